#pragma once
// CfdSolver: the cfd-node's adapter between the protocol and the physics: the GasSolver (the
// volume-averaged gas equations with immersed walls) and the ParticleCoupling (void fraction,
// drag, momentum exchange). Per coupling interval it takes the DEM's ParticleState, maps it onto
// the grid, advances the gas, and answers the ParticleFluidForces the DEM applies over the next
// interval (exchange.proto; the order of the steps is in docs/architecture.md, "Serial and
// parallel order").
#include <cstdint>
#include <memory>
#include <vector>

#include "cfd-node/physics/gas_solver.hpp"
#include "cfd-node/physics/particle_coupling.hpp"
#include "common/node/node_solver.hpp"

namespace granair::cfd {

class CfdSolver final : public node::NodeSolver {
  public:
    v1::Role role() const override { return v1::ROLE_CFD; }
    v1::Capabilities capabilities() const override;
    v1::Ready setup(const v1::Setup& setup, node::Progress& progress) override;
    void accept(const messaging::Message& message) override;
    void advance(const v1::Advance& request, node::Progress& progress) override;
    void outputs(const v1::Advance& request, node::Outbox& out) override;
    std::int64_t tick() const override { return tick_; }
    std::int64_t steps() const override { return steps_; }
    std::string state_format() const override;
    std::string save_state() const override;
    void restore_state(const std::string& state, std::int64_t tick) override;
    // The gas solver setup() built (nullptr before): what the node made of the CfdScene.
    const GasSolver* gas() const { return gas_.get(); }

  private:
    void map_particles();
    // The adapter's part of save_state / restore_state, for both directions (io(x)).
    template <class IO>
    void state_io(IO& io);

    std::unique_ptr<GasSolver> gas_;
    std::unique_ptr<ParticleCoupling> coupling_;
    std::vector<ImmersedWall> walls_;
    std::vector<geometry::Sdf> particle_walls_;  // CfdScene.particle_walls: confine the weights
    bool fixed_force_ = false;  // dem.fluid_force = fixed: send one force per particle
    // CfdScene.drag_off / pressure_gradient_off (since 1.9): the arrays of a term switched off
    // are not sent.
    bool drag_ = true, pressure_gradient_ = true;
    // The particles of the last ParticleState (in its row order) and its time.
    std::vector<std::uint64_t> ids_;
    ParticleSample particles_;
    double particles_time_ = 0;
    bool have_particles_ = false;
    double dem_dt_ = 0;
    std::int64_t tick_ = 0;
    std::int64_t steps_ = 0;
};

}  // namespace granair::cfd
