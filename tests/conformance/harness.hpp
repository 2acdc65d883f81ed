#pragma once
// The coordinator's side of one node under test (node-conformance): a ROUTER on a private ipc
// endpoint, the node spawned on it as the coordinator spawns it (PROGRAM ARGS --connect
// ENDPOINT --name dem|cfd, GRANAIR_NODE_SECRET in its environment; coordinator/session.cpp),
// and a record of everything it sent: the command connection's messages in order, its
// heartbeats with their arrival times, every envelope (for the sequence, run-id and checksum
// rules) and every message the messaging layer refused (with its reason).
#include <chrono>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "common/messaging/endpoint.hpp"
#include "granair/v1/session.pb.h"
#include "tests/support/test_support.hpp"

namespace granair::conformance {

using Clock = std::chrono::steady_clock;

struct Options {
    v1::Role role = v1::ROLE_DEM;
    double timeout_s = 10;             // the longest wait for any one answer of the node
    std::vector<std::string> command;  // PROGRAM ARGS...
};

// "dem" or "cfd": the node name the coordinator gives a node of the role.
std::string role_name(v1::Role role);

struct HeartbeatRecord {
    Clock::time_point at;
    v1::Heartbeat beat;
};

struct EnvelopeRecord {
    std::string peer;
    v1::Envelope envelope;
    Clock::time_point at;
};

class Session {
  public:
    explicit Session(const Options& options);
    ~Session();
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;

    // Waits for the Hello on the command connection; nullopt (and why()) on a timeout.
    std::optional<v1::Hello> hello();
    // Sends the Welcome (run_id filled in here) and starts the coordinator's heartbeats.
    void welcome(v1::Welcome w);
    const std::string& run_id() const { return run_id_; }
    const v1::Welcome& sent_welcome() const { return welcome_; }

    // Sends on the command connection.
    void send(v1::MessageType type, const google::protobuf::MessageLite& payload, std::int64_t tick,
              std::vector<messaging::Array> arrays = {});
    // Sends frames as given on the command connection (no envelope from the layer).
    void send_raw(const std::vector<std::string>& frames);
    // The next envelope sequence number this side would use on the command connection.
    std::uint64_t next_sequence() const { return router_.stats().messages_sent + 1; }
    // Temporarily stamps another run id on what this side sends (for the wrong-run check).
    void stamp_run_id(const std::string& id) { router_.set_run_id(id); }
    // Accepts shared arrays from the node in segments named `prefix`... (Welcome.shared_memory).
    void allow_shared_memory(const std::string& prefix) { shm_prefix_ = prefix; }

    // The next command-connection message, waiting up to the option's timeout (or `seconds`).
    std::optional<messaging::Message> next(double seconds = -1);
    // Waits for a message of `type`; other messages before it are kept in skipped().
    std::optional<messaging::Message> expect(v1::MessageType type, double seconds = -1);

    // Waits for the node to exit (pumping heartbeats unless stopped); its code or nullopt.
    std::optional<int> wait_exit(double seconds);
    // Stops the coordinator's heartbeats (the coordinator "disappears").
    void stop_heartbeats() { pumping_ = false; }

    pid_t pid() const { return node_.pid(); }
    const std::string& command_peer() const { return peer_; }
    const std::vector<HeartbeatRecord>& heartbeats() const { return heartbeats_; }
    const std::vector<EnvelopeRecord>& envelopes() const { return envelopes_; }
    const std::vector<std::string>& refused() const { return refused_; }
    const std::vector<std::string>& strangers() const { return strangers_; }
    const std::vector<messaging::Message>& skipped() const { return skipped_; }
    std::optional<Clock::time_point> welcome_sent() const { return welcome_at_; }
    // The node's own log (stdout and stderr), its last line (for a FAIL's reason).
    std::string log_tail() const;
    // Receives for `seconds`, keeping the record (heartbeats in particular).
    void idle(double seconds);
    const Options& options() const { return options_; }

  private:
    void pump(std::chrono::milliseconds wait);

    Options options_;
    testing::TempDir dir_;
    messaging::Context context_;
    messaging::Endpoint router_;
    testing::Process node_;
    std::string run_id_, peer_, shm_prefix_;
    v1::Welcome welcome_;
    bool pumping_ = false;
    Clock::time_point next_beat_{};
    std::optional<Clock::time_point> welcome_at_;
    std::deque<messaging::Message> inbox_;
    std::vector<messaging::Message> skipped_;
    std::vector<HeartbeatRecord> heartbeats_;
    std::vector<EnvelopeRecord> envelopes_;
    std::vector<std::string> refused_, strangers_;
};

}  // namespace granair::conformance
