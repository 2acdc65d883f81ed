// The contact law's parameters and its pieces that are not inline (contact_model.hpp): functions
// of their arguments alone.
#include "dem-node/physics/contact_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/core/check.hpp"
#include "common/core/contact_time.hpp"

namespace granair::dem {

ContactParams::ContactParams(double normal_stiffness, double restitution, double friction,
                             std::optional<double> tangential_stiffness, NormalForceClip clipping)
    : k_n(normal_stiffness),
      k_t(tangential_stiffness.value_or(kDefaultTangentialStiffnessRatio * normal_stiffness)),
      e(restitution),
      mu(friction),
      clip(clipping),
      zeta(0),
      damping_n(0),
      damping_t(0),
      inv_k_t(0),
      damping_t_slip(0) {
    core::check_input(k_n > 0, "contact normal stiffness k_n must be positive, got ", k_n, " N/m");
    core::check_input(k_t > 0, "contact tangential stiffness k_t must be positive, got ", k_t,
                      " N/m");
    core::check_input(
        e > 0 && e <= 1,
        "coefficient of restitution e must be in (0, 1] (at e = 0 the damping of eq. 5 "
        "needs ln e, which diverges; use a small e such as 0.01), got ",
        e);
    core::check_input(mu >= 0, "friction coefficient mu must be >= 0, got ", mu);
    zeta = damping_ratio(e);
    damping_n = 2.0 * zeta * std::sqrt(k_n);
    damping_t = 2.0 * zeta * std::sqrt(kTangentialMassRatio * k_t);
    inv_k_t = 1.0 / k_t;
    damping_t_slip = damping_t / kTangentialMassRatio;
}

double effective_mass(double m_i, double m_j) {
    GRANAIR_ASSERT(m_i > 0 && m_j > 0);
    return 1.0 / (1.0 / m_i + 1.0 / m_j);
}

double damping_ratio(double e) {
    GRANAIR_ASSERT(e > 0 && e <= 1);
    return core::damping_ratio(e);
}

double damping_coefficient(double k, double m_eff, double e) {
    GRANAIR_ASSERT(k > 0 && m_eff > 0);
    return 2.0 * damping_ratio(e) * std::sqrt(m_eff * k);
}

double contact_duration(double k, double m_eff, double e) {
    GRANAIR_ASSERT(k > 0 && m_eff > 0);
    return core::contact_duration(k, m_eff, e);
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

}  // namespace granair::dem
