#pragma once
// The DEM time-step rule: the step dt against the shortest contact duration t_c of the lightest
// particle. One rule for the scene loader (the dem.dt check and dem.dt: auto, before any node
// starts) and the DEM (its own check of the step it is given).
//
//   t_c   = min(t_pp, t_pw), the lightest particle (mass m) against another one and a wall:
//           t_pp = contact_duration(k_pp, m/2, e_pp)   m_eff = m m / (m + m) = m/2
//           t_pw = contact_duration(k_pw, m,   e_pw)   m_eff = m (a wall's mass is infinite)
//           (contact_duration(): eq. 4-5, common/core/contact_time.hpp)
//   limit: dt <= t_c / kDtLimitDivisor = t_c / 20 (to a relative 1e-9)
//   auto:  dt  = t_c / N, N = dem.steps_per_contact (default kDtAutoDivisor = 50, at least
//          kDtLimitDivisor = 20), rounded down to 1, 2 or 5 x 10^k s
//
// Why 20. The explicit central-difference scheme of Cundall & Strack (1979; velocity Verlet is
// the same scheme) is stable on one undamped linear contact only for dt < 2 / omega0 =
// (2 / pi) t_c ~ 0.64 t_c, and O'Sullivan & Bray (2004) show that in an assembly, where a
// particle has several contacts at once, the critical step lies below that single-contact
// estimate. Neither paper prescribes t_c / 20: it is the margin commonly taken in DEM practice
// for the linear spring-dashpot, about 30 times below the single-contact bound, with some 20
// steps across each contact's force pulse. `auto` takes 50 steps per contact, well resolved.
//   P. A. Cundall, O. D. L. Strack (1979), A discrete numerical model for granular
//     assemblies, Geotechnique 29(1), 47-65.
//   C. O'Sullivan, J. D. Bray (2004), Selecting a suitable time step for discrete element
//     simulations that use the central difference time integration scheme, Engineering
//     Computations 21(2/3/4), 278-303.
//
// Preconditions (k > 0, m > 0, 0 < e <= 1, t_c > 0) are the callers' to check.
#include <cmath>
#include <cstdlib>
#include <string>

#include "common/core/contact_time.hpp"

namespace granair::core {

inline constexpr double kDtLimitDivisor = 20;  // dt <= t_c / 20
inline constexpr double kDtAutoDivisor = 50;   // dt: auto is t_c / 50, rounded down

// The normal law of one pairing (particle-particle or particle-wall).
struct NormalLaw {
    double stiffness = 0;    // k_n, N/m
    double restitution = 0;  // e in (0, 1]
};

// The shortest contact duration of the lightest particle, and the pairing that gives it.
struct ShortestContact {
    double duration = 0;        // t_c, s
    bool against_wall = false;  // true: the particle-wall contact is the shorter (strictly)
};

// t_c of the lightest particle, of mass `lightest_mass` (kg), against another one
// (`particle_particle`, m_eff = m/2) and against a wall (`particle_wall`, m_eff = m). The same
// double, bit for bit, as std::min(contact_duration(k_pp, 0.5 * m, e_pp),
// contact_duration(k_pw, m, e_pw)); a tie counts as particle-particle.
inline ShortestContact shortest_contact(NormalLaw particle_particle, NormalLaw particle_wall,
                                        double lightest_mass) {
    const double t_pp = contact_duration(particle_particle.stiffness, 0.5 * lightest_mass,
                                         particle_particle.restitution);
    const double t_pw =
        contact_duration(particle_wall.stiffness, lightest_mass, particle_wall.restitution);
    if (t_pw < t_pp) return {t_pw, true};
    return {t_pp, false};
}

inline double shortest_contact_duration(NormalLaw particle_particle, NormalLaw particle_wall,
                                        double lightest_mass) {
    return shortest_contact(particle_particle, particle_wall, lightest_mass).duration;
}

// The largest step the rule allows for contact duration `t_c`.
inline double max_time_step(double t_c) {
    return t_c / kDtLimitDivisor;
}

// Whether step `dt` keeps to the limit for `t_c`, to a relative kDtLimitTolerance: a dt equal
// to t_c/20 but for rounding (its decimal text, or the same t_c computed in another order)
// passes; a dt further above does not.
inline constexpr double kDtLimitTolerance = 1e-9;
inline bool within_time_step_limit(double dt, double t_c) {
    return dt <= max_time_step(t_c) * (1 + kDtLimitTolerance);
}

// The largest 1, 2 or 5 x 10^k at most `x` (> 0, finite), as the double its decimal text gives
// (2e-5 is the double nearest 2 x 10^-5, not 2 x 10^-5 computed by pow).
inline double round_down_125(double x) {
    int exponent = static_cast<int>(std::floor(std::log10(x)));
    double mantissa = x / std::pow(10.0, exponent);
    constexpr double kSlack = 1 + 1e-12;  // log10 and pow round; 2e-5 must stay 2e-5
    if (mantissa * kSlack >= 10) {
        ++exponent;
        mantissa /= 10;
    } else if (mantissa * kSlack < 1) {
        --exponent;
        mantissa *= 10;
    }
    const int step = mantissa * kSlack >= 5 ? 5 : mantissa * kSlack >= 2 ? 2 : 1;
    // strtod, not stod: it never throws (a subnormal or zero x gives a subnormal or 0, which
    // the scene loader refuses as a step).
    const std::string text = std::to_string(step) + "e" + std::to_string(exponent);
    return std::strtod(text.c_str(), nullptr);
}

// The step dem.dt: auto takes for contact duration `t_c` and `steps_per_contact` N (>= 20,
// dem.steps_per_contact): t_c / N rounded down to 1, 2 or 5 x 10^k s (the scene loader then
// caps it at dem.dt's largest value). At the default N = 50 the same double as before the key.
inline double auto_time_step(double t_c, double steps_per_contact = kDtAutoDivisor) {
    return round_down_125(t_c / steps_per_contact);
}

}  // namespace granair::core
