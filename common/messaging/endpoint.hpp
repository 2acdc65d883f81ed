#pragma once
// Endpoint: one ZeroMQ socket speaking the granair envelope protocol.
//
// The coordinator binds one ROUTER; each node connects DEALERs (one for commands and data,
// one for heartbeats). send() frames a payload and its arrays (envelope.proto), numbering
// messages per peer; receive() waits up to a timeout and returns a message, a timeout, or a
// malformed message with the reason (bad frames, envelope, length, checksum, a sequence
// number repeated (duplicated) or skipped (lost)) —
// expected communication outcomes are values, not exceptions.
// An Endpoint belongs to one thread. Linger is always set, so closing never blocks for long.
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/messaging/message.hpp"

namespace google::protobuf {
class MessageLite;
}

namespace granair::messaging {

// Counters of one endpoint. messaging_s is time inside ZeroMQ calls (not waiting for a message
// to arrive); serialization_s is time encoding and decoding protobuf and checksumming.
struct ChannelStats {
    std::uint64_t messages_sent = 0;
    std::uint64_t messages_received = 0;
    std::uint64_t bytes_sent = 0;
    std::uint64_t bytes_received = 0;
    double messaging_s = 0;
    double serialization_s = 0;
    ChannelStats& operator+=(const ChannelStats& o);
};

enum class ReceiveStatus { message, timeout, malformed };

struct Received {
    ReceiveStatus status = ReceiveStatus::timeout;
    std::string peer;   // ROUTER: the sending connection's routing id
    Message message;    // valid when status == message
    std::string error;  // malformed: what was wrong
};

// Tunes the process's allocator so that large message buffers are reused (called by
// Context; why: endpoint.cpp; what it measured: bench/exchange.md).
void keep_large_buffers();

// A node's heartbeat connection has its command connection's routing id plus this suffix
// (session.proto).
inline constexpr std::string_view kHeartbeatSuffix = ".hb";

// Options of a socket that guard it against a hostile peer.
struct SocketOptions {
    // Every inbound frame at most this many bytes (ZMQ_MAXMSGSIZE): ZeroMQ drops the
    // connection of a peer that announces a larger one, before reading it into memory.
    // -1: no limit.
    std::int64_t max_frame_bytes = -1;
    // CURVE (curve.hpp), Z85 keys; empty: none. A ROUTER with curve_secret_key is a CURVE
    // server (its clients are checked by a ZapHandler); a DEALER with curve_server_key is a
    // client with the pair curve_public_key / curve_secret_key.
    std::string curve_secret_key, curve_public_key, curve_server_key;
};

// One ZeroMQ context per process.
class Context {
  public:
    Context();
    ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;
    void* handle();

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

class Endpoint {
  public:
    // The ZeroMQ socket itself, for a socket monitor (HandshakeMonitor); null once closed.
    void* raw_socket() const { return socket_; }
    // Binds a ROUTER at `endpoint` ("ipc:///tmp/x/c.sock", "tcp://127.0.0.1:*" for an
    // ephemeral port). Throws core::Error naming the endpoint if it cannot bind.
    // `options` are set before binding, as ZeroMQ copies a listener's options when it binds.
    static Endpoint bind_router(Context& context, const std::string& endpoint,
                                std::string sender_name, const SocketOptions& options = {});
    // Connects a DEALER with routing id `identity`. ZeroMQ reconnects by itself, so the
    // peer may bind before or after.
    static Endpoint connect_dealer(Context& context, const std::string& endpoint,
                                   const std::string& identity, std::string sender_name,
                                   const SocketOptions& options = {});

    Endpoint(Endpoint&&) noexcept;
    Endpoint& operator=(Endpoint&&) noexcept;
    ~Endpoint();

    // The endpoint actually bound or connected (the real port for "tcp://...:*").
    const std::string& endpoint() const { return endpoint_; }
    void set_run_id(std::string run_id) { run_id_ = std::move(run_id); }
    // Refuse received messages (other than HELLO) whose envelope names another run.
    void expect_run_id(std::string run_id) { expected_run_id_ = std::move(run_id); }
    // Whether sent messages checksum their array frames too (default: yes).
    void set_checksum_arrays(bool on) { checksum_arrays_ = on; }

    // Shared memory (shm_pool.hpp): when enabled, arrays copied into shm_pool() are sent as
    // references to their segment instead of frames. Receiving shared arrays needs nothing:
    // any endpoint maps them and releases them when they are dropped.
    void enable_shared_memory(bool on) { shared_memory_ = on; }
    bool shared_memory() const { return shared_memory_; }
    // The pool to copy arrays into (null unless shared memory is enabled).
    ShmPool* shm_pool() { return shared_memory_ ? pool_.get() : nullptr; }
    const std::string& sender_name() const { return sender_; }

    // Sends one message. `peer` is the routing id on a ROUTER (ignored on a DEALER).
    // Returns false if the peer is not connected (ROUTER), or if a DEALER with a send timeout
    // could not hand the message to a connection within it; arrays are not copied.
    // Nothing of a message that returned false was sent, and its sequence number is unused.
    bool send(v1::MessageType type, const google::protobuf::MessageLite& payload, std::int64_t tick,
              std::vector<Array> arrays = {}, const std::string& peer = {});

    // A DEALER's send() waits at most `timeout` for a connection to take a message (ZeroMQ
    // holds messages only for a connection whose handshake has succeeded). -1: no limit, the
    // default.
    void set_send_timeout(std::chrono::milliseconds timeout);

    // Re-sends a received message to `peer` under this endpoint's envelope (new sender and
    // sequence number); the payload and arrays are passed on without copying.
    bool forward(const Message& message, const std::string& peer = {});

    // Sends frames exactly as given, without an envelope: only for conformance tests that
    // must put malformed bytes on the wire.
    void send_raw(const std::vector<std::string>& frames, const std::string& peer = {});

    // Waits up to `timeout`; a signal ends the wait early as a timeout, so the caller can
    // look at why (SIGINT) and wait again.
    Received receive(std::chrono::milliseconds timeout);

    const ChannelStats& stats() const { return stats_; }

    // Forgets the sequence counters of a peer (it reconnected under a new identity).
    void forget_peer(const std::string& peer);

    // ROUTER: lets `peer` send shared arrays in segments whose names start with `prefix`
    // ("/granair-<pid>-"). A shared array from any other peer, or naming another segment, makes
    // its message malformed before anything is mapped. A DEALER maps what its one peer (the
    // coordinator it connected to) names.
    void allow_shared_memory(const std::string& peer, std::string prefix) {
        shm_prefixes_[peer] = std::move(prefix);
    }

  private:
    Endpoint(void* socket, bool router, std::string endpoint, std::string sender);
    void close();
    bool send_encoded(v1::MessageType type, const std::string& body, std::int64_t tick,
                      const std::vector<Array>& arrays, const std::string& peer);
    Received receive_one(std::chrono::milliseconds timeout);
    void flush_releases();

    void* socket_ = nullptr;  // zmq socket
    bool router_ = false;
    std::string endpoint_;
    std::string sender_;
    std::string run_id_;
    std::string expected_run_id_;  // "" = not checked
    bool checksum_arrays_ = true;
    bool shared_memory_ = false;
    std::shared_ptr<ShmPool> pool_ = ShmPool::create();
    std::unique_ptr<ShmMaps> maps_ = std::make_unique<ShmMaps>();
    std::shared_ptr<ReleaseQueue> releases_ = std::make_shared<ReleaseQueue>();
    bool flushing_ = false;
    std::map<std::string, std::uint64_t> sent_seq_;      // per peer
    std::map<std::string, std::uint64_t> received_seq_;  // per peer
    std::map<std::string, std::string> shm_prefixes_;    // ROUTER: allow_shared_memory()
    ChannelStats stats_;
};

}  // namespace granair::messaging
