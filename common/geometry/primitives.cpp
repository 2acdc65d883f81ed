#include "common/geometry/primitives.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include <Eigen/Geometry>

#include "common/core/check.hpp"

namespace granair::geometry {
namespace {

double sign_or_plus(double v) {
    return v < 0.0 ? -1.0 : 1.0;
}

bool all_finite(const Vec3& v) {
    return v.allFinite();
}

class PlaneNode final : public SdfNode {
  public:
    PlaneNode(const Vec3& point, const Vec3& normal) : point_(point), normal_(normal) {}
    double distance(const Vec3& x, double) const override { return normal_.dot(x - point_); }
    SdfSample sample(const Vec3& x, double t) const override {
        return {distance(x, t), normal_, Vec3::Zero()};
    }

  private:
    Vec3 point_;
    Vec3 normal_;  // unit
};

class BoxNode final : public SdfNode {
  public:
    BoxNode(const Vec3& centre, const Vec3& half) : centre_(centre), half_(half) {}
    double distance(const Vec3& x, double) const override {
        const Vec3 q = (x - centre_).cwiseAbs() - half_;
        return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    SdfSample sample(const Vec3& x, double) const override {
        const Vec3 p = x - centre_;
        const Vec3 q = p.cwiseAbs() - half_;
        const Vec3 qo = q.cwiseMax(0.0);
        const double outside = qo.norm();
        SdfSample s;
        if (outside > 0.0) {
            s.distance = outside;
            for (int a = 0; a < 3; ++a)
                s.gradient[a] = sign_or_plus(p[a]) * qo[a] / outside;
        } else {
            // The face of the largest q; on exact ties (edges, corners, medial planes) the
            // normalized sum of the tied faces' normals, e.g. the bisector on an edge.
            s.distance = q.maxCoeff();
            s.gradient = Vec3::Zero();
            for (int a = 0; a < 3; ++a) {
                if (q[a] == s.distance) s.gradient[a] = sign_or_plus(p[a]);
            }
            s.gradient.normalize();
        }
        return s;
    }

  private:
    Vec3 centre_;
    Vec3 half_;
};

class SphereNode final : public SdfNode {
  public:
    SphereNode(const Vec3& centre, double radius) : centre_(centre), radius_(radius) {}
    double distance(const Vec3& x, double) const override { return (x - centre_).norm() - radius_; }
    SdfSample sample(const Vec3& x, double) const override {
        const Vec3 p = x - centre_;
        const double r = p.norm();
        return {r - radius_, r > 0.0 ? Vec3(p / r) : Vec3::UnitZ(), Vec3::Zero()};
    }

  private:
    Vec3 centre_;
    double radius_;
};

class CylinderNode final : public SdfNode {
  public:
    CylinderNode(const Vec3& centre, const Vec3& axis, double radius, double half_length)
        : centre_(centre),
          axis_(axis),
          ortho_(axis.unitOrthogonal()),
          radius_(radius),
          half_length_(half_length) {}
    double distance(const Vec3& x, double) const override {
        const Vec3 p = x - centre_;
        const double h = p.dot(axis_);
        const double rho = (p - h * axis_).norm();
        const double d1 = rho - radius_;
        const double d2 = std::abs(h) - half_length_;
        return std::hypot(std::max(d1, 0.0), std::max(d2, 0.0)) + std::min(std::max(d1, d2), 0.0);
    }
    SdfSample sample(const Vec3& x, double) const override {
        const Vec3 p = x - centre_;
        const double h = p.dot(axis_);
        const Vec3 radial = p - h * axis_;
        const double rho = radial.norm();
        const Vec3 e_rho = rho > 0.0 ? Vec3(radial / rho) : ortho_;
        const Vec3 e_h = sign_or_plus(h) * axis_;
        const double d1 = rho - radius_;
        const double d2 = std::abs(h) - half_length_;
        const double o1 = std::max(d1, 0.0);
        const double o2 = std::max(d2, 0.0);
        const double outside = std::hypot(o1, o2);
        SdfSample s;
        if (outside > 0.0) {
            s.distance = outside;
            s.gradient = (o1 * e_rho + o2 * e_h) / outside;
        } else if (d1 > d2) {
            s.distance = d1;
            s.gradient = e_rho;
        } else if (d2 > d1) {
            s.distance = d2;
            s.gradient = e_h;
        } else {  // tie: on a rim, or inside equidistant from mantle and cap
            s.distance = d1;
            s.gradient = (e_rho + e_h).normalized();
        }
        return s;
    }

  private:
    Vec3 centre_;
    Vec3 axis_;   // unit
    Vec3 ortho_;  // a unit vector normal to the axis, for points on the axis
    double radius_;
    double half_length_;
};

}  // namespace

Sdf plane(const Vec3& point, const Vec3& normal) {
    core::check(all_finite(point), "geometry::plane: point must be finite, got (",
                point.transpose(), ")");
    const double n = normal.norm();
    core::check(std::isfinite(n) && n > 0.0,
                "geometry::plane: the normal must be a finite non-zero vector, got (",
                normal.transpose(), ")");
    return Sdf(std::make_shared<PlaneNode>(point, normal / n));
}

Sdf box(const Vec3& centre, const Vec3& half_extents) {
    core::check(all_finite(centre), "geometry::box: centre must be finite, got (",
                centre.transpose(), ")");
    core::check(all_finite(half_extents) && half_extents.minCoeff() > 0.0,
                "geometry::box: half extents must be finite and > 0 m, got (",
                half_extents.transpose(), ")");
    return Sdf(std::make_shared<BoxNode>(centre, half_extents));
}

Sdf sphere(const Vec3& centre, double radius) {
    core::check(all_finite(centre), "geometry::sphere: centre must be finite, got (",
                centre.transpose(), ")");
    core::check(std::isfinite(radius) && radius > 0.0,
                "geometry::sphere: radius must be finite and > 0 m, got ", radius);
    return Sdf(std::make_shared<SphereNode>(centre, radius));
}

Sdf cylinder(const Vec3& centre, const Vec3& axis, double radius, double half_length) {
    core::check(all_finite(centre), "geometry::cylinder: centre must be finite, got (",
                centre.transpose(), ")");
    const double n = axis.norm();
    core::check(std::isfinite(n) && n > 0.0,
                "geometry::cylinder: the axis must be a finite non-zero vector, got (",
                axis.transpose(), ")");
    core::check(std::isfinite(radius) && radius > 0.0,
                "geometry::cylinder: radius must be finite and > 0 m, got ", radius);
    core::check(std::isfinite(half_length) && half_length > 0.0,
                "geometry::cylinder: half length must be finite and > 0 m, got ", half_length);
    return Sdf(std::make_shared<CylinderNode>(centre, axis / n, radius, half_length));
}

}  // namespace granair::geometry
