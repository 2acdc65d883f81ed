#include "dem-node/physics/dem_model.hpp"

#include <cmath>
#include <numbers>

#include "common/core/check.hpp"
#include "dem-node/physics/particle_filling.hpp"

namespace granair::dem {
DemModel::DemModel(const ParticleSpec& spec, const Vec3& gravity, double dt)
    : dt_(dt), gravity_(gravity) {
    core::check(spec.count > 0 && spec.radius > 0 && spec.density > 0 && dt > 0,
                "invalid particle set: count ", spec.count, ", radius ", spec.radius,
                " m, density ", spec.density, " kg/m^3, dt ", dt, " s");
    // The initial particles: particle_filling's jittered lattice, at rest (its capacity check
    // names the limit when the region is too small).
    FillSpec fs;
    fs.min = spec.region.min;
    fs.max = spec.region.max;
    fs.count = spec.count;
    fs.sizes = {SizeDistribution::Kind::mono, spec.radius, 0, 0};
    fs.seed = spec.seed;
    FilledParticles filled = fill(fs);
    const auto n = spec.count;
    id_.resize(static_cast<std::size_t>(n));
    for (std::int64_t p = 0; p < n; ++p)
        id_[static_cast<std::size_t>(p)] = static_cast<std::uint64_t>(p);
    position_ = std::move(filled.position);
    radius_ = std::move(filled.radius);
    velocity_ = Eigen::Matrix3Xd::Zero(3, n);
    angular_velocity_ = Eigen::Matrix3Xd::Zero(3, n);
    volume_ = (4.0 / 3.0 * std::numbers::pi) * radius_.array().cube().matrix();
    mass_ = volume_ * spec.density;
}

void DemModel::set_pressure_gradient(const GridShape& grid, std::vector<double> grad_p) {
    core::check(grad_p.empty() || static_cast<std::int64_t>(grad_p.size()) == 3 * grid.count(),
                "pressure gradient has ", grad_p.size(), " values for ", grid.count(), " cells");
    gas_grid_ = grid;
    grad_p_ = std::move(grad_p);
}

void DemModel::step() {
    const auto n = size();
    for (std::int64_t p = 0; p < n; ++p) {
        Vec3 a = gravity_;
        if (!grad_p_.empty()) {
            const std::int64_t c = gas_grid_.locate(position_.col(p));
            if (c >= 0) {
                const Vec3 g(grad_p_[3 * c], grad_p_[3 * c + 1], grad_p_[3 * c + 2]);
                a -= volume_[p] / mass_[p] * g;  // eq. (1): -V_s grad p
            }
        }
        velocity_.col(p) += a * dt_;
        position_.col(p) += velocity_.col(p) * dt_;
    }
}

std::vector<double> DemModel::void_fraction(const GridShape& grid) const {
    std::vector<double> solid(static_cast<std::size_t>(grid.count()), 0.0);
    for (std::int64_t p = 0; p < size(); ++p) {
        const std::int64_t c = grid.locate(position_.col(p));
        if (c >= 0) solid[static_cast<std::size_t>(c)] += volume_[p];
    }
    const double cell_volume = grid.cell_volume();
    for (double& s : solid)
        s = std::max(0.0, 1.0 - s / cell_volume);
    return solid;
}

}  // namespace granair::dem
