// Two-way gas-particle coupling through the real coordinator, dem-node and cfd-node (real
// processes, real sockets): a glass sphere settling in still air reaches the Schiller-Naumann
// (1933) terminal velocity, with every coupling order and fluid-force mode, read back from
// results.h5 (the scene and the check: tests/support/settling_case.hpp).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/support/settling_case.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

class SettlingThroughNodes : public ::testing::TestWithParam<SettlingCase> {};

TEST_P(SettlingThroughNodes, ReachesSchillerNaumannTerminalVelocity) {
    const SettlingCase c = GetParam();
    TempDir dir;
    const auto r =
        run_coordinator(dir, write_scene(dir, settling_scene(c), "settling.yaml"), {}, 240s);
    ASSERT_EQ(r.code, 0) << r.log;
    ASSERT_EQ(r.summary["nodes"].size(), 2u);
    expect_schiller_naumann_settling(dir / "out/results.h5", c);
}

INSTANTIATE_TEST_SUITE_P(OrdersAndForceModes, SettlingThroughNodes, settling_cases(),
                         settling_case_name);

}  // namespace
}  // namespace granair::testing
