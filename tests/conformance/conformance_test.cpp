// node-conformance itself: it passes a node that keeps a rule and fails one that breaks it,
// naming what broke. The node is fault_node (tests/support), whose faults each break one rule of
// docs/writing-a-node.md; its plain behaviour keeps the protocol rules but not the Setup's
// particles (every particle at the origin, radius 1e-4 m whatever the Setup says, ids 0..n-1
// whatever the ParticleState's), which the array checks must see.
#include <gtest/gtest.h>

#include <sstream>

#include "tests/support/test_support.hpp"

namespace {

using namespace granair::testing;

struct Outcome {
    std::optional<int> code;
    std::string out;
};

Outcome conformance(const std::string& role, const std::string& only,
                    const std::vector<std::string>& node_args) {
    TempDir dir;
    std::vector<std::string> argv = {
        bin("node-conformance"), "--role", role, "--timeout", "3", "--only", only, "--",
        bin("fault_node"),       "--role", role, "--wait",    "10"};
    argv.insert(argv.end(), node_args.begin(), node_args.end());
    Process p(argv, dir / "out.log");
    Outcome o;
    o.code = p.wait(120s);
    o.out = p.log();
    return o;
}

// The line of `check` in the output ("" if none).
std::string line_of(const std::string& out, const std::string& check) {
    std::istringstream in(out);
    for (std::string line; std::getline(in, line);)
        if (line.find(" " + check + ": ") != std::string::npos) return line;
    return "";
}

// The protocol rules fault_node keeps, in either role, pass.
TEST(ConformanceSuite, RulesFaultNodeKeepsPass) {
    const std::vector<std::string> dem_checks = {"handshake.hello",
                                                 "handshake.capabilities",
                                                 "handshake.heartbeat-connection",
                                                 "handshake.reject",
                                                 "envelope.sequence",
                                                 "envelope.run-id",
                                                 "envelope.checksum",
                                                 "setup.ready",
                                                 "advance.tick0",
                                                 "advance.serial",
                                                 "advance.parallel",
                                                 "advance.vacuum",
                                                 "advance.zero-substeps",
                                                 "shutdown.bye",
                                                 "lost.coordinator"};
    for (const std::string role : {"dem", "cfd"}) {
        std::string only;
        int expected = 0;
        for (const auto& c : dem_checks) {
            if (role == "cfd" && c == "advance.vacuum") continue;
            only += (only.empty() ? "" : ",") + c;
            ++expected;
        }
        const auto o = conformance(role, only, {});
        ASSERT_TRUE(o.code.has_value()) << o.out;
        EXPECT_EQ(*o.code, 0) << o.out;
        for (const auto& c : dem_checks) {
            if (role == "cfd" && c == "advance.vacuum") continue;
            EXPECT_TRUE(line_of(o.out, c).starts_with("PASS ")) << role << " " << c << "\n"
                                                                << o.out;
        }
        EXPECT_NE(o.out.find(std::to_string(expected) + " passed, 0 failed, 0 skipped"),
                  std::string::npos)
            << o.out;
    }
}

struct Broken {
    std::string role;
    std::vector<std::string> node_args;
    std::string check;
    std::string reason;  // a part of the FAIL line's reason
};

// The name in the test's name: role, check and the node's arguments, without spaces.
void PrintTo(const Broken& b, std::ostream* os) {
    std::string name = b.role + "_" + b.check;
    for (const auto& a : b.node_args)
        name += "_" + a;
    for (char& c : name)
        if (c == ' ' || c == '@') c = '_';
    *os << name;
}

class BrokenRule : public ::testing::TestWithParam<Broken> {};

// Each broken rule is a FAIL of its check, whose reason says what broke; the exit code is 1.
TEST_P(BrokenRule, FailsItsCheckNamingWhatBroke) {
    const auto& b = GetParam();
    const auto o = conformance(b.role, b.check, b.node_args);
    ASSERT_TRUE(o.code.has_value()) << o.out;
    EXPECT_EQ(*o.code, 1) << o.out;
    const std::string line = line_of(o.out, b.check);
    EXPECT_TRUE(line.starts_with("FAIL " + b.check + ": ")) << o.out;
    EXPECT_NE(line.find(b.reason), std::string::npos) << "expected '" << b.reason << "' in\n"
                                                      << o.out;
}

INSTANTIATE_TEST_SUITE_P(
    ConformanceSuite, BrokenRule,
    ::testing::Values(
        Broken{"dem", {"--protocol-major", "2"}, "handshake.hello", "(Hello), not 1"},
        Broken{"dem", {"--claim-pid", "1"}, "handshake.hello", "pid 1, but the process spawned"},
        Broken{"cfd",
               {"--fault", "no-capabilities"},
               "handshake.capabilities",
               "does not provide 'gas_velocity'"},
        Broken{"dem",
               {"--fault", "hb-sequence"},
               "envelope.sequence",
               "HEARTBEAT from 'dem' has sequence number 2, expected 1"},
        Broken{"dem", {"--fault", "wrong-tick@10"}, "advance.serial", "Advanced{tick_reached 11"},
        Broken{"dem",
               {"--fault", "wrong-shape@0"},
               "arrays.particle-state",
               "'position' has 2 components, expected 3"},
        // fault_node ignores the Setup's radius (5e-5 m in the suite's scene).
        Broken{"dem", {}, "arrays.particle-state", "radius 0.0001 outside [5e-05, 5e-05]"},
        // ... and numbers its fluid forces 0..n-1, not as the ParticleState's rows.
        Broken{"cfd", {}, "arrays.fluid-forces", "ids are not the rows of the last ParticleState"},
        Broken{"dem",
               {"--fault", "busy-silent", "--advance-seconds", "0.7"},
               "heartbeat.busy",
               "0 heartbeats in"},
        // fault_node answers an Advance before Setup as any other (no Error, no exit 5).
        Broken{"dem", {}, "unexpected.advance-before-setup", "ADVANCE before SETUP: no ERROR"},
        Broken{"dem", {"--fault", "no-bye"}, "shutdown.bye", "no BYE after SHUTDOWN"}));

}  // namespace
