#pragma once
// NodeSolver: what a node's adapter implements so NodeRuntime can drive it.
//
// Call order (one thread): capabilities() before the handshake; setup() once; then any number
// of rounds of accept() for each input data message, advance(), outputs(). The runtime sends
// Ready after setup(), and Advanced after outputs(). An exception from any call is reported to
// the coordinator as an Error with its message, and the node exits non-zero.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/messaging/message.hpp"
#include "granair/v1/session.pb.h"

namespace granair::node {

// Progress of the Advance in hand, read by the heartbeat thread. The solver calls step()
// after each substep; step() throws Cancelled once the runtime has decided to stop (the
// coordinator went silent), so a long interval ends promptly.
class Progress {
  public:
    struct Cancelled {};
    void begin(std::int64_t substeps_total) {
        substep_ = 0;
        total_ = substeps_total;
        busy_ = true;
    }
    void step() {
        substep_.fetch_add(1, std::memory_order_relaxed);
        if (cancel_.load(std::memory_order_relaxed)) throw Cancelled{};
    }
    // `done` of the total, for work counted in other units than substeps (a setup's settle).
    void set(std::int64_t done) {
        substep_.store(done, std::memory_order_relaxed);
        if (cancel_.load(std::memory_order_relaxed)) throw Cancelled{};
    }
    void end(std::int64_t tick) {
        tick_ = tick;
        busy_ = false;
    }
    void cancel() { cancel_ = true; }
    bool cancelled() const { return cancel_; }
    std::int64_t tick() const { return tick_; }
    std::int64_t substep() const { return substep_; }
    std::int64_t total() const { return total_; }
    bool busy() const { return busy_; }

  private:
    std::atomic<std::int64_t> tick_{0}, substep_{0}, total_{0};
    std::atomic<bool> busy_{false}, cancel_{false};
};

// Messages a solver asks to send (data messages before Advanced).
struct OutMessage {
    v1::MessageType type;
    std::unique_ptr<google::protobuf::MessageLite> payload;
    std::vector<messaging::Array> arrays;
};
// Where a solver puts its outputs. Arrays it copies with `pool` (Array::copy_f64(..., pool))
// go through shared memory when the coordinator enabled it; pool may be null.
struct Outbox {
    messaging::ShmPool* pool = nullptr;
    std::vector<OutMessage> messages;
};

class NodeSolver {
  public:
    virtual ~NodeSolver() = default;
    virtual v1::Role role() const = 0;
    virtual v1::Capabilities capabilities() const = 0;
    // Builds the physics from the node's part of the scene; returns what Ready reports. A long
    // setup reports its progress: progress.begin(total), then progress.set(done) as it goes (the
    // heartbeats carry it, busy; the coordinator then holds the setup to nodes.progress_timeout
    // instead of nodes.handshake_timeout). Progress::Cancelled may escape (coordinator lost).
    virtual v1::Ready setup(const v1::Setup& setup, Progress& progress) = 0;
    // An input data message (GridFields, ...) that precedes the next Advance.
    virtual void accept(const messaging::Message& message) = 0;
    // Advances from tick() to request.target_tick() in request.substeps() substeps, calling
    // progress.step() after each. An Advance to the current tick with 0 substeps only asks for
    // outputs.
    virtual void advance(const v1::Advance& request, Progress& progress) = 0;
    // The data messages the request asks for, at tick().
    virtual void outputs(const v1::Advance& request, Outbox& out) = 0;
    virtual std::int64_t tick() const = 0;
    virtual std::int64_t steps() const = 0;  // the solver's own steps so far

    // Checkpoints (a solver that has them offers the model messaging::models::checkpoint):
    // save_state() is everything the next advance() reads, at tick(), between rounds, as bytes
    // of the layout state_format() names; restore_state() loads them after a setup() of a Setup
    // with restore set (which then builds no initial state), so the run goes on bit for bit.
    // Bad bytes throw core::InputError naming what is wrong. The defaults refuse.
    virtual std::string state_format() const { return ""; }
    virtual std::string save_state() const;
    virtual void restore_state(const std::string& state, std::int64_t tick);
};

}  // namespace granair::node
