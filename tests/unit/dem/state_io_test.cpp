// DemModel::save_state / restore_state: a model restored into a fresh one built from the same
// setup runs on bit for bit as the model that saved it (the reference: the model that never
// stopped), on one thread (several steps per sweep) and on two (ranges by work), with a moving
// wall and with fluid drag held over the interval; a damaged or foreign state is refused.
#include <gtest/gtest.h>

#include <string>

#include "common/core/check.hpp"
#include "common/geometry/csg.hpp"
#include "common/geometry/motion.hpp"
#include "common/geometry/primitives.hpp"
#include "dem-node/physics/dem_model.hpp"

namespace granair::dem {
namespace {

constexpr double kRadius = 0.5e-3;

DemParameters params(int threads) {
    DemParameters p;
    p.dt = 2e-6;
    p.density = 2500;
    p.contacts = {ContactParams(1e3, 0.5, 0.5), ContactParams(1e3, 0.5, 0.5)};
    p.threads = threads;
    p.balance_by_speed = false;    // by work: reproducible bit for bit on two threads
    p.gravity = Vec3(0, 0, -200);  // the pour piles up within the test's few thousand steps
    return p;
}

FilledParticles pour() {
    FillSpec s;
    s.min = Vec3(0, 0, 0);
    s.max = Vec3(0.012, 0.012, 0.008);
    s.count = 400;
    s.sizes = {SizeDistribution::Kind::uniform, 0, 0.8 * kRadius, kRadius};  // polydisperse
    s.seed = 5;
    return fill(s);
}

// A box the particles fall into, its floor rising slowly (a wall moved by its motion).
std::vector<Wall> walls() {
    return {
        {"box",
         geometry::complement(geometry::box(Vec3(0.006, 0.006, 0.02), Vec3(0.006, 0.006, 0.02))),
         geometry::Motion::constant_velocity(Vec3(0, 0, 0.002))}};
}

void expect_same(const DemModel& a, const DemModel& b) {
    EXPECT_EQ(a.id(), b.id());  // the same slot order
    // Exact equality, as bit for bit is the claim.
    EXPECT_TRUE(a.position() == b.position());
    EXPECT_TRUE(a.velocity() == b.velocity());
    EXPECT_TRUE(a.angular_velocity() == b.angular_velocity());
    EXPECT_TRUE(a.force() == b.force());
    EXPECT_EQ(a.time(), b.time());
    EXPECT_EQ(a.counters().steps, b.counters().steps);
    EXPECT_EQ(a.counters().neighbor_builds, b.counters().neighbor_builds);
    EXPECT_EQ(a.counters().contacts, b.counters().contacts);
}

// The reference runs 3000 + 3000 steps; the other saves after 3000 and a fresh model restores
// it and runs the rest. Enough steps that the pour rebuilds its lists several times on either
// side of the save and the particles touch (contact histories live at the save).
void check_restart(int threads, bool drag) {
    DemParameters p = params(threads);
    DemModel reference(p, pour(), walls());
    if (drag) {
        FluidDrag d;
        d.beta = Eigen::VectorXd::Constant(reference.size(), 1e-5);
        d.gas_velocity = Eigen::Matrix3Xd::Zero(3, reference.size());
        d.gas_velocity.row(2).setConstant(0.05);
        d.pressure_gradient = Eigen::Matrix3Xd::Zero(3, reference.size());
        reference.set_fluid_drag(d);
    }
    reference.steps(3000);
    const std::string state = reference.save_state();
    ASSERT_GT(reference.counters().contacts, 0);
    const std::int64_t builds_at_save = reference.counters().neighbor_builds;
    reference.steps(3000);
    EXPECT_GT(reference.counters().neighbor_builds, builds_at_save);

    DemModel restored(p, pour(), walls());
    restored.restore_state(state);
    restored.steps(3000);
    expect_same(reference, restored);
}

TEST(DemState, RestoredModelRunsOnBitForBitOnOneThread) {
    check_restart(1, false);
}
TEST(DemState, RestoredModelRunsOnBitForBitOnTwoThreadsByWork) {
    check_restart(2, false);
}
TEST(DemState, RestoredModelKeepsTheFluidDragOfTheInterval) {
    check_restart(1, true);
}

TEST(DemState, ADamagedOrForeignStateIsRefused) {
    DemModel m(params(1), pour(), walls());
    m.steps(100);
    const std::string state = m.save_state();
    const auto refused = [&](const std::string& bytes, const std::string& says) {
        DemModel fresh(params(1), pour(), walls());
        try {
            fresh.restore_state(bytes);
            ADD_FAILURE() << "accepted a state that should say: " << says;
        } catch (const core::InputError& e) {
            EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
        }
    };
    refused(state.substr(0, state.size() / 2), "truncated");
    refused(state + "x", "left over");
    std::string foreign = state;
    foreign[8] = 'X';  // the first byte of the format name, after its length
    refused(foreign, "the DEM state is of format 'Xranair-dem-state-1'");
    FillSpec fewer;
    fewer.min = Vec3(0, 0, 0);
    fewer.max = Vec3(0.012, 0.012, 0.008);
    fewer.count = 399;
    fewer.sizes = {SizeDistribution::Kind::mono, kRadius, 0, 0};
    DemModel other(params(1), fill(fewer), walls());
    try {
        other.restore_state(state);
        ADD_FAILURE() << "restored 400 particles into 399";
    } catch (const core::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("holds 400 particles, this setup 399"),
                  std::string::npos)
            << e.what();
    }
}

}  // namespace
}  // namespace granair::dem
