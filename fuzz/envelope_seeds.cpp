// Writes the envelope fuzzer's seed corpus: one real message of each type, sent by an Endpoint
// the way the coordinator or a node sends it, captured off a raw ZeroMQ socket and stored in
// the input format of frames.hpp.
//   envelope_seeds DIR
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "common/messaging/endpoint.hpp"
#include "common/messaging/grid_spec.hpp"
#include "common/messaging/names.hpp"
#include "fuzz/frames.hpp"
#include "granair/v1/exchange.pb.h"
#include "granair/v1/session.pb.h"

namespace {

using namespace granair;
namespace arrays = messaging::arrays;
using messaging::Array;

std::vector<double> ramp(std::size_t n) {
    std::vector<double> v(n);
    std::iota(v.begin(), v.end(), 0.5);
    return v;
}

std::vector<Array> particle_arrays(std::size_t n, messaging::ShmPool* pool) {
    std::vector<std::uint64_t> ids(n);
    std::iota(ids.begin(), ids.end(), 0);
    const auto v3 = ramp(3 * n), v1 = ramp(n);
    return {Array::copy_u64(arrays::id, ids.data(), n, pool),
            Array::copy_f64(arrays::position, v3.data(), n, 3, pool),
            Array::copy_f64(arrays::velocity, v3.data(), n, 3, pool),
            Array::copy_f64(arrays::angular_velocity, v3.data(), n, 3, pool),
            Array::copy_f64(arrays::radius, v1.data(), n, 1, pool),
            Array::copy_f64(arrays::force, v3.data(), n, 3, pool)};
}

// A raw ZeroMQ socket in the Endpoint's context (inproc needs one context).
struct RawSocket {
    RawSocket(messaging::Context& context, int type, const std::string& identity = {})
        : handle(zmq_socket(context.handle(), type)) {
        if (!identity.empty()) ref().set(zmq::sockopt::routing_id, identity);
    }
    ~RawSocket() { zmq_close(handle); }
    RawSocket(const RawSocket&) = delete;
    RawSocket& operator=(const RawSocket&) = delete;
    zmq::socket_ref ref() { return zmq::socket_ref(zmq::from_handle, handle); }
    std::vector<std::string> receive() {
        std::vector<zmq::message_t> frames;
        (void)zmq::recv_multipart(ref(), std::back_inserter(frames));
        std::vector<std::string> out;
        for (const auto& f : frames)
            out.push_back(f.to_string());
        return out;
    }
    void* handle;
};

class Writer {
  public:
    explicit Writer(std::string dir) : dir_(std::move(dir)) {
        capture_router_.ref().bind("inproc://seeds-node");
        node_ = std::make_unique<messaging::Endpoint>(messaging::Endpoint::connect_dealer(
            context_, "inproc://seeds-node", "fuzz-node", "dem"));
        coordinator_ = std::make_unique<messaging::Endpoint>(
            messaging::Endpoint::bind_router(context_, "inproc://seeds-coord", "coordinator"));
        capture_dealer_.ref().connect("inproc://seeds-coord");
        for (auto* e : {node_.get(), coordinator_.get()}) {
            e->set_run_id("fuzz-run");
            e->set_checksum_arrays(true);
        }
        // Each ROUTER learns its peer's routing id from the peer's first message.
        node_->send(v1::HEARTBEAT, v1::Heartbeat(), 0);
        (void)capture_router_.receive();
        capture_dealer_.ref().send(zmq::str_buffer("hi"));
        (void)coordinator_->receive(std::chrono::milliseconds(5000));
    }

    messaging::Endpoint& node() { return *node_; }
    messaging::Endpoint& coordinator() { return *coordinator_; }

    // A message the node sends (the coordinator's ROUTER receives it).
    void from_node(const std::string& name, v1::MessageType type,
                   const google::protobuf::MessageLite& payload, std::vector<Array> as = {}) {
        node_->forget_peer("");  // every seed is its sender's first message (sequence 1)
        node_->send(type, payload, 7, std::move(as));
        auto frames = capture_router_.receive();
        frames.erase(frames.begin());  // the routing id ZeroMQ adds on a ROUTER
        write(name, 0, frames);
    }

    // A message the coordinator sends (a node's DEALER receives it).
    void to_node(const std::string& name, v1::MessageType type,
                 const google::protobuf::MessageLite& payload, std::vector<Array> as = {}) {
        coordinator_->forget_peer("fuzz-node");
        coordinator_->send(type, payload, 7, std::move(as), "fuzz-node");
        write(name, fuzz::kToNode, capture_dealer_.receive());
    }

  private:
    void write(const std::string& name, std::uint8_t flags, const std::vector<std::string>& f) {
        std::ofstream(dir_ + "/" + name, std::ios::binary) << fuzz::encode_frames(flags, f);
    }

    std::string dir_;
    messaging::Context context_;
    RawSocket capture_router_{context_, ZMQ_ROUTER};
    RawSocket capture_dealer_{context_, ZMQ_DEALER, "fuzz-node"};
    std::unique_ptr<messaging::Endpoint> node_, coordinator_;
};

void write_seeds(Writer& w) {
    v1::Hello hello;
    hello.set_role(v1::ROLE_DEM);
    hello.set_node_name("dem");
    hello.set_protocol_major(messaging::kProtocolMajor);
    hello.set_protocol_minor(messaging::kProtocolMinor);
    hello.set_pid(1234);
    hello.set_host("localhost");
    hello.set_software("granair dem-node 0.1.0");
    hello.mutable_capabilities()->add_provides(arrays::position);
    hello.mutable_capabilities()->add_models(messaging::models::gravity);
    w.from_node("hello", v1::HELLO, hello);

    v1::Welcome welcome;
    welcome.set_run_id("fuzz-run");
    welcome.set_heartbeat_interval_s(0.5);
    welcome.set_coordinator_timeout_s(10);
    welcome.set_checksum_arrays(true);
    w.to_node("welcome", v1::WELCOME, welcome);

    v1::Reject reject;
    reject.set_reason("node 'dem' speaks protocol 2.0, this coordinator speaks protocol 1.4");
    w.to_node("reject", v1::REJECT, reject);

    v1::Setup setup;
    setup.mutable_schedule()->set_dem_dt_s(1e-5);
    setup.mutable_schedule()->set_coupling_interval(10);
    setup.mutable_schedule()->set_cfd_steps_per_interval(1);
    setup.mutable_schedule()->set_end_tick(100);
    setup.set_gas_coupled(true);
    w.to_node("setup", v1::SETUP, setup);

    v1::Ready ready;
    ready.set_particle_count(4);
    w.from_node("ready", v1::READY, ready);

    v1::Advance advance;
    advance.set_target_tick(10);
    advance.set_substeps(10);
    advance.set_send_particle_state(true);
    advance.set_send_fields(true);
    w.to_node("advance", v1::ADVANCE, advance);

    v1::Advanced advanced;
    advanced.set_tick_reached(10);
    advanced.set_substeps_done(10);
    advanced.set_compute_s(0.01);
    w.from_node("advanced", v1::ADVANCED, advanced);

    v1::Heartbeat hb;
    hb.set_tick(10);
    hb.set_substep(3);
    hb.set_substeps_total(10);
    hb.set_busy(true);
    w.from_node("heartbeat", v1::HEARTBEAT, hb);

    v1::Error error;
    error.set_node("dem");
    error.set_tick(10);
    error.set_reason("particle 3 left the domain");
    w.from_node("error", v1::ERROR, error);

    v1::Shutdown shutdown;
    shutdown.set_reason("done");
    w.to_node("shutdown", v1::SHUTDOWN, shutdown);

    v1::Bye bye;
    bye.mutable_counters()->set_steps(100);
    bye.mutable_counters()->set_messages_sent(12);
    w.from_node("bye", v1::BYE, bye);

    v1::ShmRelease release;
    release.add_segments("/granair-1234-0");
    w.to_node("shm_release", v1::SHM_RELEASE, release);

    v1::ParticleState ps;
    ps.set_tick(10);
    ps.set_time_s(1e-4);
    ps.set_count(4);
    w.from_node("particle_state", v1::PARTICLE_STATE, ps, particle_arrays(4, nullptr));
    w.to_node("particle_state_forwarded", v1::PARTICLE_STATE, ps, particle_arrays(4, nullptr));

    v1::ParticleFluidForces ff;
    ff.set_tick(10);
    ff.set_count(4);
    {
        std::vector<std::uint64_t> ids{0, 1, 2, 3};
        const auto v3 = ramp(12), v1 = ramp(4);
        w.from_node("fluid_forces_per_substep", v1::PARTICLE_FLUID_FORCES, ff,
                    {Array::copy_u64(arrays::id, ids.data(), 4),
                     Array::copy_f64(arrays::drag_coefficient, v1.data(), 4, 1),
                     Array::copy_f64(arrays::gas_velocity, v3.data(), 4, 3),
                     Array::copy_f64(arrays::pressure_gradient, v3.data(), 4, 3)});
        w.to_node("fluid_forces_fixed", v1::PARTICLE_FLUID_FORCES, ff,
                  {Array::copy_u64(arrays::id, ids.data(), 4),
                   Array::copy_f64(arrays::force, v3.data(), 4, 3)});
    }

    v1::GridFields gf;
    gf.set_tick(10);
    core::GridShape g;
    g.cells[0] = 2;
    g.cells[1] = 2;
    g.cells[2] = 1;
    g.origin = {0, 0, 0};
    g.spacing = {0.1, 0.1, 0.1};
    *gf.mutable_grid() = messaging::to_proto(g);
    {
        const auto v3 = ramp(12), v1 = ramp(4);
        w.from_node("grid_fields", v1::GRID_FIELDS, gf,
                    {Array::copy_f64(arrays::void_fraction, v1.data(), 4, 1),
                     Array::copy_f64(arrays::pressure, v1.data(), 4, 1),
                     Array::copy_f64(arrays::gas_velocity, v3.data(), 4, 3)});
    }

    // Shared memory: arrays of 256 KiB or more travel as segment references (empty frames).
    // The payload-only checksum is what a same-host run uses (nodes.checksum_arrays: auto).
    w.node().enable_shared_memory(true);
    w.node().set_checksum_arrays(false);
    const std::size_t n = messaging::ShmPool::kMinBytes / 8;  // radius: exactly 256 KiB
    ps.set_count(n);
    w.from_node("particle_state_shared", v1::PARTICLE_STATE, ps,
                particle_arrays(n, w.node().shm_pool()));
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::cerr << "usage: envelope_seeds DIR\n";
        return 2;
    }
    Writer w(argv[1]);
    write_seeds(w);
    return 0;
}
