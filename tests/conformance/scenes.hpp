#pragma once
// The scenes node-conformance plays, as YAML (the coordinator's own scene format), and the
// Setups the coordinator would send for them (coordinator::setup_for): a node under test gets
// exactly what a real run gives it.
#include <string>
#include <vector>

#include "granair/v1/session.pb.h"

namespace granair::conformance {

enum class SceneKind {
    coupled,   // with gas: 27 particles apart in a closed 4 x 4 x 8 mm box of air
    vacuum,    // no gas, 2000 particles far apart, no walls: free fall only
    slow_gas,  // with gas, 8^3 cells, intervals of 100 ticks (gas.dt set by a --set)
    large,     // a DEM of 12000 particles / a gas of 24^3 cells (arrays above 256 KiB)
};

// The Setup of `role` for the scene, after the `--set` style overrides.
v1::Setup scene_setup(SceneKind kind, v1::Role role, const std::vector<std::string>& sets = {});

}  // namespace granair::conformance
