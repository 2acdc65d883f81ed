// exchange_bench: cost of the particle-state exchange (ParticleState with its five arrays,
// 88 bytes per particle) between two processes over ipc:// and tcp://, beside a plain memcpy
// of the same bytes, in one run.
//
// One exchange = what the DEM node and the coordinator do for one ParticleState: the sender
// copies its particle arrays into message buffers (as DemSolver::outputs does), frames and
// checksums them and hands them to ZeroMQ; the receiver gets the frames, checks lengths,
// descriptors and the checksum, and reads the arrays in place. The peer process (this program
// started again with --serve) does the same back, so one exchange = round trip / 2.
//
// Usage: exchange_bench [--sizes 1000,100000,1000000] [--reps N] [--json FILE]
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/messaging/endpoint.hpp"
#include "granair/v1/exchange.pb.h"
#include "granair/v1/session.pb.h"
#include "tests/support/test_support.hpp"

using namespace granair;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

struct State {
    std::vector<std::uint64_t> id;
    std::vector<double> position, velocity, angular_velocity, radius;
    explicit State(std::size_t n)
        : id(n), position(3 * n), velocity(3 * n), angular_velocity(3 * n), radius(n) {
        for (std::size_t i = 0; i < n; ++i)
            id[i] = i;
        for (std::size_t i = 0; i < 3 * n; ++i) {
            position[i] = 1e-3 * static_cast<double>(i);
            velocity[i] = -1e-2 * static_cast<double>(i % 97);
            angular_velocity[i] = static_cast<double>(i % 13);
        }
        std::fill(radius.begin(), radius.end(), 5e-5);
    }
};

// Copies the arrays into fresh message buffers: the snapshot a producer takes of its state
// (what DemSolver::outputs does).
std::vector<messaging::Array> snapshot(std::size_t n, const std::uint64_t* id, const double* pos,
                                       const double* vel, const double* omega, const double* rad,
                                       messaging::ShmPool* pool = nullptr) {
    std::vector<messaging::Array> arrays;
    arrays.push_back(messaging::Array::copy_u64("id", id, n, pool));
    arrays.push_back(messaging::Array::copy_f64("position", pos, n, 3, pool));
    arrays.push_back(messaging::Array::copy_f64("velocity", vel, n, 3, pool));
    arrays.push_back(messaging::Array::copy_f64("angular_velocity", omega, n, 3, pool));
    arrays.push_back(messaging::Array::copy_f64("radius", rad, n, 1, pool));
    return arrays;
}

void send_state(messaging::Endpoint& ep, std::size_t n, std::vector<messaging::Array> arrays,
                std::int64_t tick, const std::string& peer = {}) {
    v1::ParticleState ps;
    ps.set_tick(tick);
    ps.set_count(n);
    ep.send(v1::PARTICLE_STATE, ps, tick, std::move(arrays), peer);
}

struct Views {
    std::size_t n;
    const std::uint64_t* id;
    const double *pos, *vel, *omega, *rad;
};
Views views(const messaging::Message& m) {
    const auto n = static_cast<std::int64_t>(m.parse<v1::ParticleState>().count());
    return {static_cast<std::size_t>(n),
            m.array("id", v1::UINT64, 1, n).as_u64().data(),
            m.array("position", v1::FLOAT64, 3, n).as_f64().data(),
            m.array("velocity", v1::FLOAT64, 3, n).as_f64().data(),
            m.array("angular_velocity", v1::FLOAT64, 3, n).as_f64().data(),
            m.array("radius", v1::FLOAT64, 1, n).as_f64().data()};
}

// The echoing peer. snapshot: copy the received arrays into new buffers and send those (a
// producer's exchange); otherwise forward the received frames as they are (zero copy, what
// the coordinator does when it passes fields on).
int serve(const std::string& endpoint, bool checksum_arrays, bool take_snapshot, bool shm) {
    messaging::Context ctx;
    auto ep = messaging::Endpoint::connect_dealer(ctx, endpoint, "peer", "peer");
    ep.set_checksum_arrays(checksum_arrays);
    ep.enable_shared_memory(shm);
    v1::Ready hello;
    ep.send(v1::READY, hello, 0);
    while (true) {
        auto r = ep.receive(30s);
        if (r.status != messaging::ReceiveStatus::message) return 1;
        if (r.message.type() == v1::SHUTDOWN) return 0;
        const Views v = views(r.message);
        if (take_snapshot)
            send_state(ep, v.n, snapshot(v.n, v.id, v.pos, v.vel, v.omega, v.rad, ep.shm_pool()),
                       r.message.tick());
        else
            ep.forward(r.message);
    }
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"exchange_bench: particle-state exchange over ipc and tcp vs memcpy"};
    std::vector<std::size_t> sizes = {1000, 100000, 1000000};
    int reps = 0;
    std::string serve_endpoint, json_path;
    app.add_option("--sizes", sizes, "particle counts")->delimiter(',');
    app.add_option("--reps", reps, "round trips per size (default: 200, 50, 20 by size)");
    app.add_option("--json", json_path, "also write the results as JSON");
    app.add_option("--serve", serve_endpoint, "(internal) run as the echoing peer");
    bool peer_checksum = true;
    app.add_option("--peer-checksum", peer_checksum, "(internal) the peer checksums arrays");
    bool peer_snapshot = true, peer_shm = false;
    app.add_option("--peer-shm", peer_shm, "(internal) the peer uses shared memory");
    app.add_option("--peer-snapshot", peer_snapshot, "(internal) the peer copies arrays");
    std::string handover = "both";
    app.add_option("--snapshot", handover,
                   "yes: each side copies its state into the message (a producer's exchange); "
                   "no: buffers are handed to the messaging layer without a copy; or both")
        ->check(CLI::IsMember({"yes", "no", "both"}));
    std::string sums = "both";
    app.add_option("--array-checksums", sums, "yes, no or both")
        ->check(CLI::IsMember({"yes", "no", "both"}));
    CLI11_PARSE(app, argc, argv);
    std::vector<bool> checksum_modes;
    if (sums != "no") checksum_modes.push_back(true);
    if (sums != "yes") checksum_modes.push_back(false);
    std::vector<bool> snapshot_modes;
    if (handover != "no") snapshot_modes.push_back(true);
    if (handover != "yes") snapshot_modes.push_back(false);
    if (!serve_endpoint.empty())
        return serve(serve_endpoint, peer_checksum, peer_snapshot, peer_shm);

    const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
    testing::TempDir dir;
    nlohmann::json results = nlohmann::json::array();
    std::cout << "| particles | MB | transport | array checksums | snapshot copy | exchange ms "
                 "| GB/s | memcpy ms | ratio |\n"
              << "|---:|---:|---|---|---|---:|---:|---:|---:|\n";
    // "shm+ipc": arrays through shared memory, the envelope over ipc (what spawned nodes on
    // one host do); "shm+tcp" likewise over tcp loopback.
    for (const std::string transport : {"ipc", "tcp", "shm+ipc", "shm+tcp"})
        for (const bool with_sums : checksum_modes)
            for (const bool with_snapshot : snapshot_modes) {
                const bool shm = transport.starts_with("shm");
                if (shm && !with_snapshot) continue;  // a shared array is already handed over
                messaging::Context ctx;
                auto router = messaging::Endpoint::bind_router(ctx,
                                                               transport.ends_with("ipc")
                                                                   ? "ipc://" + (dir / "bench.sock")
                                                                   : "tcp://127.0.0.1:*",
                                                               "bench");
                router.set_checksum_arrays(with_sums);
                router.enable_shared_memory(shm);
                testing::Process peer({self, "--serve", router.endpoint(), "--peer-checksum",
                                       with_sums ? "1" : "0", "--peer-snapshot",
                                       with_snapshot ? "1" : "0", "--peer-shm", shm ? "1" : "0"});
                std::string peer_id;
                {
                    auto r = router.receive(10s);
                    if (r.status != messaging::ReceiveStatus::message) {
                        std::cerr << "exchange_bench: the peer did not connect\n";
                        return 1;
                    }
                    peer_id = r.peer;
                }
                for (std::size_t n : sizes) {
                    const int k = reps > 0 ? reps : (n <= 1000 ? 200 : n <= 100000 ? 50 : 30);
                    State s(n);
                    const std::size_t bytes = 8 * n * 11;  // id + 3 x 3-vectors + radius
                    // Round trips: copy + send, peer receives, checks, copies, sends back, we
                    // receive.
                    std::vector<double> rtt;
                    // The memcpy of the same bytes between two pre-faulted buffers, timed after
                    // each round trip, so both see the same machine state (this VM's memory
                    // bandwidth drifts by tens of percent).
                    std::vector<char> a(bytes, 1), b(bytes, 2);
                    std::vector<double> mc;
                    for (int i = -3; i < k; ++i) {  // 3 warm-up round trips
                        auto take = [&] {
                            return snapshot(n, s.id.data(), s.position.data(), s.velocity.data(),
                                            s.angular_velocity.data(), s.radius.data(),
                                            router.shm_pool());
                        };
                        std::vector<messaging::Array> ready;
                        if (!with_snapshot) ready = take();  // handed over ready-made: not timed
                        const auto t0 = Clock::now();
                        send_state(router, n, with_snapshot ? take() : std::move(ready), i,
                                   peer_id);
                        auto r = router.receive(30s);
                        if (r.status != messaging::ReceiveStatus::message) {
                            std::cerr << "exchange_bench: no echo: " << r.error << "\n";
                            return 1;
                        }
                        const Views v = views(r.message);
                        if (v.n != n || v.pos[3 * n - 1] != s.position[3 * n - 1]) {
                            std::cerr << "exchange_bench: the echo differs\n";
                            return 1;
                        }
                        if (i >= 0)
                            rtt.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
                        const auto t1 = Clock::now();
                        std::memcpy(b.data(), a.data(), bytes);
                        if (i >= 0)
                            mc.push_back(std::chrono::duration<double>(Clock::now() - t1).count());
                        a[static_cast<std::size_t>(i + 3) % bytes] = b[bytes - 1];  // keep it
                    }
                    const double exchange = median(rtt) / 2, copy = median(mc);
                    std::printf("| %zu | %.1f | %s | %s | %s | %.3f | %.2f | %.3f | %.2f |\n", n,
                                bytes / 1e6, transport.c_str(), with_sums ? "yes" : "no",
                                with_snapshot ? "yes" : "no", 1e3 * exchange,
                                bytes / exchange / 1e9, 1e3 * copy, exchange / copy);
                    std::fflush(stdout);
                    results.push_back({{"particles", n},
                                       {"bytes", bytes},
                                       {"transport", transport},
                                       {"array_checksums", with_sums},
                                       {"snapshot_copy", with_snapshot},
                                       {"exchange_s", exchange},
                                       {"round_trip_s", 2 * exchange},
                                       {"memcpy_s", copy},
                                       {"ratio", exchange / copy},
                                       {"round_trips", k}});
                }
                v1::Shutdown bye;
                router.send(v1::SHUTDOWN, bye, 0, {}, peer_id);
                peer.wait(10s);
            }
    if (!json_path.empty()) std::ofstream(json_path) << results.dump(2) << "\n";
    return 0;
}
