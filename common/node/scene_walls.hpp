#pragma once
// The scene's walls as the protocol sends them (v1::Wall) -> geometry: the same conversion for
// every node, so that the DEM's walls and the gas's immersed walls are the same objects.
#include <string>

#include "common/geometry/motion.hpp"
#include "common/geometry/sdf.hpp"
#include "granair/v1/scene.pb.h"

namespace granair::node {

struct SceneWall {
    std::string name;
    geometry::Sdf shape;      // where the wall is at t = 0 (inverted if the scene says so)
    geometry::Motion motion;  // its translation (at rest when the scene gives none)
};

// Throws core::InputError naming the wall for a shape without its dimensions or a bad motion.
SceneWall wall_from_proto(const v1::Wall& wall);

}  // namespace granair::node
