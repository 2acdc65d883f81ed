// liggghts-node coupled with cfd-node through the real coordinator (real processes, real
// sockets): the settling sphere of tests/support/settling_case.hpp, the scene and tolerances
// dem-node's run of it uses (tests/system/coupled_system_test.cpp), with nodes.dem.program:
// liggghts-node, on one MPI rank and on two (rank 0 speaks the protocol). Built only when
// liggghts-node is (libliggghts-dev and OpenMPI found).
#include <gtest/gtest.h>

#include "tests/support/settling_case.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

class LiggghtsSettling : public ::testing::TestWithParam<int> {};

TEST_P(LiggghtsSettling, ReachesSchillerNaumannTerminalVelocity) {
    const int ranks = GetParam();
    TempDir dir;
    const std::string nodes =
        "  dem: {program: liggghts-node, mpi_ranks: " + std::to_string(ranks) +
        "}\n  handshake_timeout: 60\n";
    const SettlingCase c{"serial", "per_substep"};
    const auto r =
        run_coordinator(dir, write_scene(dir, settling_scene(c, nodes), "settling.yaml"), {}, 240s);
    ASSERT_EQ(r.code, 0) << r.log;
    ASSERT_EQ(r.summary["nodes"].size(), 2u);
    expect_schiller_naumann_settling(dir / "out/results.h5", c);
}

std::string ranks_name(const ::testing::TestParamInfo<int>& param) {
    return std::to_string(param.param) + "_ranks";
}

INSTANTIATE_TEST_SUITE_P(Ranks, LiggghtsSettling, ::testing::Values(1, 2), ranks_name);

}  // namespace
}  // namespace granair::testing
