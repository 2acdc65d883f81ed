#include "common/geometry/csg.hpp"

#include <cstddef>
#include <memory>
#include <utility>

#include "common/core/check.hpp"

namespace granair::geometry {
namespace {

class ComplementNode final : public SdfNode {
  public:
    explicit ComplementNode(Sdf child) : child_(std::move(child)) {}
    double distance(const Vec3& x, double t) const override { return -child_.distance(x, t); }
    SdfSample sample(const Vec3& x, double t) const override {
        SdfSample s = child_.sample(x, t);
        s.distance = -s.distance;
        s.gradient = -s.gradient;
        return s;
    }
    bool is_static() const override { return child_.is_static(); }

  private:
    Sdf child_;
};

// min (union) or max (intersection) over the children; the first extremum wins ties.
template <bool kMin>
class ExtremumNode final : public SdfNode {
  public:
    explicit ExtremumNode(std::vector<Sdf> children) : children_(std::move(children)) {
        for (const Sdf& c : children_)
            is_static_ = is_static_ && c.is_static();
    }
    double distance(const Vec3& x, double t) const override { return pick(x, t).second; }
    SdfSample sample(const Vec3& x, double t) const override {
        return children_[pick(x, t).first].sample(x, t);
    }
    bool is_static() const override { return is_static_; }

  private:
    // (index, distance) of the extremal child.
    std::pair<std::size_t, double> pick(const Vec3& x, double t) const {
        std::size_t best = 0;
        double best_d = children_[0].distance(x, t);
        for (std::size_t i = 1; i < children_.size(); ++i) {
            const double d = children_[i].distance(x, t);
            if (kMin ? d < best_d : d > best_d) {
                best = i;
                best_d = d;
            }
        }
        return {best, best_d};
    }

    std::vector<Sdf> children_;  // at least one
    bool is_static_ = true;
};

}  // namespace

Sdf complement(const Sdf& a) {
    return Sdf(std::make_shared<ComplementNode>(a));
}

Sdf unite(const std::vector<Sdf>& shapes) {
    core::check(!shapes.empty(), "geometry::unite needs at least one shape");
    if (shapes.size() == 1) return shapes.front();
    return Sdf(std::make_shared<ExtremumNode<true>>(shapes));
}

Sdf unite(const Sdf& a, const Sdf& b) {
    return unite(std::vector<Sdf>{a, b});
}

Sdf intersect(const std::vector<Sdf>& shapes) {
    core::check(!shapes.empty(), "geometry::intersect needs at least one shape");
    if (shapes.size() == 1) return shapes.front();
    return Sdf(std::make_shared<ExtremumNode<false>>(shapes));
}

Sdf intersect(const Sdf& a, const Sdf& b) {
    return intersect(std::vector<Sdf>{a, b});
}

Sdf subtract(const Sdf& a, const Sdf& b) {
    return intersect(a, complement(b));
}

}  // namespace granair::geometry
