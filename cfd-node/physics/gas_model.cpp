#include "cfd-node/physics/gas_model.hpp"

#include "common/core/check.hpp"

namespace granair::cfd {

GasModel::GasModel(const GridShape& grid, const GasProperties& gas) : grid_(grid), gas_(gas) {
    core::check(grid.count() > 0, "the gas grid has no cells");
    const auto n = static_cast<std::size_t>(grid.count());
    velocity_.assign(3 * n, 0.0);
    eps_.assign(n, 1.0);
    pressure_.resize(n);
    grad_p_.resize(3 * n);
    // Hydrostatic gas at rest: grad p = rho_f g; p = 0 at the grid's origin corner.
    for (std::int64_t k = 0; k < grid.cells[2]; ++k)
        for (std::int64_t j = 0; j < grid.cells[1]; ++j)
            for (std::int64_t i = 0; i < grid.cells[0]; ++i) {
                const auto c =
                    static_cast<std::size_t>(i + grid.cells[0] * (j + grid.cells[1] * k));
                const Vec3 x = grid.centre(i, j, k) - grid.origin;
                pressure_[c] = gas.density * gas.gravity.dot(x);
                for (int a = 0; a < 3; ++a)
                    grad_p_[3 * c + a] = gas.density * gas.gravity[a];
            }
}

void GasModel::step(double dt) {
    core::check(dt > 0, "CFD step must be positive, got ", dt);
    time_ += dt;  // gas at rest: nothing else changes
}

void GasModel::set_void_fraction(std::vector<double> eps) {
    core::check(eps.size() == eps_.size(), "void fraction has ", eps.size(), " values for ",
                eps_.size(), " cells");
    eps_ = std::move(eps);
}

}  // namespace granair::cfd
