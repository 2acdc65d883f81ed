#pragma once
// Independent references for the coupled DEM-CFD validation (cfd_coupling_validation_test.cpp):
// the published correlations written out again here, not taken from cfd-node/physics/drag.hpp,
// so that a wrong formula in the library cannot agree with itself.
#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <vector>

#include "cfd-node/physics/void_fraction.hpp"
#include "common/core/grid.hpp"

namespace granair::coupling_validation {

inline constexpr double kPi = std::numbers::pi;

// Schiller-Naumann drag on one sphere at speed v in still gas, Re = rho_f v d / mu (< 1000):
// F = 3 pi mu d v (1 + 0.15 Re^0.687) (Cd = 24/Re (1 + 0.15 Re^0.687), F = Cd rho v^2/2 A).
inline double schiller_naumann_force(double v, double d, double rho_f, double mu) {
    const double re = rho_f * v * d / mu;
    return 3 * kPi * mu * d * v * (1 + 0.15 * std::pow(re, 0.687));
}

// Terminal settling velocity: (rho_p - rho_f) V g = F(v), by bisection on [0, v_Stokes] (F(v) >=
// the Stokes force, so the root is below the Stokes velocity); 200 halvings reach round-off.
inline double terminal_velocity(double d, double rho_p, double rho_f, double mu, double g) {
    const double weight = (rho_p - rho_f) * kPi * d * d * d / 6 * g;
    double lo = 0, hi = weight / (3 * kPi * mu * d);
    for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        (schiller_naumann_force(mid, d, rho_f, mu) < weight ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

// Ergun (1952): -dp/dx = 150 mu (1-eps)^2 U / (eps^3 d^2) + 1.75 rho (1-eps) U^2 / (eps^3 d),
// U the superficial velocity.
inline double ergun_gradient(double eps, double u_s, double d, double rho_f, double mu) {
    const double e3 = eps * eps * eps;
    return 150 * mu * (1 - eps) * (1 - eps) * u_s / (e3 * d * d) +
           1.75 * rho_f * (1 - eps) * u_s * u_s / (e3 * d);
}

// A particle cloud as the coupling sees it: the grid, centres, velocities, radii (m, m/s) and
// drag coefficients gamma_p (kg/s, F_p = gamma_p (u_p - v_p)).
struct Cloud {
    core::GridShape grid;
    Eigen::Matrix3Xd x, v;
    Eigen::VectorXd r, gamma;
};

// The coupling's per-cell exchange fields from the particles: beta_c V_c = sum_p w_pc gamma_p,
// v_s,c = sum_p w_pc gamma_p v_p / (beta_c V_c) (0 in cells without particles).
struct Exchange {
    std::vector<double> beta;  // kg m^-3 s^-1
    std::vector<double> v_s;   // 3 per cell
};

inline Exchange exchange_fields(const cfd::ParticleCellWeights& w, const Cloud& c) {
    const std::vector<double> bv = cfd::deposit(w, c.gamma.transpose());
    Eigen::Matrix3Xd gv(3, c.v.cols());
    for (Eigen::Index p = 0; p < c.v.cols(); ++p)
        gv.col(p) = c.gamma[p] * c.v.col(p);
    const std::vector<double> m = cfd::deposit(w, gv);
    Exchange e;
    const double volume = c.grid.cell_volume();
    e.beta.resize(bv.size());
    e.v_s.assign(3 * bv.size(), 0.0);
    for (std::size_t cell = 0; cell < bv.size(); ++cell) {
        e.beta[cell] = bv[cell] / volume;
        if (bv[cell] > 0)
            for (int a = 0; a < 3; ++a)
                e.v_s[3 * cell + static_cast<std::size_t>(a)] =
                    m[3 * cell + static_cast<std::size_t>(a)] / bv[cell];
    }
    return e;
}

}  // namespace granair::coupling_validation
