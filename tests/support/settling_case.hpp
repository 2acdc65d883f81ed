#pragma once
// The settling sphere through the real coordinator and nodes: one scene and one check, shared by
// every DEM node that is validated on it (dem-node in tests/system/coupled_system_test.cpp,
// python-dem-node in tests/system/python_node_test.cpp, liggghts-node in
// tests/validation/liggghts_validation_test.cpp), at the same tolerances. The reference is the
// published Schiller-Naumann (1933) correlation (drag_reference.hpp), not the library's drag law.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <ostream>
#include <sstream>
#include <string>

#include "tests/support/drag_reference.hpp"
#include "tests/support/results_reader.hpp"

namespace granair::testing {

struct SettlingCase {
    std::string order;        // coupling.order
    std::string fluid_force;  // dem.fluid_force
};

// Printed into the test's name (gtest would print the object's bytes, a different name each run).
inline void PrintTo(const SettlingCase& c, std::ostream* os) {
    *os << c.order << ", " << c.fluid_force;
}

// Every coupling order and fluid-force mode a DEM node is validated in.
inline auto settling_cases() {
    return ::testing::Values(SettlingCase{"serial", "per_substep"},
                             SettlingCase{"parallel", "per_substep"},
                             SettlingCase{"serial", "fixed"});
}
inline std::string settling_case_name(const ::testing::TestParamInfo<SettlingCase>& info) {
    return info.param.order + "_" + info.param.fluid_force;
}

// d = 100 um glass (2500 kg/m^3) in air (1.2 kg/m^3, 1.8e-5 Pa s): v_t = 0.55 m/s, Re_t = 3.7,
// relaxation time tau = m / gamma ~ 57 ms. Run 0.4 s (7 tau: the transient has decayed to
// exp(-7) ~ 1e-3 of v_t). The gas: 1 cm cells (the particle fills 5e-7 of one, so eps^-2.65 and
// the gas the particle drags along shift v_t by < 1%: the Stokeslet of the particle's weight,
// F / (8 pi mu r) at r ~ 1 cm, is ~3 mm/s), 30 cells tall so the particle stays inside the
// grid (it falls ~0.2 m). No walls touched: the contact stiffness only fixes the time step
// check (t_c/20 = 1.8e-4 s >= dt).
// `nodes_extra`: lines of its nodes section ("  dem: {program: liggghts-node}\n"), "" for none.
inline std::string settling_scene(const SettlingCase& c, const std::string& nodes_extra = "") {
    std::ostringstream s;
    s << "scene: {name: settling, duration: 0.4}\n"
      << "dem:\n  dt: 1.0e-4\n  fluid_force: " << c.fluid_force << "\n"
      << "  contact:\n"
      << "    particle_particle: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}\n"
      << "    particle_wall: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}\n"
      << "  particles: {count: 1, radius: 5.0e-5, density: 2500,\n"
      << "              region: {min: [0.0145, 0.0145, 0.275], max: [0.0155, 0.0155, 0.285]}}\n"
      << "gas:\n  density: 1.2\n  viscosity: 1.8e-5\n  dt: 1.0e-3\n"
      << "  grid: {cells: [3, 3, 30], min: [0, 0, 0], max: [0.03, 0.03, 0.3]}\n"
      << "coupling: {interval: 10, order: " << c.order << "}\n"
      << "output:\n  particle_interval: 500\n";
    if (!nodes_extra.empty()) s << "nodes:\n" << nodes_extra;
    return s.str();
}

// The results.h5 of a settling_scene() run: the sphere's speed at 0.4 s is the Schiller-Naumann
// terminal velocity, approached from below without overshoot.
inline void expect_schiller_naumann_settling(const std::string& results_h5, const SettlingCase& c) {
    io::ResultsReader results(results_h5);
    ASSERT_GE(results.particle_frame_count(), 9u);  // every 0.05 s
    const auto last = results.particle_frame(results.particle_frame_count() - 1);
    ASSERT_DOUBLE_EQ(last.time, 0.4);
    const double v = -last.velocity[2];
    const double v_t = reference::terminal_velocity(1e-4, 2500, 1.2, 1.8e-5, 9.81);
    std::cout << c.order << "/" << c.fluid_force << ": v = " << v << " m/s, Schiller-Naumann v_t "
              << v_t << " m/s (" << v / v_t - 1 << ")\n";
    // 2%: the acceptance bound; the expected deviation is below 1% (see settling_scene()).
    EXPECT_NEAR(v / v_t, 1.0, 0.02);
    // Approach from below, without overshoot (the coupling interval, 1 ms, is tau/57): the
    // speed rises monotonically frame to frame and the horizontal motion stays at round-off.
    double previous = 0;
    for (std::size_t f = 1; f < results.particle_frame_count(); ++f) {
        const auto frame = results.particle_frame(f);
        const double speed = -frame.velocity[2];
        EXPECT_GT(speed, previous) << "frame " << f;
        EXPECT_LT(speed, v_t * 1.02) << "frame " << f;
        previous = speed;
        EXPECT_LT(std::hypot(frame.velocity[0], frame.velocity[1]), 1e-3 * v_t);
    }
}

}  // namespace granair::testing
