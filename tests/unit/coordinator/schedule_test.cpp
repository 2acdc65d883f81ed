// The coupling schedule (coordinator/schedule.hpp) against sequences written out by hand for
// small schedules of each order, and against its invariants over many: the end tick reached
// exactly, substeps = interval (DEM) and cfd_steps (CFD), one interval of lag in parallel
// order, outputs at the multiples of their intervals, vacuum order never naming a CFD node.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "coordinator/fault.hpp"
#include "coordinator/schedule.hpp"

namespace granair::coordinator {
namespace {

using Order = ScheduleSpec::Order;
constexpr auto DEM = v1::ROLE_DEM;
constexpr auto CFD = v1::ROLE_CFD;

std::vector<Interval> collect(const ScheduleSpec& spec) {
    std::vector<Interval> out;
    CouplingSchedule s(spec);
    while (!s.finished()) {
        out.push_back(s.next());
        if (out.size() > 100000) break;  // a schedule that never ends fails below
    }
    return out;
}

// A request, written as the protocol tests' traces read: node, input, Advance, replies (and
// whether the state may leave out what only a particle frame records: Advance.kinematics_only).
Request dem(Forward f, std::int64_t f_tick, std::int64_t target, std::int64_t substeps, bool state,
            bool kinematics_only) {
    return {DEM, f, f_tick, target, substeps, state, false, false, kinematics_only};
}
Request cfd(std::int64_t state_tick, std::int64_t target, std::int64_t substeps, bool fields) {
    return {CFD, Forward::particle_state, state_tick, target, substeps, false, fields, true};
}
Outputs outputs(bool particles, bool probes, bool fields, bool keep, bool fields_first = false) {
    return {particles, probes, fields, keep, fields_first};
}

void expect_interval(const Interval& got, std::int64_t from, std::int64_t to,
                     const std::vector<Batch>& batches, const Outputs& out) {
    SCOPED_TRACE("interval " + std::to_string(from) + " -> " + std::to_string(to));
    EXPECT_EQ(got.from, from);
    EXPECT_EQ(got.to, to);
    EXPECT_EQ(got.batches, batches);
    EXPECT_EQ(got.outputs, out);
}

ScheduleSpec gas_spec(Order order) {
    ScheduleSpec s;
    s.order = order;
    s.interval = 10;
    s.cfd_steps = 2;
    s.end_tick = 30;
    s.particle_interval = 20;
    s.field_interval = 20;
    return s;
}

TEST(CouplingSchedule, SerialSequenceWrittenOutByHand) {
    const auto iv = collect(gas_spec(Order::serial));
    ASSERT_EQ(iv.size(), 4u);
    const auto N = Forward::nothing, FF = Forward::fluid_forces;
    // Tick 0: the DEM's initial state, then the gas maps it; both frames due at 0.
    expect_interval(iv[0], 0, 0, {{dem(N, -1, 0, 0, true, false)}, {cfd(0, 0, 0, true)}},
                    outputs(true, false, true, true, true));
    // The DEM with the forces of the interval's start; the gas with the DEM's newest state.
    expect_interval(iv[1], 0, 10, {{dem(FF, 0, 10, 10, true, true)}, {cfd(10, 10, 2, false)}},
                    outputs(false, false, false, false));
    expect_interval(iv[2], 10, 20, {{dem(FF, 10, 20, 10, true, false)}, {cfd(20, 20, 2, true)}},
                    outputs(true, false, true, true));
    // 30 is no multiple of 20, but the end: both frames, and the state kept for the summary.
    expect_interval(iv[3], 20, 30, {{dem(FF, 20, 30, 10, true, false)}, {cfd(30, 30, 2, true)}},
                    outputs(true, false, true, true));
}

TEST(CouplingSchedule, ParallelSequenceWrittenOutByHand) {
    const auto iv = collect(gas_spec(Order::parallel));
    ASSERT_EQ(iv.size(), 4u);
    const auto N = Forward::nothing, FF = Forward::fluid_forces;
    expect_interval(iv[0], 0, 0, {{dem(N, -1, 0, 0, true, false)}, {cfd(0, 0, 0, true)}},
                    outputs(true, false, true, true, true));
    // One batch: both at once, the gas with the state of the interval's start.
    expect_interval(iv[1], 0, 10, {{dem(FF, 0, 10, 10, true, true), cfd(0, 10, 2, false)}},
                    outputs(false, false, false, false));
    expect_interval(iv[2], 10, 20, {{dem(FF, 10, 20, 10, true, false), cfd(10, 20, 2, true)}},
                    outputs(true, false, true, true));
    expect_interval(iv[3], 20, 30, {{dem(FF, 20, 30, 10, true, false), cfd(20, 30, 2, true)}},
                    outputs(true, false, true, true));
}

TEST(CouplingSchedule, VacuumSequenceWrittenOutByHand) {
    // n = 2, end 2000: at most max(2, 2000 / 200) = 10 ticks per request, stopping at every
    // particle-frame tick (multiples of 14) and probe tick (multiples of 6).
    ScheduleSpec s;
    s.order = Order::vacuum;
    s.interval = 2;
    s.end_tick = 2000;
    s.particle_interval = 14;
    s.probe_interval = 6;
    s.has_probes = true;
    const auto iv = collect(s);
    ASSERT_GE(iv.size(), 8u);
    const auto N = Forward::nothing;
    expect_interval(iv[0], 0, 0, {{dem(N, -1, 0, 0, true, false)}},
                    outputs(true, true, false, true));
    expect_interval(iv[1], 0, 6, {{dem(N, -1, 6, 6, true, true)}},
                    outputs(false, true, false, true));
    expect_interval(iv[2], 6, 12, {{dem(N, -1, 12, 6, true, true)}},
                    outputs(false, true, false, true));
    expect_interval(iv[3], 12, 14, {{dem(N, -1, 14, 2, true, false)}},
                    outputs(true, false, false, true));
    expect_interval(iv[4], 14, 18, {{dem(N, -1, 18, 4, true, true)}},
                    outputs(false, true, false, true));
    expect_interval(iv[5], 18, 24, {{dem(N, -1, 24, 6, true, true)}},
                    outputs(false, true, false, true));
    expect_interval(iv[6], 24, 28, {{dem(N, -1, 28, 4, true, false)}},
                    outputs(true, false, false, true));
    expect_interval(iv[7], 28, 30, {{dem(N, -1, 30, 2, true, true)}},
                    outputs(false, true, false, true));
}

TEST(CouplingSchedule, VacuumWithoutOutputsGoesInChunksOfAtMostOneTwoHundredthOfTheRun) {
    ScheduleSpec s;
    s.order = Order::vacuum;
    s.interval = 5;
    s.end_tick = 4000;      // chunk: max(5, 20) = 20
    s.probe_interval = 15;  // but no probes: the interval alone does not stop the DEM
    const auto iv = collect(s);
    ASSERT_EQ(iv.size(), 1u + 4000 / 20);
    for (std::size_t i = 1; i < iv.size(); ++i) {
        EXPECT_EQ(iv[i].to - iv[i].from, 20) << i;
        // The state only at the end, for the summary.
        EXPECT_EQ(iv[i].batches[0][0].send_particle_state, iv[i].to == 4000) << i;
    }
}

// Every order, every interval the protocol tests use (1, 7, 50) and more, with outputs.
std::vector<ScheduleSpec> many_specs() {
    std::vector<ScheduleSpec> out;
    for (Order order : {Order::serial, Order::parallel, Order::vacuum})
        for (std::int64_t n : {1, 7, 50})
            for (std::int64_t intervals : {1, 3, 40, 401}) {
                ScheduleSpec s;
                s.order = order;
                s.interval = n;
                s.cfd_steps = n == 50 ? 5 : n;
                s.end_tick = n * intervals;
                s.particle_interval = 2 * n;
                s.field_interval = 3 * n;
                s.probe_interval = 5 * n;
                s.has_probes = intervals != 3;
                s.has_gas_probes = intervals == 40;
                out.push_back(s);
            }
    return out;
}

std::string name(const ScheduleSpec& s) {
    const char* o = s.order == Order::serial     ? "serial"
                    : s.order == Order::parallel ? "parallel"
                                                 : "vacuum";
    return std::string(o) + " n=" + std::to_string(s.interval) +
           " end=" + std::to_string(s.end_tick);
}

TEST(CouplingSchedule, IntervalsAreContiguousAndEndExactlyAtTheEndTick) {
    for (const auto& spec : many_specs()) {
        SCOPED_TRACE(name(spec));
        const auto iv = collect(spec);
        ASSERT_FALSE(iv.empty());
        EXPECT_EQ(iv.front().from, 0);
        EXPECT_EQ(iv.front().to, 0);
        for (std::size_t i = 1; i < iv.size(); ++i) {
            EXPECT_EQ(iv[i].from, iv[i - 1].to);
            EXPECT_GT(iv[i].to, iv[i].from);
            EXPECT_LE(iv[i].to, spec.end_tick);
            for (const Batch& b : iv[i].batches)
                for (const Request& r : b)
                    EXPECT_EQ(r.target_tick, iv[i].to);
        }
        EXPECT_EQ(iv.back().to, spec.end_tick);
    }
}

TEST(CouplingSchedule, DemTakesOneSubstepPerTickAndCfdItsStepsPerInterval) {
    for (const auto& spec : many_specs()) {
        SCOPED_TRACE(name(spec));
        const auto iv = collect(spec);
        for (std::size_t i = 1; i < iv.size(); ++i)
            for (const Batch& b : iv[i].batches)
                for (const Request& r : b) {
                    if (r.node == DEM) {
                        EXPECT_EQ(r.substeps, iv[i].to - iv[i].from);
                    }
                    if (r.node == CFD) {
                        EXPECT_EQ(r.substeps, spec.cfd_steps);
                    }
                    if (spec.order != Order::vacuum) {
                        EXPECT_EQ(iv[i].to - iv[i].from, spec.interval);
                    }
                }
        // Tick 0 takes no step.
        for (const Batch& b : iv[0].batches)
            for (const Request& r : b)
                EXPECT_EQ(r.substeps, 0);
    }
}

TEST(CouplingSchedule, TheGasGetsTheNewestStateInSerialAndLagsOneIntervalInParallel) {
    for (const auto& spec : many_specs()) {
        if (spec.order == Order::vacuum) continue;
        SCOPED_TRACE(name(spec));
        const auto iv = collect(spec);
        for (std::size_t i = 1; i < iv.size(); ++i) {
            const bool serial = spec.order == Order::serial;
            ASSERT_EQ(iv[i].batches.size(), serial ? 2u : 1u);
            const Request& d = iv[i].batches[0][0];
            const Request& c = serial ? iv[i].batches[1][0] : iv[i].batches[0][1];
            ASSERT_EQ(d.node, DEM);
            ASSERT_EQ(c.node, CFD);
            // The DEM always gets the forces the gas computed at the interval's start.
            EXPECT_EQ(d.forward, Forward::fluid_forces);
            EXPECT_EQ(d.forward_tick, iv[i].from);
            EXPECT_TRUE(d.send_particle_state);
            EXPECT_EQ(c.forward, Forward::particle_state);
            EXPECT_EQ(c.forward_tick, serial ? iv[i].to : iv[i].from);
            EXPECT_TRUE(c.send_fluid_forces);
        }
    }
}

TEST(CouplingSchedule, OutputsFallOnTheMultiplesOfTheirIntervalsAndAtTheEnd) {
    for (const auto& spec : many_specs()) {
        SCOPED_TRACE(name(spec));
        const bool gas = spec.order != Order::vacuum;
        std::set<std::int64_t> particle_ticks, probe_ticks, field_ticks, interval_ends;
        for (const Interval& iv : collect(spec)) {
            const std::int64_t t = iv.to;
            interval_ends.insert(t);
            if (iv.outputs.particle_frame) particle_ticks.insert(t);
            if (iv.outputs.probe_sample) probe_ticks.insert(t);
            if (iv.outputs.field_frame) field_ticks.insert(t);
            // The state is kept (and asked for) whenever particles or probes are written, and
            // at the end; the gas is asked for its fields whenever a field frame is due or a
            // probe of the gas is.
            if (iv.outputs.particle_frame || iv.outputs.probe_sample || t == spec.end_tick) {
                EXPECT_TRUE(iv.outputs.keep_state) << t;
            }
            const Request& d = iv.batches[0][0];
            if (iv.outputs.keep_state) {
                EXPECT_TRUE(d.send_particle_state) << t;
            }
            if (gas) {
                const Request& c = iv.batches.back().back();
                EXPECT_EQ(c.send_fields, iv.outputs.field_frame ||
                                             (iv.outputs.probe_sample && spec.has_gas_probes))
                    << t;
            }
        }
        // Every tick that is due, and no other: multiples of each interval up to the end, and
        // the end for frames.
        std::set<std::int64_t> want_particles, want_probes, want_fields;
        for (std::int64_t t = 0; t <= spec.end_tick; ++t) {
            if (t % spec.particle_interval == 0 || t == spec.end_tick) want_particles.insert(t);
            if (spec.has_probes && t % spec.probe_interval == 0) want_probes.insert(t);
            if (gas && (t % spec.field_interval == 0 || t == spec.end_tick)) want_fields.insert(t);
        }
        EXPECT_EQ(particle_ticks, want_particles);
        EXPECT_EQ(probe_ticks, want_probes);
        EXPECT_EQ(field_ticks, want_fields);
        // None of them is skipped over: each is an interval's end.
        for (const auto* ticks : {&want_particles, &want_probes, &want_fields})
            for (std::int64_t t : *ticks)
                EXPECT_TRUE(interval_ends.count(t)) << t;
    }
}

TEST(CouplingSchedule, VacuumOrderNeverNamesACfdNodeNorForwardsAnything) {
    for (const auto& spec : many_specs()) {
        if (spec.order != Order::vacuum) continue;
        SCOPED_TRACE(name(spec));
        for (const Interval& iv : collect(spec)) {
            ASSERT_EQ(iv.batches.size(), 1u);
            ASSERT_EQ(iv.batches[0].size(), 1u);
            const Request& r = iv.batches[0][0];
            EXPECT_EQ(r.node, DEM);
            EXPECT_EQ(r.forward, Forward::nothing);
            EXPECT_FALSE(r.send_fields);
            EXPECT_FALSE(r.send_fluid_forces);
            EXPECT_FALSE(iv.outputs.field_frame);
        }
    }
}

TEST(CouplingSchedule, FieldsAreWrittenFirstOnlyAtTickZeroWithGas) {
    for (const auto& spec : many_specs()) {
        SCOPED_TRACE(name(spec));
        const auto iv = collect(spec);
        EXPECT_EQ(iv[0].outputs.fields_first, spec.order != Order::vacuum);
        for (std::size_t i = 1; i < iv.size(); ++i)
            EXPECT_FALSE(iv[i].outputs.fields_first);
    }
}

TEST(CouplingSchedule, NothingAfterTheEnd) {
    CouplingSchedule s(gas_spec(Order::serial));
    while (!s.finished())
        s.next();
    EXPECT_THROW(s.next(), InternalError);
}

TEST(CouplingSchedule, AProbeIntervalThatIsNoMultipleOfTheCouplingIntervalIsRefused) {
    ScheduleSpec s = gas_spec(Order::serial);
    s.probe_interval = 15;
    try {
        CouplingSchedule schedule(s);
        FAIL() << "no error";
    } catch (const RunError& e) {
        EXPECT_STREQ(e.what(),
                     "output.probe_interval 15 is not a multiple of coupling.interval 10");
    }
}

TEST(ScheduleSpec, OfASceneTakesItsClockOutputsAndOrder) {
    config::Scene scene;
    scene.coupling.interval = 7;
    scene.coupling.order = config::CouplingOrder::parallel;
    scene.cfd_steps_per_interval = 3;
    scene.end_tick = 700;
    scene.output.particle_interval = 14;
    scene.output.field_interval = 21;
    scene.output.probe_interval = 35;
    EXPECT_EQ(ScheduleSpec::of(scene).order, Order::vacuum);  // no gas
    scene.gas = config::GasScene{};
    ScheduleSpec s = ScheduleSpec::of(scene);
    EXPECT_EQ(s.order, Order::parallel);
    EXPECT_EQ(s.interval, 7);
    EXPECT_EQ(s.cfd_steps, 3);
    EXPECT_EQ(s.end_tick, 700);
    EXPECT_EQ(s.particle_interval, 14);
    EXPECT_EQ(s.field_interval, 21);
    EXPECT_EQ(s.probe_interval, 35);
    EXPECT_FALSE(s.has_probes);
    EXPECT_FALSE(s.has_gas_probes);
    scene.coupling.order = config::CouplingOrder::serial;
    scene.output.probes.push_back({"count", config::ProbeKind::count_in_box, {}, 0});
    s = ScheduleSpec::of(scene);
    EXPECT_EQ(s.order, Order::serial);
    EXPECT_TRUE(s.has_probes);
    EXPECT_FALSE(s.has_gas_probes);
    scene.output.probes.push_back({"p", config::ProbeKind::gas_pressure_in_box, {}, 0});
    EXPECT_TRUE(ScheduleSpec::of(scene).has_gas_probes);
}

}  // namespace
}  // namespace granair::coordinator

namespace granair::coordinator {
namespace {

// Checkpoints: due at each multiple of checkpoint_interval strictly inside the run; in vacuum an
// advance ends at each (the ticks 300 and 600 would otherwise fall inside the 1000-tick chunks);
// and a schedule resumed at a checkpoint's tick yields exactly the intervals the uninterrupted
// one yields after it (the restart's schedule is the same schedule).
TEST(CouplingSchedule, CheckpointsEndVacuumAdvancesAndAResumedScheduleGoesOnAsBefore) {
    ScheduleSpec s;
    s.order = Order::vacuum;
    s.interval = 10;
    s.end_tick = 200000;  // chunks of end_tick / 200 = 1000 ticks
    s.checkpoint_interval = 300;
    const std::vector<Interval> all = collect(s);
    std::set<std::int64_t> ends;
    for (const Interval& iv : all)
        ends.insert(iv.to);
    for (std::int64_t t : {300, 600, 900, 1200})
        EXPECT_TRUE(ends.count(t)) << t;
    CouplingSchedule probe(s);
    EXPECT_FALSE(probe.checkpoint_due(0));
    EXPECT_TRUE(probe.checkpoint_due(600));
    EXPECT_FALSE(probe.checkpoint_due(610));
    EXPECT_FALSE(probe.checkpoint_due(200000 - 200000 % 300 + 300));  // past the end
    for (const ScheduleSpec& spec : {s, [] {
                                         ScheduleSpec g = gas_spec(Order::parallel);
                                         g.checkpoint_interval = 10;
                                         return g;
                                     }()}) {
        const std::vector<Interval> whole = collect(spec);
        const std::size_t k = whole.size() / 2;
        CouplingSchedule resumed(spec);
        resumed.resume_at(whole[k].to);
        for (std::size_t i = k + 1; i < whole.size(); ++i) {
            ASSERT_FALSE(resumed.finished());
            const Interval iv = resumed.next();
            expect_interval(iv, whole[i].from, whole[i].to, whole[i].batches, whole[i].outputs);
        }
        EXPECT_TRUE(resumed.finished());
    }
}

}  // namespace
}  // namespace granair::coordinator
