// Periodic particle boundaries (DemParameters::periodic, dem-node/physics/periodic.hpp): the
// pair search against a brute-force minimum-image one, a particle crossing a face, a contact
// across a face against the same contact inside the box, and the conservation of momentum in a
// granular gas with no walls, on one thread and on two.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "common/core/check.hpp"
#include "dem-node/physics/dem_model.hpp"
#include "dem-node/physics/neighbor_list.hpp"
#include "dem-node/physics/particles.hpp"
#include "tests/unit/dem/dem_test_particles.hpp"

namespace granair::dem {
namespace {

using unit_test::kDensity;
using unit_test::kRadius;
using unit_test::particles;

PeriodicBox box_of(double lo, double length, bool x, bool y, bool z) {
    PeriodicBox b;
    const bool on[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
        b.lo[a] = on[a] ? lo : 0;
        b.length[a] = on[a] ? length : 0;
    }
    return b;
}

DemParameters params(double dt, const PeriodicBox& periodic, int threads = 1) {
    DemParameters p;
    p.dt = dt;
    p.density = kDensity;
    p.gravity = Vec3::Zero();
    p.contacts = {ContactParams(1e3, 0.5, 0.5), ContactParams(1e3, 0.5, 0.5)};
    p.threads = threads;
    p.balance_by_speed = false;  // reproducible at a thread count
    p.periodic = periodic;
    return p;
}

TEST(PeriodicBox, WrapsIntoTheBoxAndTakesTheNearestImage) {
    const PeriodicBox b = box_of(-1.0, 4.0, true, false, true);  // x, z on [-1, 3)
    EXPECT_EQ(b.wrap(Vec3(3.5, 7.0, -1.5)), Vec3(-0.5, 7.0, 2.5));
    EXPECT_EQ(b.wrap(Vec3(0.25, 7.0, 3.0)), Vec3(0.25, 7.0, -1.0));  // the high face is the low
    EXPECT_EQ(b.wrap(-1e-300, 0), -1e-300);                          // inside: unchanged
    EXPECT_EQ(b.wrap(-1.0 - 1e-17, 0), -1.0);  // x + L rounds to the high face: the low one
    EXPECT_EQ(b.image(3.5, 0), -0.5);
    EXPECT_EQ(b.image(-3.5, 2), 0.5);
    EXPECT_EQ(b.image(1.5, 0), 1.5);
    EXPECT_EQ(b.image(3.5, 1), 3.5);  // y is not periodic
}

// The pairs (by id) whose nearest images are within r_i + r_j + skin, by brute force.
std::set<std::pair<std::uint64_t, std::uint64_t>> brute_force(const detail::Particles& p,
                                                              const PeriodicBox& b, double skin) {
    std::set<std::pair<std::uint64_t, std::uint64_t>> out;
    for (std::int32_t i = 0; i < p.count(); ++i)
        for (std::int32_t j = i + 1; j < p.count(); ++j) {
            Vec3 d = p.position.col(i) - p.position.col(j);
            for (int a = 0; a < 3; ++a)  // every image, the nearest kept
                if (b.periodic(a)) d[a] -= b.length[a] * std::round(d[a] / b.length[a]);
            const double cut = p.radius[i] + p.radius[j] + skin;
            if (d.squaredNorm() < cut * cut) out.insert(std::minmax(p.id[i], p.id[j]));
        }
    return out;
}

// The periodic search lists exactly the brute-force pairs, each row ascending, on one thread
// and two, with a period of only 2 cells along one axis (its neighbour cells on both sides are
// one cell) and of many along another.
TEST(PeriodicPairSearch, ListsThePairsABruteForceMinimumImageSearchFinds) {
    const double skin = 0.2e-3;
    PeriodicBox b;
    b.lo[0] = -2e-3;
    b.length[0] = 10e-3;  // 8 cells of the 1.2 mm cut-off
    b.lo[1] = 0;
    b.length[1] = 2.5e-3;  // 2 cells
    for (int threads : {1, 2}) {
        std::mt19937_64 rng(7);
        std::uniform_real_distribution<double> u(0, 1);
        FilledParticles filled;
        const std::int32_t n = 400;
        filled.position.resize(3, n);
        filled.radius.resize(n);
        for (std::int32_t s = 0; s < n; ++s) {
            filled.position.col(s) = Vec3(-2e-3 + 10e-3 * u(rng), 2.5e-3 * u(rng), 4e-3 * u(rng));
            filled.radius[s] = 0.3e-3 + 0.2e-3 * u(rng);
        }
        detail::Particles p = detail::make_particles(std::move(filled), kDensity);
        const std::vector<std::int32_t> first = detail::even_split(n, threads);
        std::vector<detail::ThreadLists> of_thread(static_cast<std::size_t>(threads));
        detail::PairList pairs;
        const detail::PairSearch search =
            detail::search_pairs_periodic(p, skin, b, first, of_thread, pairs, threads);
        ASSERT_EQ(search.team, threads);
        std::set<std::pair<std::uint64_t, std::uint64_t>> listed;
        for (std::int32_t i = 0; i < n; ++i)
            for (std::int32_t k = pairs.row_start[i]; k < pairs.row_start[i + 1]; ++k) {
                EXPECT_GT(pairs.neighbor[k], i);
                if (k > pairs.row_start[i]) {
                    EXPECT_GT(pairs.neighbor[k], pairs.neighbor[k - 1]);
                }
                EXPECT_EQ(pairs.pair_row[k], i);
                listed.insert(std::minmax(p.id[i], p.id[pairs.neighbor[k]]));
            }
        const auto expected = brute_force(p, b, skin);
        EXPECT_EQ(listed, expected) << threads << " threads";
        EXPECT_EQ(static_cast<std::size_t>(pairs.row_start[n]), expected.size());
        // Pairs across the faces are among them (the test tests the wrap).
        std::size_t across = 0;
        for (const auto& [i, j] : expected) {
            const Vec3 d = p.position.col(p.slot_of_id[i]) - p.position.col(p.slot_of_id[j]);
            across += std::abs(d.x()) > 5e-3 || std::abs(d.y()) > 1.25e-3;
        }
        EXPECT_GT(across, 20u);
    }
}

// A particle in free flight along each periodic axis leaves through the high face and comes
// back through the low one, again and again, at its speed: with dt v and the positions
// multiples of 2^-16 m every sum is exact, so its position is (x0 + k dt v) wrapped, exactly,
// and its velocity unchanged bit for bit.
TEST(PeriodicDem, ParticleCrossesTheFacesAndKeepsItsVelocity) {
    const double length = std::ldexp(1.0, -6);  // 15.6 mm
    const double dt = std::ldexp(1.0, -18);     // 3.8 us
    const double speed = 4;                     // dt v = 2^-16 m
    for (int axis = 0; axis < 3; ++axis) {
        const PeriodicBox b = box_of(0.0, length, true, true, true);
        Vec3 x0(std::ldexp(1.0, -7), std::ldexp(3.0, -9), std::ldexp(5.0, -9));
        Vec3 v = Vec3::Zero();
        v[axis] = axis == 1 ? -speed : speed;  // one axis the other way, through the low face
        DemModel m(params(dt, b), particles({x0}), {});
        m.set_velocity(0, v);
        const int steps = 3000;  // 2.9 periods: 3 crossings from where each starts
        int wraps = 0;
        double previous = x0[axis];
        for (int k = 1; k <= steps; ++k) {
            m.step();
            const ParticlesById p = m.by_id();
            Vec3 expected = x0 + static_cast<double>(k) * dt * v;
            expected[axis] -= length * std::floor(expected[axis] / length);
            ASSERT_EQ(p.position.col(0), expected) << "axis " << axis << " step " << k;
            ASSERT_EQ(p.velocity.col(0), v);
            wraps += std::abs(p.position(axis, 0) - previous) > length / 2;
            previous = p.position(axis, 0);
            ASSERT_GE(p.position(axis, 0), 0.0);
            ASSERT_LT(p.position(axis, 0), length);
        }
        EXPECT_EQ(wraps, 3) << "axis " << axis;
    }
}

// Two particles that overlap across a face (and across an edge and a corner) get the forces
// of the same pair inside the box: positions on multiples of 2^-14 m make both separations
// exact, so the contact law sees the same numbers up to the pair's order (the slots sort by
// place, so the row across the face runs j - i where the one inside runs i - j: the law's
// numbers come out negated, equal to the last bit or so, hence 1e-12 relative). And the
// force is the spring's, k_n times the overlap the (wrapped) positions give at the minimum
// image, with e = 1 (no dashpot) and no tangential motion.
TEST(PeriodicDem, ContactAcrossAFaceActsAsTheSamePairInside) {
    const double length = std::ldexp(1.0, -6);  // 15.6 mm, [0, L) on every axis
    const double q = std::ldexp(1.0, -14);      // 61 um
    const PeriodicBox b = box_of(0.0, length, true, true, true);
    const double dt = 1e-6;
    DemParameters pars = params(dt, b);
    pars.start_overlap = 0.2;  // the pair starts in contact (0.11 of r)
    // x_j - x_i: 15.5 q = 0.947 mm against 2 r = 1 mm, an overlap of 0.053 mm.
    const Vec3 sep(9 * q, 12 * q, 4 * q);
    for (const Vec3& shift : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(1, 1, 1)}) {
        // Across: i just inside the high faces, j = i + sep wrapped round them.
        const Vec3 inside_i = Vec3::Constant(length / 2);
        const Vec3 across_i = Vec3(length / 2, length / 2, length / 2) +
                              shift.cwiseProduct(Vec3::Constant(length / 2 - 3 * q));
        const Vec3 across_j = b.wrap(Vec3(across_i + sep));
        // The pair inside, and the pair across with a tangential relative velocity and spin.
        DemModel in(pars, particles({inside_i, inside_i + sep}), {});
        DemModel out(pars, particles({across_i, across_j}), {});
        ASSERT_NE(across_j, Vec3(across_i + sep)) << "the pair must straddle a face";
        for (DemModel* m : {&in, &out}) {
            m->set_velocity(0, Vec3(0, 0, 0.01));
            m->set_angular_velocity(1, Vec3(3, 0, 0));
        }
        in.step();
        out.step();
        const ParticlesById a = in.by_id(), c = out.by_id();
        EXPECT_EQ(in.counters().contacts, 1);
        EXPECT_EQ(out.counters().contacts, 1);
        for (int k = 0; k < 2; ++k) {
            EXPECT_LT((a.force.col(k) - c.force.col(k)).norm(), 1e-12 * a.force.col(k).norm())
                << "shift " << shift.transpose();
            EXPECT_LT((a.velocity.col(k) - c.velocity.col(k)).norm(),
                      1e-12 * a.velocity.col(k).norm());
            EXPECT_LT((a.angular_velocity.col(k) - c.angular_velocity.col(k)).norm(),
                      1e-12 * a.angular_velocity.col(k).norm());
        }
        // The spring alone: e = 1, at rest but for the pair's own repulsion.
        DemParameters spring = pars;
        spring.contacts.particle_particle = ContactParams(1e3, 1.0, 0.5);
        DemModel rest(spring, particles({across_i, across_j}), {});
        rest.step();
        const ParticlesById r = rest.by_id();
        const Vec3 d = b.separation(r.position.col(0), r.position.col(1));
        const double overlap = 2 * kRadius - d.norm();
        ASSERT_GT(overlap, 0.05e-3);
        // Along x_i - x_j; 1e-12 relative: the round-off of the norm and the law.
        const Vec3 f = r.force.col(0);
        EXPECT_LT((f - 1e3 * overlap * d.normalized()).norm(), 1e-12 * 1e3 * overlap);
        EXPECT_EQ(r.force.col(1), Vec3(-f));
        // Then on over 2000 steps (the pair bounces apart and the histories carry across the
        // builds that wrap it): the same motion to round-off, relative to the positions
        // (the absolute places differ, so do their roundings: ~1e-16 of L per step).
        for (int s = 0; s < 2000; ++s) {
            in.step();
            out.step();
        }
        const ParticlesById a2 = in.by_id(), c2 = out.by_id();
        const Vec3 d_in = a2.position.col(0) - a2.position.col(1);
        const Vec3 d_out = b.separation(c2.position.col(0), c2.position.col(1));
        EXPECT_LT((d_in - d_out).norm(), 1e-12 * length);
        EXPECT_LT((a2.velocity - c2.velocity).norm(), 1e-9 * a2.velocity.norm());
    }
}

// A pair in a long contact (soft spring) with a tangential slip, moving together along x: across
// the x face one of them wraps round while they touch, which reverses the pair's slot order at
// the next build (a third particle at x = 0, far off in y, pins the sort grid's cells so that
// the two then sit in different cells); the pair's tangential history must turn with it (it is
// i's displacement relative to j). The same pair moving inside the box keeps its order. Both
// must move alike to round-off over the contact (1e-9 of the slip: the positions' roundings
// differ).
TEST(PeriodicDem, ATouchingPairThatWrapsKeepsItsTangentialSpring) {
    const double length = std::ldexp(1.0, -6);  // 15.6 mm
    const PeriodicBox b = box_of(0.0, length, true, true, true);
    DemParameters pars = params(1e-6, b);
    pars.contacts.particle_particle = ContactParams(10, 0.9, 0.5);  // t_c ~ 1.6 ms
    pars.start_overlap = 0.2;
    const Vec3 sep(0.98e-3, 0, 0);  // x_j - x_i: an overlap of 20 um
    const Vec3 spectator(0, length / 4, length / 2);
    const Vec3 inside_i(length / 2, length / 2, length / 2);
    const Vec3 across_i(length - 0.05e-3, length / 2, length / 2);  // wraps after 0.1 ms
    DemModel in(pars, particles({inside_i, inside_i + sep, spectator}), {});
    DemModel out(pars, particles({across_i, b.wrap(Vec3(across_i + sep)), spectator}), {});
    for (DemModel* m : {&in, &out}) {
        m->set_velocity(0, Vec3(0.5, 0, 0.02));
        m->set_velocity(1, Vec3(0.5, 0, -0.02));
    }
    std::int64_t touching_steps = 0, inside_steps = 0;
    const bool before = out.slot_of(0) < out.slot_of(1);
    for (int s = 0; s < 600; ++s) {
        in.step();
        out.step();
        touching_steps += out.counters().contacts;
        inside_steps += in.counters().contacts;
    }
    // In contact for ~400 steps (i wraps at ~100, the order reverses at a build after ~340),
    // as long as the pair inside. (Without the history turned: 3e-5 m/s apart at the end.)
    EXPECT_GT(touching_steps, 350);
    EXPECT_EQ(touching_steps, inside_steps);
    EXPECT_NE(out.slot_of(0) < out.slot_of(1), before);  // the pair's order reversed
    const ParticlesById a = in.by_id(), c = out.by_id();
    EXPECT_LT((a.velocity.leftCols(2) - c.velocity.leftCols(2)).norm(), 1e-9 * 0.04);
    EXPECT_LT((a.angular_velocity.leftCols(2) - c.angular_velocity.leftCols(2)).norm(),
              1e-9 * a.angular_velocity.leftCols(2).norm());
}

// A granular gas in a box periodic along every axis, no walls, no gravity: the contacts
// (inside and across the faces) exchange momentum in equal and opposite pairs, so the total
// stays what it was to round-off, while the dashpots (e = 0.5) and friction dissipate the
// kinetic energy. On one thread and on two (the second thread's range gets forces deferred
// from rows across the face), which agree with one to round-off over a short run.
TEST(PeriodicDem, GranularGasConservesMomentumAndDissipatesEnergy) {
    const double length = 8e-3;
    const PeriodicBox b = box_of(0.0, length, true, true, true);
    FillSpec s;
    s.min = Vec3::Zero();
    s.max = Vec3::Constant(length);
    s.count = 180;
    s.sizes = {SizeDistribution::Kind::uniform, 0, 0.8 * kRadius, kRadius};
    s.seed = 11;
    s.gap = 0.02;
    const FilledParticles filled = fill(s);
    std::mt19937_64 rng(5);
    std::normal_distribution<double> g(0, 0.2);
    std::vector<Vec3> v(static_cast<std::size_t>(s.count));
    for (Vec3& u : v)
        u = Vec3(g(rng), g(rng), g(rng));
    std::vector<ParticlesById> short_runs;
    for (int threads : {1, 2}) {
        DemModel m(params(2e-6, b, threads), filled, {});
        for (std::int64_t id = 0; id < s.count; ++id)
            m.set_velocity(id, v[static_cast<std::size_t>(id)]);
        const auto momentum = [&] {
            const ParticlesById p = m.by_id();
            Vec3 total = Vec3::Zero();
            double scale = 0;  // sum m |v|: the size of the terms summed
            for (std::int64_t k = 0; k < m.size(); ++k) {
                const double mass = m.mass()[m.slot_of(k)];
                total += mass * p.velocity.col(k);
                scale += mass * p.velocity.col(k).norm();
            }
            return std::pair(total, scale);
        };
        const auto [p0, scale] = momentum();
        const double e0 = m.kinetic_energy();
        m.steps(100);
        short_runs.push_back(m.by_id());
        std::int64_t contacts = 0;
        m.steps(2900, [&] { contacts += m.counters().contacts; });
        const auto [p1, unused] = momentum();
        // Round-off: each contact's +f and -f enter two velocities through dt/2 f/m, each
        // rounded at ~1e-16 of the velocity; over 3000 steps and ~1e2 contacts a step, a
        // random walk of ~1e-14 of sum m |v|.
        EXPECT_LT((p1 - p0).norm(), 1e-12 * scale) << threads << " threads";
        EXPECT_GT(contacts, 1000);
        EXPECT_LT(m.kinetic_energy(), 0.9 * e0);
        EXPECT_GT(m.counters().neighbor_builds, 10);  // the particles moved, and were wrapped
        const ParticlesById p = m.by_id();
        EXPECT_TRUE((p.position.array() >= 0).all() && (p.position.array() < length).all());
    }
    // Two threads sum the forces in another order: 100 steps apart by round-off only.
    EXPECT_LT((short_runs[0].position - short_runs[1].position).cwiseAbs().maxCoeff(),
              1e-12 * length);
}

// A period shorter than twice the pair cut-off would give a pair two nearest images.
TEST(PeriodicDem, PeriodBelowTwiceTheCutoffIsRefused) {
    // r = 0.5 mm, skin 0.1 mm: the cut-off is 1.1 mm, a period of more than 2.2 mm is needed.
    const PeriodicBox b = box_of(0.0, 2e-3, true, false, false);
    try {
        DemModel m(params(1e-6, b), particles({Vec3(1e-3, 0, 0)}), {});
        FAIL() << "accepted";
    } catch (const core::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("must exceed twice the pair cut-off"),
                  std::string::npos)
            << e.what();
    }
}

}  // namespace
}  // namespace granair::dem
