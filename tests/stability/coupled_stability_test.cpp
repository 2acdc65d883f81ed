// The coupling interval at the extremes, through the real coordinator,
// dem-node and cfd-node: the settling sphere of tests/support/settling_case.hpp (d = 100 um glass
// in air: Schiller-Naumann v_t = 0.55 m/s, Re_t = 3.7, relaxation time tau = m / gamma = 56 ms at
// v_t) with a coupling interval of the order of tau instead of tau/57, and gas.dt equal to the
// interval, so that the gas takes the substeps its own CFL and viscous limits ask for
// (cfd-node/physics/gas_solver.hpp, "Time step").
//
// Why those intervals are the largest stable ones:
//  - dem.fluid_force: fixed holds one force per particle over the interval, an explicit (Euler)
//    step of dv/dt = (v_t - v) / tau: the error goes as (1 - T/tau)^n, monotone for T < tau and
//    stable for T < 2 tau. T = 25 ms = 0.45 tau: the approach is monotone and the error after the
//    0.5 s (20 intervals) is 0.55^20 ~ 1e-5 of v_t.
//  - per_substep enters the drag in every DEM step exactly (dem_model.hpp), with the gas and beta
//    of the interval held; stable at any T. T = 56 ms = tau; 7 intervals (0.392 s) leave
//    exp(-7) ~ 1e-3 of the transient.
// Pass: the run ends (exit 0), no NaN, the particle in the domain (not lost), and the published
// reference: v within 2 % of the Schiller-Naumann terminal velocity (the settling cases'
// acceptance, settling_case.hpp), approached from below without overshoot.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <sstream>
#include <string>

#include "tests/support/drag_reference.hpp"
#include "tests/support/results_reader.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

std::string scene(const std::string& fluid_force, int interval, double duration) {
    const double t = interval * 1e-4;  // s, dem.dt = 1e-4 s
    std::ostringstream s;
    s << "scene: {name: settling_long_interval, duration: " << duration << "}\n"
      << "dem:\n  dt: 1.0e-4\n  fluid_force: " << fluid_force << "\n"
      << "  contact:\n"
      << "    particle_particle: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}\n"
      << "    particle_wall: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}\n"
      << "  particles: {count: 1, radius: 5.0e-5, density: 2500,\n"
      << "              region: {min: [0.0145, 0.0145, 0.275], max: [0.0155, 0.0155, 0.285]}}\n"
      << "gas:\n  density: 1.2\n  viscosity: 1.8e-5\n  dt: " << t << "\n"
      << "  grid: {cells: [3, 3, 30], min: [0, 0, 0], max: [0.03, 0.03, 0.3]}\n"
      << "coupling: {interval: " << interval << "}\n"
      << "output:\n  particle_interval: " << interval << "\n";
    return s.str();
}

void expect_terminal_velocity(const std::string& fluid_force, int interval, double duration) {
    TempDir dir;
    const auto r = run_coordinator(
        dir, write_scene(dir, scene(fluid_force, interval, duration), "settling.yaml"),
        set_args({"scene.on_lost_particles=fail"}), std::chrono::seconds(240));
    ASSERT_EQ(r.code, 0) << r.log;
    io::ResultsReader results(dir / "out/results.h5");
    ASSERT_GE(results.particle_frame_count(), 2u);
    const double v_t = reference::terminal_velocity(1e-4, 2500, 1.2, 1.8e-5, 9.81);
    double previous = 0;
    for (std::size_t f = 1; f < results.particle_frame_count(); ++f) {
        const auto frame = results.particle_frame(f);
        ASSERT_EQ(frame.velocity.size(), 3u);
        for (double c : frame.velocity)
            ASSERT_TRUE(std::isfinite(c)) << "frame " << f;
        ASSERT_GT(frame.position[2], 0) << "frame " << f;  // still in the gas domain
        const double speed = -frame.velocity[2];
        EXPECT_GT(speed, previous) << "frame " << f;    // monotone approach
        EXPECT_LT(speed, v_t * 1.02) << "frame " << f;  // no overshoot beyond the acceptance
        previous = speed;
    }
    const auto last = results.particle_frame(results.particle_frame_count() - 1);
    EXPECT_NEAR(last.time, duration, 1e-9);
    std::cout << fluid_force << ", interval " << interval * 1e-4 << " s: v = " << -last.velocity[2]
              << " m/s against Schiller-Naumann v_t = " << v_t << " m/s\n";
    // 2 %: the settling cases' acceptance bound (settling_case.hpp: the grid and the gas the
    // particle drags along shift v_t by < 1 %); the transient adds < 1e-3 (above).
    EXPECT_NEAR(-last.velocity[2] / v_t, 1.0, 0.02);
}

TEST(CoupledStability, FixedFluidForceAtHalfTheRelaxationTimeSettlesAtTerminalVelocity) {
    expect_terminal_velocity("fixed", 250, 0.5);
}

TEST(CoupledStability, PerSubstepDragAtOneRelaxationTimeSettlesAtTerminalVelocity) {
    expect_terminal_velocity("per_substep", 560, 0.392);
}

}  // namespace
}  // namespace granair::testing
