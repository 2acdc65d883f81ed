#pragma once
// Lost particles: a run can end "done" with nonsense (gravity of -1e6 m/s^2 sends every particle
// through the floor), so every particle state the coordinator records is checked for particles
// that left the scene: a centre outside the gas domain (gas.grid's box, with gas), or inside a
// wall's solid (signed distance < 0 at the state's time: the particle passed through it; a
// particle touching a wall overlaps it by far less than its radius, so its centre stays out).
// The counts go to summary.json ("lost_particles") and to the log (a warning the first time,
// then only when the count has doubled since the last one); with scene.on_lost_particles: fail
// the first lost particle stops the run (RunError naming the particle, the tick and where).
// Cost: per particle, one box test and one SDF evaluation per wall, at recorded ticks only.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/config/scene.hpp"
#include "common/node/scene_walls.hpp"
#include "coordinator/summary.hpp"

namespace granair::coordinator {

struct LostCount {
    std::int64_t outside_domain = 0, inside_wall = 0;
    std::int64_t total() const { return outside_domain + inside_wall; }
    std::string
        first;  // the first lost particle: "particle 12 at [0, 0, -3] is inside wall 'floor'"
};

class LostParticles {
  public:
    explicit LostParticles(const config::Scene& scene);

    // The lost particles among `id` / `position` (xyz per particle) at time `t`.
    LostCount count(std::span<const std::uint64_t> id, std::span<const double> position,
                    double t) const;

    // count(), then the summary, the log, and (on_lost_particles: fail) a RunError.
    void check(std::int64_t tick, double t, std::span<const std::uint64_t> id,
               std::span<const double> position);

    const LostSummary& summary() const { return summary_; }

  private:
    const config::Scene& scene_;
    std::vector<node::SceneWall> walls_;
    LostSummary summary_;
    std::int64_t logged_ = 0;  // the count of the last warning
};

}  // namespace granair::coordinator
