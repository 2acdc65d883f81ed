// Only the models a scene asks for, through the real coordinator, dem-node and cfd-node (real
// processes, real sockets): coupling.feedback: one_way and coupling.forces.drag /
// .pressure_gradient: false, checked against the physics each leaves (a sphere settling in
// still air: the Schiller-Naumann (1933) terminal velocity, with and without buoyancy, or free
// fall less buoyancy), the gas at rest when the particles do not act back, summary.json's
// "models", and the bytes each node exchanged against the arrays the protocol says a coupling
// interval carries (exchange.proto, docs/protocol.md "Models a scene leaves out").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "tests/support/drag_reference.hpp"
#include "tests/support/results_reader.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

constexpr double kD = 1e-4, kRhoP = 2500, kRhoG = 1.2, kMu = 1.8e-5, kG = 9.81;

// The settling sphere of tests/support/settling_case.hpp (d = 100 um glass in air), in a grid
// twice as tall (0.6 m, 60 cells of 1 cm) so that it can fall for 0.8 s: the transient from rest
// decays as exp(-t / tau_e), tau_e = m / (dF/dv) at v_t = 47 ms for the Schiller-Naumann drag
// (the linearised drag's time constant), to exp(-17) ~ 4e-8 of v_t at 0.8 s. Frames every
// 0.05 s; field frames every 0.2 s.
std::string settling_scene(double duration) {
    return "scene: {name: settling, duration: " + std::to_string(duration) +
           "}\n"
           "dem:\n  dt: 1.0e-4\n"
           "  contact:\n"
           "    particle_particle: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}\n"
           "    particle_wall: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}\n"
           "  particles: {count: 1, radius: 5.0e-5, density: 2500,\n"
           "              region: {min: [0.0145, 0.0145, 0.575], max: [0.0155, 0.0155, "
           "0.585]}}\n"
           "gas:\n  density: 1.2\n  viscosity: 1.8e-5\n  dt: 1.0e-3\n"
           "  grid: {cells: [3, 3, 60], min: [0, 0, 0], max: [0.03, 0.03, 0.6]}\n"
           "coupling: {interval: 10, order: serial}\n"
           "output:\n  particle_interval: 500\n  field_interval: 2000\n";
}

// Schiller-Naumann terminal velocity for a weight of `weight_density` x V g (rho_p - rho_g with
// buoyancy, rho_p without), the drag's Re with the gas density: bisection as
// reference::terminal_velocity, which fixes the weight to (rho_p - rho_f) V g.
double terminal_velocity(double weight_density) {
    const double weight = weight_density * reference::kPi * kD * kD * kD / 6 * kG;
    double lo = 0, hi = weight / (3 * reference::kPi * kMu * kD);
    for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        (reference::schiller_naumann_force(mid, kD, kRhoG, kMu) < weight ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

struct Settled {
    SceneRun run;
    double v_end = 0;              // the sphere's settling speed at the end, m/s
    double max_gas_speed = 0;      // the largest |u| of any cell of any field frame, m/s
    double min_void_fraction = 1;  // over every cell of every field frame
};

Settled settle(const TempDir& dir, double duration, const std::vector<std::string>& sets) {
    Settled r;
    r.run = run_coordinator(dir, write_scene(dir, settling_scene(duration), "settling.yaml"),
                            set_args(sets), 240s);
    if (r.run.code != 0) return r;
    io::ResultsReader results(dir / "out/results.h5");
    const auto last = results.particle_frame(results.particle_frame_count() - 1);
    r.v_end = -last.velocity[2];
    for (std::size_t f = 0; f < results.field_frame_count(); ++f) {
        const auto frame = results.field_frame(f);
        for (std::size_t k = 0; k < frame.names.size(); ++k) {
            const auto& v = frame.data[k];
            if (frame.names[k] == "gas_velocity")
                for (double x : v)
                    r.max_gas_speed = std::max(r.max_gas_speed, std::abs(x));
            if (frame.names[k] == "void_fraction")
                r.min_void_fraction =
                    std::min(r.min_void_fraction, *std::min_element(v.begin(), v.end()));
        }
    }
    return r;
}

// One-way: the sphere reaches the Schiller-Naumann terminal velocity of an isolated sphere (the
// drag law at eps = 1: Wen-Yu is Schiller-Naumann times eps^-2.65) and the gas does not move;
// two-way, the same sphere drags the gas along (the Stokeslet of its weight) and fills part of a
// cell.
TEST(OneWayCoupling, SphereSettlesAtSchillerNaumannWhileTheGasStaysAtRest) {
    const double v_t = terminal_velocity(kRhoP - kRhoG);
    TempDir one_dir, two_dir;
    const Settled one = settle(one_dir, 0.8, {"coupling.feedback=one_way"});
    ASSERT_EQ(one.run.code, 0) << one.run.log;
    const Settled two = settle(two_dir, 0.8, {});
    ASSERT_EQ(two.run.code, 0) << two.run.log;
    std::cout << "one-way: v/v_t - 1 = " << one.v_end / v_t - 1 << ", max |u| " << one.max_gas_speed
              << " m/s; two-way: v/v_t - 1 = " << two.v_end / v_t - 1 << ", max |u| "
              << two.max_gas_speed << " m/s\n";
    // 1e-5: the transient left at 0.8 s is ~4e-8 (settling_scene()), the drag at eps = 1 - 2^-53
    // differs from eps = 1 by 1e-16; the bound is 40x below buoyancy's share of v_t (4e-4, the
    // pressure-gradient test below) and 4x below the two-way run's excess (4e-5, the gas the
    // sphere drags along), so a gas that felt the sphere would fail it.
    EXPECT_NEAR(one.v_end / v_t, 1.0, 1e-5);
    // The gas at rest: no momentum source, eps = 1, so the gas solver keeps the hydrostatic
    // state up to its solver tolerance (measured 7e-14 m/s); 1e-9 m/s is 1e-9 of v_t and 1e-4 of
    // the two-way run's disturbance below.
    EXPECT_LT(one.max_gas_speed, 1e-9);
    EXPECT_EQ(one.min_void_fraction, 1.0);  // nothing deposited: exactly 1, not 1 - V_p/V_c
    // Two-way: the Stokeslet F / (8 pi mu r) of the sphere's weight at r ~ 1 cm is ~3 mm/s, on
    // a 1 cm grid smeared to ~1e-4 m/s (measured 8e-5): above 1e-5 m/s, 1e4 times one-way's bound.
    EXPECT_GT(two.max_gas_speed, 1e-5);
    EXPECT_LT(two.min_void_fraction, 1.0);  // the sphere's volume, V_p / V_c ~ 5e-7 of a cell

    EXPECT_EQ(one.run.summary["models"], nlohmann::json({{"contact", "contact_hooke_history"},
                                                         {"dashpot", "half_step"},
                                                         {"gas", "on"},
                                                         {"feedback", "one_way"},
                                                         {"drag", "gidaspow"},
                                                         {"pressure_gradient", "on"},
                                                         {"fluid_force", "per_substep"},
                                                         {"void_fraction", "off"},
                                                         {"immersed_walls", "0"}}));
    EXPECT_EQ(two.run.summary["models"], nlohmann::json({{"contact", "contact_hooke_history"},
                                                         {"dashpot", "half_step"},
                                                         {"gas", "on"},
                                                         {"feedback", "two_way"},
                                                         {"drag", "gidaspow"},
                                                         {"pressure_gradient", "on"},
                                                         {"fluid_force", "per_substep"},
                                                         {"void_fraction", "kernel"},
                                                         {"continuity", "void_fraction"},
                                                         {"immersed_walls", "0"}}));
}

// Without the pressure-gradient force the sphere's weight is rho_p V g, not (rho_p - rho_g) V g:
// its terminal velocity is 4.05e-4 above the buoyant one.
TEST(PressureGradientOff, SphereSettlesWithoutBuoyancy) {
    const double v_no_buoyancy = terminal_velocity(kRhoP), v_t = terminal_velocity(kRhoP - kRhoG);
    ASSERT_GT(v_no_buoyancy / v_t - 1, 40 * 1e-5);  // the bound below tells the two apart
    TempDir dir;
    const Settled r =
        settle(dir, 0.8, {"coupling.feedback=one_way", "coupling.forces.pressure_gradient=false"});
    ASSERT_EQ(r.run.code, 0) << r.run.log;
    std::cout << "v / v_t(no buoyancy) - 1 = " << r.v_end / v_no_buoyancy - 1 << "\n";
    EXPECT_NEAR(r.v_end / v_no_buoyancy, 1.0, 1e-5);  // as the one-way test above
    EXPECT_EQ(r.run.summary["models"]["pressure_gradient"], "off");
    EXPECT_EQ(r.run.summary["models"]["drag"], "gidaspow");
}

// Without the drag the sphere falls freely but for buoyancy: v = a t, z0 - z = a t^2 / 2, a =
// g (1 - rho_g / rho_p), velocity Verlet being exact for a constant force. One-way, the gas is
// hydrostatic, grad p = rho_g g.
TEST(DragOff, SphereFallsFreelyLessItsBuoyancy) {
    TempDir dir;
    const Settled r = settle(dir, 0.3, {"coupling.feedback=one_way", "coupling.forces.drag=false"});
    ASSERT_EQ(r.run.code, 0) << r.run.log;
    io::ResultsReader results(dir / "out/results.h5");
    ASSERT_EQ(results.particle_frame_count(), 7u);  // 0, 0.05, ..., 0.3 s
    const double a = kG * (1 - kRhoG / kRhoP);
    const double z0 = results.particle_frame(0).position[2];
    for (std::size_t f = 1; f < results.particle_frame_count(); ++f) {
        const auto frame = results.particle_frame(f);
        const double t = frame.time;
        const double buoyancy_dv = (kG - a) * t;  // what buoyancy takes off the speed, m/s
        // 1e-6 of the buoyancy's share (measured 2e-10: the hydrostatic grad p of the gas solver
        // to its tolerance, and round-off over 3000 steps): any drag (0.5 m/s would halve the
        // speed) or a missing buoyancy (an error of 1 in these units) fails it.
        EXPECT_NEAR(-frame.velocity[2], a * t, 1e-6 * buoyancy_dv) << "t = " << t;
        EXPECT_NEAR(z0 - frame.position[2], 0.5 * a * t * t, 1e-6 * 0.5 * buoyancy_dv * t)
            << "t = " << t;
    }
    EXPECT_EQ(r.run.summary["models"]["drag"], "off");
    EXPECT_EQ(r.run.summary["models"]["pressure_gradient"], "on");
}

// Neither force: nothing would act on the particles; the scene is refused at load, naming the
// key, before any node starts.
TEST(ModelKeys, BothForcesOffIsRefusedNamingTheKey) {
    TempDir dir;
    const SceneRun r = run_coordinator(
        dir, write_scene(dir, settling_scene(0.01), "settling.yaml"),
        set_args({"coupling.forces.drag=false", "coupling.forces.pressure_gradient=false"}), 30s);
    EXPECT_EQ(r.code, 2) << r.log;
    EXPECT_NE(r.log.find("coupling.forces.drag: false with coupling.forces.pressure_gradient "
                         "also false"),
              std::string::npos)
        << r.log;
}

// ---- What goes over the wire -------------------------------------------------------------

// N particles, K coupling intervals, no frames, no shared memory (so every array byte crosses
// the sockets and is counted in the nodes' counters, summary.json's nodes[].bytes_*).
constexpr std::int64_t kN = 1000, kK = 10;

std::string exchange_scene() {
    return "scene: {name: exchange, duration: 0.01}\n"
           "dem:\n  dt: 1.0e-4\n"
           "  contact:\n"
           "    particle_particle: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}\n"
           "    particle_wall: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}\n"
           "  particles: {count: 1000, radius: 5.0e-5, density: 2500,\n"
           "              region: {min: [0.002, 0.002, 0.4], max: [0.028, 0.028, 0.55]}}\n"
           "gas:\n  density: 1.2\n  viscosity: 1.8e-5\n  dt: 1.0e-3\n"
           "  grid: {cells: [3, 3, 60], min: [0, 0, 0], max: [0.03, 0.03, 0.6]}\n"
           "coupling: {interval: 10, order: serial}\n"
           "nodes: {shared_memory: false}\n";
}

std::int64_t counter(const SceneRun& r, const std::string& role, const std::string& key) {
    for (const auto& n : r.summary["nodes"])
        if (n["role"] == role) return n[key].get<std::int64_t>();
    ADD_FAILURE() << "no " << role << " node in the summary";
    return 0;
}

// The bytes a node counted lie between the array bytes the protocol says it exchanges (8 bytes a
// value: docs/protocol.md, "Models a scene leaves out") and those plus half the smallest array
// it must not get (so one more array of any kind fails): the rest is the envelopes, the Setup,
// Advances and heartbeats, a few kB in all.
void expect_bytes(std::int64_t counted, std::int64_t arrays, std::int64_t half_of_smallest,
                  const std::string& what) {
    EXPECT_GE(counted, arrays) << what;
    EXPECT_LT(counted, arrays + half_of_smallest) << what;
}

struct WireCase {
    std::string name;
    std::vector<std::string> sets;
    std::int64_t force_values;  // values per particle of ParticleFluidForces besides "id"
};

// Printed into the test's name (gtest would print the object's bytes, a different name each run).
void PrintTo(const WireCase& c, std::ostream* os) {
    *os << c.name;
}

std::string wire_case_name(const ::testing::TestParamInfo<WireCase>& info) {
    return info.param.name;
}

class ExchangeWire : public ::testing::TestWithParam<WireCase> {};

// Per interval: the DEM sends id, position, velocity, radius (1 + 3 + 3 + 1 values a particle;
// no angular_velocity or force, no frame reads them), the CFD gets them forwarded, and sends back
// id and the fluid terms that run, which the DEM gets. K + 1 states (tick 0 and each interval's
// end), K fluid forces forwarded (the last interval's are never used), no GridFields (no field
// frame).
TEST_P(ExchangeWire, CarriesOnlyTheArraysThatAreUsed) {
    const WireCase c = GetParam();
    TempDir dir;
    const SceneRun r = run_coordinator(dir, write_scene(dir, exchange_scene(), "exchange.yaml"),
                                       set_args(c.sets), 120s);
    ASSERT_EQ(r.code, 0) << r.log;
    const std::int64_t state = 8 * 8 * kN, forces = 8 * (1 + c.force_values) * kN;
    // The smallest array either may not carry: a scalar per particle (8 N bytes), over K
    // intervals; a grid field frame would be 540 cells x 8 bytes per field.
    const std::int64_t half_array = 8 * kN * kK / 2;
    std::cout << "per interval: DEM sent " << counter(r, "dem", "bytes_sent") / (kK + 1)
              << " B, CFD received " << counter(r, "cfd", "bytes_received") / (kK + 1)
              << " B, CFD sent " << counter(r, "cfd", "bytes_sent") / (kK + 1)
              << " B, DEM received " << counter(r, "dem", "bytes_received") / kK << " B\n";
    expect_bytes(counter(r, "dem", "bytes_sent"), (kK + 1) * state, half_array, "DEM sent");
    expect_bytes(counter(r, "cfd", "bytes_received"), (kK + 1) * state, half_array, "CFD received");
    expect_bytes(counter(r, "cfd", "bytes_sent"), (kK + 1) * forces, half_array, "CFD sent");
    expect_bytes(counter(r, "dem", "bytes_received"), kK * forces, half_array, "DEM received");
}

// Fluid terms: drag_coefficient (1) + gas_velocity (3) + pressure_gradient (3); less the drag's
// 4 or the pressure gradient's 3 when switched off.
INSTANTIATE_TEST_SUITE_P(Models, ExchangeWire,
                         ::testing::Values(WireCase{"two_way", {}, 7},
                                           WireCase{"one_way", {"coupling.feedback=one_way"}, 7},
                                           WireCase{"drag_off", {"coupling.forces.drag=false"}, 3},
                                           WireCase{"pressure_gradient_off",
                                                    {"coupling.forces.pressure_gradient=false"},
                                                    4}),
                         wire_case_name);

}  // namespace
}  // namespace granair::testing
