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
// And the void fraction from the packing limit (0.36) to 1 in a moving coupled scene: a bed
// blown apart (below).
#include <gtest/gtest.h>

#include <algorithm>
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

// ---- The void fraction from the packing limit to 1, in a moving coupled scene ---------------
// 2048 glass spheres (d = 0.5 mm) on an FCC lattice of constant a = 1.46 d (8 x 8 x 8 unit
// cells of 4 spheres), no two touching (FCC touches at a = sqrt(2) d), the
// outer lattice planes 1.02 r from the walls and the floor: a column w = 7.5 a + 2.04 r wide, in
// which the solid fraction is 256 (pi/6) d^3 / (w^2 a) = 0.64 per unit cell of height, eps =
// 0.36 (the random close packing's). The gas enters at 1 m/s (~5 U_mf of that packing; below
// the spheres' 3.8 m/s terminal velocity in air), lifts the bed and blows it apart over 40 mm of
// 1 mm cells (kernel); a lid with gas: false at 39.5 mm keeps every sphere in the gas domain.
// k = 10 N/m, dt = 1e-5 s = t_c/28.
constexpr double kFccD = 5e-4, kFccA = 1.46 * kFccD, kFccOffset = 1.02 * kFccD / 2;
constexpr double kFccWidth = 7.5 * kFccA + 2 * kFccOffset;
constexpr double kFccInlet = 1.0;  // m/s

std::string fcc_csv() {
    const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    std::ostringstream s;
    s.precision(17);
    s << "x,y,z\n";
    for (int k = 0; k < 8; ++k)
        for (int j = 0; j < 8; ++j)
            for (int i = 0; i < 8; ++i)
                for (const auto& b : basis)
                    s << (i + b[0]) * kFccA + kFccOffset << "," << (j + b[1]) * kFccA + kFccOffset
                      << "," << (k + b[2]) * kFccA + kFccOffset << "\n";
    return s.str();
}

TEST(CoupledStability, ABedAtThePackingLimitBlownApartKeepsItsVoidFractionBetweenItAndOne) {
    TempDir dir;
    write_file(dir / "fcc.csv", fcc_csv());
    const double w = kFccWidth;
    std::ostringstream s;
    s.precision(17);
    s << "scene: {name: bed_blown_apart, duration: 0.1, on_lost_particles: fail}\n"
      << "dem:\n  dt: 1.0e-5\n  contact:\n"
      << "    particle_particle: {stiffness: 10, restitution: 0.5, friction: 0.3}\n"
      << "    particle_wall: {stiffness: 10, restitution: 0.5, friction: 0.3}\n"
      << "  particles: {count: 2048, radius: 2.5e-4, density: 2500, positions_file: fcc.csv,\n"
      << "              region: {min: [0, 0, 0], max: [" << w << ", " << w << ", " << w << "]}}\n"
      << "walls:\n"
      << "  - {name: floor, shape: plane, point: [0, 0, 0], normal: [0, 0, 1], gas: false}\n"
      << "  - {name: lid, shape: plane, point: [0, 0, 0.0395], normal: [0, 0, -1], gas: false}\n"
      << "  - {name: x0, shape: plane, point: [0, 0, 0], normal: [1, 0, 0], gas: false}\n"
      << "  - {name: x1, shape: plane, point: [" << w
      << ", 0, 0], normal: [-1, 0, 0], gas: false}\n"
      << "  - {name: y0, shape: plane, point: [0, 0, 0], normal: [0, 1, 0], gas: false}\n"
      << "  - {name: y1, shape: plane, point: [0, " << w
      << ", 0], normal: [0, -1, 0], gas: false}\n"
      << "gas:\n  density: 1.2\n  viscosity: 1.8e-5\n  dt: 1.0e-4\n"
      << "  grid: {cells: [1, 1, 40], min: [0, 0, 0], max: [" << w << ", " << w << ", 0.04]}\n"
      << "  boundaries:\n"
      << "    x_min: {type: periodic}\n    x_max: {type: periodic}\n"
      << "    y_min: {type: periodic}\n    y_max: {type: periodic}\n"
      << "    z_min: {type: inlet, speed: " << kFccInlet
      << "}\n    z_max: {type: outlet, pressure: 0}\n"
      << "coupling: {interval: 10}\n"
      << "output: {field_interval: 500, particle_interval: 500}\n";
    const auto r =
        run_coordinator(dir, write_scene(dir, s.str(), "bed.yaml"), {}, std::chrono::seconds(240));
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_EQ(r.summary["lost_particles"]["most"], 0);
    io::ResultsReader results(dir / "out/results.h5");
    ASSERT_EQ(results.field_frame_count(), 21u);  // ticks 0, 500, ..., 10000
    const auto eps_of = [](const io::FieldFrame& f) {
        for (std::size_t i = 0; i < f.names.size(); ++i)
            if (f.names[i] == "void_fraction") return f.data[i];
        ADD_FAILURE() << "no void_fraction";
        return std::vector<double>{};
    };
    const std::vector<double> eps0 = eps_of(results.field_frame(0));
    ASSERT_EQ(eps0.size(), 40u);
    // The packed cells at tick 0 (the bed's 5.98 mm: cells 1-4, away from its ends, where the
    // kernel spreads a sphere over a diameter): the lattice's 0.36, within 0.03 for the kernel's
    // averaging of a lattice whose layers (a / 2 = 0.37 mm) do not divide a cell.
    for (int c = 1; c <= 4; ++c)
        EXPECT_NEAR(eps0[static_cast<std::size_t>(c)], 0.36, 0.03) << "cell " << c;
    EXPECT_DOUBLE_EQ(eps0[20], 1.0);  // the empty column above
    double most_packed_later = 0, fastest = 0;
    for (std::size_t f = 0; f < results.field_frame_count(); ++f) {
        const io::FieldFrame frame = results.field_frame(f);
        for (const auto& field : frame.data)
            for (double v : field)
                ASSERT_TRUE(std::isfinite(v)) << "field frame " << f;
        const std::vector<double> eps = eps_of(frame);
        for (double e : eps) {
            // At most 1; at least the densest packing of equal spheres, 1 - 0.7405 (Kepler):
            // the lattice may close its 3 % gaps (eps 0.295 touching) but not pass through
            // itself. Measured: 0.314 at the least. (At 2 m/s the bed, pinned at the lid by
            // the drag, compresses on its soft k = 10 N/m contacts to eps 0.16: the stiffness
            // must grow with the load, docs/scene.md's stiffness knob.)
            EXPECT_GE(e, 1 - 0.7405) << "field frame " << f;
            EXPECT_LE(e, 1.0) << "field frame " << f;
        }
        if (frame.time >= 0.05) most_packed_later = std::max(most_packed_later, eps[2]);
    }
    for (std::size_t f = 0; f < results.particle_frame_count(); ++f) {
        const auto frame = results.particle_frame(f);
        ASSERT_EQ(frame.velocity.size(), 3u * 2048u) << "frame " << f;
        for (std::size_t q = 0; q < 2048; ++q) {
            const double v = std::sqrt(frame.velocity[3 * q] * frame.velocity[3 * q] +
                                       frame.velocity[3 * q + 1] * frame.velocity[3 * q + 1] +
                                       frame.velocity[3 * q + 2] * frame.velocity[3 * q + 2]);
            ASSERT_TRUE(std::isfinite(v)) << "frame " << f;
            fastest = std::max(fastest, v);
        }
    }
    std::cout << "cell 2's void fraction 0.36 at tick 0, at most " << most_packed_later
              << " after 0.05 s; fastest sphere " << fastest << " m/s\n";
    // Blown apart: by 0.05 s the cell that held the packing is dilute (eps > 0.9).
    EXPECT_GT(most_packed_later, 0.9);
    // Energy bounded: no sphere outruns the gas at its fastest, u / eps = 1 / 0.36 = 2.8 m/s,
    // by more than 1.5x (a sphere relaxes towards the gas and rebounds at e = 0.5). Measured:
    // 0.67 m/s.
    EXPECT_LT(fastest, 1.5 * kFccInlet / 0.36);
}

}  // namespace
}  // namespace granair::testing
