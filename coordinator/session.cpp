// Session: one run of a scene, as its lifecycle (session.hpp). It orchestrates the rooms of
// the coordinator: the node links (node_links.hpp), the scene's Setups (scene_to_setup.hpp),
// the coupling schedule (schedule.hpp) carried out batch by batch (advance.hpp), and the
// recorder of every output (recorder.hpp).
#include "coordinator/session.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <optional>
#include <random>
#include <set>

#include "common/core/check.hpp"
#include "common/core/log.hpp"
#include "common/messaging/build_id.hpp"
#include "coordinator/advance.hpp"
#include "coordinator/checkpoint.hpp"
#include "coordinator/fault.hpp"
#include "coordinator/node_links.hpp"
#include "coordinator/progress_line.hpp"
#include "coordinator/recorder.hpp"
#include "coordinator/scene_to_setup.hpp"
#include "coordinator/schedule.hpp"
#include "coordinator/summary.hpp"

namespace granair::coordinator {
namespace {

using namespace std::chrono_literals;
using core::detail::concat;
using messaging::Message;

std::vector<std::string> split_words(const std::string& s) {
    std::vector<std::string> out;
    std::string cur;
    for (char c : s) {
        if (c == ' ' || c == '\t') {
            if (!cur.empty()) out.push_back(std::move(cur));
            cur.clear();
        } else {
            cur += c;
        }
    }
    if (!cur.empty()) out.push_back(std::move(cur));
    return out;
}

std::string make_run_id() {
    std::random_device rd;
    char buf[32];
    std::snprintf(buf, sizeof buf, "%08x%08x", rd(), rd());
    return buf;
}

// The latest data of one kind that the schedule forwards (the DEM's state, the CFD's forces),
// with the tick it is of.
using Latest = HeldMessage;

class Session {
  public:
    Session(const config::Scene& scene, const SessionOptions& opt)
        : scene_(scene),
          opt_(opt),
          run_id_(make_run_id()),
          links_(scene, run_id_),
          recorder_(scene, opt.out_dir) {}

    int run() {
        const auto started = Clock::now();
        std::string status = "done", error;
        int code = exit_done;
        try {
            recorder_.open();
            open_endpoint();
            start_nodes();
            handshake();
            setup_nodes();
            drive();
            links_.shutdown("done", 10s);
        } catch (const RunError& e) {
            status = e.status();
            error = e.what();
            code = status == "interrupted" ? exit_interrupted : exit_failed;
        } catch (const std::exception& e) {
            status = "failed";
            error = e.what();
            code = exit_failed;
        }
        progress_.finish();
        if (code != exit_done) {
            core::log_error(error);
            links_.shutdown(error, 3s);
        }
        links_.reap();
        recorder_.close();
        write_summary(status, error, seconds(Clock::now() - started));
        if (code == exit_done) {
            if (const auto f = recorder_.fill_ratio())
                core::log_info("fill ratio ", f->value, " (", f->die_mass_kg * 1e6,
                               " mg in the die; bulk density ", f->bulk_density_kg_m3, " kg/m^3)");
            core::log_info("done: ", scene_.duration, " s simulated in ",
                           seconds(Clock::now() - started), " s; results in ", opt_.out_dir);
        }
        return code;
    }

  private:
    bool gas() const { return scene_.gas.has_value(); }

    void open_endpoint() {
        links_.open();
        core::log_info("run ", run_id_, ": scene '", scene_.name, "', coordinator at ",
                       links_.endpoint());
    }

    // The DEM node, and a CFD node when the scene has gas: started here, or (nodes.launch:
    // external) waited for.
    void start_nodes() {
        std::set<v1::Role> roles{v1::ROLE_DEM};
        if (gas()) roles.insert(v1::ROLE_CFD);
        links_.expect(roles);
        if (scene_.nodes.launch == config::Launch::external) {
            core::log_info("waiting for ",
                           roles.size() == 2 ? "a dem-node and a cfd-node" : "a dem-node",
                           " to connect to ", links_.endpoint(), " (nodes.handshake_timeout ",
                           scene_.nodes.handshake_timeout, " s)");
            return;
        }
        for (v1::Role role : roles) {
            const std::string& cmd = role == v1::ROLE_DEM ? opt_.dem_command : opt_.cfd_command;
            auto argv = split_words(cmd);
            core::check(!argv.empty(), "no program for the ", role_label(role), " node");
            if (role == v1::ROLE_DEM)
                argv.insert(argv.begin(), opt_.dem_launcher.begin(), opt_.dem_launcher.end());
            argv.insert(argv.end(), {"--connect", links_.endpoint(), "--name", role_label(role)});
            if (!opt_.trace_dir.empty())
                argv.insert(argv.end(),
                            {"--trace", opt_.trace_dir + "/" + role_label(role) + ".trace"});
            if (opt_.quiet_nodes) argv.push_back("--quiet");
            const pid_t pid = links_.spawn(argv);
            core::log_info("started ", role_label(role), " node: ", argv[0], " (pid ", pid, ")");
        }
    }

    // Every node the scene needs says Hello within nodes.handshake_timeout.
    void handshake() {
        const auto deadline = Clock::now() + after(scene_.nodes.handshake_timeout);
        while (links_.nodes().size() < links_.expected().size()) {
            auto ev = links_.next_event(deadline);
            if (ev.kind == Event::Kind::deadline)
                throw RunError(concat("no ", missing_roles(), " said Hello at ", links_.endpoint(),
                                      " within ", scene_.nodes.handshake_timeout,
                                      " s (nodes.handshake_timeout)"));
            if (ev.kind == Event::Kind::message)
                unexpected(*ev.node, ev.message, "HELLO from the other nodes");
        }
        links_.end_handshake();
    }

    // "dem node", "dem node or cfd node": the roles that have not joined yet.
    std::string missing_roles() const {
        std::string missing;
        for (v1::Role r : links_.expected()) {
            const bool have = std::any_of(links_.nodes().begin(), links_.nodes().end(),
                                          [&](const auto& n) { return n->role == r; });
            if (!have)
                missing += std::string(missing.empty() ? "" : " or ") + role_label(r) + " node";
        }
        return missing;
    }

    // Each node is sent its Setup and answers Ready. Each setup is held to
    // nodes.handshake_timeout, unless the node reports its progress (heartbeats busy, their
    // substep rising: a dem-node settling its powder). Then, as in an Advance, only a stall
    // longer than nodes.progress_timeout ends it, however long the setup takes.
    void setup_nodes() {
        for (auto& n : links_.nodes()) {
            n->set_state(NodeState::setting_up);
            v1::Setup setup = setup_for(scene_, n->role);
            setup.set_restore(opt_.restart != nullptr);
            links_.send(*n, v1::SETUP, setup);
            if (opt_.restart) links_.send(*n, v1::RESTORE_STATE, restore_state(n->role));
        }
        const auto started = Clock::now();
        std::set<Node*> waiting;
        for (auto& n : links_.nodes())
            waiting.insert(n.get());
        while (!waiting.empty()) {
            Node* late = nullptr;
            auto deadline = Clock::time_point::max();
            for (Node* n : waiting) {
                const auto d = n->hb_busy ? n->last_progress + after(scene_.nodes.progress_timeout)
                                          : started + after(scene_.nodes.handshake_timeout);
                if (d < deadline) {
                    deadline = d;
                    late = n;
                }
            }
            if (Clock::now() > deadline) {
                if (!late->hb_busy)
                    throw RunError(
                        concat(late->label(), " did not finish its setup within ",
                               scene_.nodes.handshake_timeout,
                               " s (nodes.handshake_timeout; a node that reports its setup's "
                               "progress may take longer)"));
                fail(*late, concat(late->label(), " made no progress in its setup for ",
                                   seconds(Clock::now() - late->last_progress),
                                   " s (nodes.progress_timeout ", scene_.nodes.progress_timeout,
                                   " s) at step ", late->hb_substep, " of ", late->hb_total,
                                   ": it is hung"));
            }
            // Woken at least every 100 ms, as heartbeats may move the deadlines.
            auto ev = links_.next_event(std::min(deadline, Clock::now() + 100ms));
            if (ev.kind != Event::Kind::message) continue;
            if (ev.message.type() != v1::READY || !waiting.count(ev.node))
                unexpected(*ev.node, ev.message, "READY");
            v1::Ready ready;
            try {
                ready = ev.message.parse<v1::Ready>();
            } catch (const messaging::ProtocolError& e) {
                fail(*ev.node, e.what());
            }
            if (ev.node->role == v1::ROLE_DEM) particle_count_ = ready.particle_count();
            const std::int64_t start = opt_.restart ? opt_.restart->tick : 0;
            if (ready.tick() != start)
                fail(*ev.node, concat(ev.node->label(), " is ready at tick ", ready.tick(),
                                      "; the run starts at tick ", start));
            ev.node->tick = start;
            ev.node->set_state(NodeState::ready);
            waiting.erase(ev.node);
        }
    }

    // Carries out the coupling schedule, interval by interval, and writes the outputs due
    // at the end of each.
    void drive() {
        CouplingSchedule schedule(ScheduleSpec::of(scene_));
        progress_.start(opt_.progress, scene_.duration, scene_.end_tick);
        const ReplyRules rules{particle_count_,
                               gas() ? fluid_terms(scene_) : std::vector<const char*>{}};
        Latest dem_state, forces;
        if (scene_.output.checkpoint_interval > 0 && clear_checkpoints(opt_.out_dir))
            core::log_info("removed the checkpoints of an earlier run in ", opt_.out_dir);
        if (const auto& c = opt_.restart) {
            schedule.resume_at(c->tick);
            dem_state = c->dem_state;
            forces = c->forces;
            recorder_.resume(c->particle_frames, c->field_frames, c->probe_first, c->probe_latest);
            progress_.update(c->tick);
        }
        while (!schedule.finished()) {
            const Interval iv = schedule.next();
            links_.set_clock_tick(iv.from);
            for (const Batch& batch : iv.batches) {
                std::vector<Step> steps;
                for (const Request& r : batch)
                    steps.push_back({&links_.node(r.node), &r, input(r, dem_state, forces)});
                advance(links_, steps, rules);
                // What this batch sent that a later one forwards (with gas only).
                for (const Step& s : steps) {
                    if (s.node->role == v1::ROLE_DEM && gas())
                        dem_state = {s.request->target_tick, s.node->particle_state};
                    else if (s.node->role == v1::ROLE_CFD)
                        forces = {s.request->target_tick, std::move(s.node->fluid_forces)};
                }
            }
            links_.set_clock_tick(iv.to);
            record(iv);
            if (schedule.checkpoint_due(iv.to)) save_checkpoint(iv.to, dem_state, forces);
            if (iv.to > iv.from) progress_.update(iv.to);
        }
        progress_.finish();
        sim_ticks_reached_ = scene_.end_tick;
    }

    // The node's part of the checkpoint the run resumes from.
    v1::RestoreState restore_state(v1::Role role) const {
        const NodeCheckpoint* n = opt_.restart->node(role_label(role));
        if (!n)
            throw RunError(
                concat("the checkpoint holds no state of the ", role_label(role), " node"));
        v1::RestoreState r;
        r.set_tick(opt_.restart->tick);
        r.set_state(n->state);
        r.set_build(n->build);
        return r;
    }

    // At an interval's end (every node idle): each node's state (SAVE_STATE, answered by
    // NODE_STATE), with what the coordinator holds for the next interval, written as a new
    // generation (checkpoint.hpp).
    void save_checkpoint(std::int64_t tick, const Latest& dem_state, const Latest& forces) {
        const auto started = Clock::now();
        recorder_.flush_probes();  // results.h5 holds every sample up to the checkpoint's tick
        Checkpoint c;
        c.tick = tick;
        c.scene_name = scene_.name;
        c.scene_file = std::filesystem::absolute(scene_.source).string();
        c.overrides = opt_.overrides;
        c.digests = scene_digests(scene_);
        c.coordinator_build = messaging::own_build_id();
        c.dem_state = dem_state;
        c.forces = forces;
        c.particle_count = particle_count_;
        c.particle_frames = recorder_.particle_frames();
        c.field_frames = recorder_.field_frames();
        c.probe_first = recorder_.probe_first();
        c.probe_latest = recorder_.probe_latest();
        v1::SaveState save;
        save.set_tick(tick);
        std::set<Node*> waiting;
        for (auto& n : links_.nodes()) {
            links_.send(*n, v1::SAVE_STATE, save);
            waiting.insert(n.get());
        }
        while (!waiting.empty()) {
            auto ev = links_.next_event(std::nullopt);
            if (ev.kind != Event::Kind::message) continue;
            if (ev.message.type() != v1::NODE_STATE || !waiting.count(ev.node))
                unexpected(*ev.node, ev.message, "NODE_STATE");
            v1::NodeState s;
            try {
                s = ev.message.parse<v1::NodeState>();
            } catch (const messaging::ProtocolError& e) {
                fail(*ev.node, e.what());
            }
            if (s.tick() != tick)
                fail(*ev.node, concat(ev.node->label(), " sent its state of tick ", s.tick(),
                                      " for the checkpoint at tick ", tick));
            c.nodes.push_back({role_label(ev.node->role), s.format(), s.build(), s.state()});
            waiting.erase(ev.node);
        }
        std::sort(c.nodes.begin(), c.nodes.end(),
                  [](const NodeCheckpoint& a, const NodeCheckpoint& b) { return a.role < b.role; });
        std::size_t bytes = 0;
        for (const NodeCheckpoint& n : c.nodes)
            bytes += n.state.size();
        write_checkpoint(opt_.out_dir, c);
        core::log_info("checkpoint at tick ", tick, ": ", bytes, " bytes of node state in ",
                       seconds(Clock::now() - started), " s");
    }

    // The data a request forwards, which must be of the tick the schedule names.
    static const Message* input(const Request& r, const Latest& dem_state, const Latest& forces) {
        if (r.forward == Forward::nothing) return nullptr;
        const Latest& l = r.forward == Forward::particle_state ? dem_state : forces;
        if (!l.message || l.tick != r.forward_tick)
            throw InternalError(concat("the schedule forwards data of tick ", r.forward_tick,
                                       " but the coordinator holds ", l.message ? "" : "none of ",
                                       "tick ", l.tick));
        return &*l.message;
    }

    // The outputs due at the interval's end, from what the nodes just sent.
    void record(const Interval& iv) {
        const Outputs& o = iv.outputs;
        const Node& dem = links_.node(v1::ROLE_DEM);
        const Node* cfd = gas() ? &links_.node(v1::ROLE_CFD) : nullptr;
        const Message* fields = cfd && cfd->fields ? &*cfd->fields : nullptr;
        const bool field_frame = o.field_frame && fields;
        if (o.fields_first && field_frame) recorder_.fields(iv.to, *fields);
        if (o.keep_state && dem.particle_state)
            recorder_.particles(iv.to, *dem.particle_state, o.particle_frame, o.probe_sample,
                                fields);
        if (!o.fields_first && field_frame) recorder_.fields(iv.to, *fields);
    }

    void write_summary(const std::string& status, const std::string& error, double wall_s) {
        SummaryData d;
        d.status = status;
        d.error = error;
        d.run_id = run_id_;
        d.scene = scene_.name;
        d.scene_file = scene_.source;
        d.scene_includes = scene_.included_files;
        d.scene_warnings = scene_.warnings;
        d.models = models_of(scene_);
        d.knobs_json = knobs_of(scene_);
        d.sim_time_target_s = scene_.duration;
        d.ticks_reached = sim_ticks_reached_ ? sim_ticks_reached_ : last_completed_tick();
        d.sim_time_reached_s = static_cast<double>(d.ticks_reached) * scene_.dem.dt;
        d.wall_time_s = wall_s;
        d.coupling_order =
            scene_.coupling.order == config::CouplingOrder::serial ? "serial" : "parallel";
        d.coupling_interval = scene_.coupling.interval;
        d.cfd_steps_per_interval = scene_.cfd_steps_per_interval;
        d.particle_count = particle_count_;
        d.coarse_grain = scene_.dem.particles.coarse_grain;
        d.coordinator = links_.stats();
        for (auto& n : links_.nodes()) {
            NodeSummary s;
            s.name = n->name;
            s.role = role_label(n->role);
            s.pid = n->pid;
            s.host = n->host;
            s.software = n->software;
            if (n->child && n->child->exited()) s.exit = n->child->describe_exit();
            s.compute_s = n->compute_s;
            s.steps = n->steps;
            s.counters = n->counters;
            s.coordinator_messages_to = n->messages_to;
            s.coordinator_messages_from = n->messages_from;
            d.nodes.push_back(std::move(s));
        }
        recorder_.write_summary(std::move(d));
    }

    // After a failure: the lowest tick any node reached.
    std::int64_t last_completed_tick() const {
        std::int64_t t = scene_.end_tick;
        for (auto& n : links_.nodes())
            t = std::min(t, n->tick);
        return links_.nodes().empty() ? 0 : t;
    }

    const config::Scene& scene_;
    const SessionOptions& opt_;
    std::string run_id_;
    // Declared before the recorder and destroyed after it: the recorder may hold arrays
    // received through the links' endpoint.
    NodeLinks links_;
    Recorder recorder_;
    ProgressLine progress_;
    std::uint64_t particle_count_ = 0;
    std::int64_t sim_ticks_reached_ = 0;
};

}  // namespace

int run_session(const config::Scene& scene, const SessionOptions& options) {
    Session s(scene, options);
    return s.run();
}

}  // namespace granair::coordinator
