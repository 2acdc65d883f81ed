#include "dem-node/physics/contact_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/core/check.hpp"

namespace granair::dem {

ContactParams::ContactParams(double normal_stiffness, double restitution, double friction,
                             std::optional<double> tangential_stiffness, NormalForceClip clipping)
    : k_n(normal_stiffness),
      k_t(tangential_stiffness.value_or(kDefaultTangentialStiffnessRatio * normal_stiffness)),
      e(restitution),
      mu(friction),
      clip(clipping) {
    core::check_input(k_n > 0, "contact normal stiffness k_n must be positive, got ", k_n, " N/m");
    core::check_input(k_t > 0, "contact tangential stiffness k_t must be positive, got ", k_t,
                      " N/m");
    core::check_input(e > 0 && e <= 1, "coefficient of restitution e must be in (0, 1], got ", e);
    core::check_input(mu >= 0, "friction coefficient mu must be >= 0, got ", mu);
}

double effective_mass(double m_i, double m_j) {
    GRANAIR_ASSERT(m_i > 0 && m_j > 0);
    return 1.0 / (1.0 / m_i + 1.0 / m_j);
}

double damping_ratio(double e) {
    GRANAIR_ASSERT(e > 0 && e <= 1);
    const double ln_e = std::log(e);
    return -ln_e / std::sqrt(std::numbers::pi * std::numbers::pi + ln_e * ln_e);
}

double damping_coefficient(double k, double m_eff, double e) {
    GRANAIR_ASSERT(k > 0 && m_eff > 0);
    return 2.0 * damping_ratio(e) * std::sqrt(m_eff * k);
}

double contact_duration(double k, double m_eff, double e) {
    GRANAIR_ASSERT(k > 0 && m_eff > 0);
    const double zeta = damping_ratio(e);
    return std::numbers::pi / (std::sqrt(k / m_eff) * std::sqrt(1.0 - zeta * zeta));
}

ContactGeometry sphere_pair_geometry(const Vec3& x_i, double r_i, const Vec3& x_j, double r_j) {
    const Vec3 d = x_i - x_j;
    const double dist = d.norm();
    core::check(dist > 0, "two spheres have coincident centres at (", x_i.x(), ", ", x_i.y(), ", ",
                x_i.z(), "): the contact normal is undefined");
    ContactGeometry g;
    g.normal = d / dist;
    g.overlap = r_i + r_j - dist;
    g.arm_i = -r_i * g.normal;
    g.arm_j = r_j * g.normal;
    return g;
}

ContactGeometry sphere_wall_geometry(double r_i, double distance, const Vec3& normal) {
    GRANAIR_ASSERT(std::abs(normal.norm() - 1.0) < 1e-9);
    ContactGeometry g;
    g.normal = normal;
    g.overlap = r_i - distance;
    g.arm_i = -r_i * normal;
    return g;
}

double normal_force(const ContactParams& p, double eta_n, double overlap, double v_n) {
    const double f = p.k_n * overlap - eta_n * v_n;  // eq. (4), positive = repulsive
    return p.clip == NormalForceClip::kNonNegative ? std::max(f, 0.0) : f;
}

TangentialForce tangential_force(const ContactParams& p, double eta_t, double f_n,
                                 const Vec3& normal, const Vec3& v_t, double dt,
                                 TangentialHistory& history) {
    Vec3& xi = history.displacement;
    // (1) The contact frame turned since the last step: rotate xi into the new tangent plane.
    const double old_length = xi.norm();
    xi -= xi.dot(normal) * normal;
    const double projected = xi.norm();
    if (projected > 0) xi *= old_length / projected;
    // (2)-(3) Accumulate the tangential displacement; spring-dashpot trial force.
    xi += v_t * dt;
    TangentialForce out;
    out.force = -p.k_t * xi - eta_t * v_t;
    // (4) Coulomb limit, eq. (6); rescale the spring so that it is consistent with it.
    const double limit = p.mu * std::abs(f_n);
    const double trial = out.force.norm();
    if (trial > limit) {
        out.sliding = true;
        out.force *= limit / trial;
        xi = -(out.force + eta_t * v_t) / p.k_t;
    }
    return out;
}

ContactForce compute_contact(const ContactParams& p, const ContactGeometry& g,
                             const RelativeMotion& motion, double m_eff, double dt,
                             TangentialHistory& history) {
    GRANAIR_ASSERT(m_eff > 0 && dt > 0);
    ContactForce out;
    if (g.overlap <= 0) {
        history.displacement.setZero();
        return out;
    }
    const Vec3& n = g.normal;
    const Vec3 v_c =
        (motion.v_i + motion.w_i.cross(g.arm_i)) - (motion.v_j + motion.w_j.cross(g.arm_j));
    const double v_n = v_c.dot(n);
    const Vec3 v_t = v_c - v_n * n;

    const double zeta = damping_ratio(p.e);
    const double eta_n = 2.0 * zeta * std::sqrt(m_eff * p.k_n);
    const double eta_t = 2.0 * zeta * std::sqrt(kTangentialMassRatio * m_eff * p.k_t);

    out.normal_force = normal_force(p, eta_n, g.overlap, v_n);
    const TangentialForce t = tangential_force(p, eta_t, out.normal_force, n, v_t, dt, history);
    out.sliding = t.sliding;
    out.force_i = out.normal_force * n + t.force;
    out.torque_i = g.arm_i.cross(t.force);
    out.torque_j = g.arm_j.cross(-t.force);
    return out;
}

}  // namespace granair::dem
