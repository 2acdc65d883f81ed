// System tests of output that is never destroyed and of bounded, validated input, with the real
// coordinator and nodes (or fault_node) as processes: a second coordinator on a locked --out,
// write errors (a file-size limit, a full tmpfs), what a coordinator killed with -9 leaves,
// bad --out / --trace paths, scenes too large for the memory, bad arrays from a node, and
// particles lost through a wall. Outputs are read back from the real files.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "tests/support/results_reader.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const std::string kVacuum = "tests/system/scenes/free_fall_vacuum.yaml";

// The coordinator's command line on `scene` with its outputs in `out`.
std::vector<std::string> coordinator_argv(const std::string& scene, const std::string& out,
                                          const std::vector<std::string>& args) {
    std::vector<std::string> argv = {bin("coordinator"), scene,  "--out", out,
                                     "--progress",       "never"};
    argv.insert(argv.end(), args.begin(), args.end());
    return argv;
}

// A dem-node wrapper that first touches `marker`: whether any node was started.
std::string marking_dem_node(const TempDir& dir, const std::string& marker) {
    const std::string script = dir / "marking-dem-node";
    write_file(script, "#!/bin/sh\ntouch " + marker + "\nexec " + bin("dem-node") + " \"$@\"\n");
    fs::permissions(script, fs::perms::owner_all);
    return script;
}

// Frames of free fall from rest in vacuum: velocity Verlet is exact for a constant force, so
// z(t) = z(0) - g t^2 / 2 at every frame (tests/system/system_test.cpp derives it). Checks
// that each frame read back is whole and is the frame a full run writes.
void expect_free_fall_frames(const io::ResultsReader& results, std::size_t particles) {
    ASSERT_GE(results.particle_frame_count(), 1u);
    const auto first = results.particle_frame(0);
    ASSERT_EQ(first.tick, 0);
    ASSERT_EQ(first.id.size(), particles);
    for (std::size_t f = 1; f < results.particle_frame_count(); ++f) {
        const auto frame = results.particle_frame(f);
        ASSERT_EQ(frame.id, first.id) << "frame " << f;
        const double dz = -9.81 * frame.time * frame.time / 2;
        for (std::size_t i = 0; i < frame.id.size(); ++i)
            // 1e-10 m: far above the round-off of a few thousand steps (~1e-14 m).
            ASSERT_NEAR(frame.position[3 * i + 2], first.position[3 * i + 2] + dz, 1e-10)
                << "particle " << frame.id[i] << " at tick " << frame.tick;
    }
}

// ---- 3. Output is never destroyed ----------------------------------------------------------

TEST(OutputLock, ASecondCoordinatorOnTheSameOutExitsTwoNamingTheHolderAndTheFirstEndsIntact) {
    TempDir dir;
    // 0.04 s of 1e-5 s ticks, 5000 particles: about 2 s, a frame every 200 ticks.
    Process first(coordinator_argv(source(kVacuum), dir / "out", set_args({"scene.duration=0.04"})),
                  dir / "first.log");
    ASSERT_TRUE(wait_until([&] { return first.log().find("joined") != std::string::npos; }, 20s))
        << first.log();
    const std::string marker = dir / "second-started-a-node";
    Process second(coordinator_argv(source(kVacuum), dir / "out",
                                    {"--dem-node", marking_dem_node(dir, marker)}),
                   dir / "second.log");
    ASSERT_EQ(second.wait(20s), 2) << second.log();
    EXPECT_THAT(second.log(), HasSubstr("in use by another coordinator (coordinator pid " +
                                        std::to_string(first.pid()) + " on host "));
    EXPECT_FALSE(fs::exists(marker)) << "the second coordinator started a node";

    ASSERT_EQ(first.wait(120s), 0) << first.log();
    const auto summary = nlohmann::json::parse(read_file(dir / "out/summary.json"));
    EXPECT_EQ(summary["status"], "done");
    io::ResultsReader results(dir / "out/results.h5");
    EXPECT_EQ(results.particle_frame_count(), 4000u / 200 + 1);  // ticks 0, 200, ..., 4000
    expect_free_fall_frames(results, 5000);
}

TEST(OutputPaths, BadOutOrTracePathsExitTwoBeforeAnyNodeStarts) {
    TempDir dir;
    write_file(dir / "a_file", "x");
    const std::string marker = dir / "a-node-started";
    const std::vector<std::string> node = {"--dem-node", marking_dem_node(dir, marker)};
    struct Case {
        std::string out;
        std::vector<std::string> extra;
        std::string message;
    };
    const std::vector<Case> cases = {
        {dir / "a_file", {}, "--out " + dir / "a_file" + ": exists and is not a folder"},
        {dir / "a_file/sub", {}, "--out " + dir / "a_file/sub" + ": cannot create the folder"},
        {dir / "out",
         {"--trace", dir / "a_file"},
         "--trace " + dir / "a_file" + ": exists and is not a folder"},
        {"", {}, "--out: the folder name is empty"},
    };
    for (const Case& c : cases) {
        auto args = node;
        args.insert(args.end(), c.extra.begin(), c.extra.end());
        Process p(coordinator_argv(source(kVacuum), c.out, args), dir / "coordinator.log");
        EXPECT_EQ(p.wait(20s), 2) << p.log();
        EXPECT_THAT(p.log(), HasSubstr(c.message));
        EXPECT_FALSE(fs::exists(marker)) << c.message;
    }
}

TEST(OutputPaths, TraceDirIsCreatedLikeOut) {
    TempDir dir;
    const std::string trace = dir / "traces/of/this/run";
    const auto r = run_coordinator(dir, source(kVacuum),
                                   {"--trace", trace, "--set", "scene.duration=0.0002"}, 60s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_GT(fs::file_size(trace + "/dem.trace"), 0u);
}

// 500 particles: a frame is about 42 KB (5 arrays of 8 B x 1 or 3 per particle, and HDF5's
// headers), so a 300-block limit (dash's ulimit counts 512 B blocks: 150 KiB) lets a few
// frames through and stops a later one; summary.json and the log stay far below it.
TEST(WriteErrors, AFileSizeLimitEndsTheRunAsOutputFailedAndKeepsTheFramesBefore) {
    TempDir dir;
    const auto argv =
        coordinator_argv(source(kVacuum), dir / "out",
                         set_args({"dem.particles.count=500", "output.particle_interval=100"}));
    std::string command = "ulimit -f 300; exec";
    for (const auto& a : argv)
        command += " '" + a + "'";
    Process p({"/bin/sh", "-c", command}, dir / "coordinator.log");
    ASSERT_EQ(p.wait(60s), 3) << p.log();  // not killed by SIGXFSZ (128 + 25)
    const auto summary = nlohmann::json::parse(read_file(dir / "out/summary.json"));
    EXPECT_EQ(summary["status"], "output_failed");
    EXPECT_THAT(summary["error"].get<std::string>(), HasSubstr("File too large"));
    EXPECT_THAT(summary["error"].get<std::string>(), HasSubstr("results.h5 failed"));
    io::ResultsReader results(dir / "out/results.h5");
    EXPECT_GE(results.particle_frame_count(), 1u);
    EXPECT_LT(results.particle_frame_count(), 2000u / 100 + 1);
    expect_free_fall_frames(results, 500);
}

TEST(WriteErrors, AFullDiskEndsTheRunAsOutputFailedAndSaysSo) {
    TempDir dir;
    const std::string mnt = dir / "small_disk";
    fs::create_directories(mnt);
    if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=160k") != 0)
        GTEST_SKIP() << "cannot mount a tmpfs here (needs CAP_SYS_ADMIN): " << std::strerror(errno);
    const auto r = [&] {
        Process p(
            coordinator_argv(source(kVacuum), mnt + "/out",
                             set_args({"dem.particles.count=500", "output.particle_interval=100"})),
            dir / "coordinator.log");
        SceneRun run;
        run.code = p.wait(60s);
        run.log = p.log();
        return run;
    }();
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_THAT(r.log, HasSubstr("No space left on device"));
    // The disk is full: summary.json could not be written, and the log says so (or, if a page
    // was left, it was written and says the output failed).
    const std::string summary = read_file(mnt + "/out/summary.json");
    if (summary.empty())
        EXPECT_THAT(r.log, HasSubstr("summary.json was not written"));
    else
        EXPECT_EQ(nlohmann::json::parse(summary)["status"], "output_failed");
    {
        io::ResultsReader results(mnt + "/out/results.h5");
        expect_free_fall_frames(results, 500);
    }
    ::umount2(mnt.c_str(), MNT_DETACH);
}

TEST(KilledCoordinator, ItsIpcFolderAndItsNodesSegmentsAreReclaimedByTheNextRun) {
    TempDir dir;
    // 20000 particles: their positions (480 KB) go through shared memory (arrays of 256 KiB
    // or more); a state every interval, for long enough to be killed mid-run.
    Process first(
        coordinator_argv(source(kVacuum), dir / "out",
                         set_args({"dem.particles.count=20000",
                                   "dem.particles.region={min: [0, 0, 0], max: [0.02, 0.02, 0.02]}",
                                   "scene.duration=1", "output.particle_interval=10"})),
        dir / "first.log");
    // From the log: "coordinator at ipc:///tmp/granair-XXXXXX/coordinator.sock" and
    // "started dem node: ... (pid N)".
    std::string log, ipc_dir;
    pid_t dem = -1;
    ASSERT_TRUE(wait_until(
        [&] {
            log = first.log();
            const auto at = log.find("ipc:///tmp/granair-");
            const auto started = log.find("started dem node: ");
            if (at == std::string::npos || started == std::string::npos) return false;
            const auto pid_at = log.find("(pid ", started);
            if (pid_at == std::string::npos) return false;
            ipc_dir = log.substr(at + 6, log.find('/', at + 19) - (at + 6));
            dem = static_cast<pid_t>(std::stol(log.substr(pid_at + 5)));
            return true;
        },
        20s))
        << log;
    ASSERT_EQ(ipc_dir.size(), std::string("/tmp/granair-XXXXXX").size()) << ipc_dir;
    ASSERT_TRUE(wait_until([&] { return !segments_of(dem).empty(); }, 20s)) << first.log();
    first.signal(SIGKILL);
    ASSERT_EQ(first.wait(10s), 128 + SIGKILL);
    // The dem-node dies with it (PR_SET_PDEATHSIG) and cannot remove its segments; its ipc
    // folder stays too. (Not asserted: a coordinator of another test running beside this one
    // may reclaim them first.)
    ASSERT_TRUE(wait_until([&] { return !process_exists(dem); }, 10s));

    TempDir next;
    const auto r = run_coordinator(next, source(kVacuum), set_args({"scene.duration=0.0002"}), 60s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_FALSE(fs::exists(ipc_dir));
    EXPECT_EQ(segments_of(dem), std::vector<std::string>{});
}

TEST(KilledCoordinator, ALiveProcesssSegmentIsNeverReclaimed) {
    // A segment named as ours with this (live) test's pid, and one of a pid that cannot exist
    // (above pid_max, 2^22): only the second is removed by a run.
    const std::string live = "/dev/shm/granair-" + std::to_string(::getpid()) + "-77";
    const std::string dead = "/dev/shm/granair-99999999-0";
    const std::string other = "/dev/shm/granair-99999999-x";  // not our pattern
    for (const auto& p : {live, dead, other})
        write_file(p, "x");
    TempDir dir;
    const auto r = run_coordinator(dir, source(kVacuum), set_args({"scene.duration=0.0002"}), 60s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_TRUE(fs::exists(live));
    EXPECT_FALSE(fs::exists(dead));
    EXPECT_TRUE(fs::exists(other));
    fs::remove(live);
    fs::remove(other);
}

// ---- 4. Bounded, validated input -----------------------------------------------------------

// `coordinator --check` on the vacuum scene with `sets`.
SceneRun check_scene(const TempDir& dir, const std::vector<std::string>& sets) {
    Process p(coordinator_argv(source(kVacuum), dir / "out",
                               [&] {
                                   auto a = set_args(sets);
                                   a.push_back("--check");
                                   return a;
                               }()),
              dir / "check.log");
    SceneRun r;
    r.code = p.wait(20s);
    r.log = p.log();
    return r;
}

TEST(BoundedInputCheck, NoExceptionEscapesTheSceneLoader) {
    TempDir dir;
    // dem.dt: auto rounds t_c/50 of a particle of mass 0: std::stod threw std::out_of_range.
    const auto r = check_scene(dir, {"dem.particles.radius=1e-200", "dem.dt=auto"});
    EXPECT_EQ(r.code, 2) << r.log;
    EXPECT_THAT(r.log, HasSubstr("--set dem.particles.radius=1e-200: dem.particles.radius: "));
}

// MemAvailable (bytes), as the coordinator reads it.
double mem_available() {
    std::ifstream in("/proc/meminfo");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("MemAvailable:", 0) == 0) return std::stod(line.substr(13)) * 1024;
    return 0;
}

TEST(BoundedInputCheck, AScenePastTheMachinesMemoryIsRefusedWithTheEstimate) {
    TempDir dir;
    // 1e8 particles at 800 B each (coordinator/memory_estimate.hpp) = 80 GB in vacuum; a
    // 1000^3 grid at 800 B per cell = 800 GB. Each is refused where it does not fit.
    const double available = mem_available();
    ASSERT_GT(available, 0);
    struct Case {
        std::string set;
        double bytes;  // the estimate's size, without its base
    };
    int refused = 0;
    for (const Case& c : {Case{"dem.particles.count=100000000", 1e8 * 800},
                          Case{"gas={dt: 5.0e-5, grid: {cells: [1000, 1000, 1000], min: [0, 0, 0], "
                               "max: [0.004, 0.004, 0.016]}}",
                               1e9 * 800}}) {
        if (c.bytes < available) continue;  // it fits this machine
        const auto r = check_scene(dir, {c.set});
        EXPECT_EQ(r.code, 2) << r.log;
        EXPECT_THAT(r.log, HasSubstr("MiB available (MemAvailable)"));
        EXPECT_THAT(r.log, HasSubstr("the run needs about "));
        ++refused;
    }
    // The shipped size fits.
    EXPECT_EQ(check_scene(dir, {}).code, 0);
    if (refused == 0) GTEST_SKIP() << "this machine has " << available << " B available";
}

// A node inherits none of the coordinator's open files: not results.h5 (a node that outlived
// the coordinator, such as an MPI rank, would hold HDF5's lock on it) and not the --out lock
// (a next run on that folder would be refused while the node lives). The wrapper lists the
// files it was started with (ls inherits them), then runs dem-node.
TEST(OutputLock, NodesInheritNoneOfTheCoordinatorsFiles) {
    TempDir dir;
    const std::string script = dir / "listing-dem-node";
    write_file(script, "#!/bin/sh\nls -l /proc/self/fd/ > " + (dir / "fds.txt") + "\nexec " +
                           bin("dem-node") + " \"$@\"\n");
    fs::permissions(script, fs::perms::owner_all);
    const auto r = run_coordinator(dir, source(kVacuum), {"--dem-node", script}, 60s);
    ASSERT_EQ(r.code, 0) << r.log;
    const std::string fds = read_file(dir / "fds.txt");
    ASSERT_THAT(fds, HasSubstr("/proc/"));  // ls's own listing of its fds
    EXPECT_THAT(fds, ::testing::Not(HasSubstr("results.h5"))) << fds;
    EXPECT_THAT(fds, ::testing::Not(HasSubstr(".lock"))) << fds;
}

// fault_node as the DEM, with one bad value in its ParticleState of tick 20.
SceneRun run_with_bad_array(const TempDir& dir, const std::string& fault) {
    return run_coordinator(
        dir, source(kVacuum),
        {"--dem-node", bin("fault_node") + " --role dem --fault " + fault + "@20", "--set",
         "dem.particles.count=10", "--set", "output.particle_interval=10", "--set",
         "scene.duration=0.001"},
        60s);
}

TEST(NodeArrays, BadValuesAreRefusedNamingTheNodeTheTickTheArrayAndTheIndex) {
    struct Case {
        std::string fault, what;
    };
    // fault_node spoils particle 3 (kBadIndex).
    for (const Case& c :
         {Case{"nan-position", "array 'position' index 3 component z: nan"},
          Case{"zero-radius", "array 'radius' index 3: 0 (a radius must be positive"},
          Case{"duplicate-id", "array 'id' index 3: id 0 is also at index 0"}}) {
        TempDir dir;
        const auto r = run_with_bad_array(dir, c.fault);
        EXPECT_EQ(r.code, 3) << r.log;
        ASSERT_FALSE(r.summary.is_null()) << r.log;
        const std::string error = r.summary["error"];
        EXPECT_THAT(error, HasSubstr("node 'dem'")) << c.fault;
        EXPECT_THAT(error,
                    HasSubstr("sent its ParticleState of tick 20 with a bad value: " + c.what))
            << c.fault;
        // Frames before tick 20 were written; the bad state was not.
        io::ResultsReader results(dir / "out/results.h5");
        EXPECT_EQ(results.particle_frame_count(), 2u) << c.fault;  // ticks 0 and 10
    }
}

// pour_box (600 beads in an inverted box) for 0.01 s.
SceneRun run_pour(const TempDir& dir, const std::vector<std::string>& sets) {
    auto all = set_args({"scene.duration=0.01", "output.particle_interval=500"});
    const auto more = set_args(sets);
    all.insert(all.end(), more.begin(), more.end());
    return run_coordinator(dir, source("configs/pour_box.yaml"), all, 120s);
}

// The particles of the last frame outside the box [0, 0.01] x [0, 0.01] x [0, 0.04] (the wall
// is an inverted box: its solid is everything outside): the reference for the count.
std::int64_t outside_the_box(const io::ResultsReader& results) {
    const auto f = results.particle_frame(results.particle_frame_count() - 1);
    std::int64_t n = 0;
    for (std::size_t i = 0; i < f.id.size(); ++i) {
        const double x = f.position[3 * i], y = f.position[3 * i + 1], z = f.position[3 * i + 2];
        n += !(x >= 0 && x <= 0.01 && y >= 0 && y <= 0.01 && z >= 0 && z <= 0.04);
    }
    return n;
}

TEST(LostParticles, ParticlesThroughTheFloorAreCountedAndCanBeMadeFatal) {
    {
        // Ordinary gravity: none is lost.
        TempDir dir;
        const auto r = run_pour(dir, {});
        ASSERT_EQ(r.code, 0) << r.log;
        io::ResultsReader results(dir / "out/results.h5");
        EXPECT_EQ(outside_the_box(results), 0);
        EXPECT_EQ(r.summary["lost_particles"]["latest"], 0);
        EXPECT_EQ(r.summary["lost_particles"]["most"], 0);
    }
    {
        // -1e6 m/s^2: a step moves a bead by more than the floor's contact can stop.
        TempDir dir;
        const auto r = run_pour(dir, {"dem.gravity=[0, 0, -1e6]"});
        ASSERT_EQ(r.code, 0) << r.log;
        io::ResultsReader results(dir / "out/results.h5");
        const std::int64_t lost = outside_the_box(results);
        EXPECT_GT(lost, 0);
        EXPECT_EQ(r.summary["lost_particles"]["latest"], lost);
        EXPECT_EQ(r.summary["lost_particles"]["inside_wall"], lost);
        EXPECT_THAT(r.log, HasSubstr("lost particles at tick "));
    }
    {
        TempDir dir;
        const auto r = run_pour(dir, {"dem.gravity=[0, 0, -1e6]", "scene.on_lost_particles=fail"});
        EXPECT_EQ(r.code, 3) << r.log;
        EXPECT_EQ(r.summary["status"], "failed");
        EXPECT_THAT(r.summary["error"].get<std::string>(),
                    HasSubstr("is inside wall 'box') (scene.on_lost_particles: fail)"));
    }
}

}  // namespace
}  // namespace granair::testing
