// Stability of the DEM at the extremes, through the real DemModel
// (dem-node/physics/dem_model.hpp): restitution from 0.01 to 1, friction 0 and >= 1, a dense
// sheared bed at a step just under the limit t_c/20 over 1e5 steps (and a step just over it
// refused), and a fast wall driven into a packed bed. The references (the damped oscillator of
// eq. 4-5, Coulomb's bound, energy balance, the overlap bound) are written out here, not taken
// from the model.
//
// Pass: no NaN, energy bounded (never gained where no work is done), no particle lost, and the
// documented accuracy.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include "common/core/check.hpp"
#include "common/geometry/motion.hpp"
#include "common/geometry/primitives.hpp"
#include "dem-node/physics/dem_model.hpp"
#include "tests/support/die_filling.hpp"

namespace granair::dem {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRadius = 0.5e-3;  // m
constexpr double kDensity = 2500;   // kg/m^3
constexpr double kStiffness = 1e4;  // N/m

double mass(double r = kRadius) {
    return 4.0 / 3.0 * kPi * r * r * r * kDensity;
}
// The damped oscillator of eq. (4)-(5), written out: zeta = -ln e / sqrt(pi^2 + ln^2 e),
// t_c = pi / (omega0 sqrt(1 - zeta^2)), omega0 = sqrt(k / m_eff).
double contact_time(double k, double m_eff, double e) {
    const double ln_e = std::log(e);
    return std::sqrt(kPi * kPi + ln_e * ln_e) * std::sqrt(m_eff / k);
}

FilledParticles place(const std::vector<Vec3>& x, double r = kRadius) {
    FilledParticles p;
    p.position.resize(3, static_cast<Eigen::Index>(x.size()));
    for (std::size_t i = 0; i < x.size(); ++i)
        p.position.col(static_cast<Eigen::Index>(i)) = x[i];
    p.radius = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(x.size()), r);
    return p;
}

DemParameters parameters(double dt, const ContactParams& pp, const ContactParams& pw,
                         const Vec3& gravity) {
    DemParameters p;
    p.dt = dt;
    p.gravity = gravity;
    p.density = kDensity;
    p.contacts = ContactSettings{pp, pw};
    p.threads = 1;  // reproducible, and the label's budget is a core per test
    return p;
}

bool finite(const DemModel& m) {
    return m.position().allFinite() && m.velocity().allFinite() && m.angular_velocity().allFinite();
}

// ---- Restitution from 0.01 to 1 -------------------------------------------------------------

// Two equal spheres head on at 0.5 m/s, gravity off; the measured e = -v_n after / v_n before.
double pair_restitution(double e, double steps_per_contact, DashpotTreatment dashpot) {
    const double m_eff = mass() / 2;
    const double dt = contact_time(kStiffness, m_eff, e) / steps_per_contact;
    ContactParams cp(kStiffness, e, 0.3);
    cp.dashpot = dashpot;
    const Vec3 n = Vec3(1, 2, 2) / 3.0;  // from particle 1 to 0
    // Start 0.37 of a step of approach apart, so that the touch falls inside a step.
    const Vec3 x1 = Vec3::Zero(), x0 = x1 + (2 * kRadius + 0.37 * 0.5 * dt) * n;
    DemModel model(parameters(dt, cp, cp, Vec3::Zero()), place({x0, x1}), {});
    model.set_velocity(0, -0.25 * n);
    model.set_velocity(1, 0.25 * n);
    const auto v_n = [&] {
        return (model.velocity().col(model.slot_of(0)) - model.velocity().col(model.slot_of(1)))
            .dot(n);
    };
    const auto gap = [&] {
        return (model.position().col(model.slot_of(0)) - model.position().col(model.slot_of(1)))
                   .norm() -
               2 * kRadius;
    };
    const double before = v_n();
    bool touched = false;
    for (int k = 0; k < 20 * steps_per_contact; ++k) {
        model.step();
        if (!finite(model)) return NAN;
        if (gap() < 0) touched = true;
        if (touched && gap() > 0) return -v_n() / before;
    }
    return NAN;  // never parted
}

TEST(DemStability, RestitutionFromOneHundredthToOneIsRecoveredAndNeverGainsEnergy) {
    // At e -> 0, ln e diverges: e = 0 itself is refused (ContactParams, and the scene loader,
    // scene_stability_test.cpp); e = 0.01 is the smallest tested. For every e in [0.01, 1]:
    //  - at the limit step t_c/20 and at t_c/50 (dem.dt: auto) the impact ends, finite, with
    //    0 <= e_measured <= 1 (no energy gained: the energy bound);
    //  - at t_c/50 e is within the documented accuracy of each dashpot treatment (docs/scene.md,
    //    dem.contact.dashpot; bench/restitution.md): half_step 1.6e-2, implicit 4.6e-3 (its
    //    worst, at e = 0.1; 4e-4 for e >= 0.3);
    //  - the error is first order (half_step) in the step: at t_c/500 it is at least 5 times
    //    smaller than at t_c/50, or below 1e-4 (first order gives 10; a wrong m_eff or dashpot
    //    velocity is a zeroth-order error and cannot pass).
    // The documented accuracy is measured for e >= 0.1; below, the first-order error of the
    // half-step dashpot grows with zeta (e = 0.01: zeta = 0.826), and what we assert there is the
    // bound of 1.6e-2 with the same convergence.
    for (double e : {0.01, 0.02, 0.05, 0.1, 0.3, 0.5, 0.9, 0.99, 1.0}) {
        for (DashpotTreatment d : {DashpotTreatment::kHalfStep, DashpotTreatment::kImplicit}) {
            const char* name = d == DashpotTreatment::kHalfStep ? "half_step" : "implicit";
            const double at_limit = pair_restitution(e, 20, d);
            const double usual = pair_restitution(e, 50, d);
            const double fine = pair_restitution(e, 500, d);
            std::cout << "[ restitution ] " << name << " e = " << e << ": t_c/20 " << at_limit
                      << ", t_c/50 " << usual << ", t_c/500 " << fine << "\n";
            for (double measured : {at_limit, usual, fine}) {
                ASSERT_TRUE(std::isfinite(measured)) << name << " e = " << e;
                EXPECT_GE(measured, 0) << name << " e = " << e;
                // 1e-12: round-off of an elastic impact's velocity ratio.
                EXPECT_LE(measured, 1 + 1e-12) << name << " e = " << e;
            }
            const double documented = d == DashpotTreatment::kHalfStep ? 1.6e-2 : 4.6e-3;
            EXPECT_NEAR(usual, e, documented) << name << " e = " << e;
            if (d == DashpotTreatment::kHalfStep && std::abs(fine - e) > 1e-4) {
                EXPECT_LT(5 * std::abs(fine - e), std::abs(usual - e)) << name << " e = " << e;
            }
        }
    }
}

TEST(DemStability, RestitutionZeroIsRefusedSayingWhy) {
    try {
        ContactParams cp(kStiffness, 0, 0.3);
        FAIL() << "e = 0 was taken";
    } catch (const core::InputError& err) {
        const std::string what = err.what();
        EXPECT_NE(what.find("restitution"), std::string::npos) << what;
    }
}

// ---- Friction 0 and >= 1 --------------------------------------------------------------------

struct Oblique {
    Vec3 v_before, v_after, w_after;
    double energy_before, energy_after;
    double normal_impulse, tangential_impulse;  // N s, by the wall on the particle
    double abs_normal_impulse;                  // N s, sum over the steps of |F_n| dt
    bool ended;
};

// A sphere hits the floor z = 0 at speed (v_x, 0, -v_n) with spin w_y, gravity off.
Oblique oblique(double mu, double v_n, double v_x, double w_y) {
    const double e = 0.7;
    const double dt = contact_time(kStiffness, mass(), e) / 50;
    const ContactParams cp(kStiffness, e, mu);
    DemModel model(parameters(dt, cp, cp, Vec3::Zero()),
                   place({Vec3(0, 0, kRadius + 0.37 * v_n * dt)}),
                   {Wall{"floor", geometry::plane(Vec3::Zero(), Vec3::UnitZ()), {}}});
    model.set_velocity(0, Vec3(v_x, 0, -v_n));
    model.set_angular_velocity(0, Vec3(0, w_y, 0));
    Oblique o{};
    o.v_before = Vec3(v_x, 0, -v_n);
    o.energy_before = model.kinetic_energy();
    bool touched = false;
    for (int k = 0; k < 5000; ++k) {
        model.step();
        o.abs_normal_impulse += std::abs(model.force()(2, 0)) * dt;
        const double z = model.position()(2, 0);
        if (z < kRadius) touched = true;
        if (touched && z > kRadius) {
            o.ended = true;
            break;
        }
    }
    o.v_after = model.velocity().col(0);
    o.w_after = model.angular_velocity().col(0);
    o.energy_after = model.kinetic_energy();
    const Vec3 j = mass() * (o.v_after - o.v_before);  // the wall's impulse (gravity off)
    o.normal_impulse = j.z();
    o.tangential_impulse = std::hypot(j.x(), j.y());
    return o;
}

TEST(DemStability, FrictionlessContactLeavesTheTangentialMotionAlone) {
    // mu = 0: the tangential force is capped at mu F_n = 0, so v_x and the spin are unchanged
    // (to round-off: 1e-12 of the speed) and the normal part rebounds with e's accuracy.
    for (double incidence : {0.1, 1.0, 10.0}) {  // v_x / v_n
        const Oblique o = oblique(0, 0.5, 0.5 * incidence, 200);
        ASSERT_TRUE(o.ended);
        ASSERT_TRUE(o.v_after.allFinite() && o.w_after.allFinite());
        EXPECT_NEAR(o.v_after.x(), o.v_before.x(), 1e-12 * o.v_before.norm());
        EXPECT_NEAR(o.w_after.y(), 200, 1e-9);  // 200 rad/s, round-off
        EXPECT_LE(o.energy_after, o.energy_before * (1 + 1e-12));
    }
}

TEST(DemStability, FrictionAtOneAndAboveKeepsCoulombsBoundAndDissipates) {
    // mu = 1, 2, 10, 1e3 (up to a contact that never slides): the tangential impulse is at most
    // mu times the sum of |F_n| dt over the steps (Coulomb, eq. 6: |F_t| <= mu |F_n| at every
    // step; velocity Verlet's impulse over a contact is exactly the sum of F dt over its steps,
    // the force being zero before and after). |F_n|, not F_n: eq. (4) unclipped turns the
    // normal force attractive near the end of a contact (contact_model.hpp, NormalForceClip),
    // and the cap holds there too; at grazing incidence that tail makes the net normal impulse
    // 2.5 % smaller than the sum of |F_n| dt. And the impact never gains energy (the springs
    // give back at most what they took; both dashpots dissipate). 1e-9 relative: the sums of
    // ~50 steps' round-off.
    for (double mu : {1.0, 2.0, 10.0, 1e3})
        for (double incidence : {0.1, 1.0, 10.0}) {
            const Oblique o = oblique(mu, 0.5, 0.5 * incidence, 0);
            ASSERT_TRUE(o.ended) << "mu " << mu;
            ASSERT_TRUE(o.v_after.allFinite() && o.w_after.allFinite()) << "mu " << mu;
            EXPECT_LE(o.tangential_impulse, mu * o.abs_normal_impulse * (1 + 1e-9))
                << "mu " << mu << " incidence " << incidence;
            EXPECT_LE(o.energy_after, o.energy_before * (1 + 1e-9))
                << "mu " << mu << " incidence " << incidence;
            // The contact point's tangential speed (v_x - R w_y: the arm is -R z) may reverse
            // where the contact sticks, but never exceed the incoming v_x (a tangential
            // restitution above 1 would gain energy of the contact point's motion); 1e-9 as
            // above.
            const double slip_after = o.v_after.x() - kRadius * o.w_after.y();
            EXPECT_LE(std::abs(slip_after), std::abs(o.v_before.x()) * (1 + 1e-9)) << "mu " << mu;
        }
}

// ---- A dense, sheared bed at the step limit -------------------------------------------------

// A bed of 6 x 6 x 8 = 288 spheres in simple cubic order, touching, between a floor and a lid
// 8 diameters above it, periodic in x and y (6 diameters each). The lid first comes down by
// kSqueeze over kSqueezeSteps steps (the bed then carries a load of k x kSqueeze / 9 per column
// of 9 contacts in series: 0.0125 N, 1000 times a sphere's weight), then slides along x at
// `shear_speed`, the bed sheared between it and the floor. Gravity on; friction 0.5
// everywhere, e = 0.5.
struct ShearBed {
    DemModel model;
    double t_c;
};
constexpr int kNx = 6, kNy = 6, kNz = 8;
constexpr double kSqueeze = 0.02 * kRadius;
constexpr int kSqueezeSteps = 5000;
ShearBed shear_bed(double dt_over_limit, double shear_speed) {
    const double e = 0.5;
    const double t_c = std::min(contact_time(kStiffness, mass() / 2, e),
                                contact_time(kStiffness, mass(), e));  // pairs are shorter
    const double dt = dt_over_limit * t_c / 20;
    const ContactParams cp(kStiffness, e, 0.5);
    const double d = 2 * kRadius;
    std::vector<Vec3> x;
    for (int k = 0; k < kNz; ++k)
        for (int j = 0; j < kNy; ++j)
            for (int i = 0; i < kNx; ++i)
                x.emplace_back((i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d);
    DemParameters p = parameters(dt, cp, cp, Vec3(0, 0, -9.81));
    p.periodic.lo[0] = 0;
    p.periodic.length[0] = kNx * d;
    p.periodic.lo[1] = 0;
    p.periodic.length[1] = kNy * d;
    const double t_squeeze = kSqueezeSteps * dt, w = kSqueeze / t_squeeze;
    std::vector<Wall> walls;
    walls.push_back({"floor", geometry::plane(Vec3::Zero(), Vec3::UnitZ()), {}});
    walls.push_back(
        {"lid", geometry::plane(Vec3(0, 0, kNz * d), -Vec3::UnitZ()),
         geometry::Motion::piecewise_linear({{0, Vec3(0, 0, -w)},
                                             {t_squeeze, Vec3(0, 0, -w)},
                                             {t_squeeze * (1 + 1e-9), Vec3(shear_speed, 0, 0)}})});
    return {DemModel(p, place(x), std::move(walls)), t_c};
}

// The deepest particle-particle overlap, by the nearest images along the periodic x and y
// (period `lx`, `ly`): the test's own O(N^2) check, not the model's neighbour list.
double deepest_pair_overlap(const DemModel& m, double lx, double ly) {
    double worst = 0;
    const Eigen::Matrix3Xd& x = m.position();
    for (Eigen::Index a = 0; a < x.cols(); ++a)
        for (Eigen::Index b = a + 1; b < x.cols(); ++b) {
            Vec3 r = x.col(a) - x.col(b);
            r.x() -= lx * std::round(r.x() / lx);
            r.y() -= ly * std::round(r.y() / ly);
            worst = std::max(worst, 2 * kRadius - r.norm());
        }
    return worst;
}

double deepest_overlap(const DemModel& m) {
    // Against the floor and the lid where it ends up (kSqueeze below its start: an upper bound
    // while it comes down).
    double worst = 0;
    const double top = kNz * 2 * kRadius - kSqueeze;
    for (Eigen::Index s = 0; s < m.position().cols(); ++s) {
        const double z = m.position()(2, s);
        worst = std::max({worst, kRadius - z, z + kRadius - top});
    }
    return worst;
}

TEST(DemStability, DenseShearedBedJustUnderTheStepLimitStaysStableOver1e5Steps) {
    // dt = 0.95 t_c/20 (just under the limit), 1e5 steps (0.12 s): the squeeze, then the lid
    // travels 11.7 mm at V = 0.1 m/s, a shear strain of 1.5 at a rate of 12.5/s. Pass:
    //  - every position and velocity finite at every check (every 1000 steps);
    //  - no particle lost: every centre between floor and lid, all 288 there;
    //  - the deepest overlap (walls and pairs) stays below 5 % of r. Reference: the squeeze
    //    kSqueeze = 0.02 r shared by the 9 contacts of a column is 2.2e-3 r each (the weight
    //    adds 8 m g / k = 2e-5 r); the shear's dynamic overlaps are of order V sqrt(m/k) =
    //    1.1e-6 m = 2.3e-3 r; even the whole squeeze on one contact is 0.02 r. 5 % is 2.5 times
    //    that, while an unstable step grows overlaps without bound (past r: through a wall);
    //  - the kinetic energy stays below N 1/2 m (2 V)^2: between walls at 0 and V each
    //    particle's mean velocity lies between the walls' (N 1/2 m V^2 at most in all), and the
    //    fluctuations of a dense sheared bed are a fraction of V; a factor 4 over the mean flow's
    //    bound is margin, an instability gains orders of magnitude;
    //  - the bed is sheared, not slid over: its kinetic energy after the squeeze peaks above 1 %
    //    of that bound (the lid sliding over the unloaded bed, without the squeeze, gave
    //    2e-6 of it). Not its mean velocity: the frictional columns of a simple cubic bed roll
    //    on each other as gears, so the mean x velocity takes either sign (-0.11 V measured).
#ifdef GRANAIR_STABILITY_SHORT
    GTEST_SKIP() << "1e5 steps of 288 spheres: minutes under the sanitizers (tests/stability)";
#endif
    const double v = 0.1;
    ShearBed bed = shear_bed(0.95, v);
    DemModel& m = bed.model;
    const double ke_bound = m.size() * 0.5 * mass() * (2 * v) * (2 * v);
    double worst_overlap = 0, worst_ke = 0, worst_ke_sheared = 0, mean_vx_sum = 0;
    int sheared_blocks = 0;
    const double top = kNz * 2 * kRadius;  // the lid's start: no centre may pass it
    for (int block = 0; block < 100; ++block) {
        m.steps(1000);
        ASSERT_TRUE(finite(m)) << "at step " << m.counters().steps;
        for (Eigen::Index q = 0; q < m.size(); ++q) {
            ASSERT_GT(m.position()(2, q), 0) << "lost through the floor";
            ASSERT_LT(m.position()(2, q), top) << "lost through the lid";
        }
        worst_overlap = std::max({worst_overlap, deepest_overlap(m),
                                  deepest_pair_overlap(m, kNx * 2 * kRadius, kNy * 2 * kRadius)});
        worst_ke = std::max(worst_ke, m.kinetic_energy());
        ASSERT_LT(worst_overlap, 0.05 * kRadius) << "at step " << m.counters().steps;
        ASSERT_LT(worst_ke, ke_bound) << "at step " << m.counters().steps;
        if (m.counters().steps > kSqueezeSteps) {
            worst_ke_sheared = std::max(worst_ke_sheared, m.kinetic_energy());
            mean_vx_sum += m.velocity().row(0).mean();
            ++sheared_blocks;
        }
    }
    const double mean_vx = mean_vx_sum / sheared_blocks;
    EXPECT_GT(worst_ke_sheared, 0.01 * ke_bound);
    EXPECT_EQ(m.counters().steps, 100000);
    EXPECT_EQ(m.size(), kNx * kNy * kNz);
    std::cout << "[ shear ] dt = 0.95 t_c/20 = " << m.dt() << " s: deepest overlap "
              << worst_overlap / kRadius << " r, top kinetic energy " << worst_ke / ke_bound
              << " of the bound, mean x velocity " << mean_vx / v << " V\n";
}

TEST(DemStability, AStepJustOverTheLimitIsRefusedWithTheLimit) {
    // 1.05 t_c/20: the DEM refuses it (common/core/time_step.hpp), and its message gives the
    // limit so that the caller knows what to set.
    try {
        ShearBed bed = shear_bed(1.05, 0.1);
        FAIL() << "dt = 1.05 t_c/20 was taken";
    } catch (const core::InputError& err) {
        const std::string what = err.what();
        EXPECT_NE(what.find("t_c"), std::string::npos) << what;
        std::cout << "[ refused ] " << what << "\n";
    }
}

// ---- A fast wall into a packed bed ----------------------------------------------------------

TEST(DemStability, FastWallIntoAPackedBedGivesBoundedOverlapsAndNoEnergyOnceItStops) {
    // The bed of the shear case, 4 layers (144 spheres), at rest on the floor; a lid starts
    // 0.37 of a step above the top layer and comes down at U = 2 m/s for a travel s = 0.4 r,
    // then stops and stays (geometry::Motion: 2 m/s over [0, s/U], then 0). e = 0.5, mu = 0.5,
    // dt = t_c/50. Pass:
    //  - finite throughout, no particle lost (every centre between floor and lid);
    //  - the deepest overlap (walls every step, pairs every 10 steps) stays below s + U sqrt(m/k):
    //  the columns between floor and lid are
    //    shortened by at most s in all (their overlaps along one column add to that), and the
    //    top sphere's impact on a wall at U adds its dynamic overlap, at most U / omega0 =
    //    U sqrt(m/k) (an undamped sphere of mass m against a rigid wall);
    //  - once the lid stops, no work is done on the bed: its energy (kinetic + potential +
    //    elastic) never rises above its value then by more than velocity Verlet's oscillation
    //    of the elastic energy, (omega0 dt)^2 / 4 ~ (pi/50)^2 / 4 = 1e-3 of it; we allow 1 %.
    const double e = 0.5, u = 2.0, s = 0.4 * kRadius;
    const double t_c = contact_time(kStiffness, mass() / 2, e);
    const double dt = t_c / 50;
    const ContactParams cp(kStiffness, e, 0.5);
    const double d = 2 * kRadius;
    const int layers = 4;
    std::vector<Vec3> x;
    for (int k = 0; k < layers; ++k)
        for (int j = 0; j < kNy; ++j)
            for (int i = 0; i < kNx; ++i)
                x.emplace_back((i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d);
    DemParameters p = parameters(dt, cp, cp, Vec3(0, 0, -9.81));
    p.periodic.lo[0] = 0;
    p.periodic.length[0] = kNx * d;
    p.periodic.lo[1] = 0;
    p.periodic.length[1] = kNy * d;
    const double lid0 = layers * d + 0.37 * u * dt;
    const double t_stop = (s + 0.37 * u * dt) / u;
    std::vector<Wall> walls;
    walls.push_back({"floor", geometry::plane(Vec3::Zero(), Vec3::UnitZ()), {}});
    walls.push_back(
        {"lid", geometry::plane(Vec3(0, 0, lid0), -Vec3::UnitZ()),
         geometry::Motion::piecewise_linear(
             {{0, Vec3(0, 0, -u)}, {t_stop, Vec3(0, 0, -u)}, {t_stop + 1e-3 * dt, Vec3::Zero()}})});
    DemModel m(p, place(x), std::move(walls));
    const double lid_final = layers * d - s;
    const double bound = s + u * std::sqrt(mass() / kStiffness);
    double worst = 0, energy_at_stop = NAN, scale_at_stop = NAN, worst_rise = 0;
    const int total = static_cast<int>(std::ceil(20 * t_stop / dt)) + 2000;
    for (int k = 0; k < total; ++k) {
        m.step();
        ASSERT_TRUE(finite(m)) << "step " << k;
        const double lid = m.time() < t_stop ? lid0 - u * m.time() : lid_final;
        for (Eigen::Index q = 0; q < m.size(); ++q) {
            const double z = m.position()(2, q);
            worst = std::max({worst, kRadius - z, z + kRadius - lid});
            ASSERT_GT(z, 0) << "a particle through the floor at step " << k;
            ASSERT_LT(z, lid) << "a particle through the lid at step " << k;
        }
        if (k % 10 == 0) worst = std::max(worst, deepest_pair_overlap(m, kNx * d, kNy * d));
        const double energy = m.kinetic_energy() + m.potential_energy() + m.elastic_energy();
        if (m.time() > t_stop + dt) {
            if (std::isnan(energy_at_stop)) {
                energy_at_stop = energy;
                scale_at_stop = m.kinetic_energy() + m.elastic_energy();
            }
            worst_rise = std::max(worst_rise, energy - energy_at_stop);
        }
    }
    std::cout << "[ fast wall ] deepest overlap " << worst / kRadius << " r (bound "
              << bound / kRadius << " r); largest energy rise after the stop " << worst_rise
              << " J against " << scale_at_stop << " J kinetic + elastic then\n";
    EXPECT_LT(worst, bound);
    EXPECT_LE(worst_rise, 0.01 * scale_at_stop);
}

// ---- Edges and corners of composed walls at shoe speeds -------------------------------------

// The die-filling walls (tests/support/die_filling.hpp: a table with a 4 mm die cut into it, each
// a union of exact boxes, and an open-bottom shoe): 200 spheres of r = 0.2 mm resting on the
// table inside the shoe are carried by it at `speed` across the die, fall in and land in its
// edges and corners; the shoe stops past the die. e = 0.5, mu = 0.5, dt = t_c/50. The shoe
// slides `gap` above the table.
struct ShoeRun {
    double deepest_overlap = 0;  // m, against the table or the shoe
    double fastest = 0;          // m/s, the largest particle speed seen
    double bound_speed = 0;      // m/s, 2 V + sqrt(2 g H)
    int lost = 0;                // centres inside a wall's solid
    int in_die = 0;              // centres below the table top at the end
    bool finite = true;
};
ShoeRun shoe_over_die(double speed, double gap) {
    constexpr double r = 0.2e-3, k = 1e3, e = 0.5;
    const double m = 4.0 / 3.0 * kPi * r * r * r * kDensity;
    const double dt = contact_time(k, m / 2, e) / 50;
    const ContactParams cp(k, e, 0.5);
    testing::DieFillingSpec spec;
    spec.table_x_min = -0.02;
    spec.table_x_max = 0.02;
    spec.table_width = 0.01;
    spec.table_thickness = 0.008;
    spec.die_width = 0.004;
    spec.die_length = 0.004;
    spec.die_depth = 0.004;
    spec.shoe_outer_size = Vec3(0.006, 0.006, 0.004);
    spec.shoe_wall = 0.0005;
    spec.shoe_start_x = -0.006;
    spec.shoe_gap = gap;
    const double travel = 0.012;  // the shoe's interior passes the whole die
    spec.shoe_motion =
        geometry::Motion::piecewise_linear({{0, Vec3(speed, 0, 0)},
                                            {travel / speed, Vec3(speed, 0, 0)},
                                            {travel / speed * (1 + 1e-9), Vec3::Zero()}});
    // The walls as the test sees them (the shoe moved by its motion, for the checks), and the
    // model's: the shoe at its t = 0 place with the motion as the Wall's own, as dem-node builds
    // it (common/node/scene_walls.cpp). The model's neighbour lists track a wall's Motion; a
    // shape that moves of itself (geometry::moving) with the Wall at rest would not be tracked:
    // its contacts would appear only at the next rebuild (measured: 0.5 r overlaps, spheres
    // thrown at 7 m/s by a shoe at 0.1 m/s).
    const testing::DieFillingWalls walls = testing::die_filling_walls(spec);
    testing::DieFillingSpec at_rest = spec;
    at_rest.shoe_motion = geometry::Motion();
    const testing::DieFillingWalls model_walls = testing::die_filling_walls(at_rest);
    // A 10 x 10 x 2 lattice inside the shoe (interior x in [-8.5, -3.5] mm, |y| <= 2.5 mm),
    // 0.05 mm apart, the bottom layer 0.01 mm above the table.
    std::vector<Vec3> x;
    for (int kz = 0; kz < 2; ++kz)
        for (int j = 0; j < 10; ++j)
            for (int i = 0; i < 10; ++i)
                x.emplace_back(-0.0084 + r + i * (2 * r + 5e-5), -0.0024 + r + j * (2 * r + 5e-5),
                               r + 1e-5 + kz * (2 * r + 5e-5));
    DemParameters p;
    p.dt = dt;
    p.density = kDensity;
    p.contacts = ContactSettings{cp, cp};
    p.threads = 1;
    DemModel model(
        p, place(x, r),
        {Wall{"table", model_walls.table, {}}, Wall{"shoe", model_walls.shoe, spec.shoe_motion}});
    ShoeRun run;
    const double drop = spec.shoe_outer_size.z() + spec.die_depth;  // the highest fall, m
    run.bound_speed = 2 * speed + std::sqrt(2 * 9.81 * drop);
    const auto steps = static_cast<std::int64_t>(std::ceil((travel / speed + 0.02) / dt));
    for (std::int64_t s = 0; s < steps; ++s) {
        model.step();
        if (s % 20 != 0 && s + 1 != steps) continue;
        if (!finite(model)) {
            run.finite = false;
            return run;
        }
        const double t = model.time();
        for (Eigen::Index q = 0; q < model.size(); ++q) {
            const Vec3 c = model.position().col(q);
            const double phi = std::min(walls.table.distance(c, t), walls.shoe.distance(c, t));
            if (phi < 0) ++run.lost;
            run.deepest_overlap = std::max(run.deepest_overlap, r - phi);
            run.fastest = std::max(run.fastest, model.velocity().col(q).norm());
        }
    }
    for (Eigen::Index q = 0; q < model.size(); ++q)
        if (model.position()(2, q) < 0) ++run.in_die;
    std::cout << "[ shoe ] " << speed << " m/s: deepest wall overlap " << run.deepest_overlap / r
              << " r, fastest " << run.fastest << " m/s (bound " << run.bound_speed << "), "
              << run.in_die << " of 200 in the die, " << run.lost << " lost\n";
    return run;
}

TEST(DemStability, ParticlesInTheEdgesAndCornersOfComposedWallsAtShoeSpeedsStayBounded) {
    // Shoe speeds 0.1 and 1 m/s (the die-filling paper's range reaches 1 m/s). Pass:
    //  - finite throughout; no particle lost (no centre inside the table or the shoe, checked
    //    every 20 steps); the powder reaches the die (some centres below the table top);
    //  - no particle faster than 2 V + sqrt(2 g H) (an elastic bounce off a wall moving at V
    //    gives at most 2 V more than the speed before, and a fall from the shoe's top to the die
    //    floor, H = 8 mm, gives sqrt(2 g H) = 0.40 m/s): energy bounded;
    //  - the deepest wall overlap below that speed's impact overlap, v sqrt(m/k) (an undamped
    //    sphere against a rigid wall; each contact of a sphere in an edge or corner acts along
    //    its own normal), plus the weight of the two layers above it, 2 m g / k (1e-9 m).
    // The shoe slides 0.5 mm (1.25 d) above the table. With a gap below d, a sphere straddling
    // the die's far rim is pinched between the rim and the passing shoe wall, a gap closing to
    // nothing that bounds no overlap: at gap 0 and 1 m/s it was thrown at 4.6 m/s with a
    // 0.27 r overlap (at 0.1 m/s the bounds held). That is the geometry, not the scheme
    // (docs/tests.md, "Stability at the extremes").
#ifdef GRANAIR_STABILITY_SHORT
    GTEST_SKIP() << "~2e5 steps of 200 spheres against SDF unions: minutes under the sanitizers";
#endif
    constexpr double r = 0.2e-3, k = 1e3;
    const double m = 4.0 / 3.0 * kPi * r * r * r * kDensity;
    for (double speed : {0.1, 1.0}) {
        const ShoeRun run = shoe_over_die(speed, 0.5e-3);
        ASSERT_TRUE(run.finite) << speed << " m/s";
        EXPECT_EQ(run.lost, 0) << speed << " m/s";
        EXPECT_GT(run.in_die, 0) << speed << " m/s";
        EXPECT_LT(run.fastest, run.bound_speed) << speed << " m/s";
        EXPECT_LT(run.deepest_overlap, run.bound_speed * std::sqrt(m / k) + 3 * m * 9.81 / k)
            << speed << " m/s";
    }
}

}  // namespace
}  // namespace granair::dem
