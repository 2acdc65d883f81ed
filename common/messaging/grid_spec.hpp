#pragma once
// v1::GridSpec <-> core::GridShape.
#include "common/core/check.hpp"
#include "common/core/grid.hpp"
#include "granair/v1/scene.pb.h"

namespace granair::messaging {

inline v1::Vec3 to_proto(const core::Vec3& v) {
    v1::Vec3 p;
    p.set_x(v.x());
    p.set_y(v.y());
    p.set_z(v.z());
    return p;
}

inline core::Vec3 from_proto(const v1::Vec3& v) {
    return {v.x(), v.y(), v.z()};
}

inline v1::GridSpec to_proto(const core::GridShape& g) {
    v1::GridSpec p;
    for (int a = 0; a < 3; ++a)
        p.add_cells(static_cast<std::uint32_t>(g.cells[a]));
    *p.mutable_origin() = to_proto(g.origin);
    *p.mutable_spacing() = to_proto(g.spacing);
    return p;
}

// Throws core::Error if the spec is not a valid grid.
inline core::GridShape from_proto(const v1::GridSpec& p) {
    core::check(p.cells_size() == 3, "a grid needs 3 cell counts, got ", p.cells_size());
    core::GridShape g;
    for (int a = 0; a < 3; ++a) {
        g.cells[a] = p.cells(a);
        core::check(g.cells[a] > 0, "a grid needs at least one cell per axis");
    }
    g.origin = from_proto(p.origin());
    g.spacing = from_proto(p.spacing());
    core::check(g.spacing.minCoeff() > 0, "a grid needs positive cell sizes");
    return g;
}

}  // namespace granair::messaging
