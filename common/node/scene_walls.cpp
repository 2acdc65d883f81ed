#include "common/node/scene_walls.hpp"

#include <vector>

#include "common/core/check.hpp"
#include "common/geometry/csg.hpp"
#include "common/geometry/primitives.hpp"
#include "common/messaging/grid_spec.hpp"

namespace granair::node {

using messaging::from_proto;

SceneWall wall_from_proto(const v1::Wall& w) {
    const std::string what = "wall '" + w.name() + "': ";
    geometry::Sdf shape = [&] {
        try {
            switch (w.shape()) {
                case v1::Wall::PLANE:
                    return geometry::plane(from_proto(w.point()), from_proto(w.normal()));
                case v1::Wall::BOX:
                    return geometry::box(from_proto(w.centre()), from_proto(w.half_extents()));
                case v1::Wall::CYLINDER:
                    return geometry::cylinder(from_proto(w.centre()), from_proto(w.axis()),
                                              w.radius(), w.half_length());
                case v1::Wall::SPHERE:
                    return geometry::sphere(from_proto(w.centre()), w.radius());
                default:
                    break;
            }
        } catch (const core::Error& e) {
            throw core::InputError(what + e.what());
        }
        throw core::InputError(what + "no shape given");
    }();
    if (w.inverted()) shape = geometry::complement(shape);
    SceneWall wall{w.name(), shape, geometry::Motion()};
    if (w.motion_size() > 0) {
        std::vector<geometry::VelocityKnot> knots;
        for (const auto& k : w.motion())
            knots.push_back({k.time_s(), from_proto(k.velocity())});
        try {
            wall.motion = geometry::Motion::piecewise_linear(std::move(knots));
        } catch (const core::Error& e) {
            throw core::InputError(what + "motion: " + e.what());
        }
    }
    return wall;
}

}  // namespace granair::node
