#pragma once
// LiggghtsSolver: the liggghts-node's NodeSolver (rank 0): the protocol's DEM part turned into
// LIGGGHTS commands (deck.hpp) that the Engine runs on every rank, and LIGGGHTS' atoms back
// into messages. The mapping of each scene key is in docs/liggghts-node.md.
#include <cstdint>
#include <vector>

#include "common/node/node_solver.hpp"
#include "liggghts-node/engine.hpp"

namespace granair::lig {

class LiggghtsSolver final : public node::NodeSolver {
  public:
    explicit LiggghtsSolver(Engine& engine) : engine_(engine) {}
    v1::Role role() const override { return v1::ROLE_DEM; }
    v1::Capabilities capabilities() const override;
    v1::Ready setup(const v1::Setup& setup, node::Progress& progress) override;
    void accept(const messaging::Message& message) override;
    void advance(const v1::Advance& request, node::Progress& progress) override;
    void outputs(const v1::Advance& request, node::Outbox& out) override;
    std::int64_t tick() const override { return tick_; }
    std::int64_t steps() const override { return steps_; }

  private:
    // Runs `n` LIGGGHTS steps in chunks of about a tenth of a second each, calling
    // after_chunk(steps done) after each (for the heartbeats' progress).
    template <class AfterChunk>
    void run_steps(std::int64_t n, AfterChunk&& after_chunk);

    Engine& engine_;
    double dt_ = 0;
    std::int64_t tick_ = 0, steps_ = 0;
    std::int64_t count_ = 0;
    bool fixed_fluid_force_ = false;
    bool coupled_ = false;
    bool fresh_run_ = true;       // the next `run` sets LIGGGHTS up (pre yes)
    std::int64_t chunk_ = 10;     // steps per `run` command, adapted to the wall time
    std::vector<double> volume_;  // per particle by id, m^3 (the pressure-gradient force)
    double density_ = 0;          // kg/m^3
    bool warned_stiff_drag_ = false;
};

}  // namespace granair::lig
