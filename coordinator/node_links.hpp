#pragma once
// NodeLinks: the coordinator's side of every node connection, and the node processes it
// started. It binds the ROUTER endpoint, starts node programs, admits the nodes that say Hello
// (handshake.hpp), sends and forwards their messages, sends heartbeats, and watches every node
// for the faults of docs/architecture.md ("Fault handling"): a child that ends, silence past
// nodes.heartbeat_timeout, no progress past nodes.progress_timeout inside an Advance, a
// malformed message, an Error. At the end it shuts the nodes down and reaps the children.
//
// Call order: open(); expect() the roles the scene needs; spawn() each node program (or none,
// for nodes started by hand); then next_event() in the handshake, the setup and each Advance
// (end_handshake() once every node has joined), send() / forward() as the schedule says;
// shutdown(); reap(). One thread.
//
// Faults end the run: they throw RunError naming the node, its pid, the tick and what it was
// doing, after marking the node gone. A deadline that passes is not a fault of this layer: it
// is an event, and the caller says what it means.
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/config/scene.hpp"
#include "common/messaging/curve.hpp"
#include "common/messaging/endpoint.hpp"
#include "coordinator/child_process.hpp"
#include "coordinator/node.hpp"
#include "coordinator/wire_guard.hpp"

namespace google::protobuf {
class MessageLite;
}

namespace granair::coordinator {

struct Event {
    enum class Kind {
        message,   // `node` sent `message` (neither a heartbeat, a Hello nor an Error)
        hello,     // a Hello was handled: a node joined, or was refused and the run goes on
        deadline,  // the deadline passed before anything else happened
    };
    Kind kind = Kind::message;
    Node* node = nullptr;  // with message
    messaging::Message message;
};

class NodeLinks {
  public:
    NodeLinks(const config::Scene& scene, std::string run_id);
    ~NodeLinks();
    NodeLinks(const NodeLinks&) = delete;
    NodeLinks& operator=(const NodeLinks&) = delete;

    // Binds nodes.endpoint (external nodes), tcp://127.0.0.1:* (nodes.transport: tcp) or an
    // ipc:// socket in a fresh /tmp/granair-XXXXXX folder. Throws core::Error.
    void open();
    // The endpoint bound ("" before open()).
    std::string endpoint() const;

    // The roles the scene needs; a Hello of another role is refused.
    void expect(std::set<v1::Role> roles) { expected_ = std::move(roles); }
    const std::set<v1::Role>& expected() const { return expected_; }
    // Starts a node program (argv[0] a path) and returns its pid; it joins when it says Hello.
    // Throws core::Error if it cannot start.
    pid_t spawn(const std::vector<std::string>& argv);
    // From now on every Hello is refused ("the run has already started").
    void end_handshake() { handshake_done_ = true; }

    // The tick messages are stamped with (the coordinator's clock).
    void set_clock_tick(std::int64_t tick) { clock_tick_ = tick; }

    // The next event, handling heartbeats, Hellos and liveness on the way; waits until
    // `deadline`, or for ever when nullopt. Throws RunError on every fault (and on SIGINT /
    // SIGTERM, with status "interrupted").
    Event next_event(std::optional<Clock::time_point> deadline);

    // Sends to / forwards to node n. A node whose connection is gone ends the run (RunError,
    // naming how its process ended when it did).
    void send(Node& n, v1::MessageType type, const google::protobuf::MessageLite& payload);
    void forward(Node& to, const messaging::Message& m);

    // Every node that joined, in the order it joined.
    const std::vector<std::unique_ptr<Node>>& nodes() const { return nodes_; }
    // The node of `role`; RunError if none joined.
    Node& node(v1::Role role);

    // Sends Shutdown{reason} to every node that is not gone, and waits up to `grace` for each
    // Bye (its counters go to the summary). A node that does not answer is warned about.
    void shutdown(const std::string& reason, Clock::duration grace);
    // Reaps every child: a node that said Bye gets 2 s to exit, any other 0.3 s (0.5 s for a
    // program that never joined), then SIGKILL; removes the shared-memory segments of a node
    // that did not end cleanly, and the ipc folder.
    void reap();

    // The endpoint's counters ({} before open()).
    messaging::ChannelStats stats() const;

  private:
    Node* by_identity(const std::string& identity);
    void check_interrupt() const;
    void check_children();
    void check_liveness();
    void send_heartbeats();
    // Admits or refuses a Hello; false when it was dropped as a stranger's (logged, bounded).
    bool on_hello(const std::string& peer, const messaging::Message& m);
    [[noreturn]] void disconnected(Node& n, const std::string& doing);

    const config::Scene& scene_;
    std::string run_id_;
    std::map<pid_t, std::string> secrets_;  // of the spawned children not yet joined, by pid
    StrangerLog strangers_;
    messaging::Context context_;
    std::unique_ptr<messaging::ZapHandler> zap_;  // with nodes.curve; outlives endpoint_
    std::unique_ptr<messaging::Endpoint> endpoint_;
    std::unique_ptr<messaging::HandshakeMonitor> handshakes_;  // with nodes.curve; dies first
    std::string ipc_dir_;
    std::set<v1::Role> expected_;
    std::vector<std::unique_ptr<ChildProcess>> spawned_;  // not yet adopted by a Node
    std::vector<std::unique_ptr<Node>> nodes_;
    bool handshake_done_ = false;
    std::int64_t clock_tick_ = 0;
    Clock::time_point next_heartbeat_{};
};

}  // namespace granair::coordinator
