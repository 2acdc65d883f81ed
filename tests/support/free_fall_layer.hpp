#pragma once
// The dem section of a free-fall test scene shared by the system tests of probes
// (probe_system_test.cpp) and of liggghts-node (liggghts_system_test.cpp): 16 spheres of
// r = 50 um in one jittered lattice layer at z = 10 mm, no walls and no contacts (the layer
// falls as one), so gravity alone moves them: x(t) = x_0 + g t^2 / 2 under velocity Verlet.
// The soft contact only fixes the time-step check (t_c/20 >= dt = 1e-5 s).
#include <string>

namespace granair::testing {

inline const std::string kFreeFallLayerDem = R"(dem:
  dt: 1.0e-5
  gravity: [0, 0, -9.81]
  contact:
    particle_particle: {stiffness: 0.05, restitution: 0.9, friction: 0.5}
    particle_wall: {stiffness: 0.05, restitution: 0.9, friction: 0.5}
  particles:
    count: 16
    radius: 5.0e-5
    density: 2500
    region: {min: [0, 0, 0.010], max: [0.00043, 0.00043, 0.01012]}
    seed: 3
)";

}  // namespace granair::testing
