#include "common/geometry/motion.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <memory>
#include <utility>

#include "common/core/check.hpp"

namespace granair::geometry {

Motion::Motion() : Motion(std::vector<VelocityKnot>{VelocityKnot{}}) {}

Motion Motion::constant_velocity(const Vec3& v) {
    return piecewise_linear({VelocityKnot{0.0, v}});
}

Motion Motion::piecewise_linear(std::vector<VelocityKnot> knots) {
    core::check(!knots.empty(), "geometry::Motion: a velocity profile needs at least one knot");
    for (std::size_t i = 0; i < knots.size(); ++i) {
        core::check(std::isfinite(knots[i].time) && knots[i].velocity.allFinite(),
                    "geometry::Motion: knot ", i, " must be finite, got t = ", knots[i].time,
                    " s, v = (", knots[i].velocity.transpose(), ") m/s");
        core::check(i == 0 || knots[i].time > knots[i - 1].time,
                    "geometry::Motion: knot times must increase strictly; knot ", i,
                    " at t = ", knots[i].time, " s follows t = ", (i > 0 ? knots[i - 1].time : 0.0),
                    " s");
    }
    return Motion(std::move(knots));
}

Motion::Motion(std::vector<VelocityKnot> knots) : knots_(std::move(knots)) {
    integral_.assign(knots_.size(), Vec3::Zero());
    for (std::size_t i = 1; i < knots_.size(); ++i) {
        const double dt = knots_[i].time - knots_[i - 1].time;
        integral_[i] = integral_[i - 1] + 0.5 * dt * (knots_[i - 1].velocity + knots_[i].velocity);
    }
    offset_ = antiderivative(0.0);
}

Vec3 Motion::velocity(double t) const {
    if (t <= knots_.front().time) return knots_.front().velocity;
    if (t >= knots_.back().time) return knots_.back().velocity;
    // First knot after t; its predecessor starts the segment holding t.
    const auto next =
        std::upper_bound(knots_.begin(), knots_.end(), t,
                         [](double tt, const VelocityKnot& k) { return tt < k.time; });
    const VelocityKnot& a = *std::prev(next);
    const VelocityKnot& b = *next;
    const double w = (t - a.time) / (b.time - a.time);
    return (1.0 - w) * a.velocity + w * b.velocity;
}

Vec3 Motion::antiderivative(double t) const {
    if (t <= knots_.front().time) return (t - knots_.front().time) * knots_.front().velocity;
    if (t >= knots_.back().time) {
        return integral_.back() + (t - knots_.back().time) * knots_.back().velocity;
    }
    const auto next =
        std::upper_bound(knots_.begin(), knots_.end(), t,
                         [](double tt, const VelocityKnot& k) { return tt < k.time; });
    const auto i = static_cast<std::size_t>(std::distance(knots_.begin(), next)) - 1;
    const VelocityKnot& a = knots_[i];
    const VelocityKnot& b = knots_[i + 1];
    const double tau = t - a.time;
    return integral_[i] + tau * a.velocity +
           (0.5 * tau * tau / (b.time - a.time)) * (b.velocity - a.velocity);
}

Vec3 Motion::displacement(double t) const {
    return antiderivative(t) - offset_;
}

namespace {

class MovingNode final : public SdfNode {
  public:
    MovingNode(Sdf child, Motion motion) : child_(std::move(child)), motion_(std::move(motion)) {}
    double distance(const Vec3& x, double t) const override {
        return child_.distance(x - motion_.displacement(t), t);
    }
    SdfSample sample(const Vec3& x, double t) const override {
        SdfSample s = child_.sample(x - motion_.displacement(t), t);
        s.velocity += motion_.velocity(t);
        return s;
    }
    bool is_static() const override { return false; }

  private:
    Sdf child_;
    Motion motion_;
};

}  // namespace

Sdf moving(const Sdf& shape, const Motion& motion) {
    return Sdf(std::make_shared<MovingNode>(shape, motion));
}

}  // namespace granair::geometry
