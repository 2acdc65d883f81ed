#pragma once
// Gas-particle drag: the interphase momentum transfer coefficient beta of eq. (7)-(10) of the
// die-filling paper (Yao et al. 2018; the equations and the laws' sources: docs/references.md),
// and the per-particle force coefficient gamma.
//
// Sign and units. The drag on one particle (eq. 7) is
//     F_d = beta / (1 - eps) * (u_f - v) * V_s = gamma * (u_f - v),
//     gamma = beta V_s / (1 - eps)                                    [kg/s],
// beta in kg m^-3 s^-1, eps the gas volume fraction (void fraction) of the particle's cell,
// u_f the gas velocity, v the particle velocity, V_s = pi d^3 / 6 the particle volume.
// F_d pushes the particle towards the gas velocity; the gas feels -F_d (eq. 13).
//
// Reynolds number (eq. 10): Re = |u_f - v| eps rho_f d / mu_f (dimensionless).
//
// Every law is written with 1/Re eliminated (Cd * |u_f - v| is expanded), so beta is finite
// and continuous as the slip |u_f - v| -> 0, and beta(slip = 0) is the viscous (Stokes or
// Ergun) limit. Only schiller_naumann_cd itself is singular (at Re = 0).
//
// Laws:
//  - gidaspow (eq. 8 of the die-filling paper): Ergun for eps <= 0.8, Wen-Yu for eps > 0.8:
//      beta_Ergun  = 150 (1-eps)^2 / eps * mu_f / d^2 + 1.75 (1-eps) rho_f / d * |u_f - v|
//      beta_WenYu  = 3/4 Cd eps (1-eps) / d * rho_f |u_f - v| eps^-2.65   (as printed)
//                  = 18 mu_f (1-eps) / d^2 (1 + 0.15 Re^0.687) eps^-2.65  (Re <= 1000)
//                  = 0.33 eps (1-eps) / d * rho_f |u_f - v| eps^-2.65     (Re > 1000)
//    with the Schiller-Naumann Cd of eq. (9). The switch at eps = 0.8 is discontinuous: that
//    is the published law (Ergun / Wen-Yu at eps = 0.8 is 1.153 as slip -> 0 and 1.212 at
//    Re = 26.7, e.g. d = 1 mm in air at 0.5 m/s).
//  - gidaspow_blended (Huilin & Gidaspow 2003, eq. 23-24 of their paper): the same two laws
//    blended by a smooth weight instead of the switch,
//      beta = (1 - phi) beta_Ergun + phi beta_WenYu,  phi = 1/2 + arctan(262.5 (eps - 0.8)) / pi,
//    continuous (and smooth) in eps; phi = 1/2 at 0.8, < 0.0122 below eps = 0.7 and > 0.9878
//    above 0.9 (1/(26.25 pi)), so it meets each law away from the switch.
//  - di_felice (Di Felice 1994): the force on one particle is
//      F_d = 1/2 Cd rho_f (pi d^2 / 4) eps^2 |u_f - v| (u_f - v) eps^-chi,
//      Cd  = (0.63 + 4.8 / sqrt(Re))^2,
//      chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2),
//    expressed as beta = 3/4 Cd rho_f |u_f - v| eps^(2-chi) (1-eps) / d so that eq. (7) holds;
//    Cd |u_f - v| = (0.63 sqrt(|u_f - v|) + 4.8 sqrt(mu_f / (eps rho_f d)))^2 has no 1/Re.
//    In chi, Re is clamped below at the smallest normal double (2.2e-308) so log10 stays
//    finite; chi -> 3.7 as Re -> 0 and the clamp gives exactly 3.7 there (exp underflows to 0).
//
// Preconditions (checked, core::Error): eps in (0, 1], slip >= 0, d, rho_f, mu_f > 0 and all
// finite; particle_drag_coefficient needs eps in (0, 1) (it divides by 1 - eps in eq. 7).
#include "common/core/model_options.hpp"

namespace granair::cfd {

struct DragInput {
    double eps = 1;        // gas volume fraction of the particle's cell, in (0, 1]
    double slip = 0;       // |u_f - v|, m/s
    double d = 1e-3;       // particle diameter, m
    double rho_f = 1.2;    // gas density, kg/m^3
    double mu_f = 1.8e-5;  // gas dynamic viscosity, Pa s
};

// gidaspow (Ergun + Wen-Yu, eq. 8), di_felice or gidaspow_blended; named by core::option_name.
using core::DragLaw;

// Eq. (10): Re = slip eps rho_f d / mu_f.
double reynolds_number(const DragInput& in);

// Eq. (9), Schiller-Naumann: Cd = 24/Re (1 + 0.15 Re^0.687) for Re <= 1000, 0.44 above.
// Singular at Re = 0: needs Re > 0 (checked). The drag laws do not call it for Re <= 1000.
double schiller_naumann_cd(double re);

// The individual betas (kg m^-3 s^-1), each valid for any eps in (0, 1] (no eps = 0.8 switch).
double ergun_beta(const DragInput& in);
double wen_yu_beta(const DragInput& in);
double di_felice_beta(const DragInput& in);

// The weight of Wen-Yu in gidaspow_blended: phi = 1/2 + arctan(262.5 (eps - 0.8)) / pi.
double gidaspow_blend_weight(double eps);

// beta of eq. (7) for the chosen law (gidaspow switches at eps = 0.8: Ergun for eps <= 0.8).
double drag_beta(DragLaw law, const DragInput& in);

// gamma = beta V_s / (1 - eps), kg/s: the particle's drag is F = gamma (u_f - v).
// Needs eps in (0, 1). Computed without dividing by 1 - eps (beta carries that factor), so it
// is accurate for eps close to 1; it tends to 3 pi mu_f d (Stokes) for gidaspow as eps -> 1 and
// slip -> 0.
double particle_drag_coefficient(DragLaw law, const DragInput& in);

}  // namespace granair::cfd
