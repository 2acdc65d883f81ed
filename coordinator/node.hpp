#pragma once
// A node taking part in the run, as the coordinator sees it: who it is (from its Hello), where
// it is in its lifecycle, what its heartbeats last said, what it sent during the current
// Advance, and the counts summary.json reports.
//
// Lifecycle (NodeState). A Node is created when its Hello is accepted and it is sent Welcome:
//   joined --Setup sent--> setting_up --Ready--> ready --Advance sent--> advancing
//   advancing --Advanced--> ready
//   joined | setting_up | ready | advancing | shutting_down --Shutdown sent--> shutting_down
//     (again when the run fails during the first shutdown) --Bye--> gone
//   any state --a fault of this node (it died, went silent, broke the protocol, failed)--> gone
// gone is final: such a node is not asked anything again, not even to shut down; marking it
// gone again changes nothing. Any other transition is a coordinator bug: set_state throws
// InternalError naming the node and both states.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "common/messaging/message.hpp"
#include "coordinator/child_process.hpp"
#include "granair/v1/session.pb.h"

namespace granair::coordinator {

using Clock = std::chrono::steady_clock;

// Seconds of a clock duration; the clock duration of `s` seconds (timeouts, intervals).
inline double seconds(Clock::duration d) {
    return std::chrono::duration<double>(d).count();
}
inline Clock::duration after(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

enum class NodeState { joined, setting_up, ready, advancing, shutting_down, gone };

// "joined", "setting up", "ready", "advancing", "shutting down", "gone".
const char* to_string(NodeState state);

// Whether the lifecycle above allows going from `from` to `to`.
bool transition_allowed(NodeState from, NodeState to);

// "dem" or "cfd": the name a node of this role gets on its command line and in summary.json.
const char* role_label(v1::Role role);

struct Node {
    v1::Role role = v1::ROLE_UNSPECIFIED;
    std::string name;      // from Hello
    std::string identity;  // routing id of its command connection
    long pid = 0;
    std::string host, software;
    // The arrays it declared it consumes (Hello.capabilities): the coordinator forwards it no
    // others.
    std::vector<std::string> consumes;
    std::unique_ptr<ChildProcess> child;  // when the coordinator started it

    // Liveness: heard = any message, heartbeats included; progress = (tick, substep) of its
    // heartbeats last changed (or an Advance was sent).
    Clock::time_point last_heard{}, last_progress{};
    // Its last heartbeat: tick, substep and substeps_total of the current Advance (or setup
    // step), and whether it said busy.
    std::int64_t hb_tick = -1, hb_substep = -1, hb_total = 0;
    bool hb_busy = false;
    // Inside an Advance: since when its heartbeats say it is idle and its command connection
    // has been silent (the Advance or its Advanced was lost); unset while it works or sends.
    std::optional<Clock::time_point> idle_in_advance;

    std::int64_t tick = 0;  // the tick it reached (its last Advanced)
    // Data received during the current Advance (reset when one is sent).
    std::optional<messaging::Message> particle_state, fields, fluid_forces;

    // For summary.json: from its Advanced replies, its Bye, and what the coordinator counted.
    double compute_s = 0;
    std::int64_t steps = 0;
    std::optional<v1::NodeCounters> counters;  // from Bye
    std::uint64_t messages_to = 0, messages_from = 0;

    NodeState state() const { return state_; }
    // Moves to `to`; throws InternalError if the lifecycle does not allow it.
    void set_state(NodeState to);
    // ready -> advancing to `target` in `substeps`; resets the data of the previous Advance and
    // starts the progress deadline afresh (last_progress).
    void start_advance(std::int64_t target, std::int64_t substeps);
    // advancing -> ready, at the Advance's target tick.
    void finish_advance();
    bool gone() const { return state_ == NodeState::gone; }
    // Inside an Advance that takes steps: its heartbeats must show progress.
    bool busy() const { return state_ == NodeState::advancing && substeps_ > 0; }
    std::int64_t target() const { return target_; }

    // "node 'dem' (pid 1234)"
    std::string label() const;
    // What it is expected to be doing, for messages: "waiting for its Setup", "setting up",
    // "waiting", "advancing to tick 20", "shutting down", "gone".
    std::string doing() const;

  private:
    NodeState state_ = NodeState::joined;
    std::int64_t target_ = 0, substeps_ = 0;  // of the current (or last) Advance
};

// Ends the run because of node n: n is gone (it is not asked to shut down politely) and
// RunError(message) is thrown.
[[noreturn]] void fail(Node& n, const std::string& message);

// fail() for a message n should not have sent now: "node 'dem' (pid 1) sent an unexpected
// READY at tick 20 while the coordinator expected <expected>".
[[noreturn]] void unexpected(Node& n, const messaging::Message& m, const std::string& expected);

}  // namespace granair::coordinator
