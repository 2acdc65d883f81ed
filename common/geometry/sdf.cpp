#include "common/geometry/sdf.hpp"

#include <utility>

#include "common/core/check.hpp"

namespace granair::geometry {

Sdf::Sdf(std::shared_ptr<const SdfNode> node) : node_(std::move(node)) {
    core::check(node_ != nullptr, "geometry::Sdf needs a shape, got a null node");
}

Vec3 Sdf::closest_point(const Vec3& x, double t) const {
    const SdfSample s = node_->sample(x, t);
    return x - s.distance * s.gradient;
}

double Sdf::distance(const Vec3& x) const {
    GRANAIR_ASSERT(is_static());
    return node_->distance(x, 0.0);
}

Vec3 Sdf::gradient(const Vec3& x) const {
    GRANAIR_ASSERT(is_static());
    return node_->sample(x, 0.0).gradient;
}

Vec3 Sdf::closest_point(const Vec3& x) const {
    GRANAIR_ASSERT(is_static());
    return closest_point(x, 0.0);
}

}  // namespace granair::geometry
