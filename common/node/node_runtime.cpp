#include "common/node/node_runtime.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>

#include <chrono>
#include <optional>
#include <random>
#include <thread>

#include "common/core/log.hpp"
#include "common/messaging/build_id.hpp"
#include "common/messaging/curve.hpp"
#include "common/messaging/endpoint.hpp"
#include "common/messaging/message.hpp"
#include "common/messaging/spawn_secret.hpp"
#include "common/node/trace.hpp"

namespace granair::node {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string unique_identity(const std::string& name) {
    std::random_device rd;
    return core::detail::concat(name, "-", ::getpid(), "-", std::hex, rd());
}

std::string host_name() {
    char buf[256] = {};
    ::gethostname(buf, sizeof buf - 1);
    return buf;
}

// Both connections' options: CURVE when the node was given keys.
messaging::SocketOptions socket_options(const NodeOptions& opt) {
    messaging::SocketOptions o;
    if (opt.curve_key.empty() && opt.server_key.empty()) return o;
    core::check(!opt.curve_key.empty() && !opt.server_key.empty(),
                "--curve-key and --server-key go together");
    const auto keys = messaging::read_secret_key(opt.curve_key);
    o.curve_secret_key = keys.secret_key;
    o.curve_public_key = keys.public_key;
    o.curve_server_key = messaging::read_public_key(opt.server_key);
    return o;
}

// The heartbeat connection: sends the node's progress every interval and watches that the
// coordinator is still there (it sends heartbeats too). Owns its own socket and thread.
class HeartbeatThread {
  public:
    HeartbeatThread(messaging::Context& ctx, const NodeOptions& opt, const std::string& identity,
                    const std::string& run_id, const v1::Welcome& welcome, Progress& progress)
        : progress_(progress) {
        endpoint_ = std::make_unique<messaging::Endpoint>(messaging::Endpoint::connect_dealer(
            ctx, opt.endpoint, identity + std::string(messaging::kHeartbeatSuffix), opt.name,
            socket_options(opt)));
        endpoint_->set_run_id(run_id);
        interval_ = std::chrono::duration<double>(welcome.heartbeat_interval_s());
        timeout_ = std::chrono::duration<double>(welcome.coordinator_timeout_s());
        // A heartbeat that no connection takes is dropped after one interval, so the loop
        // keeps listening and notices the coordinator's silence.
        endpoint_->set_send_timeout(
            std::chrono::duration_cast<std::chrono::milliseconds>(interval_) + 1ms);
        thread_ = std::thread([this] { loop(); });
    }
    ~HeartbeatThread() { stop(); }
    void stop() {
        stop_ = true;
        if (thread_.joinable()) thread_.join();
    }
    bool coordinator_lost() const { return lost_; }
    messaging::ChannelStats stats() const { return endpoint_->stats(); }  // after stop()

  private:
    void loop() {
        auto last_heard = Clock::now();
        auto next_send = Clock::now();
        while (!stop_) {
            if (Clock::now() >= next_send) {
                v1::Heartbeat hb;
                hb.set_tick(progress_.tick());
                hb.set_substep(progress_.substep());
                hb.set_substeps_total(progress_.total());
                hb.set_busy(progress_.busy());
                endpoint_->send(v1::HEARTBEAT, hb, progress_.tick());
                next_send += std::chrono::duration_cast<Clock::duration>(interval_);
            }
            auto r = endpoint_->receive(20ms);
            if (r.status != messaging::ReceiveStatus::timeout) last_heard = Clock::now();
            if (Clock::now() - last_heard > timeout_ && !lost_) {
                core::log_error("the coordinator sent nothing for ", timeout_.count(),
                                " s: stopping");
                lost_ = true;
                progress_.cancel();
            }
        }
    }
    Progress& progress_;
    std::unique_ptr<messaging::Endpoint> endpoint_;
    std::chrono::duration<double> interval_{0.2}, timeout_{10};
    std::atomic<bool> stop_{false}, lost_{false};
    std::thread thread_;
};

// A message no connection to the coordinator took within the send timeout.
struct CoordinatorGone {
    std::string message;
};

class Runner {
  public:
    Runner(const NodeOptions& opt, NodeSolver& solver)
        : opt_(opt), solver_(solver), identity_(unique_identity(opt.name)) {}

    int run() {
        const auto started = Clock::now();
        if (!opt_.trace_path.empty()) {
            trace_ = std::make_unique<Trace>(opt_.trace_path, opt_.name);
            trace_->header(::getpid());
        }
        endpoint_ = std::make_unique<messaging::Endpoint>(messaging::Endpoint::connect_dealer(
            ctx_, opt_.endpoint, identity_, opt_.name, socket_options(opt_)));
        int code = handshake();
        if (code != exit_ok) return code;
        heartbeat_ =
            std::make_unique<HeartbeatThread>(ctx_, opt_, identity_, run_id_, welcome_, progress_);
        try {
            code = serve();
        } catch (const CoordinatorGone& gone) {
            core::log_error("the coordinator took no ", gone.message, " for ",
                            welcome_.coordinator_timeout_s(), " s: stopping");
            code = exit_lost;
        }
        heartbeat_->stop();
        if (code == exit_ok) {
            v1::Bye bye;
            auto* c = bye.mutable_counters();
            messaging::ChannelStats s = endpoint_->stats();
            s += heartbeat_->stats();
            c->set_compute_s(compute_s_);
            c->set_steps(solver_.steps());
            c->set_messages_sent(s.messages_sent + 1);  // + this Bye
            c->set_messages_received(s.messages_received);
            c->set_bytes_sent(s.bytes_sent);
            c->set_bytes_received(s.bytes_received);
            c->set_messaging_s(s.messaging_s);
            c->set_serialization_s(s.serialization_s);
            c->set_wall_s(std::chrono::duration<double>(Clock::now() - started).count());
            try {
                send(v1::BYE, bye, {});
            } catch (const CoordinatorGone&) {
                core::log_warn("the coordinator took no BYE: it has gone");
            }
        }
        return code;
    }

  private:
    // The trace line is written before the message leaves, so its time stamp precedes the
    // receiver's (the protocol tests order events across processes by these stamps).
    void send(v1::MessageType type, const google::protobuf::MessageLite& payload,
              std::vector<messaging::Array> arrays) {
        if (trace_)
            trace_->record("send", type, solver_.tick(), endpoint_->stats().messages_sent + 1,
                           payload.SerializeAsString(), arrays);
        if (!endpoint_->send(type, payload, solver_.tick(), std::move(arrays)))
            throw CoordinatorGone{messaging::type_name(type)};
    }

    void send_error(const std::string& reason) {
        core::log_error(reason);
        v1::Error e;
        e.set_node(opt_.name);
        e.set_tick(solver_.tick());
        e.set_reason(reason);
        send(v1::ERROR, e, {});
    }

    int handshake() {
        v1::Hello hello;
        hello.set_role(solver_.role());
        hello.set_node_name(opt_.name);
        hello.set_protocol_major(messaging::kProtocolMajor);
        hello.set_protocol_minor(messaging::kProtocolMinor);
        *hello.mutable_capabilities() = solver_.capabilities();
        hello.set_pid(::getpid());
        hello.set_host(host_name());
        hello.set_software(opt_.software);
        hello.set_spawn_secret(messaging::take_spawn_secret());
        const std::chrono::duration<double> wait(opt_.wait_s);
        endpoint_->set_send_timeout(std::chrono::duration_cast<std::chrono::milliseconds>(wait));
        const auto deadline = Clock::now() + wait;
        try {
            send(v1::HELLO, hello, {});
        } catch (const CoordinatorGone&) {
            core::log_error("no coordinator at ", opt_.endpoint, " took this node's HELLO within ",
                            opt_.wait_s,
                            " s: nothing listens there, or the connection's handshake failed (a "
                            "coordinator with CURVE needs --curve-key and --server-key, and this "
                            "node's public key among its authorized keys)");
            return exit_lost;
        }
        while (Clock::now() < deadline) {
            auto r = endpoint_->receive(100ms);
            if (r.status == messaging::ReceiveStatus::timeout) continue;
            if (r.status == messaging::ReceiveStatus::malformed) {
                core::log_error("the coordinator sent a malformed message: ", r.error);
                return exit_protocol;
            }
            if (trace_) trace_->record("recv", r.message);
            if (r.message.type() == v1::REJECT) {
                core::log_error("the coordinator refused this node: ",
                                r.message.parse<v1::Reject>().reason());
                return exit_rejected;
            }
            if (r.message.type() == v1::WELCOME) {
                welcome_ = r.message.parse<v1::Welcome>();
                run_id_ = welcome_.run_id();
                endpoint_->set_run_id(run_id_);
                endpoint_->expect_run_id(run_id_);
                endpoint_->set_checksum_arrays(welcome_.checksum_arrays());
                endpoint_->enable_shared_memory(welcome_.shared_memory());
                // A coordinator that takes no message for its own silence limit is gone.
                endpoint_->set_send_timeout(std::chrono::milliseconds(
                    static_cast<std::int64_t>(welcome_.coordinator_timeout_s() * 1000)));
                return exit_ok;
            }
            core::log_error("expected WELCOME from the coordinator, got ",
                            messaging::type_name(r.message.type()));
            return exit_protocol;
        }
        core::log_error("no answer from a coordinator at ", opt_.endpoint, " within ", opt_.wait_s,
                        " s");
        return exit_lost;
    }

    int serve() {
        bool set_up = false;
        std::optional<v1::Ready> restore_pending;  // a Setup with restore: Ready after the state
        while (true) {
            if (heartbeat_->coordinator_lost()) return exit_lost;
            auto r = endpoint_->receive(100ms);
            if (r.status == messaging::ReceiveStatus::timeout) continue;
            if (r.status == messaging::ReceiveStatus::malformed) {
                send_error("the coordinator sent a malformed message: " + r.error);
                return exit_protocol;
            }
            const messaging::Message& m = r.message;
            if (trace_) trace_->record("recv", m);
            try {
                switch (m.type()) {
                    case v1::SETUP: {
                        const auto t0 = Clock::now();
                        v1::Ready ready;
                        try {
                            const auto setup = m.parse<v1::Setup>();
                            ready = solver_.setup(setup, progress_);
                            if (setup.restore()) restore_pending = ready;
                        } catch (const Progress::Cancelled&) {
                            return exit_lost;
                        }
                        compute_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
                        progress_.end(solver_.tick());
                        set_up = true;
                        if (!restore_pending) send(v1::READY, ready, {});
                        break;
                    }
                    case v1::SAVE_STATE:
                    case v1::RESTORE_STATE:
                        if (!set_up)
                            throw messaging::ProtocolError(messaging::type_name(m.type()) +
                                                           " before SETUP");
                        checkpoint(m, restore_pending);
                        break;
                    case v1::ADVANCE: {
                        if (!set_up || restore_pending)
                            throw messaging::ProtocolError(restore_pending
                                                               ? "ADVANCE before RESTORE_STATE"
                                                               : "ADVANCE before SETUP");
                        if (!advance(m.parse<v1::Advance>())) return exit_lost;
                        break;
                    }
                    case v1::PARTICLE_STATE:
                    case v1::GRID_FIELDS:
                    case v1::PARTICLE_FLUID_FORCES: {
                        const auto t0 = Clock::now();
                        solver_.accept(m);
                        compute_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
                        break;
                    }
                    case v1::SHUTDOWN:
                        core::log_debug("shutdown: ", m.parse<v1::Shutdown>().reason());
                        return exit_ok;
                    default:
                        throw messaging::ProtocolError("unexpected " +
                                                       messaging::type_name(m.type()) +
                                                       " from the coordinator");
                }
            } catch (const messaging::ProtocolError& e) {
                send_error(e.what());
                return exit_protocol;
            } catch (const std::exception& e) {
                send_error(e.what());
                return exit_failed;
            }
        }
    }

    // SAVE_STATE: the solver's state goes back as NODE_STATE. RESTORE_STATE (after a Setup with
    // restore): the solver loads it, and Ready follows at its tick.
    void checkpoint(const messaging::Message& m, std::optional<v1::Ready>& restore_pending) {
        const auto t0 = Clock::now();
        if (m.type() == v1::SAVE_STATE) {
            if (restore_pending) throw messaging::ProtocolError("SAVE_STATE before RESTORE_STATE");
            v1::NodeState state;
            state.set_tick(solver_.tick());
            state.set_format(solver_.state_format());
            state.set_state(solver_.save_state());
            state.set_build(messaging::own_build_id());
            compute_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
            send(v1::NODE_STATE, state, {});
            return;
        }
        if (!restore_pending)
            throw messaging::ProtocolError("RESTORE_STATE without a Setup that has restore set");
        const auto r = m.parse<v1::RestoreState>();
        core::check(r.build() == messaging::own_build_id(), "the checkpoint's ", opt_.name,
                    " state was written by build ", r.build(), "; this ", opt_.name,
                    "-node is build ", messaging::own_build_id(),
                    " (a run resumes bit for bit only on the build that wrote it)");
        solver_.restore_state(r.state(), r.tick());
        compute_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
        progress_.end(solver_.tick());
        v1::Ready ready = *restore_pending;
        ready.set_tick(solver_.tick());
        restore_pending.reset();
        send(v1::READY, ready, {});
    }

    // Returns false if the run was cancelled (coordinator lost).
    bool advance(const v1::Advance& a) {
        const std::int64_t tick = solver_.tick();
        if (a.target_tick() < tick || (a.target_tick() > tick && a.substeps() < 1) ||
            (a.target_tick() == tick && a.substeps() != 0))
            throw messaging::ProtocolError(core::detail::concat("cannot advance from tick ", tick,
                                                                " to tick ", a.target_tick(),
                                                                " in ", a.substeps(), " substeps"));
        const auto t0 = Clock::now();
        progress_.begin(a.substeps());
        try {
            solver_.advance(a, progress_);
        } catch (const Progress::Cancelled&) {
            return false;
        }
        // Busy until the Advanced has gone: outputs that take long must not look like an idle
        // node whose Advanced was lost (node_links.cpp, check_liveness).
        Outbox out;
        out.pool = endpoint_->shm_pool();
        solver_.outputs(a, out);
        const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
        compute_s_ += dt;
        for (auto& o : out.messages)
            send(o.type, *o.payload, std::move(o.arrays));
        v1::Advanced done;
        done.set_tick_reached(solver_.tick());
        done.set_substeps_done(a.substeps());
        done.set_compute_s(dt);
        send(v1::ADVANCED, done, {});
        progress_.end(solver_.tick());
        return true;
    }

    const NodeOptions& opt_;
    NodeSolver& solver_;
    std::string identity_;
    messaging::Context ctx_;
    std::unique_ptr<messaging::Endpoint> endpoint_;
    std::unique_ptr<HeartbeatThread> heartbeat_;
    std::unique_ptr<Trace> trace_;
    Progress progress_;
    v1::Welcome welcome_;
    std::string run_id_;
    double compute_s_ = 0;
};

}  // namespace

int run_node(const NodeOptions& options, NodeSolver& solver) {
    try {
        Runner runner(options, solver);
        return runner.run();
    } catch (const std::exception& e) {
        core::log_error(e.what());
        return exit_failed;
    }
}

int node_main(int argc, char** argv, const std::string& program, const std::string& default_name,
              const std::function<std::unique_ptr<NodeSolver>()>& make_solver) {
    NodeOptions opt;
    opt.name = default_name;
    opt.software = "granair " + program + " 0.1.0";
    CLI::App app{"granair " + program +
                     ": a solver node. It is started by the coordinator (or by hand, for a scene "
                     "with nodes.launch: external) and gets its part of the scene over the "
                     "protocol; it reads no files.",
                 program};
    app.add_option("--connect", opt.endpoint,
                   "the coordinator's endpoint, e.g. ipc:///tmp/granair-x/c.sock or "
                   "tcp://127.0.0.1:5555")
        ->required();
    app.add_option("--name", opt.name, "node name, unique in a run")->capture_default_str();
    app.add_option("--trace", opt.trace_path,
                   "write every protocol message sent and received to FILE (JSON lines)");
    app.add_option("--wait", opt.wait_s,
                   "seconds to wait for the coordinator to answer the handshake")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    app.add_option("--curve-key", opt.curve_key,
                   "this node's CURVE secret key file (coordinator --make-keys NAME writes "
                   "NAME.key), for a coordinator with nodes.curve")
        ->check(CLI::ExistingFile);
    app.add_option("--server-key", opt.server_key,
                   "the coordinator's CURVE public key file (its NAME.pub)")
        ->check(CLI::ExistingFile);
    bool quiet = false;
    app.add_flag("--quiet", quiet, "log only warnings and errors");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : exit_usage;
    }
    core::set_log_prefix(opt.name);
    messaging::bound_protobuf_log();
    if (quiet) core::set_log_level(core::LogLevel::warn);
    auto solver = make_solver();
    return run_node(opt, *solver);
}

}  // namespace granair::node
