// The node connections: endpoint, children, heartbeats, liveness, Hellos, shutdown
// (node_links.hpp).
#include "coordinator/node_links.hpp"

#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <map>
#include <thread>

#include "common/core/check.hpp"
#include "common/core/log.hpp"
#include "common/messaging/shm_pool.hpp"
#include "coordinator/fault.hpp"
#include "coordinator/handshake.hpp"
#include "coordinator/stale_reclaim.hpp"

namespace granair::coordinator {
namespace {

using namespace std::chrono_literals;
using messaging::Message;
using messaging::type_name;

std::string host_name() {
    char buf[256] = {};
    ::gethostname(buf, sizeof buf - 1);
    return buf;
}

}  // namespace

NodeLinks::NodeLinks(const config::Scene& scene, std::string run_id)
    : scene_(scene), run_id_(std::move(run_id)) {}

NodeLinks::~NodeLinks() = default;

void NodeLinks::open() {
    std::string ep;
    if (scene_.nodes.launch == config::Launch::external) {
        ep = scene_.nodes.endpoint;
    } else if (scene_.nodes.transport == config::Transport::tcp) {
        ep = "tcp://127.0.0.1:*";
    } else {
        char dir[] = "/tmp/granair-XXXXXX";
        core::check(::mkdtemp(dir) != nullptr,
                    "cannot create a directory for the ipc endpoint: ", std::strerror(errno));
        ipc_dir_ = dir;
        mark_ipc_dir(ipc_dir_);  // so that a later run can reclaim it if this one is killed
        ep = "ipc://" + ipc_dir_ + "/coordinator.sock";
    }
    endpoint_ = std::make_unique<messaging::Endpoint>(
        messaging::Endpoint::bind_router(context_, ep, "coordinator"));
    endpoint_->set_run_id(run_id_);
    endpoint_->expect_run_id(run_id_);
    endpoint_->set_checksum_arrays(checksum_arrays(scene_.nodes.checksum_arrays, ep));
}

std::string NodeLinks::endpoint() const {
    return endpoint_ ? endpoint_->endpoint() : "";
}

messaging::ChannelStats NodeLinks::stats() const {
    return endpoint_ ? endpoint_->stats() : messaging::ChannelStats{};
}

pid_t NodeLinks::spawn(const std::vector<std::string>& argv) {
    spawned_.push_back(std::make_unique<ChildProcess>(argv));
    return spawned_.back()->pid();
}

Node* NodeLinks::by_identity(const std::string& identity) {
    for (auto& n : nodes_)
        if (n->identity == identity) return n.get();
    return nullptr;
}

Node& NodeLinks::node(v1::Role role) {
    for (auto& n : nodes_)
        if (n->role == role) return *n;
    throw RunError(std::string("no ") + role_label(role) + " node");
}

void NodeLinks::check_interrupt() const {
    if (int sig = pending_interrupt())
        throw RunError(core::detail::concat("interrupted by signal ", sig, " (", ::strsignal(sig),
                                            ") at tick ", clock_tick_),
                       "interrupted");
}

// Children that ended: a node's (named, with what it was doing) or one not yet joined.
void NodeLinks::check_children() {
    for (auto& n : nodes_) {
        if (n->child && !n->gone() && n->child->poll())
            fail(*n, n->label() + " " + n->child->describe_exit() + " at tick " +
                         std::to_string(n->tick) + ", while " + n->doing());
    }
    for (auto& c : spawned_) {
        if (c->poll())
            throw RunError("the node program '" + c->program() + "' (pid " +
                           std::to_string(c->pid()) + ") " + c->describe_exit() +
                           " before its handshake");
    }
}

void NodeLinks::check_liveness() {
    const auto now = Clock::now();
    const auto silence = std::chrono::duration<double>(scene_.nodes.heartbeat_timeout);
    const auto stall = std::chrono::duration<double>(scene_.nodes.progress_timeout);
    for (auto& n : nodes_) {
        if (n->gone()) continue;
        if (now - n->last_heard > silence)
            fail(*n,
                 core::detail::concat(n->label(), " sent nothing, not even a heartbeat, for ",
                                      seconds(now - n->last_heard), " s (nodes.heartbeat_timeout ",
                                      scene_.nodes.heartbeat_timeout, " s) at tick ", n->tick,
                                      ", while ", n->doing(), ": it is dead or frozen"));
        if (n->busy() && now - n->last_progress > stall)
            fail(*n, core::detail::concat(
                         n->label(), " made no progress for ", seconds(now - n->last_progress),
                         " s (nodes.progress_timeout ", scene_.nodes.progress_timeout,
                         " s) at tick ", n->hb_tick, ", substep ", n->hb_substep, ", while ",
                         n->doing(), ": it is hung"));
    }
}

void NodeLinks::send_heartbeats() {
    const auto now = Clock::now();
    if (now < next_heartbeat_) return;
    next_heartbeat_ = now + after(scene_.nodes.heartbeat_interval);
    v1::Heartbeat hb;
    hb.set_tick(clock_tick_);
    for (auto& n : nodes_)
        if (!n->gone())
            endpoint_->send(v1::HEARTBEAT, hb, clock_tick_, {},
                            n->identity + std::string(messaging::kHeartbeatSuffix));
}

namespace {
void on_heartbeat(Node& n, const Message& m) {
    const auto hb = m.parse<v1::Heartbeat>();
    n.hb_busy = hb.busy();
    n.hb_total = hb.substeps_total();
    if (hb.tick() != n.hb_tick || hb.substep() != n.hb_substep) {
        n.hb_tick = hb.tick();
        n.hb_substep = hb.substep();
        n.last_progress = Clock::now();
    }
}
}  // namespace

Event NodeLinks::next_event(std::optional<Clock::time_point> deadline) {
    while (true) {
        check_interrupt();
        check_children();
        send_heartbeats();
        if (deadline && Clock::now() > *deadline) return {Event::Kind::deadline, nullptr, {}};
        auto r = endpoint_->receive(20ms);
        if (r.status == messaging::ReceiveStatus::timeout) {
            // Silence is judged only when nothing is waiting to be read: after the
            // coordinator itself was busy (writing a large frame), the nodes' heartbeats
            // are still queued and must not count as silence.
            check_liveness();
            continue;
        }
        const auto& suffix = messaging::kHeartbeatSuffix;
        const bool hb_peer = r.peer.size() > suffix.size() && r.peer.ends_with(suffix);
        Node* n = by_identity(hb_peer ? r.peer.substr(0, r.peer.size() - suffix.size()) : r.peer);
        if (r.status == messaging::ReceiveStatus::malformed) {
            if (!n) {
                core::log_warn("ignored a malformed message from an unknown peer: ", r.error);
                continue;
            }
            // It broke the protocol: it is not asked to shut down politely.
            fail(*n, core::detail::concat(n->label(), " sent a malformed message at tick ", n->tick,
                                          ", while ", n->doing(), ": ", r.error));
        }
        if (n) {
            n->last_heard = Clock::now();
            ++n->messages_from;
        }
        if (hb_peer) {
            if (n && r.message.type() == v1::HEARTBEAT) {
                try {
                    on_heartbeat(*n, r.message);
                } catch (const messaging::ProtocolError& e) {
                    fail(*n, e.what());
                }
            }
            continue;
        }
        if (r.message.type() == v1::HELLO) {
            on_hello(r.peer, r.message);
            return {Event::Kind::hello, nullptr, {}};
        }
        if (!n) {
            core::log_warn("ignored a ", type_name(r.message.type()), " from unknown peer '",
                           r.peer, "'");
            continue;
        }
        if (r.message.type() == v1::ERROR) {
            const auto e = r.message.parse<v1::Error>();
            fail(*n, core::detail::concat(n->label(), " failed at tick ", e.tick(), ", while ",
                                          n->doing(), ": ", e.reason()));
        }
        return {Event::Kind::message, n, std::move(r.message)};
    }
}

void NodeLinks::on_hello(const std::string& peer, const Message& m) {
    const auto hello = m.parse<v1::Hello>();
    std::map<v1::Role, std::string> joined;
    for (auto& n : nodes_)
        joined.emplace(n->role, n->name);
    const Admission a =
        admit_hello(scene_, hello, m.envelope.protocol_major(), expected_, joined, handshake_done_);
    if (a.verdict != Admission::Verdict::admit) {
        v1::Reject rj;
        rj.set_reason(a.reason);
        endpoint_->send(v1::REJECT, rj, clock_tick_, {}, peer);
        endpoint_->forget_peer(peer);
        core::log_warn("refused node '", hello.node_name(), "': ", a.reason);
        if (a.verdict == Admission::Verdict::refuse_and_end) throw RunError(a.reason);
        return;
    }
    auto node = std::make_unique<Node>();
    node->role = hello.role();
    node->name = hello.node_name().empty() ? role_label(hello.role()) : hello.node_name();
    node->identity = peer;
    node->pid = hello.pid();
    node->host = hello.host();
    node->software = hello.software();
    for (auto& c : spawned_)
        if (c->pid() == hello.pid() && !c->exited()) {
            // Adopt the child: its exit is now this node's.
            node->child = std::move(c);
        }
    std::erase_if(spawned_, [](const auto& c) { return !c; });
    node->last_heard = node->last_progress = Clock::now();
    ++node->messages_from;  // the Hello
    core::log_info(node->label(), " joined: ", node->software, " on ", node->host);
    Node& ref = *node;
    nodes_.push_back(std::move(node));
    send(ref, v1::WELCOME,
         welcome(scene_, run_id_, endpoint_->endpoint(), hello.host() == host_name()));
}

// The peer's connection is gone: if its process ended, say how (it is being reaped while its
// socket closes); otherwise report the lost connection.
void NodeLinks::disconnected(Node& n, const std::string& doing) {
    const auto until = Clock::now() + 500ms;
    while (n.child && Clock::now() < until) {
        check_children();
        std::this_thread::sleep_for(5ms);  // waiting for the kernel to reap, not a socket
    }
    fail(n, n.label() + " is no longer connected (" + doing + ")");
}

void NodeLinks::send(Node& n, v1::MessageType type, const google::protobuf::MessageLite& payload) {
    if (!endpoint_->send(type, payload, clock_tick_, {}, n.identity))
        disconnected(n, "sending " + type_name(type));
    ++n.messages_to;
}

void NodeLinks::forward(Node& to, const Message& m) {
    if (!endpoint_->forward(m, to.identity)) disconnected(to, "forwarding " + type_name(m.type()));
    ++to.messages_to;
}

void NodeLinks::shutdown(const std::string& reason, Clock::duration grace) {
    if (!endpoint_) return;
    v1::Shutdown s;
    s.set_reason(reason);
    std::set<Node*> waiting;
    for (auto& n : nodes_) {
        if (n->gone()) continue;
        n->set_state(NodeState::shutting_down);
        if (endpoint_->send(v1::SHUTDOWN, s, clock_tick_, {}, n->identity)) {
            ++n->messages_to;
            waiting.insert(n.get());
        }
    }
    const auto deadline = Clock::now() + grace;
    while (!waiting.empty() && Clock::now() < deadline) {
        auto r = endpoint_->receive(20ms);
        if (r.status != messaging::ReceiveStatus::message) continue;
        Node* n = by_identity(r.peer);
        if (!n || !waiting.count(n)) continue;
        ++n->messages_from;
        if (r.message.type() == v1::BYE) {
            n->counters = r.message.parse<v1::Bye>().counters();
            n->set_state(NodeState::gone);
            waiting.erase(n);
        }
        for (auto& c : spawned_)
            (void)c->poll();
    }
    for (Node* n : waiting)
        core::log_warn(n->label(), " did not acknowledge the shutdown in time");
}

// A node that said Bye gets time to exit by itself; one that failed (or never answered the
// shutdown) is killed soon.
void NodeLinks::reap() {
    for (auto& n : nodes_) {
        if (n->child) n->child->wait_or_kill(n->counters ? 2000ms : 300ms);
        // A node that did not end cleanly may have left shared-memory segments.
        if (!n->counters && n->pid > 0 && (!n->child || n->child->exited()))
            messaging::remove_segments_of(n->pid);
    }
    for (auto& c : spawned_)
        c->wait_or_kill(500ms);
    if (!ipc_dir_.empty()) {
        std::error_code ec;
        std::filesystem::remove_all(ipc_dir_, ec);
    }
}

}  // namespace granair::coordinator
