// python-dem-node (python-node/, docs/python-node.md) through the real coordinator, as the scene's
// DEM (--dem-node bin/python-dem-node; real processes, real sockets, results.h5 read back):
//  - coupled with cfd-node, the settling sphere of tests/support/settling_case.hpp reaches the
//    Schiller-Naumann terminal velocity, in every coupling order and fluid-force mode, to the
//    tolerance dem-node is held to (tests/system/coupled_system_test.cpp);
//  - in vacuum, a free particle follows x0 + g t^2 / 2 (velocity Verlet is exact for a constant
//    force: the only error is round-off), and particles on a plane wall come to rest at the
//    contact's equilibrium overlap m g / k (eq. 4 at rest), during the settle phase;
//  - what the guide (docs/writing-a-node.md) asks of a node's failures: a wall shape it lacks is
//    refused with an Error naming the wall (exit 3 of the run), no coordinator is exit 4, a bad
//    command line exit 2.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "tests/support/results_reader.hpp"
#include "tests/support/settling_case.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

std::vector<std::string> python_dem() {
    return {"--dem-node", bin("python-dem-node")};
}

class PythonNodeSettling : public ::testing::TestWithParam<SettlingCase> {};

TEST_P(PythonNodeSettling, ReachesSchillerNaumannTerminalVelocity) {
    const SettlingCase c = GetParam();
    TempDir dir;
    const auto r = run_coordinator(dir, write_scene(dir, settling_scene(c), "settling.yaml"),
                                   python_dem(), 240s);
    ASSERT_EQ(r.code, 0) << r.log;
    ASSERT_EQ(r.summary["nodes"].size(), 2u);
    expect_schiller_naumann_settling(dir / "out/results.h5", c);
}

INSTANTIATE_TEST_SUITE_P(OrdersAndForceModes, PythonNodeSettling, settling_cases(),
                         settling_case_name);

constexpr double kG = 9.81;

// A scene in vacuum under gravity g = 9.81 m/s^2 down, spheres of 2500 kg/m^3 with the contact
// k = 10 N/m, e = 0.5, mu = 0.3 (both pairings). `particles`: the keys of dem.particles other
// than the density; `rest`: further sections (walls, output).
std::string vacuum_scene(const std::string& name, const std::string& duration,
                         const std::string& dt, const std::string& particles,
                         const std::string& rest) {
    return "scene: {name: " + name + ", duration: " + duration + "}\n" + "dem:\n  dt: " + dt +
           "\n  gravity: [0, 0, -9.81]\n" +
           "  contact:\n"
           "    particle_particle: {stiffness: 10, restitution: 0.5, friction: 0.3}\n"
           "    particle_wall: {stiffness: 10, restitution: 0.5, friction: 0.3}\n"
           "  particles: {density: 2500, " +
           particles + "}\n" + rest;
}
// One 1 mm sphere in a 3 mm cube of the lattice, 0.5 m up.
constexpr const char* kOneSphere =
    "count: 1, radius: 1.0e-3, region: {min: [0, 0, 0.5], max: [0.003, 0.003, 0.503]}";

// One 1 mm sphere, no walls, no gas, 0.1 s (1000 steps of 1e-4 s), a frame every 100 steps.
TEST(PythonNodeVacuum, FreeParticleFallsAsHalfGTSquared) {
    TempDir dir;
    const std::string scene = vacuum_scene("free_fall", "0.1", "1.0e-4", kOneSphere,
                                           "output: {particle_interval: 100}\n");
    const auto r = run_coordinator(dir, write_scene(dir, scene), python_dem(), 120s);
    ASSERT_EQ(r.code, 0) << r.log;
    io::ResultsReader results(dir / "out/results.h5");
    ASSERT_EQ(results.particle_frame_count(), 11u);
    const auto first = results.particle_frame(0);
    ASSERT_EQ(first.time, 0.0);
    const double m = 2500 * 4.0 / 3.0 * std::numbers::pi * 1e-9;
    for (std::size_t f = 0; f < results.particle_frame_count(); ++f) {
        const auto p = results.particle_frame(f);
        const double t = p.time;
        // Velocity Verlet under a constant force reproduces x0 + v0 t + g t^2 / 2 exactly; what is
        // left is the round-off of 1000 additions of dt v (~1e-16 x 0.5 m each: < 1e-13 m) and of
        // dt g (< 1e-13 m/s). 1e-11 is two orders above that and far below one step's g dt^2 / 2
        // (5e-8 m), so a scheme of first order (Euler: an error of g t dt / 2 = 5e-5 m) fails.
        EXPECT_NEAR(p.position[0], first.position[0], 1e-11) << "t = " << t;
        EXPECT_NEAR(p.position[1], first.position[1], 1e-11) << "t = " << t;
        EXPECT_NEAR(p.position[2], first.position[2] - 0.5 * kG * t * t, 1e-11) << "t = " << t;
        EXPECT_NEAR(p.velocity[2], -kG * t, 1e-11) << "t = " << t;
        EXPECT_EQ(p.velocity[0], 0.0);
        EXPECT_EQ(p.angular_velocity[2], 0.0);
        // The ParticleState's force: gravity alone, m g (relative round-off).
        ASSERT_EQ(p.force.size(), 3u);
        EXPECT_NEAR(p.force[2], -m * kG, 1e-12 * m * kG);
    }
}

// Four spheres of radii drawn in [1, 1.5] mm (four different masses), one lattice row just above
// a plane wall z = 0, settled for 0.3 s before tick 0, then 0.01 s of run. At rest the wall's
// normal force k delta equals the weight: delta = m g / k (eq. 4; the dashpot is idle at v = 0).
// k = 10 N/m gives delta ~ 1e-5..3.5e-5 m (1-2 % of r).
TEST(PythonNodeVacuum, ParticlesOnAPlaneWallRestAtTheEquilibriumOverlap) {
    TempDir dir;
    const double k = 10;
    const std::string scene = vacuum_scene(
        "resting", "0.01", "5.0e-5",
        "count: 4, radius: 1.0e-3, radius_max: 1.5e-3, seed: 7, settle_time: 0.3, "
        "region: {min: [0, 0, 1.0e-4], max: [0.0126, 0.00315, 0.00325]}",
        "walls:\n  - {name: floor, shape: plane, point: [0, 0, 0], normal: [0, 0, 1]}\n"
        "output: {particle_interval: 100}\n");
    const auto r = run_coordinator(dir, write_scene(dir, scene), python_dem(), 120s);
    ASSERT_EQ(r.code, 0) << r.log;
    io::ResultsReader results(dir / "out/results.h5");
    ASSERT_GE(results.particle_frame_count(), 2u);
    for (std::size_t f : {std::size_t{0}, results.particle_frame_count() - 1}) {
        const auto p = results.particle_frame(f);
        ASSERT_EQ(p.radius.size(), 4u);
        for (std::size_t i = 0; i < 4; ++i) {
            const double radius = p.radius[i];
            EXPECT_GE(radius, 1.0e-3);
            EXPECT_LE(radius, 1.5e-3);
            const double m = 2500 * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
            const double overlap = radius - p.position[3 * i + 2];
            // The settle left the bounce's oscillation damped by exp(-zeta w0 t) <= exp(-29)
            // (e = 0.5: zeta = 0.215; w0 = sqrt(k/m) >= 530 /s; t >= 0.25 s after landing): of an
            // amplitude v_impact / w0 ~ 2e-4 m, ~1e-16 m is left; 1e-9 relative is round-off
            // margin on delta = r - z (~1e-5 m out of z ~ 1e-3 m: ~1e-14 relative).
            EXPECT_NEAR(overlap / (m * kG / k), 1.0, 1e-9) << "frame " << f << " particle " << i;
            EXPECT_LT(std::abs(p.velocity[3 * i + 2]), 1e-9) << "frame " << f;
            // Contact and gravity cancel: the force sent is the weight's imbalance, ~0.
            EXPECT_LT(std::abs(p.force[3 * i + 2]), 1e-9 * m * kG) << "frame " << f;
        }
    }
}

TEST(PythonNodeErrors, ABoxWallIsRefusedWithAnErrorNamingIt) {
    TempDir dir;
    const std::string scene = vacuum_scene(
        "boxed", "0.001", "1.0e-4", kOneSphere,
        "walls:\n  - {name: crate, shape: box, centre: [0, 0, 0], half_extents: [1, 1, 0.1]}\n");
    const auto r = run_coordinator(dir, write_scene(dir, scene), python_dem(), 60s);
    // The node fails in its Setup: the run is a node failure (exit 3), and the coordinator's log
    // carries the node's Error with the wall's name and shape.
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_NE(r.log.find("wall 'crate' is a box: python-dem-node has plane walls only"),
              std::string::npos)
        << r.log;
}

// python-dem-node runs the half-step dashpot only: a scene asking for the implicit one is refused
// at the handshake (exit 3), naming the model it lacks and the key, never run with the other.
TEST(PythonNodeErrors, AnImplicitDashpotIsRefusedAtTheHandshakeNamingTheModelAndTheKey) {
    TempDir dir;
    const std::string scene = vacuum_scene("implicit", "0.001", "1.0e-4", kOneSphere, "");
    std::vector<std::string> args = set_args({"dem.contact.dashpot=implicit"});
    for (const std::string& a : python_dem())
        args.push_back(a);
    const auto r = run_coordinator(dir, write_scene(dir, scene), args, 60s);
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_NE(r.log.find("cannot take part in this scene: it does not implement the model "
                         "'dashpot_implicit' (dem.contact.dashpot: implicit; "
                         "dem.contact.dashpot: half_step runs on every DEM node)"),
              std::string::npos)
        << r.log;
}

// A coarse-grained scene (dem.coarse_grain > 1) needs a DEM node of protocol 1.7 with the model
// coarse_grain; python-dem-node is neither (it speaks 1.5): refused at the handshake (exit 3),
// naming its version and the key.
TEST(PythonNodeErrors, ACoarseGrainedSceneIsRefusedAtTheHandshake) {
    TempDir dir;
    const std::string scene = vacuum_scene(
        "coarse", "0.001", "1.0e-4",
        "count: 8, radius: 1.0e-3, region: {min: [0, 0, 0.5], max: [0.01, 0.01, 0.51]}", "");
    std::vector<std::string> args = python_dem();
    for (const std::string& a : set_args({"dem.coarse_grain=2"}))
        args.push_back(a);
    const auto r = run_coordinator(dir, write_scene(dir, scene), args, 60s);
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_NE(r.log.find("refused node 'dem'"), std::string::npos) << r.log;
    EXPECT_NE(r.log.find("dem.coarse_grain needs a DEM node of 1.7 or later"), std::string::npos)
        << r.log;
}

// A scene with periodic particle boundaries (dem.periodic) needs a DEM node of protocol 1.8 with
// the model periodic_particles; python-dem-node is neither (it speaks 1.5): refused at the
// handshake (exit 3), naming its version and the key.
TEST(PythonNodeErrors, APeriodicSceneIsRefusedAtTheHandshake) {
    TempDir dir;
    const std::string scene = vacuum_scene("periodic", "0.001", "1.0e-4", kOneSphere, "");
    std::vector<std::string> args = python_dem();
    for (const std::string& a : set_args({"dem.periodic.x=[0, 0.01]"}))
        args.push_back(a);
    const auto r = run_coordinator(dir, write_scene(dir, scene), args, 60s);
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_NE(r.log.find("refused node 'dem'"), std::string::npos) << r.log;
    EXPECT_NE(r.log.find("dem.periodic needs a DEM node of 1.8 or later"), std::string::npos)
        << r.log;
}

// A scene that switches a fluid force term off (coupling.forces.drag: false) needs a DEM node of
// protocol 1.9 with the model fluid_force_terms, which reads the gas node's fluid forces without
// that term's arrays; python-dem-node speaks 1.5: refused at the handshake (exit 3), naming the
// key. (coupling.feedback: one_way asks nothing of the DEM node: see
// OneWaySettlingWithCfdNode.)
TEST(PythonNodeErrors, ASceneWithoutTheDragIsRefusedAtTheHandshake) {
    TempDir dir;
    std::vector<std::string> args = python_dem();
    for (const std::string& a : set_args({"coupling.forces.drag=false", "scene.duration=0.01"}))
        args.push_back(a);
    const auto r = run_coordinator(
        dir, write_scene(dir, settling_scene({"serial", "per_substep"}), "settling.yaml"), args,
        60s);
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_NE(r.log.find("refused node 'dem'"), std::string::npos) << r.log;
    EXPECT_NE(r.log.find("coupling.forces (a term switched off) needs a DEM node of 1.9 or later"),
              std::string::npos)
        << r.log;
}

// One-way coupling is the gas node's alone: python-dem-node takes part unchanged, and its sphere
// settles at the Schiller-Naumann velocity (the two-way check's tolerances, which one-way, with
// no gas dragged along, meets more closely).
TEST(OneWaySettlingWithCfdNode, PythonDemNodeReachesSchillerNaumannTerminalVelocity) {
    const SettlingCase c{"serial", "per_substep"};
    TempDir dir;
    std::vector<std::string> args = python_dem();
    for (const std::string& a : set_args({"coupling.feedback=one_way"}))
        args.push_back(a);
    const auto r =
        run_coordinator(dir, write_scene(dir, settling_scene(c), "settling.yaml"), args, 240s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_EQ(r.summary["models"]["feedback"], "one_way");
    expect_schiller_naumann_settling(dir / "out/results.h5", c);
}

TEST(PythonNodeErrors, NoCoordinatorWithinWaitIsExitFourAndABadCommandLineExitTwo) {
    TempDir dir;
    Process lonely(
        {bin("python-dem-node"), "--connect", "ipc://" + (dir / "nobody.sock"), "--wait", "1"},
        dir / "lonely.log");
    // --wait 1: Welcome is waited for 1 s; the rest is the interpreter's start (< 1 s here,
    // several under a loaded machine).
    EXPECT_EQ(lonely.wait(30s), 4) << lonely.log();
    EXPECT_NE(lonely.log().find("no answer from a coordinator"), std::string::npos) << lonely.log();
    Process bad({bin("python-dem-node"), "--wait", "1"}, dir / "bad.log");  // no --connect
    EXPECT_EQ(bad.wait(30s), 2) << bad.log();
}

}  // namespace
}  // namespace granair::testing
