// array_check_bench: what the coordinator's checks of a node's arrays cost
// (coordinator/array_checks.hpp): bad_array_value() on a whole ParticleState (ids shuffled,
// 3 vec3 arrays and the radii) of each size, best of --reps, in ns per particle. Compare with
// the DEM's ns per particle-step (bench/dem_pour.md); the figure is in docs/architecture.md.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numeric>
#include <random>

#include "common/messaging/array.hpp"
#include "coordinator/array_checks.hpp"
#include "granair/v1/envelope.pb.h"

int main(int argc, char** argv) {
    using namespace granair;
    std::vector<std::size_t> sizes = {5000, 100000, 1000000};
    int reps = 5;
    CLI::App app{"array_check_bench: the cost of the coordinator's array value checks"};
    app.add_option("--sizes", sizes, "particles per state")->delimiter(',');
    app.add_option("--reps", reps, "repetitions per size (the fastest counts)");
    CLI11_PARSE(app, argc, argv);
    for (std::size_t n : sizes) {
        messaging::Message m;
        m.envelope.set_type(v1::PARTICLE_STATE);
        std::vector<std::uint64_t> ids(n);
        std::iota(ids.begin(), ids.end(), 0);
        std::shuffle(ids.begin(), ids.end(), std::mt19937(1));
        m.arrays.push_back(messaging::Array::u64("id", std::move(ids)));
        for (const char* a : {"position", "velocity", "angular_velocity"})
            m.arrays.push_back(messaging::Array::f64(a, std::vector<double>(3 * n, 1.0), 3));
        m.arrays.push_back(messaging::Array::f64("radius", std::vector<double>(n, 1e-4), 1));
        double best = 1e300;
        for (int r = 0; r < reps; ++r) {
            const auto t0 = std::chrono::steady_clock::now();
            const auto bad = coordinator::bad_array_value(m);
            const double s =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            if (bad) {
                std::fprintf(stderr, "unexpected: %s\n", bad->c_str());
                return 1;
            }
            best = std::min(best, s);
        }
        std::printf("%zu particles: %.3f ms, %.1f ns per particle\n", n, best * 1e3,
                    best / static_cast<double>(n) * 1e9);
    }
    return 0;
}
