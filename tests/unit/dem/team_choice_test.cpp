// The DEM's choice of team (dem-node/physics/team_choice.hpp) on simulated machines: each step
// takes the wall time a pace function gives for the team and the moment, and each change of team
// costs a rebuild. The reference is the run that always takes the faster team at no cost; the
// bounds follow from the choice's own rules (its probe budget and its windows), named at each.
#include "dem-node/physics/team_choice.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <utility>
#include <vector>

namespace granair::dem::detail {
namespace {

using Pace = std::function<double(int team, double time)>;  // seconds per step

struct SimulatedRun {
    double seconds = 0;  // the run's wall time, rebuilds of switches included
    double ideal = 0;    // always on the faster team, no switch
    double seconds_on_slower = 0;
    int team_at_end = 0;
    std::vector<std::pair<double, int>> changes;  // (time, new team)
};

constexpr double kRebuild = 3e-3;  // s: a rebuild of 20,000 particles, about 10 steps' time

SimulatedRun simulate(TeamChoice& choice, int most, const Pace& pace, double duration) {
    SimulatedRun r;
    while (r.seconds < duration) {
        const int team = choice.team();
        const double step = pace(team, r.seconds);
        const double best = std::min(pace(1, r.seconds), pace(most, r.seconds));
        if (step > best) r.seconds_on_slower += step;
        r.seconds += step;
        r.ideal += best;
        if (choice.record(1, step)) {
            choice.switched(kRebuild);
            r.seconds += kRebuild;
            r.changes.emplace_back(r.seconds, choice.team());
        }
    }
    r.team_at_end = choice.team();
    return r;
}

// What the run may lose at its start: a first window on the wrong team and a probe, at the
// slower team's pace, and two rebuilds.
double startup_bound(double slow_pace) {
    return (TeamChoice::kWindowSeconds + TeamChoice::kProbeSeconds) +
           (TeamChoice::kWindowSteps + TeamChoice::kProbeSteps) * slow_pace + 2 * kRebuild;
}

TEST(TeamChoice, FixedAlwaysRunsEveryThread) {
    TeamChoice choice(2, false);
    for (int k = 0; k < 10000; ++k) {
        EXPECT_FALSE(choice.record(1, k % 7 == 0 ? 1.0 : 1e-4));
        ASSERT_EQ(choice.team(), 2);
    }
    EXPECT_EQ(choice.stats().probes, 0);
    TeamChoice one(1, true);  // one thread: nothing to choose
    EXPECT_FALSE(one.record(100, 10.0));
    EXPECT_EQ(one.team(), 1);
}

// An idle machine: two threads at 1.9x the speed of one (bench/dem_pour.md). The choice moves to
// two threads and stays; probes of one thread cost at most kBudget of the run.
TEST(TeamChoice, IdleMachineKeepsBothThreadsAndProbesWithinItsBudget) {
    const double one = 5e-4, two = one / 1.9;
    TeamChoice choice(2, true);
    const SimulatedRun r = simulate(
        choice, 2, [&](int team, double) { return team == 1 ? one : two; }, 300.0);
    EXPECT_EQ(r.team_at_end, 2);
    ASSERT_FALSE(r.changes.empty());
    EXPECT_LT(r.changes.front().first, 0.2);  // the first probe, after kFirstWait (0.1 s)
    // Lost probes cost at most kBudget of the time since, the start its bound.
    EXPECT_LE(r.seconds, r.ideal * (1 + TeamChoice::kBudget) + startup_bound(one) +
                             2 * kRebuild * static_cast<double>(choice.stats().probes));
    EXPECT_GT(choice.stats().probes, 10);  // it does keep measuring
}

// Another process on the other core: a step on two threads waits a time slice (~24x one
// thread's pace, the 20k pour at load 5). The choice stays on one thread; its probes of two
// end after a step and cost at most kBudget.
TEST(TeamChoice, SharedCoreKeepsOneThreadAndProbesWithinItsBudget) {
    const double one = 5e-4, two = 24 * one;
    TeamChoice choice(2, true);
    const SimulatedRun r = simulate(
        choice, 2, [&](int team, double) { return team == 1 ? one : two; }, 300.0);
    EXPECT_EQ(r.team_at_end, 1);
    EXPECT_LE(r.seconds, r.ideal * (1 + TeamChoice::kBudget) + startup_bound(two) +
                             2 * kRebuild * static_cast<double>(choice.stats().probes));
    EXPECT_EQ(choice.stats().switches, 0);  // it starts on one thread and never leaves it
}

// Load that comes and goes: idle, then shared from 100 s to 200 s, then idle. The choice follows
// within a window when two threads slow down (its home window falls behind one thread's last
// pace), and within the wait between probes when they recover: that wait is a lost probe's cost
// over kBudget, here a step of 24x and two rebuilds, (23 x 5e-4 + 6e-3) / 0.01 = 1.75 s.
TEST(TeamChoice, FollowsLoadThatComesAndGoes) {
    const double one = 5e-4;
    const auto shared = [](double t) { return t >= 100 && t < 200; };
    TeamChoice choice(2, true);
    const SimulatedRun r = simulate(
        choice, 2,
        [&](int team, double t) { return team == 1 ? one : (shared(t) ? 24 * one : one / 1.9); },
        300.0);
    EXPECT_EQ(r.team_at_end, 2);
    const auto team_at = [&](double t) {
        int team = 1;
        for (const auto& [when, to] : r.changes)
            if (when <= t) team = to;
        return team;
    };
    EXPECT_EQ(team_at(99.9), 2);
    EXPECT_EQ(team_at(100.0 + TeamChoice::kWindowSeconds + 0.05), 1);
    EXPECT_EQ(team_at(199.9), 1);
    EXPECT_EQ(team_at(200.0 + 1.75 + TeamChoice::kWindowSeconds + TeamChoice::kProbeSeconds), 2);
    // Time on the slower team: the two reactions above and the probes (at most kBudget).
    EXPECT_LT(r.seconds_on_slower, 1.75 + 0.2 + (1 + 2 * TeamChoice::kBudget) * 0.01 * 300.0);
}

// Timing noise of +-3 % (a shared machine at rest) around teams whose pace differs by less than
// the margin: the choice does not flap between them.
TEST(TeamChoice, NoiseBelowTheMarginDoesNotMakeItFlap) {
    const double one = 5e-4, two = 0.98 * one;
    std::uint32_t state = 12345;
    const auto noise = [&] {
        state = state * 1664525u + 1013904223u;
        return 1.0 + 0.03 * (2.0 * (state >> 8) / double(1 << 24) - 1.0);
    };
    TeamChoice choice(2, true);
    simulate(
        choice, 2, [&](int team, double) { return (team == 1 ? one : two) * noise(); }, 100.0);
    // Averaged over a window (>= 100 steps) the noise is ~0.3 %, far inside the 5 % margin.
    EXPECT_EQ(choice.stats().switches, 0);
}

}  // namespace
}  // namespace granair::dem::detail
