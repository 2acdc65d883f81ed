#pragma once
// The DEM particle model. For now: particles created on a jittered lattice (fill()), moved by
// gravity and by the gas pressure-gradient force -V_s grad p of eq. (1), with symplectic Euler
// steps. Contacts (eq. 3-6) and drag (eq. 7) come with the dem-node issue.
//
// Storage is structure-of-arrays with 3 x N column-major matrices, so particle i's position is
// position.col(i) and the whole array is contiguous x0 y0 z0 x1 ... (the wire layout).
#include <cstdint>
#include <vector>

#include "common/core/grid.hpp"

namespace granair::dem {

using core::Vec3;

struct Lattice {
    Vec3 min = Vec3::Zero();
    Vec3 max = Vec3::Zero();
};

struct ParticleSpec {
    std::int64_t count = 0;
    double radius = 0;   // m
    double density = 0;  // kg/m^3
    Lattice region;      // where the particles start, at rest (particle_filling.hpp)
    std::uint64_t seed = 1;
};

using core::GridShape;

class DemModel {
  public:
    DemModel(const ParticleSpec& spec, const Vec3& gravity, double dt);

    // One step of dt: v += (g + F_p/m) dt; x += v dt.
    void step();

    // The gas pressure gradient (Pa/m) per cell of `grid`, 3 values per cell; applied as the
    // force -V_s grad p to particles in that cell until replaced. Empty: no gas force.
    void set_pressure_gradient(const GridShape& grid, std::vector<double> grad_p);

    // Void fraction of each cell of `grid` with each particle's volume in the cell holding
    // its centre (cell-centre model): eps = 1 - sum V_s / V_cell, at least 0.
    std::vector<double> void_fraction(const GridShape& grid) const;

    std::int64_t size() const { return static_cast<std::int64_t>(id_.size()); }
    const std::vector<std::uint64_t>& id() const { return id_; }
    const Eigen::Matrix3Xd& position() const { return position_; }
    const Eigen::Matrix3Xd& velocity() const { return velocity_; }
    const Eigen::Matrix3Xd& angular_velocity() const { return angular_velocity_; }
    const Eigen::VectorXd& radius() const { return radius_; }
    double dt() const { return dt_; }

  private:
    double dt_;
    Vec3 gravity_;
    std::vector<std::uint64_t> id_;
    Eigen::Matrix3Xd position_, velocity_, angular_velocity_;
    Eigen::VectorXd radius_, mass_, volume_;
    GridShape gas_grid_;
    std::vector<double> grad_p_;
};

}  // namespace granair::dem
