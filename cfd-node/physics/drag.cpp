#include "cfd-node/physics/drag.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "common/core/check.hpp"

namespace granair::cfd {
namespace {

constexpr double kGidaspowSwitch = 0.8;    // eq. (8): Ergun for eps <= 0.8
constexpr double kBlendSharpness = 262.5;  // Huilin & Gidaspow (2003): arctan(262.5 (eps - 0.8))
constexpr double kReTurbulent = 1000;      // eq. (9): Cd = 0.44 above

void check_input_values(const DragInput& in) {
    core::check(std::isfinite(in.eps) && in.eps > 0 && in.eps <= 1,
                "drag: void fraction eps must be in (0, 1], got ", in.eps);
    core::check(std::isfinite(in.slip) && in.slip >= 0,
                "drag: slip speed |u_f - v| must be finite and >= 0, got ", in.slip, " m/s");
    core::check(std::isfinite(in.d) && in.d > 0, "drag: particle diameter must be positive, got ",
                in.d, " m");
    core::check(std::isfinite(in.rho_f) && in.rho_f > 0, "drag: gas density must be positive, got ",
                in.rho_f, " kg/m^3");
    core::check(std::isfinite(in.mu_f) && in.mu_f > 0, "drag: gas viscosity must be positive, got ",
                in.mu_f, " Pa s");
}

// Each law as beta / (1 - eps) (kg m^-3 s^-1): beta = (1 - eps) * this, gamma = V_s * this.
// Inputs already checked.
double ergun_per_solid(const DragInput& in) {
    return 150 * (1 - in.eps) / in.eps * in.mu_f / (in.d * in.d) + 1.75 * in.rho_f / in.d * in.slip;
}

double wen_yu_per_solid(const DragInput& in) {
    const double re = reynolds_number(in);
    const double crowding = std::pow(in.eps, -2.65);
    if (re <= kReTurbulent) {
        // 3/4 Cd eps rho_f slip / d with Cd slip = 24 mu_f / (eps rho_f d) (1 + 0.15 Re^0.687).
        return 18 * in.mu_f / (in.d * in.d) * (1 + 0.15 * std::pow(re, 0.687)) * crowding;
    }
    return 0.75 * 0.44 * in.eps / in.d * in.rho_f * in.slip * crowding;
}

double di_felice_per_solid(const DragInput& in) {
    const double re = reynolds_number(in);
    // Cd slip = (0.63 + 4.8 / sqrt(Re))^2 slip = (0.63 sqrt(slip) + 4.8 sqrt(slip / Re))^2,
    // slip / Re = mu_f / (eps rho_f d): finite at slip = 0.
    const double viscous_speed = in.mu_f / (in.eps * in.rho_f * in.d);  // m/s
    const double root = 0.63 * std::sqrt(in.slip) + 4.8 * std::sqrt(viscous_speed);
    // Re clamped only inside chi: log10(0) is -inf; at the clamp exp(...) underflows to 0.
    const double re_chi = std::max(re, std::numeric_limits<double>::min());
    const double lg = 1.5 - std::log10(re_chi);
    const double chi = 3.7 - 0.65 * std::exp(-lg * lg / 2);
    return 0.75 * root * root * in.rho_f * std::pow(in.eps, 2 - chi) / in.d;
}

double per_solid(DragLaw law, const DragInput& in) {
    switch (law) {
        case DragLaw::gidaspow:
            return in.eps <= kGidaspowSwitch ? ergun_per_solid(in) : wen_yu_per_solid(in);
        case DragLaw::di_felice:
            return di_felice_per_solid(in);
        case DragLaw::gidaspow_blended: {
            const double phi = gidaspow_blend_weight(in.eps);
            return (1 - phi) * ergun_per_solid(in) + phi * wen_yu_per_solid(in);
        }
    }
    throw core::Error("drag: unknown drag law value " + std::to_string(static_cast<int>(law)));
}

}  // namespace

double gidaspow_blend_weight(double eps) {
    return 0.5 + std::atan(kBlendSharpness * (eps - kGidaspowSwitch)) / std::numbers::pi;
}

double reynolds_number(const DragInput& in) {
    check_input_values(in);
    return in.slip * in.eps * in.rho_f * in.d / in.mu_f;
}

double schiller_naumann_cd(double re) {
    core::check(std::isfinite(re) && re > 0,
                "Schiller-Naumann Cd needs a positive, finite Reynolds number, got ", re);
    if (re > kReTurbulent) return 0.44;
    return 24 / re * (1 + 0.15 * std::pow(re, 0.687));
}

double ergun_beta(const DragInput& in) {
    check_input_values(in);
    return (1 - in.eps) * ergun_per_solid(in);
}

double wen_yu_beta(const DragInput& in) {
    check_input_values(in);
    return (1 - in.eps) * wen_yu_per_solid(in);
}

double di_felice_beta(const DragInput& in) {
    check_input_values(in);
    return (1 - in.eps) * di_felice_per_solid(in);
}

double drag_beta(DragLaw law, const DragInput& in) {
    check_input_values(in);
    return (1 - in.eps) * per_solid(law, in);
}

double particle_drag_coefficient(DragLaw law, const DragInput& in) {
    check_input_values(in);
    core::check(in.eps < 1,
                "drag: the particle drag coefficient beta V_s / (1 - eps) needs eps < 1, got ",
                in.eps);
    const double volume = std::numbers::pi * in.d * in.d * in.d / 6;
    return per_solid(law, in) * volume;
}

}  // namespace granair::cfd
