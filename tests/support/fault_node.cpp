// fault_node: a second, independent implementation of the node side of the protocol
// (session.proto), written directly on the messaging layer, for protocol tests. It behaves
// like a well-mannered node of either role (data of the right shapes, gas at rest, particles
// at rest, no fluid force) until told to misbehave:
//   --fault garbage@T       answers the Advance to tick T with random bytes
//   --fault checksum@T      ... with a valid envelope whose checksum is wrong
//   --fault truncated@T     ... with a payload shorter than the envelope says
//   --fault wrong-tick@T    ... with Advanced{T + 1}
//   --fault unexpected@T    ... with a READY
//   --fault hang@T          stops making progress at tick T (heartbeats go on)
//   --fault exit@T          exits with code 7 when asked to advance to tick T
//   --fault nan-position@T  its ParticleState of tick T has a NaN z at particle kBadIndex
//   --fault zero-radius@T   ... a radius of 0 there
//   --fault duplicate-id@T  ... the id of another particle there
//   --fault duplicate@T     sends its Advanced to tick T twice, the same frames (sequence too)
//   --fault drop-advance@T  ignores the Advance to tick T, as if it was lost on the way
//   --fault drop-advanced@T advances to tick T but never sends its Advanced (lost on the way)
//   --fault no-capabilities says Hello without capabilities
//   --fault wrong-shape@T   its ParticleState of tick T has 'position' of 2 components
//   --fault hb-sequence     numbers its first heartbeat 2 (as if the first one was lost)
//   --fault busy-silent     sends no heartbeat while it computes an Advance
//   --fault no-bye          exits 0 on Shutdown without saying Bye
//   --advance-seconds S     takes S seconds over each Advance with substeps, its substep rising
//   --setup-seconds S       takes S seconds over its Setup, reporting its progress (heartbeats
//                           busy, substep rising every 50 ms: a dem-node settling its powder)
//   --fault setup-quiet     ... without reporting it (heartbeats idle, as an older node)
//   --fault setup-hang      reports one step of its Setup, then none (heartbeats go on)
//   --hello-delay S         waits S seconds before it says Hello
//   --claim-pid P           says Hello with pid P instead of its own
//   --protocol-major K      says Hello with protocol major version K
//   --protocol-minor K      ... and minor version K (default: this build's, or 0 for another
//                           major)
// Exit codes: 0 after Shutdown, 3 if rejected, 4 if the coordinator went silent, 7 (exit@).
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <optional>
#include <random>
#include <thread>

#include "common/messaging/endpoint.hpp"
#include "common/messaging/grid_spec.hpp"
#include "common/messaging/spawn_secret.hpp"
#include "granair/v1/exchange.pb.h"
#include "granair/v1/session.pb.h"

using namespace granair;
using namespace std::chrono_literals;

namespace {

struct Options {
    std::string endpoint, name = "fault", role = "dem", fault = "none";
    std::uint32_t major = messaging::kProtocolMajor;
    std::optional<std::uint32_t> minor;
    double wait_s = 20;
    double setup_s = 0;
    double hello_delay_s = 0;
    double advance_s = 0;
    std::optional<long> claim_pid;
};

// The particle whose value the nan-position, zero-radius and duplicate-id faults spoil.
constexpr std::size_t kBadIndex = 3;

std::atomic<std::int64_t> g_tick{0}, g_substep{0}, g_total{0};
std::atomic<bool> g_busy{false}, g_stop{false}, g_lost{false};
// --fault busy-silent: the heartbeat thread holds its heartbeats while this is set.
std::atomic<bool> g_silent{false};

// The frames of a message whose envelope is written here rather than by the messaging layer,
// to give it a sequence number or a checksum of the fault's choosing.
std::vector<std::string> hand_framed(v1::MessageType type, const std::string& body,
                                     const std::string& sender, const std::string& run_id,
                                     std::int64_t tick, std::uint64_t sequence, bool bad_checksum) {
    v1::Envelope env;
    env.set_protocol_major(messaging::kProtocolMajor);
    env.set_protocol_minor(messaging::kProtocolMinor);
    env.set_type(type);
    env.set_sender(sender);
    env.set_run_id(run_id);
    env.set_tick(tick);
    env.set_sequence(sequence);
    env.set_payload_length(body.size());
    env.set_payload_checksum(messaging::checksum(body, {}) ^ (bad_checksum ? 1u : 0u));
    return {env.SerializeAsString(), body};
}

std::chrono::steady_clock::duration interval_steps(std::chrono::duration<double> d) {
    return std::chrono::duration_cast<std::chrono::steady_clock::duration>(d);
}

void heartbeats(messaging::Context& ctx, const Options& o, const std::string& identity,
                const v1::Welcome& w) {
    auto ep = messaging::Endpoint::connect_dealer(
        ctx, o.endpoint, identity + std::string(messaging::kHeartbeatSuffix), o.name);
    ep.set_run_id(w.run_id());
    auto last_heard = std::chrono::steady_clock::now();
    auto next = last_heard;
    const auto interval = std::chrono::duration<double>(w.heartbeat_interval_s());
    if (o.fault == "hb-sequence")  // a heartbeat numbered 2 before the layer's own 1
        ep.send_raw(hand_framed(v1::HEARTBEAT, v1::Heartbeat().SerializeAsString(), o.name,
                                w.run_id(), 0, 2, false));
    while (!g_stop) {
        if (std::chrono::steady_clock::now() >= next && g_silent) next += interval_steps(interval);
        if (std::chrono::steady_clock::now() >= next) {
            v1::Heartbeat hb;
            hb.set_tick(g_tick);
            hb.set_substep(g_substep);
            hb.set_substeps_total(g_total);
            hb.set_busy(g_busy);
            ep.send(v1::HEARTBEAT, hb, g_tick);
            next += interval_steps(interval);
        }
        if (ep.receive(20ms).status != messaging::ReceiveStatus::timeout)
            last_heard = std::chrono::steady_clock::now();
        if (std::chrono::steady_clock::now() - last_heard >
            std::chrono::duration<double>(w.coordinator_timeout_s()))
            g_lost = true;
    }
}

// Particle ids 0..n-1, as the rows of the states and forces this node sends.
messaging::Array id_array(std::uint64_t n) {
    std::vector<std::uint64_t> ids(n);
    for (std::uint64_t i = 0; i < n; ++i)
        ids[i] = i;
    return messaging::Array::u64("id", std::move(ids));
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    CLI::App app{"fault_node: a protocol test node that misbehaves on request"};
    app.add_option("--connect", o.endpoint)->required();
    app.add_option("--name", o.name);
    app.add_option("--role", o.role)->check(CLI::IsMember({"dem", "cfd"}));
    app.add_option("--fault", o.fault);
    app.add_option("--protocol-major", o.major);
    app.add_option("--protocol-minor", o.minor);
    app.add_option("--wait", o.wait_s);
    app.add_option("--setup-seconds", o.setup_s);
    app.add_option("--hello-delay", o.hello_delay_s);
    app.add_option("--advance-seconds", o.advance_s);
    app.add_option("--claim-pid", o.claim_pid);
    std::string trace;
    app.add_option("--trace", trace);  // accepted for command-line compatibility; unused
    bool quiet = false;
    app.add_flag("--quiet", quiet);
    CLI11_PARSE(app, argc, argv);

    std::string kind = o.fault;
    std::int64_t at = -1;
    if (auto p = o.fault.find('@'); p != std::string::npos) {
        kind = o.fault.substr(0, p);
        at = std::stoll(o.fault.substr(p + 1));
    }
    const std::string identity = o.name + "-" + std::to_string(::getpid());
    messaging::Context ctx;
    auto ep = messaging::Endpoint::connect_dealer(ctx, o.endpoint, identity, o.name);

    v1::Hello hello;
    hello.set_role(o.role == "dem" ? v1::ROLE_DEM : v1::ROLE_CFD);
    hello.set_node_name(o.name);
    hello.set_protocol_major(o.major);
    // Another major version's minor is 0 (the tests name "2.0").
    hello.set_protocol_minor(o.minor                                ? *o.minor
                             : o.major == messaging::kProtocolMajor ? messaging::kProtocolMinor
                                                                    : 0);
    hello.set_pid(o.claim_pid ? *o.claim_pid : ::getpid());
    hello.set_software("granair fault_node");
    hello.set_spawn_secret(messaging::take_spawn_secret());
    // What it sends (see below); --fault no-capabilities declares nothing.
    if (kind != "no-capabilities") {
        auto* caps = hello.mutable_capabilities();
        if (o.role == "dem") {
            for (const char* a : {"id", "position", "velocity", "angular_velocity", "radius"})
                caps->add_provides(a);
            for (const char* a : {"drag_coefficient", "gas_velocity", "pressure_gradient", "force"})
                caps->add_consumes(a);
        } else {
            for (const char* a : {"drag_coefficient", "gas_velocity", "pressure_gradient", "force",
                                  "pressure", "void_fraction"})
                caps->add_provides(a);
            for (const char* a : {"id", "position", "velocity", "radius"})
                caps->add_consumes(a);
            for (const char* m : {"drag_gidaspow", "drag_di_felice", "void_fraction_kernel",
                                  "void_fraction_centre"})
                caps->add_models(m);
        }
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(o.hello_delay_s));
    ep.send(v1::HELLO, hello, 0);

    v1::Welcome welcome;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_s);
    while (true) {
        if (std::chrono::steady_clock::now() > deadline) return 4;
        auto r = ep.receive(50ms);
        if (r.status == messaging::ReceiveStatus::timeout) continue;
        if (r.status != messaging::ReceiveStatus::message) return 5;
        if (r.message.type() == v1::REJECT) {
            std::cerr << "fault_node: rejected: " << r.message.parse<v1::Reject>().reason() << "\n";
            return 3;
        }
        if (r.message.type() == v1::WELCOME) {
            welcome = r.message.parse<v1::Welcome>();
            break;
        }
    }
    ep.set_run_id(welcome.run_id());
    ep.set_checksum_arrays(welcome.checksum_arrays());
    std::thread hb(heartbeats, std::ref(ctx), std::cref(o), identity, welcome);
    auto finish = [&](int code) {
        g_stop = true;
        hb.join();
        return code;
    };

    v1::Setup setup;
    std::uint64_t particles = 0;
    core::GridShape grid;
    std::int64_t tick = 0;
    while (true) {
        if (g_lost) return finish(4);
        auto r = ep.receive(50ms);
        if (r.status == messaging::ReceiveStatus::timeout) continue;
        if (r.status != messaging::ReceiveStatus::message) return finish(5);
        const auto& m = r.message;
        switch (m.type()) {
            case v1::SETUP: {
                setup = m.parse<v1::Setup>();
                if (o.setup_s > 0 || kind == "setup-hang") {
                    const auto steps = static_cast<std::int64_t>(std::ceil(o.setup_s / 0.05));
                    const bool report = kind != "setup-quiet";
                    g_total = report ? steps : 0;
                    g_busy = report;
                    for (std::int64_t s = 0; kind == "setup-hang" || s < steps; ++s) {
                        if (g_lost) return finish(4);
                        if (report && (kind != "setup-hang" || s == 0)) ++g_substep;
                        std::this_thread::sleep_for(50ms);
                    }
                    g_busy = false;
                    g_substep = 0;
                    g_total = 0;
                }
                v1::Ready ready;
                if (setup.has_dem()) {
                    particles = setup.dem().particles().count();
                    if (setup.gas_coupled())
                        grid = messaging::from_proto(setup.dem().coupling_grid());
                    ready.set_particle_count(particles);
                } else {
                    grid = messaging::from_proto(setup.cfd().grid());
                    ready.set_cell_count(static_cast<std::uint64_t>(grid.count()));
                }
                ep.send(v1::READY, ready, tick);
                break;
            }
            case v1::PARTICLE_STATE:  // the CFD's input: only its count is used
                particles = m.parse<v1::ParticleState>().count();
                break;
            case v1::PARTICLE_FLUID_FORCES:
                break;  // the DEM's input: accepted, unused
            case v1::ADVANCE: {
                const auto a = m.parse<v1::Advance>();
                const std::int64_t target = a.target_tick();
                const bool fault_now = target == at;
                if (fault_now && kind == "exit") std::_Exit(7);  // abrupt, like a crash
                if (fault_now && kind == "drop-advance") break;
                g_busy = true;
                g_substep = 0;
                g_total = a.substeps();
                if (o.advance_s > 0 && a.substeps() > 0) {  // computing: substep rising with time
                    g_silent = kind == "busy-silent";
                    const auto t0 = std::chrono::steady_clock::now();
                    const auto span = std::chrono::duration<double>(o.advance_s);
                    for (auto t = t0; t - t0 < span; t = std::chrono::steady_clock::now()) {
                        g_substep = static_cast<std::int64_t>(
                            static_cast<double>(a.substeps()) *
                            std::chrono::duration<double>(t - t0).count() / o.advance_s);
                        std::this_thread::sleep_for(10ms);
                    }
                    g_silent = false;
                }
                g_substep = 0;
                for (std::int64_t s = 0; s < a.substeps(); ++s) {
                    if (fault_now && kind == "hang") {
                        while (!g_stop && !g_lost)
                            std::this_thread::sleep_for(10ms);
                        return finish(4);
                    }
                    ++g_substep;
                }
                tick = target;
                g_tick = tick;
                g_busy = false;
                if (fault_now && kind == "garbage") {
                    std::mt19937 rng(42);
                    std::string junk(64, '\0');
                    for (char& c : junk)
                        c = static_cast<char>(rng());
                    ep.send_raw({junk, junk});
                    break;
                }
                // An Advanced framed by hand, to damage or repeat its bytes.
                auto raw_advanced = [&](bool bad_checksum) {
                    v1::Advanced done;
                    done.set_tick_reached(target);
                    done.set_substeps_done(a.substeps());
                    return hand_framed(v1::ADVANCED, done.SerializeAsString(), o.name,
                                       welcome.run_id(), target, ep.stats().messages_sent + 1,
                                       bad_checksum);
                };
                if (fault_now && (kind == "checksum" || kind == "truncated")) {
                    auto frames = raw_advanced(kind == "checksum");
                    if (kind == "truncated") frames[1].resize(frames[1].size() / 2);
                    ep.send_raw(frames);
                    break;
                }
                if (fault_now && kind == "unexpected") {
                    ep.send(v1::READY, v1::Ready(), tick);
                    break;
                }
                const double time = static_cast<double>(tick) * setup.schedule().dem_dt_s();
                if (a.send_particle_state()) {
                    v1::ParticleState ps;
                    ps.set_tick(tick);
                    ps.set_time_s(time);
                    ps.set_count(particles);
                    std::vector<messaging::Array> arrays;
                    std::vector<double> position(3 * particles, 0.0);
                    std::vector<double> radius(particles, 1e-4);
                    // The bad value is put at particle kBadIndex (or the last one).
                    const std::size_t bad = std::min<std::size_t>(kBadIndex, particles - 1);
                    if (fault_now && kind == "nan-position")
                        position[3 * bad + 2] = std::numeric_limits<double>::quiet_NaN();
                    if (fault_now && kind == "zero-radius") radius[bad] = 0.0;
                    if (fault_now && kind == "duplicate-id" && particles > 1) {
                        std::vector<std::uint64_t> ids(particles);
                        for (std::size_t i = 0; i < particles; ++i)
                            ids[i] = i;
                        ids[bad] = ids[bad == 0 ? 1 : 0];
                        arrays.push_back(messaging::Array::u64("id", std::move(ids)));
                    } else {
                        arrays.push_back(id_array(particles));
                    }
                    if (fault_now && kind == "wrong-shape") position.resize(2 * particles);
                    arrays.push_back(
                        messaging::Array::f64("position", std::move(position),
                                              fault_now && kind == "wrong-shape" ? 2 : 3));
                    for (const char* n : {"velocity", "angular_velocity"})
                        arrays.push_back(
                            messaging::Array::f64(n, std::vector<double>(3 * particles, 0.0), 3));
                    arrays.push_back(messaging::Array::f64("radius", std::move(radius), 1));
                    ep.send(v1::PARTICLE_STATE, ps, tick, std::move(arrays));
                }
                if (a.send_fluid_forces()) {
                    v1::ParticleFluidForces ff;
                    ff.set_tick(tick);
                    ff.set_count(particles);
                    std::vector<messaging::Array> arrays;
                    arrays.push_back(id_array(particles));
                    if (setup.cfd().fluid_force() == v1::FIXED) {
                        arrays.push_back(messaging::Array::f64(
                            "force", std::vector<double>(3 * particles, 0.0), 3));
                    } else {
                        arrays.push_back(messaging::Array::f64(
                            "drag_coefficient", std::vector<double>(particles, 0.0), 1));
                        for (const char* n : {"gas_velocity", "pressure_gradient"})
                            arrays.push_back(messaging::Array::f64(
                                n, std::vector<double>(3 * particles, 0.0), 3));
                    }
                    ep.send(v1::PARTICLE_FLUID_FORCES, ff, tick, std::move(arrays));
                }
                if (a.send_fields()) {
                    v1::GridFields f;
                    f.set_tick(tick);
                    f.set_time_s(time);
                    *f.mutable_grid() = messaging::to_proto(grid);
                    const auto n = static_cast<std::size_t>(grid.count());
                    std::vector<messaging::Array> arrays;
                    if (setup.has_dem()) {
                        arrays.push_back(
                            messaging::Array::f64("void_fraction", std::vector<double>(n, 1.0), 1));
                    } else {
                        arrays.push_back(messaging::Array::f64("gas_velocity",
                                                               std::vector<double>(3 * n, 0.0), 3));
                        arrays.push_back(messaging::Array::f64("pressure_gradient",
                                                               std::vector<double>(3 * n, 0.0), 3));
                        arrays.push_back(
                            messaging::Array::f64("pressure", std::vector<double>(n, 0.0), 1));
                    }
                    ep.send(v1::GRID_FIELDS, f, tick, std::move(arrays));
                }
                v1::Advanced done;
                done.set_tick_reached(fault_now && kind == "wrong-tick" ? target + 1 : target);
                done.set_substeps_done(a.substeps());
                if (fault_now && kind == "drop-advanced") break;
                if (fault_now && kind == "duplicate") {
                    const auto frames = raw_advanced(false);
                    ep.send_raw(frames);
                    ep.send_raw(frames);
                    break;
                }
                ep.send(v1::ADVANCED, done, tick);
                break;
            }
            case v1::SHUTDOWN: {
                g_stop = true;
                hb.join();
                if (kind == "no-bye") return 0;
                v1::Bye bye;
                bye.mutable_counters()->set_messages_sent(ep.stats().messages_sent + 1);
                ep.send(v1::BYE, bye, tick);
                return 0;
            }
            default:
                break;
        }
    }
}
