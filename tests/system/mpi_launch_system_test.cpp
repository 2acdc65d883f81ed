// A DEM node started under mpirun (nodes.dem.mpi_ranks > 1) with the real coordinator, mpirun
// and dem-node as processes: rank 0 is the node (a wrapper execs dem-node there; the other rank
// stands for LIGGGHTS's other ranks, which speak no protocol). Checked: the spawn secret
// reaches rank 0 through mpirun; rank 0's pid is the node's (its shared-memory segments are
// admitted under it, and removed under it when it is killed); an interrupt or a dead rank 0
// ends the whole process tree. And the scene's node programs: a missing one is bad input, a
// LIGGGHTS deck for a DEM node that does not take one is refused at the handshake.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>

#include "tests/support/results_reader.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const std::string kVacuum = "tests/system/scenes/free_fall_vacuum.yaml";

bool have_mpirun() {
    return std::system("command -v mpirun >/dev/null 2>&1") == 0;
}

// A node program for mpirun: each rank writes its pid to dir/rank<N>.pid; rank 0 becomes
// dem-node, the others `others` ("exit 0", or "exec sleep 300": a rank that stays until killed).
std::string ranked_dem_node(const TempDir& dir, const std::string& others) {
    const std::string script = dir / "ranked-dem-node";
    write_file(script, "#!/bin/sh\necho $$ > " + dir.path() +
                           "/rank$OMPI_COMM_WORLD_RANK.pid\n"
                           "[ \"$OMPI_COMM_WORLD_RANK\" = 0 ] && exec " +
                           bin("dem-node") + " \"$@\"\n" + others + "\n");
    fs::permissions(script, fs::perms::owner_all);
    return script;
}

pid_t pid_in(const std::string& file) {
    const std::string t = read_file(file);
    return t.empty() || t.back() != '\n' ? -1 : static_cast<pid_t>(std::stol(t));
}

// The pid the coordinator logged for the process it started ("started dem node: P (pid N)").
pid_t started_pid(const std::string& log) {
    const auto at = log.find("started dem node: ");
    const auto pid_at = at == std::string::npos ? at : log.find("(pid ", at);
    return pid_at == std::string::npos ? -1 : static_cast<pid_t>(std::stol(log.substr(pid_at + 5)));
}

// 20000 particles: their positions (480 KB) go through shared memory (arrays of 256 KiB or
// more), which must then be named after rank 0's pid, not mpirun's.
std::vector<std::string> mpi_sets(const std::string& program, const std::string& duration) {
    return set_args({"nodes.dem={program: " + program + ", mpi_ranks: 2}",
                     "nodes.shared_memory=true", "dem.particles.count=20000",
                     "dem.particles.region={min: [0, 0, 0.01], max: [0.02, 0.02, 0.03]}",
                     "scene.duration=" + duration, "output.particle_interval=100"});
}

TEST(MpiLaunch, RankZeroIsTheNodeAndItsSegmentsAreAdmittedUnderItsOwnPid) {
    if (!have_mpirun()) GTEST_SKIP() << "no mpirun on PATH (Debian: openmpi-bin)";
    TempDir dir;
    const auto r = run_coordinator(dir, source(kVacuum),
                                   mpi_sets(ranked_dem_node(dir, "exit 0"), "0.002"), 120s);
    ASSERT_EQ(r.code, 0) << r.log;
    const pid_t rank0 = pid_in(dir / "rank0.pid");
    ASSERT_GT(rank0, 0);
    ASSERT_GT(pid_in(dir / "rank1.pid"), 0);  // mpirun started both ranks
    EXPECT_THAT(r.log, HasSubstr("started dem node: "));
    EXPECT_NE(started_pid(r.log), rank0);  // the coordinator's child is mpirun
    ASSERT_EQ(r.summary["nodes"].size(), 1u);
    EXPECT_EQ(r.summary["nodes"][0]["pid"], rank0);
    // The physics went through: free fall from rest in vacuum, exact for velocity Verlet under
    // a constant force (tests/system/system_test.cpp): z(t) = z(0) - g t^2 / 2.
    const io::ResultsReader results(dir / "out/results.h5");
    ASSERT_GE(results.particle_frame_count(), 2u);
    const auto first = results.particle_frame(0);
    const auto last = results.particle_frame(results.particle_frame_count() - 1);
    ASSERT_EQ(last.id, first.id);
    const double dz = -9.81 * last.time * last.time / 2;
    for (std::size_t i = 0; i < last.id.size(); i += 997)
        // 1e-10 m: far above the round-off of a few hundred steps (~1e-15 m).
        ASSERT_NEAR(last.position[3 * i + 2], first.position[3 * i + 2] + dz, 1e-10);
    EXPECT_TRUE(segments_of(rank0).empty());
}

// A long run whose rank 1 never exits by itself, once both ranks run and rank 0's states go
// through its segments: the coordinator, and the pids of mpirun and of both ranks.
struct RunningRanks {
    Process coordinator;
    pid_t mpirun = -1, rank0 = -1, rank1 = -1;
};
RunningRanks start_ranks(const TempDir& dir) {
    RunningRanks r{start_coordinator(dir, source(kVacuum),
                                     mpi_sets(ranked_dem_node(dir, "exec sleep 300"), "5"))};
    EXPECT_TRUE(wait_until(
        [&] {
            r.rank0 = pid_in(dir / "rank0.pid");
            r.rank1 = pid_in(dir / "rank1.pid");
            return r.rank0 > 0 && r.rank1 > 0 && !segments_of(r.rank0).empty();
        },
        60s))
        << r.coordinator.log();
    r.mpirun = started_pid(r.coordinator.log());
    return r;
}

TEST(MpiLaunch, AnInterruptEndsEveryRankAndMpirun) {
    if (!have_mpirun()) GTEST_SKIP() << "no mpirun on PATH (Debian: openmpi-bin)";
    TempDir dir;
    RunningRanks run = start_ranks(dir);
    ASSERT_GT(run.mpirun, 0);
    ASSERT_GT(run.rank1, 0);
    run.coordinator.signal(SIGTERM);
    const auto r = finish_run(run.coordinator, dir, 30s);
    EXPECT_EQ(r.code, 4) << r.log;
    // The rank that speaks no protocol would have kept mpirun waiting: it is killed too.
    for (pid_t p : {run.mpirun, run.rank0, run.rank1})
        EXPECT_TRUE(wait_until([&] { return !process_exists(p); }, 10s)) << "pid " << p;
    EXPECT_TRUE(segments_of(run.rank0).empty());
}

TEST(MpiLaunch, ADeadRankZeroFailsTheRunAndItsSegmentsAreRemovedUnderItsPid) {
    if (!have_mpirun()) GTEST_SKIP() << "no mpirun on PATH (Debian: openmpi-bin)";
    TempDir dir;
    RunningRanks run = start_ranks(dir);
    ASSERT_GT(run.rank1, 0);
    ::kill(run.rank0, SIGKILL);  // it cannot remove its own segments
    const auto r = finish_run(run.coordinator, dir, 30s);
    EXPECT_EQ(r.code, 3) << r.log;
    for (pid_t p : {run.mpirun, run.rank1})
        EXPECT_TRUE(wait_until([&] { return !process_exists(p); }, 10s)) << "pid " << p;
    // (Another coordinator's stale-segment reclaim could remove them too; none leaves them.)
    EXPECT_TRUE(segments_of(run.rank0).empty()) << r.log;
}

TEST(NodePrograms, AMissingProgramIsBadInputNamingTheKeyAndThePath) {
    TempDir dir;
    const auto r = run_coordinator(dir, source(kVacuum),
                                   set_args({"nodes.dem.program=no-such-dem-node"}), 30s);
    EXPECT_EQ(r.code, 2) << r.log;
    EXPECT_THAT(r.log, HasSubstr("--set nodes.dem.program=no-such-dem-node: nodes.dem.program: "
                                 "no program '" +
                                 fs::path(bin("coordinator")).parent_path().string() +
                                 "/no-such-dem-node'"));
    EXPECT_THAT(r.log, ::testing::Not(HasSubstr("started dem node")));
}

TEST(NodePrograms, ALiggghtsDeckForADemNodeThatTakesNoneIsRefusedAtTheHandshake) {
    TempDir dir;
    write_file(dir / "in.deck", "# a deck dem-node cannot run\n");
    const auto r = run_coordinator(dir, source(kVacuum),
                                   set_args({"dem.liggghts.input=" + (dir / "in.deck")}), 60s);
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_THAT(r.log, HasSubstr("cannot take part in this scene"));
    EXPECT_THAT(r.log, HasSubstr("liggghts_input"));
}

}  // namespace
}  // namespace granair::testing
