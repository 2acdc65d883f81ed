// The node connections: endpoint, children, heartbeats, liveness, Hellos, shutdown
// (node_links.hpp).
#include "coordinator/node_links.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <map>
#include <thread>

#include "common/core/check.hpp"
#include "common/core/log.hpp"
#include "common/messaging/curve.hpp"
#include "common/messaging/shm_pool.hpp"
#include "common/messaging/spawn_secret.hpp"
#include "coordinator/fault.hpp"
#include "coordinator/handshake.hpp"
#include "coordinator/stale_reclaim.hpp"
#include "coordinator/wire_guard.hpp"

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

// A routing id as a log can show it: as is when printable, else in hex (ZeroMQ gives an
// anonymous peer 5 binary bytes).
std::string printable(const std::string& id) {
    const bool text = !id.empty() && std::all_of(id.begin(), id.end(), [](unsigned char c) {
        return c >= 0x20 && c < 0x7f;
    });
    if (text) return id.size() <= 64 ? id : id.substr(0, 64) + "...";
    std::string hex = "0x";
    for (std::size_t i = 0; i < std::min<std::size_t>(id.size(), 32); ++i) {
        static const char* digits = "0123456789abcdef";
        hex += digits[static_cast<unsigned char>(id[i]) >> 4];
        hex += digits[static_cast<unsigned char>(id[i]) & 15];
    }
    return hex;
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
    messaging::SocketOptions options;
    options.max_frame_bytes = max_frame_bytes(scene_);
    if (!scene_.nodes.curve_secret_key.empty()) {
        // Every connection is authenticated by its client key (the ZAP handler, bound before
        // the socket) and encrypted.
        const auto keys = load_curve_keys(scene_.nodes);
        options.curve_secret_key = keys.server.secret_key;
        zap_ = std::make_unique<messaging::ZapHandler>(
            context_, keys.authorized, [](const std::string& what) {
                static core::BoundedCount refused(StrangerLog::kFirstLines, 100);
                if (const auto n = refused.count())
                    core::log_warn("refused ", what, " (", n, " refused so far)");
            });
        core::log_info("CURVE: ", keys.authorized.size(), " authorized node key(s) from ",
                       scene_.nodes.curve_authorized_keys);
    }
    endpoint_ = std::make_unique<messaging::Endpoint>(
        messaging::Endpoint::bind_router(context_, ep, "coordinator", options));
    if (zap_) {
        // A peer without CURVE fails before ZAP is asked: logged here, bounded as above.
        handshakes_ = std::make_unique<messaging::HandshakeMonitor>(
            context_, endpoint_->raw_socket(), [](const std::string& what) {
                static core::BoundedCount failed(StrangerLog::kFirstLines, 100);
                if (const auto n = failed.count())
                    core::log_warn("refused ", what, " (", n, " failed handshakes so far)");
            });
    }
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
    // Each child gets its own secret: the Hello that repeats it is that child's, whatever pid
    // it claims.
    std::string secret = make_spawn_secret();
    spawned_.push_back(std::make_unique<ChildProcess>(
        argv,
        std::vector<std::string>{std::string(messaging::kSpawnSecretVariable) + "=" + secret}));
    secrets_[spawned_.back()->pid()] = std::move(secret);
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
        // Idle by its heartbeats and silent on its command connection while the coordinator
        // waits on it: the Advance never reached it, or its Advanced never came. Half the
        // heartbeat timeout leaves room for a heartbeat sent before the Advance arrived, and
        // for data still streaming in.
        if (n->state() == NodeState::advancing && n->idle_in_advance &&
            now - *n->idle_in_advance > silence / 2) {
            // Its tick tells which was lost, unless the Advance does not move it (tick 0).
            const char* lost = n->target() == n->tick      ? "the ADVANCE to it or its ADVANCED"
                               : n->hb_tick >= n->target() ? "its ADVANCED"
                                                           : "the ADVANCE to it";
            fail(*n, core::detail::concat(
                         n->label(), "'s heartbeats have said for ",
                         seconds(now - *n->idle_in_advance), " s that it is idle at tick ",
                         n->hb_tick, " while the coordinator waits for its ADVANCED to tick ",
                         n->target(), ": ", lost, " was lost (nodes.heartbeat_timeout ",
                         scene_.nodes.heartbeat_timeout, " s)"));
        }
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
    if (n.state() != NodeState::advancing || hb.busy())
        n.idle_in_advance.reset();
    else if (!n.idle_in_advance)
        n.idle_in_advance = Clock::now();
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
                strangers_.dropped("a malformed message from peer " + printable(r.peer) +
                                   ", not a node of this run: " + r.error);
                continue;
            }
            // It broke the protocol: it is not asked to shut down politely.
            fail(*n, core::detail::concat(n->label(), " sent a malformed message at tick ", n->tick,
                                          ", while ", n->doing(), ": ", r.error));
        }
        if (n) {
            n->last_heard = Clock::now();
            ++n->messages_from;
            if (!hb_peer) n->idle_in_advance.reset();  // it is sending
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
            if (!on_hello(r.peer, r.message)) continue;
            return {Event::Kind::hello, nullptr, {}};
        }
        if (!n) {
            strangers_.dropped("a " + type_name(r.message.type()) + " from peer " +
                               printable(r.peer) + ", not a node of this run");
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

bool NodeLinks::on_hello(const std::string& peer, const Message& m) {
    const std::string from = "a HELLO from peer " + printable(peer);
    if (by_identity(peer)) {
        Node& n = *by_identity(peer);
        fail(n, n.label() + " said HELLO again at tick " + std::to_string(n.tick) + ", while " +
                    n.doing());
    }
    v1::Hello hello;
    try {
        hello = m.parse<v1::Hello>();
    } catch (const messaging::ProtocolError&) {
        strangers_.dropped(from + " whose payload does not parse");
        return false;
    }
    const std::string claims = from + " (claiming node '" + hello.node_name() + "', pid " +
                               std::to_string(hello.pid()) + ")";
    // Hello is the first message: it has no arrays, and a segment it names is never mapped.
    if (!m.arrays.empty()) {
        strangers_.dropped(claims + " with array frames, which a HELLO never has");
        return false;
    }
    // A spawned run admits only the processes it started, each by its own secret.
    const bool spawning = scene_.nodes.launch == config::Launch::spawn;
    ChildProcess* child = nullptr;
    for (auto& c : spawned_) {
        const auto it = secrets_.find(c->pid());
        if (it != secrets_.end() && secrets_match(hello.spawn_secret(), it->second))
            child = c.get();
    }
    if (spawning && !child) {
        strangers_.dropped(claims + (hello.spawn_secret().empty() ? " without" : " with a wrong") +
                           " secret: it is not a node this coordinator spawned");
        v1::Reject rj;
        rj.set_reason("not a node this coordinator spawned (no matching " +
                      std::string(messaging::kSpawnSecretVariable) + ")");
        endpoint_->send(v1::REJECT, rj, clock_tick_, {}, peer);
        endpoint_->forget_peer(peer);
        return false;
    }
    if (handshake_done_ && !spawning) {
        // An external run cannot tell a late node from a stranger: neither may end the run.
        strangers_.dropped(claims + ": the run has already started");
        v1::Reject rj;
        rj.set_reason("the run has already started");
        endpoint_->send(v1::REJECT, rj, clock_tick_, {}, peer);
        endpoint_->forget_peer(peer);
        return false;
    }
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
        return true;
    }
    auto node = std::make_unique<Node>();
    node->role = hello.role();
    node->name = hello.node_name().empty() ? role_label(hello.role()) : hello.node_name();
    node->identity = peer;
    node->pid = hello.pid();
    node->host = hello.host();
    node->software = hello.software();
    node->consumes.assign(hello.capabilities().consumes().begin(),
                          hello.capabilities().consumes().end());
    if (child) {
        // Adopt the child: its exit is now this node's, and its pid is the one known for
        // certain (the Hello's is only claimed).
        // A node started under mpirun is its rank 0, below the child: its pid is certain
        // when /proc shows it there, and it names the node's shared-memory segments.
        if (hello.pid() != child->pid() &&
            child->is_self_or_descendant(static_cast<pid_t>(hello.pid()))) {
            node->pid = hello.pid();
            core::log_info("node '", hello.node_name(), "' is pid ", hello.pid(), ", below ",
                           child->program(), " (pid ", child->pid(), ")");
        } else {
            if (hello.pid() != child->pid())
                core::log_warn("node '", hello.node_name(), "' claims pid ", hello.pid(),
                               "; it is the child with pid ", child->pid());
            node->pid = child->pid();
        }
        secrets_.erase(child->pid());  // one Hello per secret
        for (auto& c : spawned_)
            if (c.get() == child) node->child = std::move(c);
        std::erase_if(spawned_, [](const auto& c) { return !c; });
    }
    node->last_heard = node->last_progress = Clock::now();
    ++node->messages_from;  // the Hello
    core::log_info(node->label(), " joined: ", node->software, " on ", node->host);
    Node& ref = *node;
    nodes_.push_back(std::move(node));
    const auto w = welcome(scene_, run_id_, endpoint_->endpoint(), hello.host() == host_name());
    // It may share its own segments only ("/granair-<pid>-<n>", shm_pool.hpp).
    if (w.shared_memory())
        endpoint_->allow_shared_memory(peer, "/granair-" + std::to_string(ref.pid) + "-");
    send(ref, v1::WELCOME, w);
    return true;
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
        // A node that did not end cleanly may have left shared-memory segments. Only a child's
        // pid is known for certain: an external node's Hello only claims one, which may be
        // another process's, whose segments are not the coordinator's to remove.
        if (!n->counters && n->child && n->child->exited()) messaging::remove_segments_of(n->pid);
    }
    for (auto& c : spawned_)
        c->wait_or_kill(500ms);
    strangers_.flush();
    if (!ipc_dir_.empty()) {
        std::error_code ec;
        std::filesystem::remove_all(ipc_dir_, ec);
    }
}

}  // namespace granair::coordinator
