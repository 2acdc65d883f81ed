// Two-way gas-particle coupling through the real coordinator, dem-node and cfd-node (real
// processes, real sockets): a glass sphere settling in still air reaches the Schiller-Naumann
// (1933) terminal velocity, with every coupling order and fluid-force mode, read back from
// results.h5. The reference is the published correlation (tests/support/drag_reference.hpp),
// not the library's drag law.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/support/results_reader.hpp"
#include "tests/support/settling_case.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

struct SettlingCase {
    std::string order;        // coupling.order
    std::string fluid_force;  // dem.fluid_force
};

// Printed into the test's name (gtest would print the object's bytes, a different name each run).
void PrintTo(const SettlingCase& c, std::ostream* os) {
    *os << c.order << ", " << c.fluid_force;
}

class SettlingThroughNodes : public ::testing::TestWithParam<SettlingCase> {};

// The scene and its checks: tests/support/settling_case.hpp (liggghts-node runs the same).
TEST_P(SettlingThroughNodes, ReachesSchillerNaumannTerminalVelocity) {
    const SettlingCase c = GetParam();
    TempDir dir;
    const auto r = run_coordinator(
        dir, write_scene(dir, settling_scene(c.order, c.fluid_force), "settling.yaml"), {}, 240s);
    ASSERT_EQ(r.code, 0) << r.log;
    ASSERT_EQ(r.summary["nodes"].size(), 2u);
    expect_terminal_velocity(io::ResultsReader(dir / "out/results.h5"),
                             c.order + "/" + c.fluid_force);
}

INSTANTIATE_TEST_SUITE_P(OrdersAndForceModes, SettlingThroughNodes,
                         ::testing::Values(SettlingCase{"serial", "per_substep"},
                                           SettlingCase{"parallel", "per_substep"},
                                           SettlingCase{"serial", "fixed"}),
                         [](const auto& param_info) {
                             return param_info.param.order + "_" + param_info.param.fluid_force;
                         });

}  // namespace
}  // namespace granair::testing
