// libFuzzer harness: multipart frames -> Endpoint::receive -> the payload and its arrays, the
// decode path of the coordinator (ROUTER) and of a node (DEALER). Input format: frames.hpp.
//
// The frames go over a real ZeroMQ pair (inproc), so receive() sees them exactly as it sees a
// peer's: frame count, envelope, version, run id, type, payload length, array descriptors,
// shared-memory references, checksum and sequence. A message it accepts is then decoded as the
// receivers do: the payload parsed as the type's message, and the arrays of a data message
// checked (Message::array) against the count its payload declares and read to the last byte,
// so that an array shorter than its descriptor says shows up under ASan.
//
// Not mapped: shared memory named by the input. A shared-array reference is pointed at a
// segment the harness owns (the offset and size stay as fuzzed). Each input starts with fresh
// sequence counters (forget_peer), so inputs do not depend on one another.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "common/core/check.hpp"
#include "common/messaging/endpoint.hpp"
#include "common/messaging/grid_spec.hpp"
#include "common/messaging/names.hpp"
#include "fuzz/frames.hpp"
#include "granair/v1/exchange.pb.h"
#include "granair/v1/session.pb.h"

namespace {

using namespace granair;
using messaging::Message;
namespace arrays = messaging::arrays;

constexpr const char* kRunId = "fuzz-run";
constexpr const char* kNodeId = "fuzz-node";
// inproc delivers before send() returns; the wait only bounds a lost message.
constexpr std::chrono::milliseconds kWait{5000};

struct Harness {
    messaging::Context context;
    messaging::Endpoint router =
        messaging::Endpoint::bind_router(context, "inproc://envelope-fuzzer", "coordinator");
    messaging::Endpoint dealer = messaging::Endpoint::connect_dealer(
        context, "inproc://envelope-fuzzer", kNodeId, "fuzz-node");
    std::shared_ptr<messaging::ShmPool> pool = messaging::ShmPool::create();
    std::shared_ptr<messaging::ShmPool::Slot> segment = pool->allocate(1 << 20);

    Harness() {
        // Protobuf logs every string field that is not UTF-8; mutated inputs have many.
        google::protobuf::SetLogHandler(nullptr);
        router.set_run_id(kRunId);
        router.expect_run_id(kRunId);
        dealer.set_run_id(kRunId);
        dealer.expect_run_id(kRunId);
        // The ROUTER learns the node's routing id from its first message.
        v1::Heartbeat hb;
        dealer.send(v1::HEARTBEAT, hb, 0);
        const auto r = router.receive(kWait);
        if (r.status != messaging::ReceiveStatus::message) std::abort();
        router.forget_peer(kNodeId);
        dealer.forget_peer("");
    }
};

Harness& harness() {
    static Harness h;
    return h;
}

// Reads every byte of an array (ASan sees a read past what was received).
std::uint64_t touch(const messaging::Array& a) {
    std::uint64_t x = 0;
    const auto* p = static_cast<const unsigned char*>(a.data());
    for (std::size_t i = 0; i < a.bytes(); ++i)
        x += p[i];
    return x;
}

// The element count of each array of a data message must match its payload's count, as the
// coordinator (advance.cpp, recorder.cpp) and the nodes (dem_adapter.cpp, cfd_adapter.cpp)
// check it before they read count x components values.
void read_arrays(const Message& m, std::int64_t count,
                 std::initializer_list<std::pair<const char*, std::uint32_t>> wanted) {
    std::uint64_t sum = 0;
    for (const auto& [name, components] : wanted) {
        if (!m.find(name)) continue;
        const auto& a = m.array(name, v1::FLOAT64, components, count);
        const auto values = a.as_f64();
        if (values.size() != static_cast<std::size_t>(count) * components) std::abort();
        sum += touch(a);
    }
    if (m.find(arrays::id)) {
        const auto ids = m.array(arrays::id, v1::UINT64, 1, count).as_u64();
        if (ids.size() != static_cast<std::size_t>(count)) std::abort();
    }
    (void)sum;
}

void decode(const Message& m) {
    switch (m.type()) {
        case v1::HELLO:
            (void)m.parse<v1::Hello>();
            break;
        case v1::WELCOME:
            (void)m.parse<v1::Welcome>();
            break;
        case v1::REJECT:
            (void)m.parse<v1::Reject>();
            break;
        case v1::SETUP:
            (void)m.parse<v1::Setup>();
            break;
        case v1::READY:
            (void)m.parse<v1::Ready>();
            break;
        case v1::ADVANCE:
            (void)m.parse<v1::Advance>();
            break;
        case v1::ADVANCED:
            (void)m.parse<v1::Advanced>();
            break;
        case v1::HEARTBEAT:
            (void)m.parse<v1::Heartbeat>();
            break;
        case v1::ERROR:
            (void)m.parse<v1::Error>();
            break;
        case v1::SHUTDOWN:
            (void)m.parse<v1::Shutdown>();
            break;
        case v1::BYE:
            (void)m.parse<v1::Bye>();
            break;
        case v1::PARTICLE_STATE: {
            const auto ps = m.parse<v1::ParticleState>();
            read_arrays(m, static_cast<std::int64_t>(ps.count()),
                        {{arrays::position, 3},
                         {arrays::velocity, 3},
                         {arrays::angular_velocity, 3},
                         {arrays::radius, 1},
                         {arrays::force, 3}});
            break;
        }
        case v1::PARTICLE_FLUID_FORCES: {
            const auto ff = m.parse<v1::ParticleFluidForces>();
            read_arrays(m, static_cast<std::int64_t>(ff.count()),
                        {{arrays::force, 3},
                         {arrays::drag_coefficient, 1},
                         {arrays::gas_velocity, 3},
                         {arrays::pressure_gradient, 3}});
            break;
        }
        case v1::GRID_FIELDS: {
            const auto gf = m.parse<v1::GridFields>();
            const auto grid = messaging::from_proto(gf.grid());
            read_arrays(m, static_cast<std::int64_t>(grid.count()),
                        {{arrays::void_fraction, 1},
                         {arrays::solid_fraction, 1},
                         {arrays::pressure, 1},
                         {arrays::gas_velocity, 3}});
            break;
        }
        default:
            break;
    }
}

// Points every shared-array reference at the harness's own segment.
void own_segments(std::vector<std::string>& frames, const std::string& segment) {
    v1::Envelope env;
    if (frames.empty() || !env.ParseFromString(frames[0])) return;
    bool changed = false;
    for (auto& d : *env.mutable_arrays()) {
        if (!d.has_shared()) continue;
        d.mutable_shared()->set_segment(segment);
        changed = true;
    }
    if (changed) frames[0] = env.SerializeAsString();
}

// Writes the checksum the frames need into their envelope (kFixChecksum).
void fix_checksum(std::vector<std::string>& frames) {
    v1::Envelope env;
    if (frames.size() < 2 || !env.ParseFromString(frames[0])) return;
    std::vector<messaging::Array> as;
    for (std::size_t i = 2; i < frames.size(); ++i) {
        const auto d = static_cast<int>(i - 2) < env.arrays_size()
                           ? env.arrays(static_cast<int>(i - 2))
                           : v1::ArrayDescriptor();
        as.push_back(messaging::Array::view(d, nullptr, frames[i].data(), frames[i].size()));
    }
    env.set_payload_checksum(messaging::checksum(frames[1], as, env.arrays_checksummed()));
    frames[0] = env.SerializeAsString();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    Harness& h = harness();
    const std::uint8_t flags = data[0];
    std::vector<std::string> frames = fuzz::decode_frames(data + 1, size - 1);
    if (frames.empty() || frames.size() > 64) return 0;
    own_segments(frames, h.segment->name);
    if (flags & fuzz::kFixChecksum) fix_checksum(frames);

    const bool to_node = flags & fuzz::kToNode;
    messaging::Endpoint& sender = to_node ? h.router : h.dealer;
    messaging::Endpoint& receiver = to_node ? h.dealer : h.router;
    sender.send_raw(frames, to_node ? kNodeId : "");
    // A real message after it, so that the wait ends even when the input is one the receiver
    // consumes without a result (a valid SHM_RELEASE).
    sender.send(v1::HEARTBEAT, v1::Heartbeat(), 0, {}, to_node ? kNodeId : "");
    const auto r = receiver.receive(kWait);
    if (r.status == messaging::ReceiveStatus::timeout) std::abort();  // a message vanished
    static const bool verbose = std::getenv("ENVELOPE_FUZZER_VERBOSE") != nullptr;
    if (verbose)
        std::fprintf(stderr, "envelope_fuzzer: %s %s\n",
                     r.status == messaging::ReceiveStatus::message ? "accepted" : "malformed:",
                     r.status == messaging::ReceiveStatus::message
                         ? messaging::type_name(r.message.type()).c_str()
                         : r.error.c_str());
    if (r.status == messaging::ReceiveStatus::message) {
        try {
            decode(r.message);
        } catch (const messaging::ProtocolError&) {
            // a refused payload or array: what the receivers report, not a crash
        } catch (const granair::core::Error&) {
            // from_proto: a grid that is not one
        }
    }
    // Drain the rest (the heartbeat) and the receiver's SHM_RELEASEs for the arrays just
    // dropped, so nothing carries over to the next input.
    while (receiver.receive(std::chrono::milliseconds(0)).status !=
           messaging::ReceiveStatus::timeout) {
    }
    while (sender.receive(std::chrono::milliseconds(0)).status !=
           messaging::ReceiveStatus::timeout) {
    }
    receiver.forget_peer(to_node ? "" : kNodeId);
    sender.forget_peer(to_node ? kNodeId : "");
    return 0;
}
