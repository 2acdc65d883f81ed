// The coordinator's socket against peers that are not its nodes, and against a node whose
// messages are lost or repeated on the way (docs/protocol.md, "Security"; docs/architecture.md,
// "Fault handling"). The strangers are ZeroMQ DEALERs of this test process, speaking to the
// coordinator's real ROUTER; the nodes are fault_node processes.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <sstream>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "common/messaging/message.hpp"
#include "granair/v1/envelope.pb.h"
#include "granair/v1/session.pb.h"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

// 64 particles in vacuum, a DEM node only, interval 10, 60 ticks; heartbeats every 0.1 s.
std::string scene_text(const std::string& nodes = "") {
    return R"(scene:
  name: wire
  duration: 0.0006
dem:
  dt: 1.0e-5
  contact:
    particle_particle: {stiffness: 1, restitution: 0.5, friction: 0.5}
    particle_wall: {stiffness: 1, restitution: 0.5, friction: 0.5}
  particles:
    count: 64
    radius: 1.0e-4
    density: 2500
    region: {min: [0, 0, 0.002], max: [0.002, 0.002, 0.004]}
coupling:
  interval: 10
nodes: {heartbeat_interval: 0.1)" +
           nodes + "}\n";
}

// A peer of the coordinator's ROUTER that is none of its nodes.
class Stranger {
  public:
    Stranger(zmq::context_t& ctx, const std::string& endpoint)
        : socket_(ctx, zmq::socket_type::dealer) {
        socket_.set(zmq::sockopt::linger, 0);
        socket_.connect(endpoint);
    }
    void send(const std::vector<std::string>& frames) {
        for (std::size_t i = 0; i < frames.size(); ++i)
            socket_.send(zmq::buffer(frames[i]),
                         i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
    // The type of the next message it is sent, within `timeout` (UNSPECIFIED: none came).
    v1::MessageType receive_type(std::chrono::milliseconds timeout, std::string* payload) {
        zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
        if (zmq::poll(&item, 1, timeout) == 0) return v1::MESSAGE_TYPE_UNSPECIFIED;
        std::vector<zmq::message_t> frames;
        (void)zmq::recv_multipart(socket_, std::back_inserter(frames));
        v1::Envelope env;
        if (frames.size() < 2 || !env.ParseFromArray(frames[0].data(), int(frames[0].size())))
            return v1::MESSAGE_TYPE_UNSPECIFIED;
        *payload = frames[1].to_string();
        return env.type();
    }
    zmq::socket_t& socket() { return socket_; }

  private:
    zmq::socket_t socket_;
};

// A Hello as a dem-node says it (without a secret), framed by hand; `edit` may change the
// envelope before it is written. Its checksum covers `arrays` when any are declared.
std::vector<std::string> hello_frames(const std::function<void(v1::Envelope&)>& edit = {},
                                      std::uint32_t major = messaging::kProtocolMajor,
                                      const std::string* payload = nullptr) {
    v1::Hello h;
    h.set_role(v1::ROLE_DEM);
    h.set_node_name("dem");
    h.set_protocol_major(major);
    h.set_protocol_minor(messaging::kProtocolMinor);
    for (const char* a : {"id", "position", "velocity", "angular_velocity", "radius"})
        h.mutable_capabilities()->add_provides(a);
    h.set_pid(::getpid());
    const std::string body = payload ? *payload : h.SerializeAsString();
    v1::Envelope env;
    env.set_protocol_major(major);
    env.set_protocol_minor(messaging::kProtocolMinor);
    env.set_type(v1::HELLO);
    env.set_sender("dem");
    env.set_sequence(1);
    env.set_payload_length(body.size());
    env.set_payload_checksum(messaging::checksum(body, {}));
    if (edit) edit(env);
    std::vector<std::string> frames = {env.SerializeAsString(), body};
    for (int i = 0; i < env.arrays_size(); ++i)
        frames.emplace_back();  // shared arrays: empty frames
    return frames;
}

// A shared array descriptor on a Hello: `count` float64 values in `segment` of `size` bytes
// at `offset`, covered by the checksum (so that a receiver that maps it reads it).
std::function<void(v1::Envelope&)> shared_array(std::string segment, std::uint64_t size,
                                                std::uint64_t offset, std::uint64_t count) {
    return [=](v1::Envelope& env) {
        auto* d = env.add_arrays();
        d->set_name("position");
        d->set_dtype(v1::FLOAT64);
        d->set_components(1);
        d->set_count(count);
        d->mutable_shared()->set_segment(segment);
        d->mutable_shared()->set_size(size);
        d->mutable_shared()->set_offset(offset);
        env.set_arrays_checksummed(true);
    };
}

// The text after the first `marker` in `text` up to a space, ')' or the line's end ("" if none).
std::string word_after(const std::string& text, const std::string& marker) {
    const auto p = text.find(marker);
    if (p == std::string::npos) return "";
    const auto from = p + marker.size();
    return text.substr(from, text.find_first_of(" )\n", from) - from);
}

std::size_t count_of(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1))
        ++n;
    return n;
}

class WireTest : public ::testing::Test {
  protected:
    // Starts the coordinator on `scene` with fault_node as its DEM node (`node_args` added).
    Process start(const std::string& scene, const std::string& node_args) {
        return start_coordinator(dir_, write_scene(dir_, scene),
                                 {"--dem-node", bin("fault_node") + " --role dem " + node_args});
    }
    std::string log() const { return read_file(dir_ / "coordinator.log"); }
    // Waits until the coordinator's log shows `text`.
    bool log_shows(const std::string& text, std::chrono::milliseconds timeout = 10s) const {
        return wait_until([&] { return log().find(text) != std::string::npos; }, timeout);
    }
    // The endpoint the coordinator bound, from its log.
    std::string endpoint() const { return word_after(log(), "coordinator at "); }

    TempDir dir_;
    zmq::context_t ctx_;
};

// A Hello whose arrays name shared memory (a segment smaller than claimed, an offset that
// wraps around 2^64, another process's segment) is refused before anything is mapped: the run
// it arrives in goes on and ends well. The fault_node's 3 s setup keeps the run open meanwhile.
TEST_F(WireTest, HelloNamingSharedMemoryCannotCrashTheCoordinator) {
    ShmSegment small("/granair-wire-" + std::to_string(::getpid()) + "-small", 4096);
    ShmSegment theirs("/granair-" + std::to_string(::getpid()) + "-0", 1 << 20);
    Process coord = start(scene_text(), "--setup-seconds 3");
    ASSERT_TRUE(log_shows("node 'dem'")) << log();
    Stranger s(ctx_, endpoint());
    s.send(hello_frames(shared_array(small.name(), 1 << 20, 0, (1 << 20) / 8)));
    s.send(hello_frames(shared_array(theirs.name(), 1 << 20, ~std::uint64_t{0} - 15, 6)));
    s.send(hello_frames(shared_array(theirs.name(), 1 << 20, 0, 6)));
    ASSERT_TRUE(wait_until([&] { return count_of(log(), "from peer 0x") >= 3; }, 10s)) << log();
    const auto r = finish_run(coord, dir_, 30s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_EQ(count_of(r.log, "which is not one this peer may share (it may share none)"), 3u)
        << r.log;
    EXPECT_TRUE(theirs.exists());
}

// After the handshake, a Hello of another protocol major, one whose payload does not parse,
// and one of the right role without the spawned node's secret are a stranger's: dropped and
// logged, and the run goes on to its end (exit 0).
TEST_F(WireTest, StrangersHelloAfterTheHandshakeDoesNotEndTheRun) {
    Process coord = start(scene_text(), "--setup-seconds 3");
    ASSERT_TRUE(log_shows("node 'dem'")) << log();
    Stranger a(ctx_, endpoint()), b(ctx_, endpoint()), c(ctx_, endpoint());
    const std::string junk = "\xff\xff\xff\xff not a protobuf";
    a.send(hello_frames({}, 2));
    b.send(hello_frames({}, messaging::kProtocolMajor, &junk));
    c.send(hello_frames());
    const auto r = finish_run(coord, dir_, 30s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_EQ(r.summary["status"], "done");
    EXPECT_EQ(count_of(r.log, "without secret: it is not a node this coordinator spawned"), 2u)
        << r.log;  // the Hellos of major 2 and of major 1
    EXPECT_EQ(count_of(r.log, "whose payload does not parse"), 1u) << r.log;
}

// A stranger that says Hello before the spawned node (here 1.5 s late) gets a Reject, not the
// Welcome; the spawned node still joins and the run ends well. tcp: the endpoint any local
// process can reach.
TEST_F(WireTest, StrangerCannotTakeTheSpawnedNodesPlace) {
    Process coord = start(scene_text(), "--hello-delay 1.5");
    ASSERT_TRUE(log_shows("coordinator at ")) << log();
    Stranger s(ctx_, endpoint());
    s.send(hello_frames());
    std::string payload;
    ASSERT_EQ(s.receive_type(10s, &payload), v1::REJECT) << log();
    v1::Reject rj;
    ASSERT_TRUE(rj.ParseFromString(payload));
    EXPECT_NE(rj.reason().find("not a node this coordinator spawned"), std::string::npos)
        << rj.reason();
    const auto r = finish_run(coord, dir_, 30s);
    ASSERT_EQ(r.code, 0) << r.log;
    const std::string started = word_after(r.log, "started dem node: ");
    ASSERT_FALSE(started.empty()) << r.log;
    const std::string pid = word_after(r.log, started + " (pid ");
    ASSERT_FALSE(pid.empty()) << r.log;
    ASSERT_EQ(r.summary["nodes"].size(), 1u);
    EXPECT_EQ(r.summary["nodes"][0]["pid"].get<long>(), std::stol(pid));
}

// 1000 messages of garbage give at most StrangerLog::kFirstLines lines, a notice, and one
// summary line per 5 s (the run lasts about 3 s: at most one, plus the final one), which
// counts all 1000.
TEST_F(WireTest, GarbageFloodGivesABoundedNumberOfLogLines) {
    Process coord = start(scene_text(), "--setup-seconds 3");
    ASSERT_TRUE(log_shows("node 'dem'")) << log();
    Stranger s(ctx_, endpoint());
    for (int i = 0; i < 1000; ++i)
        s.send({"garbage " + std::to_string(i), "more garbage"});
    const auto r = finish_run(coord, dir_, 30s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_NE(r.log.find("(1000 in all)"), std::string::npos) << r.log;
    EXPECT_LE(count_of(r.log, "ignored"), 5u + 1 + 2) << r.log;
}

// Envelopes whose sender is not UTF-8 make protobuf itself log a line each as it refuses
// them: those lines are bounded too (the first StrangerLog::kFirstLines, then a count every
// 1000th), so a stranger cannot flood the log through the library either.
TEST_F(WireTest, InvalidUtf8FloodGivesABoundedNumberOfLibraryLogLines) {
    Process coord = start(scene_text(), "--setup-seconds 3");
    ASSERT_TRUE(log_shows("node 'dem'")) << log();
    Stranger s(ctx_, endpoint());
    // protocol_major = 1 (field 1, varint), sender = 0xff 0xfe (field 5, length 2): written
    // by hand, since protobuf would refuse to serialize a string that is not UTF-8.
    const std::string envelope("\x08\x01\x2a\x02\xff\xfe", 6);
    for (int i = 0; i < 1000; ++i)
        s.send({envelope, ""});
    const auto r = finish_run(coord, dir_, 30s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_GE(count_of(r.log, "invalid UTF-8"), 1u) << r.log;  // the library did complain
    EXPECT_LE(count_of(r.log, "invalid UTF-8"), 5u + 1) << r.log;
}

// A frame larger than the scene's largest (64 particles: 64 x 3 x 8 bytes + 1 MiB) ends the
// sender's connection before it is read: the stranger's socket sees it disconnected.
TEST_F(WireTest, OversizedFrameEndsTheSendersConnection) {
    Process coord = start(scene_text(), "--setup-seconds 3");
    ASSERT_TRUE(log_shows("node 'dem'")) << log();
    Stranger s(ctx_, endpoint());
    zmq::socket_t events(ctx_, zmq::socket_type::pair);
    ASSERT_EQ(
        zmq_socket_monitor(s.socket().handle(), "inproc://stranger-events", ZMQ_EVENT_DISCONNECTED),
        0);
    events.connect("inproc://stranger-events");
    s.send({std::string(4 << 20, 'x'), "x"});
    // Within 1.5 s, while the run is still in its 3 s setup: the coordinator itself ending
    // would close the connection too, but later.
    zmq::pollitem_t item{events.handle(), 0, ZMQ_POLLIN, 0};
    EXPECT_EQ(zmq::poll(&item, 1, std::chrono::milliseconds(1500)), 1)
        << "the coordinator kept the connection";
    EXPECT_TRUE(coord.running());
    const auto r = finish_run(coord, dir_, 30s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_EQ(r.log.find("4194304 bytes"), std::string::npos) << r.log;  // never read
}

// A node's claimed pid (here this test's) never leads the coordinator to remove that process's
// segments: only its child's, whose pid it knows. The node exits abruptly at tick 20.
TEST_F(WireTest, ClaimedPidNeverRemovesAnotherProcesssSegments) {
    ShmSegment mine("/granair-" + std::to_string(::getpid()) + "-77", 4096);
    Process coord =
        start(scene_text(), "--fault exit@20 --claim-pid " + std::to_string(::getpid()));
    const auto r = finish_run(coord, dir_, 30s);
    ASSERT_EQ(r.code, 3) << r.log;
    EXPECT_NE(r.log.find("exited with code 7"), std::string::npos) << r.log;
    EXPECT_NE(r.log.find("claims pid " + std::to_string(::getpid())), std::string::npos) << r.log;
    EXPECT_TRUE(mine.exists());
}

// ------------------------------------------------ CURVE: nodes on other hosts

// Key pairs written by `coordinator --make-keys`, and the scene of an external run that admits
// the key "dem" only.
class CurveTest : public WireTest {
  protected:
    void SetUp() override {
        for (const char* name : {"coordinator", "dem", "intruder"}) {
            Process p({bin("coordinator"), "--make-keys", dir_ / name}, dir_ / "keys.log");
            ASSERT_EQ(p.wait(10s), 0) << p.log();
        }
    }
    std::string scene(const std::string& endpoint) {
        return scene_text(", launch: external, endpoint: '" + endpoint +
                          "', handshake_timeout: 20, curve: {secret_key: coordinator.key, "
                          "authorized_keys: dem.pub}");
    }
    // A dem-node connecting to `endpoint` with the key pair `key` (prefix: a command that
    // runs it elsewhere, e.g. in another network namespace).
    Process dem_node(const std::string& endpoint, const std::string& key,
                     std::vector<std::string> prefix = {}) {
        prefix.insert(prefix.end(),
                      {bin("dem-node"), "--connect", endpoint, "--curve-key", dir_ / (key + ".key"),
                       "--server-key", dir_ / "coordinator.pub", "--wait", "3"});
        return Process(prefix, dir_ / (key + ".log"));
    }
};

TEST_F(CurveTest, MakeKeysWritesASecretOnlyItsOwnerCanRead) {
    struct stat st {};
    ASSERT_EQ(::stat((dir_ / "dem.key").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u);
    // One Z85 key of 32 bytes: 40 characters and a newline.
    EXPECT_EQ(read_file(dir_ / "dem.key").size(), 41u);
    EXPECT_EQ(read_file(dir_ / "dem.pub").size(), 41u);
    EXPECT_NE(read_file(dir_ / "dem.pub"), read_file(dir_ / "intruder.pub"));
    Process again({bin("coordinator"), "--make-keys", dir_ / "dem"}, dir_ / "again.log");
    EXPECT_EQ(again.wait(10s), 2);  // never overwrites a key
    EXPECT_NE(again.log().find("File exists"), std::string::npos) << again.log();
}

// Bad input before any node starts (exit 2, naming the key): an endpoint other hosts can reach
// without nodes.curve, half of nodes.curve, or a key file that holds no key.
TEST_F(CurveTest, SceneWithoutTheKeysItNeedsIsBadInput) {
    write_file(dir_ / "bad.pub", "not a key\n");
    const std::vector<std::pair<std::string, std::string>> cases = {
        {", launch: external, endpoint: 'tcp://0.0.0.0:5555'",
         "nodes.endpoint: 'tcp://0.0.0.0:5555' may be reached from other hosts: it needs "
         "nodes.curve"},
        {", launch: external, endpoint: 'tcp://0.0.0.0:5555', curve: {secret_key: "
         "coordinator.key}",
         "nodes.curve.authorized_keys: required with nodes.curve.secret_key"},
        {", launch: external, endpoint: 'tcp://0.0.0.0:5555', curve: {secret_key: "
         "coordinator.key, authorized_keys: bad.pub}",
         "bad.pub:1: 'not' is not a CURVE key"},
    };
    for (const auto& [nodes, said] : cases) {
        Process p({bin("coordinator"), write_scene(dir_, scene_text(nodes)), "--check"},
                  dir_ / "check.log");
        const auto code = p.wait(10s);
        EXPECT_EQ(code, 2) << nodes << "\n" << p.log();
        EXPECT_NE(p.log().find(said), std::string::npos) << said << " in\n" << p.log();
    }
}

// Whether the coordinator logged a failed CURVE handshake on endpoint `ep` (a plain peer).
bool logs_failed_handshake(const std::string& log, const std::string& ep) {
    const std::string at = "refused a connection on " + ep + ": ";
    return log.find(at + "it does not speak CURVE") != std::string::npos ||
           log.find(at + "its handshake failed") != std::string::npos;
}

// With nodes.curve, a plain ZeroMQ peer and a CURVE peer whose key is not authorized cannot
// join: the Hello of the first (another major, which would end the run if it were read) never
// reaches the coordinator, and its failed handshake is logged; the second's connection is
// refused and logged. The node with the authorized key joins and the run ends well.
TEST_F(CurveTest, OnlyAnAuthorizedKeyJoins) {
    Process coord = start_coordinator(dir_, write_scene(dir_, scene("tcp://127.0.0.1:*")));
    ASSERT_TRUE(log_shows("coordinator at ")) << log();
    const std::string ep = endpoint();
    Stranger plain(ctx_, ep);
    plain.send(hello_frames({}, 2));
    Process intruder = dem_node(ep, "intruder");
    ASSERT_TRUE(log_shows("with CURVE key " + read_file(dir_ / "intruder.pub").substr(0, 40) +
                          ": key not authorized"))
        << log();
    EXPECT_EQ(intruder.wait(20s), 4) << intruder.log();  // never welcomed
    Process dem = dem_node(ep, "dem");
    const auto r = finish_run(coord, dir_, 60s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_EQ(dem.wait(10s), 0) << dem.log();
    ASSERT_EQ(r.summary["nodes"].size(), 1u);
    EXPECT_EQ(r.summary["nodes"][0]["pid"].get<long>(), dem.pid());
    EXPECT_EQ(r.log.find("speaks protocol 2"), std::string::npos) << r.log;
    // The plain peer's attempt is logged too, though it never reached ZAP.
    // Which side notices the mismatch first is a race (curve.cpp): either wording names it.
    EXPECT_TRUE(logs_failed_handshake(r.log, ep)) << r.log;
    std::string payload;
    EXPECT_EQ(plain.receive_type(100ms, &payload), v1::MESSAGE_TYPE_UNSPECIFIED);
}

// A node without keys against a coordinator with CURVE: its connection's handshake fails, and
// ZeroMQ then holds no connection that could take its Hello. fault_node says Hello only after
// the failure (--hello-delay 0.5), where a send without a timeout blocked for ever; it must
// give up within its --wait (3 s) with exit 4. A dem-node without keys, whose Hello may go
// either side of the failure, gives up in the same time and says why.
TEST_F(CurveTest, ANodeWithoutKeysGivesUpWithinItsWait) {
    Process coord = start_coordinator(dir_, write_scene(dir_, scene("tcp://127.0.0.1:*")));
    ASSERT_TRUE(log_shows("coordinator at ")) << log();
    Process late({bin("fault_node"), "--connect", endpoint(), "--role", "dem", "--hello-delay",
                  "0.5", "--wait", "3"},
                 dir_ / "late.log");
    Process plain({bin("dem-node"), "--connect", endpoint(), "--wait", "3"}, dir_ / "plain.log");
    // 0.5 + 3 s plus process start and teardown on a loaded 2-core machine.
    EXPECT_EQ(late.wait(15s), 4) << late.log();
    EXPECT_EQ(plain.wait(15s), 4) << plain.log();
    const bool said = plain.log().find("took this node's HELLO within 3 s") != std::string::npos ||
                      plain.log().find("no answer from a coordinator") != std::string::npos;
    EXPECT_TRUE(said) << plain.log();
    Process dem = dem_node(endpoint(), "dem");
    const auto r = finish_run(coord, dir_, 60s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_EQ(dem.wait(10s), 0) << dem.log();
}

// A second network namespace joined to this one by a veth pair: "another host" at `peer`,
// reaching this one at `local`. Needs root (CAP_NET_ADMIN) and iproute2; ok() says whether it
// could be made.
class OtherHost {
  public:
    OtherHost() : name_("gw" + std::to_string(::getpid() % 100000)) {
        const std::string net = "10.213." + std::to_string(::getpid() % 250) + ".";
        local = net + "1";
        peer = net + "2";
        const std::string a = name_ + "a", b = name_ + "b", in = "ip netns exec " + name_ + " ";
        ok_ = run("ip netns add " + name_) &&
              run("ip link add " + a + " type veth peer name " + b) &&
              run("ip link set " + b + " netns " + name_) &&
              run("ip addr add " + local + "/24 dev " + a) && run("ip link set " + a + " up") &&
              run(in + "ip addr add " + peer + "/24 dev " + b) &&
              run(in + "ip link set " + b + " up") && run(in + "ip link set lo up");
    }
    ~OtherHost() { run("ip netns del " + name_); }  // the veth pair goes with it
    bool ok() const { return ok_; }
    // The prefix that runs a command there.
    std::vector<std::string> exec() const { return {"/usr/sbin/ip", "netns", "exec", name_}; }
    std::string local, peer;

  private:
    static bool run(const std::string& command) {
        return std::system((command + " >/dev/null 2>&1").c_str()) == 0;
    }
    std::string name_;
    bool ok_ = false;
};

// As OnlyAnAuthorizedKeyJoins, from another network namespace over a veth pair (a network the
// coordinator's endpoint is bound to, not loopback): a node without the key (fault_node, plain,
// saying Hello with protocol major 2) is never welcomed, nor is one with an unauthorized key,
// whose attempt is logged with its address; the authorized node joins and the run ends well.
TEST_F(CurveTest, OnlyAnAuthorizedKeyJoinsFromAnotherNetworkNamespace) {
    OtherHost other;
    if (!other.ok())
        GTEST_SKIP() << "cannot create a network namespace with a veth pair (needs root and "
                        "iproute2); the loopback test OnlyAnAuthorizedKeyJoins covers CURVE";
    Process coord =
        start_coordinator(dir_, write_scene(dir_, scene("tcp://" + other.local + ":*")));
    ASSERT_TRUE(log_shows("coordinator at ")) << log();
    const std::string ep = endpoint();
    auto plain_argv = other.exec();
    plain_argv.insert(plain_argv.end(), {bin("fault_node"), "--connect", ep, "--role", "dem",
                                         "--protocol-major", "2", "--wait", "3"});
    Process plain(plain_argv, dir_ / "plain.log");
    Process intruder = dem_node(ep, "intruder", other.exec());
    ASSERT_TRUE(log_shows("a connection from " + other.peer + " with CURVE key " +
                          read_file(dir_ / "intruder.pub").substr(0, 40) + ": key not authorized"))
        << log();
    EXPECT_EQ(plain.wait(20s), 4) << plain.log();  // no Welcome, nor a Reject
    EXPECT_EQ(intruder.wait(20s), 4) << intruder.log();
    Process dem = dem_node(ep, "dem", other.exec());
    const auto r = finish_run(coord, dir_, 60s);
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_EQ(dem.wait(10s), 0) << dem.log();
    ASSERT_EQ(r.summary["nodes"].size(), 1u);
    EXPECT_EQ(r.log.find("speaks protocol 2"), std::string::npos) << r.log;
    EXPECT_TRUE(logs_failed_handshake(r.log, ep)) << r.log;
}

// ------------------------------------------------ lost and repeated messages of a real node

// heartbeat_timeout 1 s, progress_timeout 20 s: a loss must be named within the first.
constexpr double kHeartbeatTimeout = 1.0;
constexpr double kMargin = 3.0;  // process start and teardown on a loaded 2-core machine

struct LossCase {
    std::string name, fault, said;
};

void PrintTo(const LossCase& c, std::ostream* os) {
    *os << "--fault " << c.fault;
}

class LostMessage : public WireTest, public ::testing::WithParamInterface<LossCase> {};

TEST_P(LostMessage, IsReportedForWhatItIsWithinTheHeartbeatTimeout) {
    const auto& c = GetParam();
    std::ostringstream nodes;
    nodes << ", heartbeat_timeout: " << kHeartbeatTimeout << ", progress_timeout: 20";
    Process coord = start(scene_text(nodes.str()), "--fault " + c.fault);
    const auto r = finish_run(coord, dir_, 40s);
    ASSERT_EQ(r.code, 3) << r.log;
    EXPECT_NE(r.log.find(c.said), std::string::npos) << r.log;
    EXPECT_EQ(r.log.find("hung"), std::string::npos) << r.log;
    EXPECT_LT(r.seconds, kHeartbeatTimeout + kMargin) << r.log;
}

// A real node whose outputs take 1.5 s, three times the half heartbeat timeout (0.5 s) after
// which an idle node's missing Advanced counts as lost: its heartbeats say busy until the
// Advanced has gone, so the run ends well, and nothing is called lost.
TEST_F(WireTest, SlowOutputsAreNotMistakenForALostAdvanced) {
    std::ostringstream nodes;
    nodes << ", heartbeat_timeout: " << kHeartbeatTimeout << ", progress_timeout: 20";
    Process coord =
        start_coordinator(dir_, write_scene(dir_, scene_text(nodes.str())),
                          {"--dem-node", bin("slow_output_node") + " --output-delay 1.5", "--set",
                           "scene.duration=0.0002"});
    const auto r = finish_run(coord, dir_, 60s);
    EXPECT_EQ(r.code, 0) << r.log;
    EXPECT_EQ(r.log.find("was lost"), std::string::npos) << r.log;
}

INSTANTIATE_TEST_SUITE_P(
    Wire, LostMessage,
    ::testing::Values(LossCase{"DuplicatedAdvanced", "duplicate@20",
                               "(a duplicated message: number"},
                      LossCase{"DroppedAdvance", "drop-advance@20", "the ADVANCE to it was lost"},
                      LossCase{"DroppedAdvanced", "drop-advanced@20", "its ADVANCED was lost"}),
    [](const auto& param_info) { return param_info.param.name; });

}  // namespace
}  // namespace granair::testing
