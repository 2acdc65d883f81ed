// Starting a node by the scene's program (coordinator/node_command.hpp), under mpirun for
// nodes.dem.mpi_ranks > 1; the process tree of such a node killed as a whole and its rank 0 told
// from a stranger (coordinator/child_process.hpp); and a node's own files in the Setup, refused
// to a DEM node that does not take a LIGGGHTS deck (protocol 1.6, docs/protocol.md).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "common/core/check.hpp"
#include "common/messaging/message.hpp"
#include "common/messaging/names.hpp"
#include "coordinator/child_process.hpp"
#include "coordinator/handshake.hpp"
#include "coordinator/node_command.hpp"
#include "coordinator/scene_to_setup.hpp"
#include "tests/support/test_support.hpp"

namespace granair::coordinator {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::TempDir;
using namespace std::chrono_literals;

void make_executable(const std::string& path, bool executable) {
    testing::write_file(path, "#!/bin/sh\nexit 0\n");
    ::chmod(path.c_str(), executable ? 0755 : 0644);
}

config::NodeProgram program(const std::string& name, bool bare) {
    return {name, bare, 1, "nodes.dem.program", "scene.yaml:7", ""};
}

TEST(ResolveProgram, ABareNameIsTheProgramBesideTheCoordinator) {
    TempDir dir;
    make_executable(dir / "liggghts-node", true);
    EXPECT_EQ(resolve_program(program("liggghts-node", true), dir.path()), dir / "liggghts-node");
    EXPECT_EQ(resolve_program(program(dir / "liggghts-node", false), "/nonexistent"),
              dir / "liggghts-node");
}

TEST(ResolveProgram, AMissingOrNonExecutableProgramNamesTheKeyAndThePathTried) {
    TempDir dir;
    try {
        resolve_program(program("no-such-node", true), dir.path());
        FAIL() << "no error";
    } catch (const core::InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("scene.yaml:7: nodes.dem.program: no program '" +
                                        (dir / "no-such-node") + "'"));
    }
    make_executable(dir / "plain", false);
    try {
        resolve_program(program(dir / "plain", false), dir.path());
        FAIL() << "no error";
    } catch (const core::InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("nodes.dem.program: '" + (dir / "plain") +
                                        "' is not an executable file"));
    }
}

TEST(MpiLauncher, OneRankIsTheProgramAloneAndMoreAreMpirunOnPath) {
    TempDir dir;
    std::filesystem::create_directories(dir / "a");
    std::filesystem::create_directories(dir / "b");
    make_executable(dir / "a/mpirun", false);  // not executable: skipped, as a shell would
    make_executable(dir / "b/mpirun", true);
    EXPECT_EQ(find_on_path("mpirun", dir / "a" + ":" + dir / "b"), dir / "b/mpirun");
    EXPECT_EQ(find_on_path("mpirun", dir / "a"), "");
    EXPECT_TRUE(mpi_launcher(1, "scene.yaml:9").empty());
    const char* old = std::getenv("PATH");
    const std::string saved = old ? old : "";
    ::setenv("PATH", (dir / "b").c_str(), 1);
    const auto argv = mpi_launcher(3, "scene.yaml:9");
    ::setenv("PATH", (dir / "a").c_str(), 1);
    std::string error;
    try {
        mpi_launcher(2, "scene.yaml:9");
    } catch (const core::InputError& e) {
        error = e.what();
    }
    ::setenv("PATH", saved.c_str(), 1);
    ASSERT_GE(argv.size(), 6u);
    // The spawn secret must reach rank 0 (-x), on this host or another.
    EXPECT_THAT(
        std::vector<std::string>(argv.begin(), argv.begin() + 6),
        ElementsAre(dir / "b/mpirun", "-np", "3", "--oversubscribe", "-x", "GRANAIR_NODE_SECRET"));
    EXPECT_EQ(argv.size(), ::geteuid() == 0 ? 7u : 6u);
    EXPECT_THAT(error, HasSubstr("scene.yaml:9: nodes.dem.mpi_ranks: 2 ranks need mpirun"));
}

// The pid a shell started in the background, which it wrote to `file`.
pid_t read_pid(const std::string& file) {
    pid_t pid = -1;
    EXPECT_TRUE(testing::wait_until(
        [&] {
            const std::string t = testing::read_file(file);
            if (t.empty() || t.back() != '\n') return false;
            pid = static_cast<pid_t>(std::stol(t));
            return true;
        },
        10s));
    return pid;
}

TEST(ChildProcessTree, KillingTheChildKillsWhatItStartedAndTellsItsOwnFromStrangers) {
    TempDir dir;
    // A launcher like mpirun: a shell holding a grandchild that would outlive a SIGKILL to it.
    ChildProcess child({"/bin/sh", "-c", "sleep 60 & echo $! > " + (dir / "pid") + "; wait"});
    const pid_t grandchild = read_pid(dir / "pid");
    ASSERT_GT(grandchild, 0);
    EXPECT_TRUE(child.is_self_or_descendant(child.pid()));
    EXPECT_TRUE(child.is_self_or_descendant(grandchild));
    EXPECT_FALSE(child.is_self_or_descendant(::getpid()));  // its parent
    EXPECT_FALSE(child.is_self_or_descendant(1));
    child.wait_or_kill(0ms);
    EXPECT_TRUE(child.exited());
    EXPECT_TRUE(testing::wait_until([&] { return !testing::process_exists(grandchild); }, 10s));
}

TEST(NodeConfigSetup, TheDeckAndItsFilesGoToTheDemOnlyAndNeedANodeThatTakesThem) {
    config::Scene s;
    s.dem.dt = 1e-5;
    s.dem.liggghts.input = "in.deck";
    s.dem.liggghts.files = {{"in.deck", "run 1\n"}, {"wall.stl", std::string("\0\1", 2)}};
    const v1::Setup setup = setup_for(s, v1::ROLE_DEM);
    ASSERT_TRUE(setup.has_node_config());
    EXPECT_EQ(setup.node_config().input(), "in.deck");
    ASSERT_EQ(setup.node_config().files_size(), 2);
    EXPECT_EQ(setup.node_config().files(1).name(), "wall.stl");
    EXPECT_EQ(setup.node_config().files(1).content(), std::string("\0\1", 2));
    // A DEM node of 1.6 without the model: refused, naming it; one of 1.5: refused for its minor.
    v1::Hello h;
    h.set_role(v1::ROLE_DEM);
    h.set_node_name("dem");
    h.set_protocol_major(messaging::kProtocolMajor);
    h.set_protocol_minor(6);
    *h.mutable_capabilities() = required_capabilities(s, v1::ROLE_DEM);
    EXPECT_EQ(admit_hello(s, h, messaging::kProtocolMajor, {v1::ROLE_DEM}, {}, false).verdict,
              Admission::Verdict::admit);
    h.mutable_capabilities()->clear_models();
    const Admission refused =
        admit_hello(s, h, messaging::kProtocolMajor, {v1::ROLE_DEM}, {}, false);
    EXPECT_EQ(refused.verdict, Admission::Verdict::refuse_and_end);
    EXPECT_THAT(refused.reason, HasSubstr(messaging::models::liggghts_input));
    *h.mutable_capabilities() = required_capabilities(s, v1::ROLE_DEM);
    h.set_protocol_minor(5);
    EXPECT_THAT(admit_hello(s, h, messaging::kProtocolMajor, {v1::ROLE_DEM}, {}, false).reason,
                HasSubstr("dem.liggghts.input needs a DEM node of 1.6"));
    // Without a deck no node_config and no such model.
    s.dem.liggghts = {};
    EXPECT_FALSE(setup_for(s, v1::ROLE_DEM).has_node_config());
    EXPECT_EQ(required_capabilities(s, v1::ROLE_DEM).models_size(), 0);
}

}  // namespace
}  // namespace granair::coordinator
