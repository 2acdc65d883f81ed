#pragma once
// The gas model. For now the gas stays at rest: u = 0 and the pressure is hydrostatic,
// p = rho_f g . (x - origin) (the reference is arbitrary: only
// grad p = rho_f g enters the particles' force -V_s grad p of eq. (1)). The void fraction the
// DEM sends is kept and reported. The volume-averaged equations (11)-(13) come with the
// cfd-node issue.
#include <cstdint>
#include <vector>

#include "common/core/grid.hpp"

namespace granair::cfd {

using core::GridShape;
using core::Vec3;

struct GasProperties {
    double density = 1.2;       // kg/m^3
    double viscosity = 1.8e-5;  // Pa s
    Vec3 gravity{0, 0, -9.81};  // m/s^2
};

class GasModel {
  public:
    GasModel(const GridShape& grid, const GasProperties& gas);

    void step(double dt);  // one CFD step
    void set_void_fraction(std::vector<double> eps);

    const GridShape& grid() const { return grid_; }
    const std::vector<double>& velocity() const { return velocity_; }         // 3 per cell
    const std::vector<double>& pressure() const { return pressure_; }         // Pa
    const std::vector<double>& pressure_gradient() const { return grad_p_; }  // 3 per cell
    const std::vector<double>& void_fraction() const { return eps_; }
    double time() const { return time_; }

  private:
    GridShape grid_;
    GasProperties gas_;
    std::vector<double> velocity_, pressure_, grad_p_, eps_;
    double time_ = 0;
};

}  // namespace granair::cfd
