// DemModel as a whole: integration, neighbour bookkeeping, threads, fluid forces and the input
// checks. Physics validation against references is in tests/validation.
#include "dem-node/physics/dem_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <utility>

#include "common/core/check.hpp"
#include "common/geometry/csg.hpp"
#include "common/geometry/motion.hpp"
#include "common/geometry/primitives.hpp"
#include "common/geometry/sdf.hpp"
#include "tests/unit/dem/dem_test_particles.hpp"

namespace granair::dem {
namespace {

using unit_test::kDensity;
using unit_test::kRadius;
using unit_test::particles;
const double kMass = kDensity * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);

DemParameters params(double dt, double skin = 0, int threads = 1) {
    DemParameters p;
    p.dt = dt;
    p.density = kDensity;
    p.contacts = {ContactParams(1e3, 0.5, 0.5), ContactParams(1e3, 0.5, 0.5)};
    p.skin = skin;
    p.threads = threads;
    return p;
}

FilledParticles pour(std::int64_t count, std::uint64_t seed = 3) {
    FillSpec s;
    s.min = Vec3(0, 0, 0);
    s.max = Vec3(0.012, 0.012, 0.1);
    s.count = count;
    s.sizes = {SizeDistribution::Kind::uniform, 0, 0.8 * kRadius, kRadius};
    s.seed = seed;
    return fill(s);
}

std::vector<Wall> box_walls() {
    // Particles live inside the box: its complement is the solid.
    return {
        {"box",
         geometry::complement(geometry::box(Vec3(0.006, 0.006, 0.05), Vec3(0.006, 0.006, 0.05))),
         geometry::Motion()}};
}

// With a constant force, velocity Verlet is exact: x_n = x_0 + g (n dt)^2 / 2.
TEST(DemModel, FreeFallIsExactForVelocityVerlet) {
    const double dt = 2e-6;
    DemModel m(params(dt), particles({Vec3(0, 0, 1), Vec3(0.01, 0, 1)}), {});
    for (int s = 0; s < 1000; ++s)
        m.step();
    const double t = 1000 * dt;
    const auto p = m.by_id();
    // Round-off of 1000 additions of O(1) m positions: ~1e-13 m.
    EXPECT_NEAR(p.position(2, 0), 1.0 - 0.5 * 9.81 * t * t, 1e-12);
    EXPECT_NEAR(p.velocity(2, 1), -9.81 * t, 1e-12);
    EXPECT_NEAR(m.time(), t, 1e-15);
}

// The contacts the model counts are exactly the overlapping pairs a brute-force search finds,
// after the pour has moved particles far past many rebuilds.
TEST(DemModel, ContactsAreThoseABruteForceSearchFinds) {
    DemParameters p = params(2e-6);
    p.gravity = Vec3(0, 0, -1000);  // 100 g: a packed bed within the test's 8 ms
    DemModel m(p, pour(1500), box_walls());
    for (int s = 0; s < 4000; ++s)
        m.step();
    ASSERT_GT(m.counters().neighbor_builds, 5);
    const auto q = m.by_id();
    std::int64_t overlapping = 0;
    for (Eigen::Index i = 0; i < q.radius.size(); ++i)
        for (Eigen::Index j = i + 1; j < q.radius.size(); ++j)
            if ((q.position.col(i) - q.position.col(j)).norm() < q.radius[i] + q.radius[j])
                ++overlapping;
    ASSERT_GT(overlapping, 100);  // the test means something only if particles touch
    // counters() are of the last step's force evaluation, at the current positions.
    EXPECT_EQ(m.counters().contacts, overlapping);
}

// The model's pair loop (compute_contact specialised for two spheres) gives what
// compute_contact gives for the same contact, forces and torques on both particles, with either
// dashpot treatment (the contact starts within the step, so the implicit one weights it).
TEST(DemModel, PairLoopAppliesTheContactLawOfComputeContact) {
    for (const DashpotTreatment treatment :
         {DashpotTreatment::kHalfStep, DashpotTreatment::kImplicit}) {
        const double dt = 1e-6;
        DemParameters p = params(dt);
        p.gravity = Vec3::Zero();
        p.contacts.particle_particle.dashpot = treatment;
        const Vec3 x0(0, 0, 0), x1 = Vec3(0.3, 0.2, 0.9).normalized() * (2 * kRadius);
        DemModel m(p, particles({x0, x1}), {});
        const Vec3 v0(0.2, -0.1, 0.5), w0(30, -10, 5), v1(-0.1, 0.3, -0.4), w1(-20, 40, 10);
        m.set_velocity(0, v0);
        m.set_angular_velocity(0, w0);
        m.set_velocity(1, v1);
        m.set_angular_velocity(1, w1);
        m.step();
        // Velocity Verlet: no force at t = 0, so the drift moves with v0, v1 and the new forces,
        // evaluated with these velocities, enter one half kick.
        const ContactGeometry g =
            sphere_pair_geometry(x0 + dt * v0, kRadius, x1 + dt * v1, kRadius);
        ASSERT_GT(g.overlap, 0);
        TangentialHistory h;
        const ContactForce c =
            compute_contact(p.contacts.particle_particle, g, {v0, w0, v1, w1}, 0.5 * kMass, dt, h);
        ASSERT_GT((c.force_i - c.force_i.dot(g.normal) * g.normal).norm(), 0.0);  // friction
        const double inertia = 0.4 * kMass * kRadius * kRadius;
        const auto q = m.by_id();
        const double tol = 1e-12;  // round-off of O(1) velocities
        const int t = static_cast<int>(treatment);
        EXPECT_LT((q.velocity.col(0) - (v0 + 0.5 * dt * c.force_i / kMass)).norm(), tol) << t;
        EXPECT_LT((q.velocity.col(1) - (v1 - 0.5 * dt * c.force_i / kMass)).norm(), tol) << t;
        EXPECT_LT((q.angular_velocity.col(0) - (w0 + 0.5 * dt * c.torque_i / inertia)).norm(),
                  tol * 1e3)
            << t;  // angular velocities are O(1e1 - 1e2)
        EXPECT_LT((q.angular_velocity.col(1) - (w1 + 0.5 * dt * c.torque_j / inertia)).norm(),
                  tol * 1e3)
            << t;
    }
}

// O(N) neighbour search: at a fixed number density the distance checks per particle of a
// build do not grow with N.
TEST(DemModel, NeighborSearchCostPerParticleStaysFlatFrom1e3To6e4) {
    std::vector<double> per_particle;
    for (std::int64_t n : {1000, 8000, 64000}) {
        FillSpec s;
        const double side = 0.02 * std::cbrt(static_cast<double>(n) / 1000.0);
        s.min = Vec3::Zero();
        s.max = Vec3(side, side, side);
        s.count = n;
        s.sizes = {SizeDistribution::Kind::mono, kRadius, 0, 0};
        DemModel m(params(2e-6), fill(s), {});
        per_particle.push_back(static_cast<double>(m.counters().distance_checks) /
                               static_cast<double>(n));
    }
    // Boundary cells hold fewer neighbours, so small sets check somewhat less per particle;
    // 30 % covers that surface effect, while O(N^2) would grow the ratio 64-fold.
    const auto [lo, hi] = std::minmax_element(per_particle.begin(), per_particle.end());
    EXPECT_LT(*hi / *lo, 1.3) << per_particle[0] << " " << per_particle[1] << " "
                              << per_particle[2];
}

// Tangential histories survive neighbour-list rebuilds and slot reordering: a tiny skin
// (rebuilds every few steps) and a huge one (no rebuild) give the same trajectories.
TEST(DemModel, TangentialHistorySurvivesRebuilds) {
    auto run = [](double skin) {
        DemParameters p = params(1e-6, skin);
        p.gravity = Vec3::Zero();
        DemModel m(p, particles({Vec3(0, 0, 0), Vec3(0.0005, 0, 0.00095)}), {});
        m.set_velocity(0, Vec3(0, 0, 0.3));
        m.set_velocity(1, Vec3(0.05, 0, -0.3));
        for (int s = 0; s < 600; ++s)
            m.step();
        return std::make_pair(m.by_id(), m.counters().neighbor_builds);
    };
    const auto [small, small_builds] = run(1e-6);
    const auto [large, large_builds] = run(5e-3);
    EXPECT_GT(small_builds, 20);
    EXPECT_EQ(large_builds, 1);
    // Friction acted (the spin is far from zero) ...
    ASSERT_GT(small.angular_velocity.col(0).norm(), 1.0);
    // ... and the two runs agree to round-off (same operations, other pair bookkeeping).
    EXPECT_LT((small.angular_velocity - large.angular_velocity).norm(), 1e-9);
    EXPECT_LT((small.velocity - large.velocity).norm(), 1e-12);
}

// A pair that separates starts its next contact with a fresh tangential spring (eq. 6: the
// history belongs to one contact). Two spheres collide off-centre with spin and fly apart; then
// both velocities are reversed, so they collide again. A second model, started from the first
// one's state while the pair flies free (so it holds no history), must follow the same
// trajectory through the second collision. A history left over from the first contact would
// change the second one's friction by up to mu F_n.
// Run with a small skin (the list is rebuilt between the collisions) and with a huge one (the
// pair stays in the list throughout).
class PairRecontact : public ::testing::TestWithParam<double> {};
INSTANTIATE_TEST_SUITE_P(DemModel, PairRecontact, ::testing::Values(2e-5, 5e-3));
TEST_P(PairRecontact, PairThatSeparatesStartsItsNextContactWithoutHistory) {
    DemParameters p = params(1e-6, GetParam());
    p.gravity = Vec3::Zero();
    DemModel a(p, particles({Vec3(-0.0006, 0, 0), Vec3(0.0006, 0, 0.0003)}), {});
    a.set_velocity(0, Vec3(0.3, 0, 0));
    a.set_velocity(1, Vec3(-0.3, 0, 0));
    a.set_angular_velocity(0, Vec3(0, 300, 0));
    // Through the first collision, then 300 steps apart.
    bool touched = false;
    int apart = 0;
    for (int s = 0; s < 20000 && apart < 300; ++s) {
        a.step();
        touched = touched || a.counters().contacts > 0;
        apart += touched && a.counters().contacts == 0;
    }
    ASSERT_TRUE(touched);
    ASSERT_EQ(apart, 300);
    const ParticlesById q = a.by_id();
    FilledParticles state;
    state.position = q.position;
    state.radius = q.radius;
    DemModel b(p, state, {});
    for (int id = 0; id < 2; ++id) {  // free flight: no contact force to keep
        a.set_velocity(id, -q.velocity.col(id));
        b.set_velocity(id, -q.velocity.col(id));
        b.set_angular_velocity(id, q.angular_velocity.col(id));
    }
    int second = 0;
    for (int s = 0; s < 3000; ++s) {
        a.step();
        b.step();
        second += a.counters().contacts > 0;
    }
    ASSERT_GT(second, 10) << "the pair did not collide again";
    if (GetParam() > 1e-3) {
        ASSERT_EQ(a.counters().neighbor_builds, 1);
    }
    ASSERT_EQ(a.counters().contacts, 0) << "the second collision is not over";
    const ParticlesById qa = a.by_id(), qb = b.by_id();
    // The first collision left a spring |xi| ~ mu F_n / k_t (microns), whose force would
    // change the rebound velocities by far more than round-off (1e-12 m/s).
    EXPECT_LT((qa.velocity - qb.velocity).norm(), 1e-9);
    EXPECT_LT((qa.angular_velocity - qb.angular_velocity).norm(), 1e-6);
}

// Two threads give the one-thread result up to the order of force sums; with the ranges set
// by work alone (no measured balance), two runs on two threads agree bit for bit.
TEST(DemModel, TwoThreadsAgreeWithOne) {
    auto run = [](int threads, bool balance_by_speed) {
        DemParameters p = params(2e-6, 0, threads);
        p.balance_by_speed = balance_by_speed;
        DemModel m(p, pour(2000), box_walls());
        for (int s = 0; s < 300; ++s)
            m.step();
        return m.by_id().position;
    };
    const Eigen::Matrix3Xd one = run(1, true), two = run(2, true);
    // Round-off (1e-16 relative) amplified by a few hundred steps of contacts stays far below
    // a nanometre.
    EXPECT_LT((one - two).cwiseAbs().maxCoeff(), 1e-9);
    const Eigen::Matrix3Xd fixed_a = run(2, false), fixed_b = run(2, false);
    EXPECT_EQ((fixed_a - fixed_b).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LT((one - fixed_a).cwiseAbs().maxCoeff(), 1e-9);
}

// A cubic lattice of 12^3 spheres whose neighbours overlap by 0.2 % of d, inside box_walls():
// ~3 contacts per particle at the start, so the pair loop flushes many full batches (kicks in
// mid-pass).
// The same particles bit for bit: position, velocity, spin and force.
void expect_same_particles(const ParticlesById& a, const ParticlesById& b) {
    EXPECT_EQ((a.position - b.position).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((a.velocity - b.velocity).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((a.angular_velocity - b.angular_velocity).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((a.force - b.force).cwiseAbs().maxCoeff(), 0.0);
}

std::vector<Vec3> overlapping_lattice() {
    std::vector<Vec3> lattice;
    const double spacing = 0.998 * 2 * kRadius;
    for (int x = 0; x < 12; ++x)
        for (int y = 0; y < 12; ++y)
            for (int z = 0; z < 12; ++z)
                lattice.emplace_back(Vec3(x, y, z) * spacing + Vec3::Constant(1.01 * kRadius));
    return lattice;
}

// A model built inside another parallel region gets a team of one (OpenMP nesting is off by
// default): it runs on the threads it got, with the numbers of a one-thread model. (Its passes
// split the work in one part per thread: with fewer threads than parts, rows of the list had
// been left unbuilt.)
TEST(DemModel, ModelInsideAParallelRegionRunsOnTheThreadsItGets) {
    const auto run = [](int threads) {
        DemParameters p = params(2e-6, 0, threads);
        p.balance_by_speed = false;
        p.start_overlap = 0.01;
        DemModel m(p, particles(overlapping_lattice()), box_walls());
        m.steps(200);
        return std::make_pair(m.threads(), m.by_id().position);
    };
    const auto [one_threads, one] = run(1);
    std::vector<std::pair<int, Eigen::Matrix3Xd>> inside(2);
#pragma omp parallel num_threads(2)
    {
#pragma omp for
        for (int k = 0; k < 2; ++k)
            inside[static_cast<std::size_t>(k)] = run(2);
    }
    ASSERT_EQ(one_threads, 1);
    for (const auto& [threads, position] : inside) {
        EXPECT_EQ(threads, 1);
        EXPECT_EQ((position - one).cwiseAbs().maxCoeff(), 0.0);
    }
}

// The kick fused into the force pass (DemParameters::fuse_kick) does the separate kick pass's
// operations on each particle, in the same order, once the particle's force is complete: the
// same numbers bit for bit, on one and on two threads (where the slots an earlier range reaches
// wait for the hand-over), across neighbour rebuilds, with contacts and a wall.
TEST(DemModel, FusedKickGivesTheSeparateKickPassNumbersBitForBit) {
    const std::vector<Vec3> lattice = overlapping_lattice();
    auto run = [&](int threads, bool fuse) {
        DemParameters p = params(2e-6, 0, threads);
        p.balance_by_speed = false;  // ranges by work alone: reproducible bit for bit
        p.fuse_kick = fuse;
        p.start_overlap = 0.01;
        DemModel m(p, particles(lattice), box_walls());
        std::mt19937 rng(5);
        std::uniform_real_distribution<double> speed(-0.3, 0.3);
        for (std::int64_t id = 0; id < m.size(); ++id)
            m.set_velocity(id, Vec3(speed(rng), speed(rng), speed(rng)));
        std::int64_t contacts = 0;
        m.steps(600, [&] { contacts += m.counters().contacts + m.counters().wall_contacts; });
        return std::make_pair(std::move(m), contacts);
    };
    for (int threads : {1, 2}) {
        SCOPED_TRACE(threads);
        const auto [fused, fused_contacts] = run(threads, true);
        const auto [separate, separate_contacts] = run(threads, false);
        // The case exercises what the fusion must get right: rebuilds (slots move) and contacts.
        EXPECT_GE(fused.counters().neighbor_builds, 4);
        EXPECT_GT(fused_contacts, 600 * 1000);  // > 1,000 per step: batches of 256 fill
        EXPECT_EQ(fused_contacts, separate_contacts);
        EXPECT_EQ(fused.counters().neighbor_builds, separate.counters().neighbor_builds);
        const ParticlesById a = fused.by_id(), b = separate.by_id();
        EXPECT_EQ((a.position - b.position).cwiseAbs().maxCoeff(), 0.0);
        EXPECT_EQ((a.velocity - b.velocity).cwiseAbs().maxCoeff(), 0.0);
        EXPECT_EQ((a.angular_velocity - b.angular_velocity).cwiseAbs().maxCoeff(), 0.0);
    }
}

// Several steps in one sweep (DemParameters::steps_per_sweep): each sweep trails the one before
// by the window of partners and does what a pass of its own would, in the same order; they run
// only where a bound on the speeds shows that no neighbour build falls between them. So the
// numbers are those of one step per sweep bit for bit: particles, contacts of every step,
// builds. The dense lattice of the fused-kick test (many full batches, rebuilds, a wall), with
// equal spheres and with radii from 0.9985 to 1 r (most neighbours still overlap; no shared
// mass: the per-particle branches).
TEST(DemModel, SeveralStepsPerSweepGiveTheNumbersOfOneStepPerSweepBitForBit) {
    const std::vector<Vec3> lattice = overlapping_lattice();
    struct Run {
        ParticlesById state;
        DemCounters counters;
        std::vector<std::int64_t> contacts;  // per step, as after_each sees them
    };
    auto run = [&](bool equal, int steps_per_sweep) {
        DemParameters p = params(2e-6);
        p.steps_per_sweep = steps_per_sweep;
        p.start_overlap = 0.01;
        FilledParticles f = particles(lattice);
        std::mt19937 sizes(9);
        std::uniform_real_distribution<double> radius(0.9985 * kRadius, kRadius);
        if (!equal)
            for (Eigen::Index i = 0; i < f.radius.size(); ++i)
                f.radius[i] = radius(sizes);
        DemModel m(p, std::move(f), box_walls());
        std::mt19937 rng(5);
        std::uniform_real_distribution<double> speed(-0.3, 0.3);
        for (std::int64_t id = 0; id < m.size(); ++id)
            m.set_velocity(id, Vec3(speed(rng), speed(rng), speed(rng)));
        Run r;
        m.steps(600, [&] {
            r.contacts.push_back(m.counters().contacts * 1000 + m.counters().wall_contacts);
        });
        r.state = m.by_id();
        r.counters = m.counters();
        return r;
    };
    for (bool equal : {true, false}) {
        SCOPED_TRACE(equal ? "equal spheres" : "polydisperse");
        const Run one = run(equal, 1);
        EXPECT_EQ(one.counters.grouped_steps, 0);
        EXPECT_GT(one.contacts.front(), 1000 * 1000);  // > 1,000 contacts: batches of 256 fill
        EXPECT_GE(one.counters.neighbor_builds, 4);    // slots move between the sweeps' lists
        for (int k : {2, 3, kMaxStepsPerSweep}) {
            SCOPED_TRACE(k);
            const Run several = run(equal, k);
            // Most steps ran grouped (the bound refuses only the steps just before a build).
            EXPECT_GT(several.counters.grouped_steps, several.counters.steps / 2);
            EXPECT_EQ(several.counters.steps, one.counters.steps);
            EXPECT_EQ(several.counters.neighbor_builds, one.counters.neighbor_builds);
            EXPECT_EQ(several.contacts, one.contacts);
            expect_same_particles(several.state, one.state);
        }
    }
}

// Walls that move by their prescribed motion (the shoe of die filling) group steps too: each
// sweep samples them at its own step's time, and the bound counts their speed and their shift
// since the build (needs_rebuild's test). A lid that accelerates down onto the dense lattice,
// presses into it, and goes back up (a piecewise-linear profile with knots inside the run), and
// a side wall sliding along its own plane (its velocity enters the contacts' relative velocity;
// its shift counts towards the skin): the numbers of one step per sweep, bit for bit. Then a
// settle() (the walls back at their t = 0 place, a jump of the lid) and more steps (the lid
// jumps back): the bound counts each pass's wall shift from the pass before, jumps included.
TEST(DemModel, SeveralStepsPerSweepFollowMovingWalls) {
    const std::vector<Vec3> lattice = overlapping_lattice();
    const double top = lattice.back().z() + kRadius;  // the lattice's top surface
    struct Run {
        ParticlesById state;
        DemCounters counters;
        std::vector<std::int64_t> contacts, wall_contacts;  // per step
    };
    auto run = [&](int steps_per_sweep) {
        DemParameters p = params(2e-6);
        p.steps_per_sweep = steps_per_sweep;
        p.start_overlap = 0.01;
        std::vector<Wall> walls = box_walls();
        walls.push_back({"lid", geometry::plane(Vec3(0, 0, top + 0.07e-3), -Vec3::UnitZ()),
                         geometry::Motion::piecewise_linear({{0.0, Vec3::Zero()},
                                                             {0.2e-3, Vec3(0, 0, -0.3)},
                                                             {0.6e-3, Vec3(0, 0, -0.3)},
                                                             {0.8e-3, Vec3(0, 0, 0.3)}})});
        walls.push_back({"side", geometry::plane(Vec3(0.011995, 0, 0), -Vec3::UnitX()),
                         geometry::Motion::constant_velocity(Vec3(0, 0.2, 0))});
        DemModel m(p, particles(lattice), std::move(walls));
        std::mt19937 rng(5);
        std::uniform_real_distribution<double> speed(-0.3, 0.3);
        for (std::int64_t id = 0; id < m.size(); ++id)
            m.set_velocity(id, Vec3(speed(rng), speed(rng), speed(rng)));
        Run r;
        const auto record = [&] {
            r.contacts.push_back(m.counters().contacts);
            r.wall_contacts.push_back(m.counters().wall_contacts);
        };
        m.steps(600, record);
        m.settle(100 * 2e-6, 0.0);
        m.steps(200, record);
        r.state = m.by_id();
        r.counters = m.counters();
        return r;
    };
    const Run one = run(1);
    EXPECT_EQ(one.counters.grouped_steps, 0);
    EXPECT_GE(one.counters.neighbor_builds, 4);
    // The lid reached the lattice: more wall contacts at its deepest than at the start.
    EXPECT_GT(*std::max_element(one.wall_contacts.begin(), one.wall_contacts.end()),
              one.wall_contacts.front() + 50);
    for (int k : {2, 4, kMaxStepsPerSweep}) {
        SCOPED_TRACE(k);
        const Run several = run(k);
        EXPECT_GT(several.counters.grouped_steps, several.counters.steps / 2);
        EXPECT_EQ(several.counters.neighbor_builds, one.counters.neighbor_builds);
        EXPECT_EQ(several.contacts, one.contacts);
        EXPECT_EQ(several.wall_contacts, one.wall_contacts);
        expect_same_particles(several.state, one.state);
    }
}

// Violent impacts, where a step changes speeds by much of themselves: two lattices flying into
// each other at 6 m/s with the wall's and each other's springs stiff (k_n = 1e5 N/m, at the
// step limit's reach). The bound on the speeds (steps_for_one_sweep) must still hold (the model
// throws if a particle outruns it) and leave fewer steps grouped than the same lattices meeting
// at 0.3 m/s, with the same numbers as one step per sweep. And a piston at 6 m/s into one of the
// lattices at rest, where the wall's speed alone makes the impact (the bound counts it). And a
// floor sinking slowly (3 cm/s) with a lattice riding it down under gravity, then settle(),
// which puts the walls back at their t = 0 place: the floor jumps 0.3 mm up into the slow
// lattice between two passes (the bound counts a wall's shift since the pass before, not only
// its speed, which is small).
TEST(DemModel, SeveralStepsPerSweepHoldAcrossViolentImpacts) {
    std::vector<Vec3> x;
    const double spacing = 2.02 * kRadius;
    for (int side = 0; side < 2; ++side)
        for (int a = 0; a < 5; ++a)
            for (int b = 0; b < 5; ++b)
                for (int c = 0; c < 5; ++c)
                    x.emplace_back(Vec3(0.0008 + (side ? 0.0052 : 0.0) + a * spacing,
                                        0.004 + b * spacing, 0.004 + c * spacing));
    auto run = [&](int steps_per_sweep, double speed) {
        DemParameters p = params(2e-7);
        p.contacts = {ContactParams(1e5, 0.9, 0.3), ContactParams(1e5, 0.9, 0.3)};
        p.steps_per_sweep = steps_per_sweep;
        DemModel m(p, particles(x), box_walls());
        for (std::int64_t id = 0; id < m.size(); ++id)
            m.set_velocity(id, Vec3(id < 125 ? speed : -speed, 0.0, 0.0));
        m.steps(4000);
        return std::make_pair(m.by_id(), m.counters());
    };
    const auto [one, one_counters] = run(1, 6.0);
    const auto [several, counters] = run(kMaxStepsPerSweep, 6.0);
    const auto [calm, calm_counters] = run(kMaxStepsPerSweep, 0.3);
    // They met: the left lattice's front rows fly back.
    EXPECT_LT(one.velocity.row(0).head(125).minCoeff(), 0.0);
    EXPECT_GE(one_counters.neighbor_builds, 10);
    EXPECT_GT(counters.grouped_steps, 0);
    EXPECT_LT(counters.grouped_steps, calm_counters.grouped_steps);
    EXPECT_EQ(counters.neighbor_builds, one_counters.neighbor_builds);
    EXPECT_EQ((several.position - one.position).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((several.velocity - one.velocity).cwiseAbs().maxCoeff(), 0.0);

    const std::vector<Vec3> left(x.begin(), x.begin() + 125);  // its face at x = 0.3 mm
    auto piston = [&](int steps_per_sweep) {
        DemParameters p = params(2e-7);
        p.contacts = {ContactParams(1e5, 0.9, 0.3), ContactParams(1e5, 0.9, 0.3)};
        p.steps_per_sweep = steps_per_sweep;
        std::vector<Wall> walls = box_walls();
        walls.push_back({"piston", geometry::plane(Vec3(0.0002, 0, 0), Vec3::UnitX()),
                         geometry::Motion::constant_velocity(Vec3(6.0, 0, 0))});
        DemModel m(p, particles(left), std::move(walls));
        m.steps(1000);  // the piston pushes the lattice ~1 mm
        return std::make_pair(m.by_id(), m.counters());
    };
    const auto [pushed_one, pushed_one_counters] = piston(1);
    const auto [pushed, pushed_counters] = piston(kMaxStepsPerSweep);
    EXPECT_GT(pushed_one.velocity.row(0).maxCoeff(), 6.0);  // the front row flies off it
    EXPECT_GT(pushed_counters.grouped_steps, 0);
    EXPECT_EQ(pushed_counters.neighbor_builds, pushed_one_counters.neighbor_builds);
    EXPECT_EQ((pushed.position - pushed_one.position).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((pushed.velocity - pushed_one.velocity).cwiseAbs().maxCoeff(), 0.0);

    std::vector<Vec3> resting;  // on the floor at z = 0.02
    for (const Vec3& c : left)
        resting.push_back(Vec3(c.x(), c.y(), c.z() - 0.004 + 0.02 + 0.5 * spacing));
    auto sinking = [&](int steps_per_sweep) {
        DemParameters p = params(2e-6);
        p.steps_per_sweep = steps_per_sweep;
        std::vector<Wall> walls = box_walls();
        walls.push_back({"floor", geometry::plane(Vec3(0, 0, 0.02), Vec3::UnitZ()),
                         geometry::Motion::constant_velocity(Vec3(0, 0, -0.03))});
        DemModel m(p, particles(resting), std::move(walls));
        m.steps(5000);  // the floor 0.3 mm lower
        m.settle(50 * 2e-6, 0.0);
        m.steps(50);
        return std::make_pair(m.by_id(), m.counters());
    };
    const auto [jumped_one, jumped_one_counters] = sinking(1);
    const auto [jumped, jumped_counters] = sinking(kMaxStepsPerSweep);
    EXPECT_GT(jumped_one.velocity.row(2).maxCoeff(), 0.3);  // thrown up by the floor's jump
    EXPECT_GT(jumped_counters.grouped_steps, 0);
    EXPECT_EQ(jumped_counters.neighbor_builds, jumped_one_counters.neighbor_builds);
    EXPECT_EQ((jumped.position - jumped_one.position).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((jumped.velocity - jumped_one.velocity).cwiseAbs().maxCoeff(), 0.0);
}

// Where the bound does not apply, every step is a sweep of its own: a wall whose shape moves
// of itself (not by the wall's prescribed motion), fluid forces (no fused kick), two threads;
// and a count outside 1-8 is refused naming the knob.
TEST(DemModel, StepsPerSweepOnlyWhereTheyApply) {
    int threads = 0;  // that the last model got
    const auto grouped = [&](DemParameters p, std::vector<Wall> walls, bool fluid) {
        if (fluid) p.fluid_force = FluidForceMode::fixed;
        DemModel m(p, pour(300), std::move(walls));
        if (fluid) m.set_fixed_fluid_force(Eigen::Matrix3Xd::Zero(3, m.size()));
        m.steps(200);
        threads = m.threads();
        return m.counters().grouped_steps;
    };
    EXPECT_GT(grouped(params(2e-6), box_walls(), false), 100);
    EXPECT_EQ(grouped(params(2e-6), box_walls(), true), 0);
    const std::int64_t on_two = grouped(params(2e-6, 0, 2), box_walls(), false);
    if (threads == 2)
        EXPECT_EQ(on_two, 0);
    else  // OpenMP gave one thread (OMP_THREAD_LIMIT): grouped as on one
        EXPECT_GT(on_two, 100);
    std::vector<Wall> moving = box_walls();
    moving[0].motion = geometry::Motion::constant_velocity(Vec3(0, 0, -0.01));
    EXPECT_GT(grouped(params(2e-6), moving, false), 100);  // moved by its motion: grouped
    moving[0].motion = geometry::Motion();
    moving[0].shape =
        geometry::moving(moving[0].shape, geometry::Motion::constant_velocity(Vec3(0, 0, -0.01)));
    EXPECT_EQ(grouped(params(2e-6), moving, false), 0);
    for (int bad : {0, kMaxStepsPerSweep + 1}) {
        DemParameters p = params(2e-6);
        p.steps_per_sweep = bad;
        try {
            DemModel m(p, pour(10), box_walls());
            FAIL() << "expected an InputError for " << bad;
        } catch (const core::InputError& e) {
            EXPECT_NE(std::string(e.what()).find("steps per sweep must be 1 to 8"),
                      std::string::npos)
                << e.what();
        }
    }
}

TEST(DemModel, StepAboveTheContactLimitIsRefusedWithTheLimit) {
    // The damped contact duration (eq. 4-5): t_c = pi / (omega0 sqrt(1 - zeta^2)), omega0 =
    // sqrt(k / m_eff), zeta = -ln e / sqrt(pi^2 + ln^2 e),
    // with the pair's m_eff = m / 2 (the shorter of the pairings here: same k and e).
    const double ln_e = std::log(0.5);
    const double zeta = -ln_e / std::sqrt(std::numbers::pi * std::numbers::pi + ln_e * ln_e);
    const double t_c =
        std::numbers::pi / (std::sqrt(1e3 / (0.5 * kMass)) * std::sqrt(1 - zeta * zeta));
    try {
        DemModel m(params(t_c / 10), particles({Vec3(0, 0, 0)}), {});
        FAIL() << "expected an InputError";
    } catch (const core::InputError& e) {
        const std::string text = e.what();
        const std::string key = "t_c/20 = ";
        const auto at = text.find(key);
        ASSERT_NE(at, std::string::npos) << text;
        EXPECT_NEAR(std::stod(text.substr(at + key.size())), t_c / 20, 1e-9 * t_c) << text;
    }
    EXPECT_NO_THROW(DemModel(params(t_c / 21), particles({Vec3(0, 0, 0)}), {}));
}

TEST(DemModel, OverlapAtTheStartIsRefusedNamingParticlesAndWall) {
    EXPECT_THROW(DemModel(params(1e-6), particles({Vec3(0, 0, 0), Vec3(0.0009, 0, 0)}), {}),
                 core::InputError);
    try {
        DemModel m(params(1e-6), particles({Vec3(0, 0, 0.0004)}),
                   {{"floor", geometry::plane(Vec3::Zero(), Vec3::UnitZ()), geometry::Motion()}});
        FAIL();
    } catch (const core::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("wall 'floor'"), std::string::npos) << e.what();
    }
}

// A restart from a settled packing (DemParameters::start_overlap = kStartOverlap) keeps its
// shallow contacts, particle-particle and particle-wall; deeper ones are still refused.
TEST(DemModel, StartOverlapAllowsASettledPackingsContactsOnly) {
    DemParameters p = params(1e-6);
    p.start_overlap = kStartOverlap;
    const double d = 2 * kRadius;
    const std::vector<Wall> floor = {
        {"floor", geometry::plane(Vec3::Zero(), Vec3::UnitZ()), geometry::Motion()}};
    auto model = [&](double pair_overlap, double wall_overlap) {
        const double z = kRadius * (1 - wall_overlap);
        return DemModel(p, particles({Vec3(0, 0, z), Vec3(d * (1 - 0.5 * pair_overlap), 0, z)}),
                        floor);
    };
    EXPECT_NO_THROW(model(0.5 * kStartOverlap, 0.5 * kStartOverlap));
    EXPECT_THROW(model(1.5 * kStartOverlap, 0), core::InputError);
    EXPECT_THROW(model(0, 1.5 * kStartOverlap), core::InputError);
    // The default refuses even the shallow ones (a lattice start has none).
    p.start_overlap = DemParameters{}.start_overlap;
    EXPECT_THROW(model(0.5 * kStartOverlap, 0), core::InputError);
}

// settle() runs floor(duration / dt) steps, reporting the time spent after every 100 (the
// dem-node's progress lines), and leaves the clock at 0. With a speed tolerance it stops at the
// first report at which every particle is slower: a bead placed touching the floor sinks by its
// resting overlap m g / k = 1.3e-8 m and oscillates about it at ~ (m g / k) sqrt(k / m) =
// 3.6e-4 m/s, below 1e-3 m/s, so after the first 100 steps.
TEST(DemModel, SettleReportsItsProgressAndStopsWhenEveryParticleIsSlow) {
    const double dt = 2e-6;
    const std::vector<Wall> floor = {
        {"floor", geometry::plane(Vec3::Zero(), Vec3::UnitZ()), geometry::Motion()}};
    {
        DemModel model(params(dt), particles({Vec3(0, 0, 3 * kRadius)}), floor);
        std::vector<double> seen;
        const double duration = 10250.5 * dt;  // floor: 10250 steps, robust to round-off
        const double spent = model.settle(duration, 0, [&](double t) { seen.push_back(t); });
        EXPECT_DOUBLE_EQ(spent, 10250 * dt);
        ASSERT_EQ(seen.size(), 103u);  // 102 reports of 100 steps, then the last 50
        for (std::size_t k = 0; k + 1 < seen.size(); ++k)
            EXPECT_DOUBLE_EQ(seen[k], static_cast<double>(100 * (k + 1)) * dt) << k;
        EXPECT_EQ(seen.back(), spent);
        EXPECT_EQ(model.time(), 0.0);
        EXPECT_LT(model.position()(2, 0), 3 * kRadius);  // it fell
    }
    {
        DemModel model(params(dt), particles({Vec3(0, 0, kRadius)}), floor);
        std::vector<double> seen;
        const double spent = model.settle(0.1, 1e-3, [&](double t) { seen.push_back(t); });
        EXPECT_DOUBLE_EQ(spent, 100 * dt);
        ASSERT_EQ(seen.size(), 1u);
        EXPECT_EQ(seen[0], spent);
        EXPECT_LT(model.velocity().col(0).norm(), 1e-3);
    }
    {
        // A bead thrown up at v0 = g 100 dt reaches the top of its flight at the first report,
        // at rest there (to round-off) but not settled: the tolerance must hold over the whole
        // run of 100 steps (the speed there fell from v0 = 2e-3 m/s). It falls 3 radii, bounces
        // (e = 0.5) and comes to rest on the floor, which ends the settle: within 0.5 s (the
        // bounces take ~3 sqrt(2 h / g) = 0.05 s), at its resting height r - m g / k.
        DemModel model(params(dt), particles({Vec3(0, 0, 4 * kRadius)}), floor);
        const double v0 = 9.81 * 100 * dt;
        model.set_velocity(0, Vec3(0, 0, v0));
        std::vector<double> seen;
        const double spent = model.settle(0.5, 1e-3, [&](double t) { seen.push_back(t); });
        ASSERT_GE(seen.size(), 2u);
        EXPECT_GT(spent, 100 * dt);
        EXPECT_LT(spent, 0.5);
        // Its resting overlap m g / k = 1.3e-8 m, and the oscillation about it (3.6e-4 m/s over
        // sqrt(m / k) = 2e-4 s: 7e-8 m): 1e-7 m.
        EXPECT_NEAR(model.position()(2, 0), kRadius - kMass * 9.81 / 1e3, 1e-7);
    }
}

// Per-substep drag: m dv/dt = m g + beta (u - v). For m / beta >> dt the velocity follows the
// exact exponential relaxation; for m / beta << dt it stays stable and settles on u + m g / beta.
TEST(DemModel, PerSubstepDragRelaxesExactlyAndStaysStableWhenStiff) {
    const double dt = 1e-6;
    for (double tau : {2e-4, 1e-8}) {  // relaxation times m / beta: 200 dt, and dt / 100
        DemModel m(params(dt), particles({Vec3(0, 0, 0)}), {});
        FluidDrag drag;
        drag.beta = Eigen::VectorXd::Constant(1, kMass / tau);
        drag.gas_velocity = Eigen::Matrix3Xd::Zero(3, 1);
        drag.gas_velocity(0, 0) = 1.0;
        drag.pressure_gradient = Eigen::Matrix3Xd::Zero(3, 1);
        m.set_fluid_drag(drag);
        for (int s = 0; s < 400; ++s)
            m.step();
        const double t = 400 * dt;
        const Vec3 v = m.by_id().velocity.col(0);
        const Vec3 terminal(1.0, 0, -9.81 * tau);
        const Vec3 exact = terminal * (1 - std::exp(-t / tau));
        // The kick integrates this equation exactly (constant coefficients): round-off only.
        EXPECT_NEAR(v.x(), exact.x(), 1e-12) << "tau " << tau;
        EXPECT_NEAR(v.z(), exact.z(), 1e-12) << "tau " << tau;
    }
}

TEST(DemModel, FixedFluidForceAndPressureGradientAddToGravity) {
    DemParameters p = params(2e-6);
    p.fluid_force = FluidForceMode::fixed;
    DemModel m(p, particles({Vec3(0.5e-3, 0.5e-3, 0.5e-3)}), {});
    m.set_fixed_fluid_force(Eigen::Matrix3Xd::Constant(3, 1, 2 * kMass));  // 2 g up on each axis
    GridShape grid;
    grid.cells[0] = grid.cells[1] = grid.cells[2] = 1;
    grid.origin = Vec3(-1, -1, -1);
    grid.spacing = Vec3(2, 2, 2);
    const double volume = kMass / kDensity;
    m.set_pressure_gradient(grid, {0, 0, kMass / volume});  // -V grad p = -m (1 m/s^2) in z
    for (int s = 0; s < 100; ++s)
        m.step();
    const Vec3 v = m.by_id().velocity.col(0);
    const double t = 100 * 2e-6;
    EXPECT_NEAR(v.x(), 2.0 * t, 1e-12);
    EXPECT_NEAR(v.z(), (2.0 - 1.0 - 9.81) * t, 1e-12);
    EXPECT_THROW(m.set_fluid_drag(FluidDrag{}), core::Error);  // the scene said 'fixed'
}

TEST(DemModel, UnstableStepIsReportedNotSilentlyNaN) {
    DemParameters p = params(2e-6);
    p.fluid_force = FluidForceMode::fixed;
    DemModel m(p, particles({Vec3(0, 0, 0)}), {});
    m.set_fixed_fluid_force(Eigen::Matrix3Xd::Constant(3, 1, std::nan("")));
    EXPECT_THROW(
        {
            for (int s = 0; s < 1000; ++s)
                m.step();
        },
        core::Error);
}

// A floor z = 0 (solid below) whose distance is NaN from x = edge on: a wall the speed bound of
// several steps per sweep cannot foresee, so a particle gliding over the edge gets a non-finite
// force inside a sweep of several steps.
class PoisonedFloor final : public geometry::SdfNode {
  public:
    explicit PoisonedFloor(double edge) : edge_(edge) {}
    double distance(const Vec3& x, double) const override {
        return x.x() < edge_ ? x.z() : std::nan("");
    }
    geometry::SdfSample sample(const Vec3& x, double t) const override {
        return {distance(x, t), Vec3::UnitZ(), Vec3::Zero()};
    }

  private:
    double edge_;
};

// The error of an unstable step names the same particle and time, after the same steps, with
// several steps per sweep as with one: the steps the sweep ran past it are not counted, and a
// particle it left non-finite later in the sweep is not the one named, whichever slot it has.
// Two spheres glide over the edge in parallel lanes, the second a step after the first.
TEST(DemModel, UnstableStepInsideASweepIsNamedAsWithOneStepPerSweep) {
    const double dt = 2e-6, speed = 0.5, skin = 2e-4;  // a build every ~100 steps
    struct Outcome {
        std::string error;
        int calls = 0;
        DemCounters counters;
    };
    // first_id: the first one's id; first_lane: its lane, 0 or 1 (slots follow the cells, so
    // one of the lanes holds the lower slot).
    const auto run = [&](int steps_per_sweep, int crossing_step, int first_id, int first_lane) {
        DemParameters p = params(dt, skin);
        p.gravity = Vec3::Zero();
        p.steps_per_sweep = steps_per_sweep;
        const double x0 = 0.003, z = kRadius + 0.5 * skin;  // wall candidates, not touching
        // The first over the edge in the kick of step crossing_step (before the first build
        // after the start), the second one step later.
        const double edge = x0 + (crossing_step + 0.5) * dt * speed;
        std::vector<Wall> walls{
            {"floor", geometry::Sdf(std::make_shared<PoisonedFloor>(edge)), geometry::Motion()}};
        const double lane[2] = {0.004, 0.0055};
        std::vector<Vec3> x{Vec3(x0, lane[first_lane], z),
                            Vec3(x0 - dt * speed, lane[1 - first_lane], z)};
        if (first_id == 1) std::swap(x[0], x[1]);
        DemModel m(p, particles(x), std::move(walls));
        m.set_velocity(0, Vec3(speed, 0, 0));
        m.set_velocity(1, Vec3(speed, 0, 0));
        Outcome o;
        try {
            m.steps(200, [&] { ++o.calls; });
        } catch (const core::Error& e) {
            o.error = e.what();
        }
        o.counters = m.counters();
        return o;
    };
    std::int64_t grouped = 0;
    for (int first_id : {0, 1})
        for (int first_lane : {0, 1})
            // Eight steps in a row: the crossing falls at every place in the sweeps of 4 (and 8)
            // steps that run from the start.
            for (int crossing = 40; crossing < 48; ++crossing) {
                const Outcome one = run(1, crossing, first_id, first_lane);
                const std::string named =
                    "particle " + std::to_string(first_id) + " has a non-finite position";
                EXPECT_NE(one.error.find(named), std::string::npos) << one.error;
                EXPECT_EQ(one.counters.grouped_steps, 0);
                for (int k : {4, kMaxStepsPerSweep}) {
                    const Outcome several = run(k, crossing, first_id, first_lane);
                    EXPECT_EQ(several.error, one.error)
                        << k << " steps per sweep, step " << crossing;
                    EXPECT_EQ(several.calls, one.calls)
                        << k << " steps per sweep, step " << crossing;
                    EXPECT_EQ(several.counters.steps, one.counters.steps);
                    EXPECT_EQ(several.counters.wall_contacts, one.counters.wall_contacts);
                    grouped += several.counters.grouped_steps;
                }
            }
    EXPECT_GT(grouped, 0);  // the steps before the edge ran grouped
}

// The adaptive team (DemParameters::adaptive_threads, team_choice.hpp) switches between one
// thread and two at a neighbour build, which redraws the ranges and carries the tangential
// histories across. Forced to switch every 37 steps, the dense lattice of the fused-kick test
// (many contacts with histories, rebuilds, a wall) keeps the trajectory of a run on one thread:
// they differ only in the order of sums (the ranges, the extra builds), so by round-off grown
// over the steps, bounded here by 1e-9 d. A history lost at a switch would restart a tangential
// spring of k_t * slip: with slips of ~1e-7 m at these speeds, a change of ~1e-9 m in the
// particle's place within a step, growing in the steps after.
TEST(DemModel, SwitchingTeamsKeepsTheTrajectoryOfOneThread) {
    const std::vector<Vec3> lattice = overlapping_lattice();
    auto run = [&](int threads, std::int64_t switch_every) {
        DemParameters p = params(2e-6, 0, threads);
        p.balance_by_speed = false;
        p.start_overlap = 0.01;
        p.adaptive_threads = switch_every > 0;
        p.team_switch_every = switch_every;
        DemModel m(p, particles(lattice), box_walls());
        std::mt19937 rng(5);
        std::uniform_real_distribution<double> speed(-0.3, 0.3);
        for (std::int64_t id = 0; id < m.size(); ++id)
            m.set_velocity(id, Vec3(speed(rng), speed(rng), speed(rng)));
        m.steps(600);
        return m;
    };
    const DemModel one = run(1, 0);
    const DemModel switching = run(2, 37);
    ASSERT_EQ(switching.max_threads(), 2);
    // (A switch falls at the end of a sweep of up to kMaxStepsPerSweep steps.)
    EXPECT_GE(switching.team_stats().switches, 600 / (37 + kMaxStepsPerSweep));
    const ParticlesById a = one.by_id(), b = switching.by_id();
    const double d = 2 * kRadius;
    EXPECT_LT((a.position - b.position).cwiseAbs().maxCoeff(), 1e-9 * d);
    // Velocities: the same bound over the step's travel, 1e-9 d / dt.
    EXPECT_LT((a.velocity - b.velocity).cwiseAbs().maxCoeff(), 1e-9 * d / 2e-6);
}

// A checkpoint of an adaptive model holds the team it ran on; a model that restores it takes
// that team up (it starts on one thread) and runs on: here saved on two threads after 45 steps,
// restored, and both run 100 steps more, to the bound of the test above (round-off).
TEST(DemModel, AnAdaptiveModelRestoresAStateSavedOnTheOtherTeam) {
    const std::vector<Vec3> lattice = overlapping_lattice();
    auto make = [&](std::int64_t switch_every) {
        DemParameters p = params(2e-6, 0, 2);
        p.balance_by_speed = false;
        p.start_overlap = 0.01;
        p.adaptive_threads = true;
        p.team_switch_every = switch_every;
        DemModel m(p, particles(lattice), box_walls());
        for (std::int64_t id = 0; id < m.size(); ++id)
            m.set_velocity(id, Vec3(0.1, -0.2, 0.05 * static_cast<double>(id % 5)));
        return m;
    };
    DemModel saved = make(30);
    saved.steps(45);
    ASSERT_EQ(saved.threads(), 2);
    DemModel restored = make(1000000);  // on one thread until it restores
    ASSERT_EQ(restored.threads(), 1);
    restored.restore_state(saved.save_state());
    EXPECT_EQ(restored.threads(), 2);
    saved.steps(100);
    restored.steps(100);
    const double d = 2 * kRadius;
    EXPECT_LT((saved.by_id().position - restored.by_id().position).cwiseAbs().maxCoeff(), 1e-9 * d);
}

}  // namespace
}  // namespace granair::dem
