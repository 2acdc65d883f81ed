#pragma once
// DemSolver: the dem-node's adapter between the protocol (NodeSolver, protobuf messages) and
// the physics (DemModel, Eigen). The only dem-node code that sees protocol types.
#include <memory>
#include <optional>

#include "common/node/node_solver.hpp"
#include "dem-node/physics/dem_model.hpp"

namespace granair::dem {

class DemSolver final : public node::NodeSolver {
  public:
    // Logs how an adaptive team was chosen (DemParameters::adaptive_threads).
    ~DemSolver() override;
    v1::Role role() const override { return v1::ROLE_DEM; }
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

  private:
    void start_velocities(const v1::ParticleSet& particles);
    std::unique_ptr<DemModel> model_;
    std::optional<GridShape> coupling_grid_;  // set when the scene has gas
    double dt_ = 0;
    // DemScene.drag_off / pressure_gradient_off (since 1.9): the gas node sends no arrays of a
    // term switched off, and the term does not act.
    bool drag_ = true, pressure_gradient_ = true;
    std::int64_t tick_ = 0;
    std::int64_t steps_ = 0;
};

}  // namespace granair::dem
