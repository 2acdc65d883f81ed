#include "common/messaging/endpoint.hpp"

#include <google/protobuf/message_lite.h>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include <malloc.h>

#include <chrono>

namespace granair::messaging {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// ZeroMQ frees a zero-copy frame by calling this with the heap-held owner.
void release_owner(void* /*data*/, void* hint) {
    delete static_cast<std::shared_ptr<const void>*>(hint);
}

zmq::socket_ref ref(void* s) {
    return zmq::socket_ref(zmq::from_handle, s);
}

}  // namespace

ChannelStats& ChannelStats::operator+=(const ChannelStats& o) {
    messages_sent += o.messages_sent;
    messages_received += o.messages_received;
    bytes_sent += o.bytes_sent;
    bytes_received += o.bytes_received;
    messaging_s += o.messaging_s;
    serialization_s += o.serialization_s;
    return *this;
}

struct Context::Impl {
    zmq::context_t ctx;
};
Context::Context() : impl_(std::make_unique<Impl>()) {
    keep_large_buffers();
}

void keep_large_buffers() {
    static const bool done = [] {
        // Message buffers of up to 32 MiB (a 3-vector array of ~1.4e6 particles) come from
        // the heap and are reused, instead of fresh mmap()ed pages each time, whose first-touch
        // page faults cost far more than a memcpy of the same bytes. One arena: ZeroMQ's I/O
        // thread allocates the received frames and frees the sent ones; with per-thread arenas
        // those buffers are returned to the OS and faulted in again on every message. What
        // each setting measured: bench/exchange.md.
        mallopt(M_ARENA_MAX, 1);
        mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
        mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
        return true;
    }();
    (void)done;
}
Context::~Context() = default;
void* Context::handle() {
    return impl_->ctx.handle();
}

Endpoint::Endpoint(void* socket, bool router, std::string endpoint, std::string sender)
    : socket_(socket),
      router_(router),
      endpoint_(std::move(endpoint)),
      sender_(std::move(sender)) {}

Endpoint::Endpoint(Endpoint&& o) noexcept {
    *this = std::move(o);
}
Endpoint& Endpoint::operator=(Endpoint&& o) noexcept {
    if (this != &o) {
        close();
        socket_ = o.socket_;
        o.socket_ = nullptr;
        router_ = o.router_;
        endpoint_ = std::move(o.endpoint_);
        sender_ = std::move(o.sender_);
        run_id_ = std::move(o.run_id_);
        expected_run_id_ = std::move(o.expected_run_id_);
        checksum_arrays_ = o.checksum_arrays_;
        shared_memory_ = o.shared_memory_;
        pool_ = std::move(o.pool_);
        maps_ = std::move(o.maps_);
        releases_ = std::move(o.releases_);
        sent_seq_ = std::move(o.sent_seq_);
        received_seq_ = std::move(o.received_seq_);
        shm_prefixes_ = std::move(o.shm_prefixes_);
        stats_ = o.stats_;
    }
    return *this;
}
Endpoint::~Endpoint() {
    close();
}

void Endpoint::close() {
    if (socket_) {
        zmq_close(socket_);
        socket_ = nullptr;
    }
}

namespace {
void* make_socket(Context& context, int type, const SocketOptions& options) {
    void* s = zmq_socket(context.handle(), type);
    core::check(s != nullptr, "cannot create a ZeroMQ socket: ", zmq_strerror(zmq_errno()));
    // Linger bounds how long closing waits to deliver what is queued (a final Bye).
    ref(s).set(zmq::sockopt::linger, 2000);
    ref(s).set(zmq::sockopt::maxmsgsize, options.max_frame_bytes);

    return s;
}
}  // namespace

Endpoint Endpoint::bind_router(Context& context, const std::string& endpoint,
                               std::string sender_name, const SocketOptions& options) {
    void* s = make_socket(context, ZMQ_ROUTER, options);
    ref(s).set(zmq::sockopt::router_mandatory, 1);  // sending to a gone peer is an error
    if (!options.curve_secret_key.empty()) {
        ref(s).set(zmq::sockopt::curve_server, 1);
        ref(s).set(zmq::sockopt::curve_secretkey, options.curve_secret_key);
        ref(s).set(zmq::sockopt::zap_domain, "granair");
    }
    if (zmq_bind(s, endpoint.c_str()) != 0) {
        std::string why = zmq_strerror(zmq_errno());
        zmq_close(s);
        throw core::Error("cannot bind the coordinator endpoint '" + endpoint + "': " + why);
    }
    std::string real = ref(s).get(zmq::sockopt::last_endpoint);
    return Endpoint(s, true, real, std::move(sender_name));
}

Endpoint Endpoint::connect_dealer(Context& context, const std::string& endpoint,
                                  const std::string& identity, std::string sender_name,
                                  const SocketOptions& options) {
    void* s = make_socket(context, ZMQ_DEALER, options);
    if (!options.curve_server_key.empty()) {
        ref(s).set(zmq::sockopt::curve_serverkey, options.curve_server_key);
        ref(s).set(zmq::sockopt::curve_publickey, options.curve_public_key);
        ref(s).set(zmq::sockopt::curve_secretkey, options.curve_secret_key);
    }
    ref(s).set(zmq::sockopt::routing_id, identity);
    if (zmq_connect(s, endpoint.c_str()) != 0) {
        std::string why = zmq_strerror(zmq_errno());
        zmq_close(s);
        throw core::Error("cannot connect to '" + endpoint + "': " + why);
    }
    return Endpoint(s, false, endpoint, std::move(sender_name));
}

void Endpoint::forget_peer(const std::string& peer) {
    sent_seq_.erase(peer);
    received_seq_.erase(peer);
    shm_prefixes_.erase(peer);
}

bool Endpoint::send(v1::MessageType type, const google::protobuf::MessageLite& payload,
                    std::int64_t tick, std::vector<Array> arrays, const std::string& peer) {
    const auto t0 = Clock::now();
    std::string body;
    payload.SerializeToString(&body);
    stats_.serialization_s += seconds_since(t0);
    return send_encoded(type, body, tick, arrays, peer);
}

bool Endpoint::forward(const Message& message, const std::string& peer) {
    return send_encoded(message.type(), message.payload, message.tick(), message.arrays, peer);
}

void Endpoint::flush_releases() {
    if (flushing_) return;
    flushing_ = true;
    for (auto& [peer, segments] : releases_->take()) {
        v1::ShmRelease r;
        for (auto& s : segments)
            r.add_segments(s);
        send(v1::SHM_RELEASE, r, 0, {}, peer);
    }
    flushing_ = false;
}

bool Endpoint::send_encoded(v1::MessageType type, const std::string& body, std::int64_t tick,
                            const std::vector<Array>& arrays, const std::string& peer) {
    flush_releases();
    const auto t0 = Clock::now();
    v1::Envelope env;
    env.set_protocol_major(kProtocolMajor);
    env.set_protocol_minor(kProtocolMinor);
    env.set_type(type);
    env.set_run_id(run_id_);
    env.set_sender(sender_);
    env.set_tick(tick);
    env.set_sequence(sent_seq_[router_ ? peer : std::string()] + 1);
    env.set_payload_length(body.size());
    env.set_arrays_checksummed(checksum_arrays_);
    env.set_payload_checksum(checksum(body, arrays, checksum_arrays_));
    // Arrays in this endpoint's shared-memory pool travel as references (empty frames).
    std::vector<bool> shared(arrays.size(), false);
    for (std::size_t i = 0; i < arrays.size(); ++i) {
        const auto& a = arrays[i];
        auto* d = env.add_arrays();
        *d = a.descriptor();
        d->clear_shared();  // a forwarded shared array travels as a frame
        const auto& slot = a.shm_slot();
        if (shared_memory_ && slot && slot->pool == pool_) {
            shared[i] = true;
            d->mutable_shared()->set_segment(slot->name);
            d->mutable_shared()->set_size(slot->size);
            d->mutable_shared()->set_offset(0);
        }
    }
    std::string head = env.SerializeAsString();
    stats_.serialization_s += seconds_since(t0);

    const auto t1 = Clock::now();
    auto sock = ref(socket_);
    std::size_t bytes = head.size() + body.size();
    try {
        if (router_) sock.send(zmq::buffer(peer), zmq::send_flags::sndmore);
        // A DEALER with a send timeout gives up if its first frame is not taken (no connection
        // to the peer: ZeroMQ detaches the pipe of a connection whose handshake failed). The
        // other frames of a message that has started always follow it.
        if (!sock.send(zmq::buffer(head), zmq::send_flags::sndmore) && !router_) {
            stats_.messaging_s += seconds_since(t1);
            return false;
        }
        sock.send(zmq::buffer(body),
                  arrays.empty() ? zmq::send_flags::none : zmq::send_flags::sndmore);
        for (std::size_t i = 0; i < arrays.size(); ++i) {
            bytes += arrays[i].bytes();
            if (shared[i]) {
                arrays[i].shm_slot()->sent = true;  // busy until the peer releases it
                sock.send(zmq::message_t(),
                          i + 1 < arrays.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
                continue;
            }
            // Zero copy: ZeroMQ keeps the array's owner alive until the bytes are out.
            auto* hint = new std::shared_ptr<const void>(arrays[i].owner());
            zmq::message_t frame(const_cast<void*>(arrays[i].data()), arrays[i].bytes(),
                                 release_owner, hint);
            sock.send(frame,
                      i + 1 < arrays.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
        }
    } catch (const zmq::error_t& e) {
        stats_.messaging_s += seconds_since(t1);
        if (e.num() == EHOSTUNREACH) return false;
        throw core::Error(core::detail::concat("cannot send ", type_name(type), " on '", endpoint_,
                                               "': ", e.what()));
    }
    stats_.messaging_s += seconds_since(t1);
    ++sent_seq_[router_ ? peer : std::string()];
    ++stats_.messages_sent;
    stats_.bytes_sent += bytes;
    return true;
}

void Endpoint::set_send_timeout(std::chrono::milliseconds timeout) {
    ref(socket_).set(zmq::sockopt::sndtimeo, static_cast<int>(timeout.count()));
}

void Endpoint::send_raw(const std::vector<std::string>& frames, const std::string& peer) {
    auto sock = ref(socket_);
    if (router_) sock.send(zmq::buffer(peer), zmq::send_flags::sndmore);
    for (std::size_t i = 0; i < frames.size(); ++i)
        sock.send(zmq::buffer(frames[i]),
                  i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
}

Received Endpoint::receive(std::chrono::milliseconds timeout) {
    // SHM_RELEASE is handled here, not returned: the wait goes on for the rest of `timeout`.
    const auto deadline = Clock::now() + timeout;
    while (true) {
        flush_releases();
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
        Received r = receive_one(std::max(left, std::chrono::milliseconds(0)));
        if (r.status != ReceiveStatus::message || r.message.type() != v1::SHM_RELEASE) return r;
        v1::ShmRelease rel;
        if (rel.ParseFromString(r.message.payload))
            for (const auto& s : rel.segments())
                pool_->release(s);
        if (Clock::now() >= deadline) return Received{};
    }
}

namespace {
// Owner of a received shared-memory array: dropping the last reference queues its release.
struct ReleaseToken {
    ReleaseToken(std::shared_ptr<ReleaseQueue> q, std::string p, std::string s)
        : queue(std::move(q)), peer(std::move(p)), segment(std::move(s)) {}
    ReleaseToken(const ReleaseToken&) = delete;
    ReleaseToken& operator=(const ReleaseToken&) = delete;
    ~ReleaseToken() { queue->push(peer, segment); }
    std::shared_ptr<ReleaseQueue> queue;
    std::string peer, segment;
};
}  // namespace

Received Endpoint::receive_one(std::chrono::milliseconds timeout) {
    Received r;
    zmq::pollitem_t item{socket_, 0, ZMQ_POLLIN, 0};
    try {
        if (zmq::poll(&item, 1, timeout) == 0) return r;  // timeout
    } catch (const zmq::error_t& e) {
        if (e.num() == EINTR) return r;  // a signal: the caller looks at why, then polls again
        throw core::Error(std::string("cannot poll '") + endpoint_ + "': " + e.what());
    }

    const auto t0 = Clock::now();
    std::vector<zmq::message_t> frames;
    (void)zmq::recv_multipart(ref(socket_), std::back_inserter(frames));
    stats_.messaging_s += seconds_since(t0);
    ++stats_.messages_received;
    for (const auto& f : frames)
        stats_.bytes_received += f.size();

    const auto t1 = Clock::now();
    std::size_t first = 0;
    if (router_) {
        if (frames.empty()) {
            r.status = ReceiveStatus::malformed;
            r.error = "an empty message";
            return r;
        }
        r.peer = frames[0].to_string();
        first = 1;
    }
    auto malformed = [&](std::string why) {
        r.status = ReceiveStatus::malformed;
        r.error = std::move(why);
        stats_.serialization_s += seconds_since(t1);
        return r;
    };
    const std::size_t n = frames.size() - first;
    if (n < 2)
        return malformed(core::detail::concat(n, " frame(s), expected an envelope and a payload"));
    Message& m = r.message;
    if (!m.envelope.ParseFromArray(frames[first].data(), static_cast<int>(frames[first].size())))
        return malformed(core::detail::concat("an envelope of ", frames[first].size(),
                                              " bytes that does not parse"));
    const auto& env = m.envelope;
    const std::string what = type_name(env.type()) + " from '" + env.sender() + "'";
    if (env.type() != v1::HELLO && env.protocol_major() != kProtocolMajor)
        return malformed(core::detail::concat(what, " speaks protocol ", env.protocol_major(), ".",
                                              env.protocol_minor(), ", this process speaks ",
                                              kProtocolMajor, ".", kProtocolMinor));
    if (!expected_run_id_.empty() && env.type() != v1::HELLO && env.run_id() != expected_run_id_)
        return malformed(core::detail::concat(what, " belongs to run '", env.run_id(),
                                              "', this is run '", expected_run_id_, "'"));
    if (!v1::MessageType_IsValid(env.type()) || env.type() == v1::MESSAGE_TYPE_UNSPECIFIED)
        return malformed(core::detail::concat("a message of unknown type ",
                                              static_cast<int>(env.type()), " from '", env.sender(),
                                              "'"));
    if (frames[first + 1].size() != env.payload_length())
        return malformed(core::detail::concat(what, " with a payload of ", frames[first + 1].size(),
                                              " bytes, the envelope says ", env.payload_length(),
                                              " (truncated?)"));
    if (static_cast<std::size_t>(env.arrays_size()) != n - 2)
        return malformed(core::detail::concat(what, " with ", n - 2,
                                              " array frame(s), the "
                                              "envelope declares ",
                                              env.arrays_size()));
    m.payload = frames[first + 1].to_string();
    // The segments the peer may name (allow_shared_memory): a peer not admitted maps
    // nothing, whatever its descriptors say.
    const auto prefix = router_ ? shm_prefixes_.find(r.peer) : shm_prefixes_.end();
    for (int i = 0; i < env.arrays_size(); ++i) {
        const auto& d = env.arrays(i);
        auto& f = frames[first + 2 + static_cast<std::size_t>(i)];
        const std::size_t esize = Array::element_size(d.dtype());
        // count x components x size without overflow: a descriptor whose product wraps
        // around would otherwise pass for a short (or empty) frame.
        std::uint64_t want = 0;
        const bool wraps =
            __builtin_mul_overflow(d.count(), std::uint64_t{d.components()}, &want) ||
            __builtin_mul_overflow(want, std::uint64_t{esize}, &want);
        if (wraps)
            return malformed(core::detail::concat(what, ": array '", d.name(), "' declares ",
                                                  d.count(), " x ", d.components(),
                                                  " elements, more bytes than can be addressed"));
        if (d.has_shared()) {
            const auto& sh = d.shared();
            if (router_ &&
                (prefix == shm_prefixes_.end() || !sh.segment().starts_with(prefix->second)))
                return malformed(core::detail::concat(
                    what, ": shared array '", d.name(), "' names segment '", sh.segment(),
                    "', which is not one this peer may share (",
                    prefix == shm_prefixes_.end() ? std::string("it may share none")
                                                  : "its own are " + prefix->second + "*",
                    ")"));
            // offset + want <= size, written so that it cannot wrap around.
            if (f.size() != 0 || esize == 0 || d.components() == 0 || sh.offset() > sh.size() ||
                want > sh.size() - sh.offset())
                return malformed(core::detail::concat(
                    what, ": shared array '", d.name(), "' (", want, " bytes at offset ",
                    sh.offset(), " of segment '", sh.segment(), "', ", sh.size(),
                    " bytes) does not fit, or its frame is not empty"));
            const void* base = nullptr;
            try {
                base = maps_->map(sh.segment(), sh.size());
            } catch (const core::Error& e) {
                return malformed(what + ": " + e.what());
            }
            auto token = std::make_shared<ReleaseToken>(releases_, r.peer, sh.segment());
            m.arrays.push_back(
                Array::view(d, token, static_cast<const char*>(base) + sh.offset(), want));
            stats_.bytes_received += want;
            continue;
        }
        if (esize == 0 || d.components() == 0 || f.size() != want)
            return malformed(core::detail::concat(what, ": array '", d.name(), "' has ", f.size(),
                                                  " bytes, its descriptor (",
                                                  v1::DType_Name(d.dtype()), ", ", d.count(), " x ",
                                                  d.components(), ") needs ", want));
        auto owner = std::make_shared<zmq::message_t>(std::move(f));
        const void* data = owner->data();
        const std::size_t size = owner->size();
        m.arrays.push_back(
            Array::view(d, std::shared_ptr<const void>(owner, owner.get()), data, size));
    }
    const std::uint64_t sum = checksum(m.payload, m.arrays, env.arrays_checksummed());
    if (sum != env.payload_checksum())
        return malformed(core::detail::concat(what, " at tick ", env.tick(),
                                              " fails its checksum (corrupted bytes)"));
    auto& last = received_seq_[r.peer];
    if (env.sequence() == 0 || env.sequence() <= last)
        return malformed(core::detail::concat(
            what, " has sequence number ", env.sequence(), ", expected ", last + 1,
            env.sequence() == 0 ? " (numbers start at 1)"
                                : core::detail::concat(" (a duplicated message: number ",
                                                       env.sequence(), " was already received)")));
    if (env.sequence() != last + 1)
        return malformed(core::detail::concat(what, " has sequence number ", env.sequence(),
                                              ", expected ", last + 1, " (",
                                              env.sequence() - last - 1, " message(s) were lost)"));
    last = env.sequence();
    stats_.serialization_s += seconds_since(t1);
    r.status = ReceiveStatus::message;
    return r;
}

}  // namespace granair::messaging
