// System tests: the shipped scenes run end to end through the real coordinator and nodes;
// summary.json and results.h5 are read back from disk and checked against independent
// references (the closed form of the time stepping, conservation of particle volume).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>

#include "common/io/results_reader.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

using nlohmann::json;

struct SceneRun {
    int code = -1;
    std::string log;
    json summary;
};

SceneRun run_scene(const TempDir& dir, const std::string& scene,
                   const std::vector<std::string>& sets) {
    std::vector<std::string> argv = {bin("coordinator"), source(scene), "--out",
                                     dir / "out",        "--progress",  "never"};
    for (const auto& s : sets)
        argv.insert(argv.end(), {"--set", s});
    Process p(argv, dir / "coordinator.log");
    SceneRun r;
    r.code = p.wait(240s).value_or(-1);
    r.log = p.log();
    const std::string s = read_file(dir / "out/summary.json");
    if (!s.empty()) r.summary = json::parse(s);
    return r;
}

// Particles start at rest and feel a uniform acceleration a. Velocity Verlet (the DEM's
// integrator: half kick, drift, half kick) is exact for a constant force: x_n = x_0 + a (n dt)^2 /
// 2, v_n = n a dt. (Symplectic Euler would give a dt^2 n (n + 1) / 2, off by a dt^2 n / 2.)
void expect_uniform_acceleration(const io::ResultsReader& results, double dt, double a_z) {
    ASSERT_GE(results.particle_frame_count(), 3u);
    const auto first = results.particle_frame(0);
    ASSERT_EQ(first.tick, 0);
    for (std::size_t f = 1; f < results.particle_frame_count(); ++f) {
        const auto frame = results.particle_frame(f);
        ASSERT_EQ(frame.id, first.id);
        const double n = static_cast<double>(frame.tick);
        const double dz = a_z * dt * dt * n * n / 2;
        const double vz = n * a_z * dt;
        for (std::size_t i = 0; i < frame.id.size(); ++i) {
            // 1e-10 m: far above the round-off of a few thousand steps (~1e-14 m), far below
            // the buoyancy term that tells air from vacuum (rho_f/rho_p * |dz| ~ 1e-6 m).
            ASSERT_NEAR(frame.position[3 * i + 2], first.position[3 * i + 2] + dz, 1e-10)
                << "particle " << frame.id[i] << " at tick " << frame.tick;
            ASSERT_NEAR(frame.position[3 * i], first.position[3 * i], 1e-15);
            ASSERT_NEAR(frame.velocity[3 * i + 2], vz, 1e-9 * std::abs(vz) + 1e-15);
        }
    }
}

TEST(DefaultScene, RunsInAirAndWritesSummaryAndResultsThatReadBack) {
    TempDir dir;
    const auto r = run_scene(dir, "configs/die_filling.yaml", {"scene.duration=0.01"});
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_EQ(r.summary["status"], "done");
    EXPECT_DOUBLE_EQ(r.summary["sim_time_reached_s"].get<double>(), 0.01);
    EXPECT_EQ(r.summary["ticks_reached"], 1000);
    ASSERT_EQ(r.summary["nodes"].size(), 2u);
    for (const auto& n : r.summary["nodes"]) {
        // DEM: one step per tick; CFD: gas.dt = 5 dem.dt -> 2 steps per 10-tick interval.
        EXPECT_EQ(n["steps"], n["role"] == "dem" ? 1000 : 200) << n;
        EXPECT_GT(n["messages_sent"].get<int>(), 0);
        EXPECT_GT(n["bytes_received"].get<int>(), 0);
        EXPECT_GE(n["compute_s"].get<double>(), 0.0);
    }

    io::ResultsReader results(dir / "out/results.h5");
    // Buoyancy from the gas's hydrostatic pressure gradient, -V grad p = -V rho_f g:
    // a = g (1 - rho_f / rho_p) with the scene's air (1.2) and powder (2500).
    expect_uniform_acceleration(results, 1e-5, -9.81 * (1 - 1.2 / 2500));

    // Void fraction: the particles' volume is conserved when mapped to the grid,
    // sum (1 - eps) V_cell = N V_p (every particle is inside the grid).
    ASSERT_GE(results.field_frame_count(), 1u);
    const auto fields = results.field_frame(0);
    const double cell_volume = (0.004 / 8) * (0.004 / 8) * (0.016 / 32);
    const double vp = 4.0 / 3.0 * M_PI * std::pow(5e-5, 3);
    bool found = false;
    for (std::size_t k = 0; k < fields.names.size(); ++k) {
        if (fields.names[k] == "void_fraction") {
            found = true;
            double solid = 0;
            for (double e : fields.data[k])
                solid += (1 - e) * cell_volume;
            // Round-off of summing 2048 cells: relative 1e-12 is far above it.
            EXPECT_NEAR(solid / (5000 * vp), 1.0, 1e-12);
        }
        if (fields.names[k] == "pressure_gradient") {
            EXPECT_NEAR(fields.data[k][2], 1.2 * -9.81, 1e-12);  // rho_f g_z, at rest
        }
    }
    EXPECT_TRUE(found);
    EXPECT_FALSE(read_file(dir / "out/results.xdmf").empty());
}

TEST(DefaultScene, VacuumStartsNoCfdNodeAndFallsAtG) {
    TempDir dir;
    const auto r = run_scene(dir, "configs/die_filling_vacuum.yaml", {"scene.duration=0.01"});
    ASSERT_EQ(r.code, 0) << r.log;
    ASSERT_EQ(r.summary["nodes"].size(), 1u);
    EXPECT_EQ(r.summary["nodes"][0]["role"], "dem");
    io::ResultsReader results(dir / "out/results.h5");
    expect_uniform_acceleration(results, 1e-5, -9.81);
    EXPECT_EQ(results.field_frame_count(), 0u);
}

TEST(DefaultScene, ParallelCouplingGivesTheSameParticlesAsSerialForGasAtRest) {
    // With the gas at rest its fields do not change, so the one-interval lag of parallel
    // coupling must not change the particles: both orders give identical frames.
    TempDir a, b;
    const auto ra =
        run_scene(a, "configs/die_filling.yaml", {"scene.duration=0.004", "coupling.order=serial"});
    const auto rb = run_scene(b, "configs/die_filling.yaml",
                              {"scene.duration=0.004", "coupling.order=parallel"});
    ASSERT_EQ(ra.code, 0) << ra.log;
    ASSERT_EQ(rb.code, 0) << rb.log;
    io::ResultsReader fa(a / "out/results.h5"), fb(b / "out/results.h5");
    ASSERT_EQ(fa.particle_frame_count(), fb.particle_frame_count());
    const auto last = fa.particle_frame_count() - 1;
    EXPECT_EQ(fa.particle_frame(last).position, fb.particle_frame(last).position);
}

TEST(DefaultScene, LargeParticleStatesThroughSharedMemoryEqualThoseThroughTheSocket) {
    // 20,000 particles: each 3-vector array (480 kB) is above ShmPool::kMinBytes.
    const std::vector<std::string> big = {"scene.duration=0.004", "dem.particles.count=20000",
                                          "dem.particles.region.max=[0.008,0.008,0.016]"};
    auto with = [&](const std::string& shm) {
        auto sets = big;
        sets.push_back("nodes.shared_memory=" + shm);
        return sets;
    };
    TempDir a, b;
    const auto ra = run_scene(a, "configs/die_filling_vacuum.yaml", with("true"));
    const auto rb = run_scene(b, "configs/die_filling_vacuum.yaml", with("false"));
    ASSERT_EQ(ra.code, 0) << ra.log;
    ASSERT_EQ(rb.code, 0) << rb.log;
    io::ResultsReader fa(a / "out/results.h5"), fb(b / "out/results.h5");
    ASSERT_EQ(fa.particle_frame_count(), fb.particle_frame_count());
    for (std::size_t f = 0; f < fa.particle_frame_count(); ++f) {
        EXPECT_EQ(fa.particle_frame(f).position, fb.particle_frame(f).position) << f;
        EXPECT_EQ(fa.particle_frame(f).id, fb.particle_frame(f).id) << f;
    }
    expect_uniform_acceleration(fa, 1e-5, -9.81);
    // The dem-node removed its segments when it ended.
    const auto pid = ra.summary["nodes"][0]["pid"].get<long>();
    for (const auto& e : std::filesystem::directory_iterator("/dev/shm"))
        EXPECT_NE(e.path().filename().string().rfind("granair-" + std::to_string(pid) + "-", 0), 0u)
            << e.path();
}

TEST(DefaultScene, BadOverrideStopsBeforeAnyNodeStarts) {
    TempDir dir;
    const auto r = run_scene(dir, "configs/die_filling.yaml", {"dem.dt=-1"});
    EXPECT_EQ(r.code, 2) << r.log;
    EXPECT_NE(r.log.find("dem.dt"), std::string::npos) << r.log;
    EXPECT_TRUE(read_file(dir / "out/summary.json").empty());  // nothing ran
}

}  // namespace
}  // namespace granair::testing

namespace granair::testing {
namespace {

// The command line: --set may come before or after the scene, each taking one value.
TEST(CommandLine, SetOverridesBeforeAndAfterTheSceneAreApplied) {
    TempDir dir;
    Process p({bin("coordinator"), "--set", "scene.duration=0.001",
               source("configs/die_filling_vacuum.yaml"), "--set", "dem.dt=2e-5", "--check"},
              dir / "log");
    ASSERT_EQ(p.wait(30s), 0) << p.log();
    EXPECT_NE(p.log().find("ok (50 ticks, vacuum)"), std::string::npos) << p.log();  // 1e-3/2e-5
}

TEST(CommandLine, UnknownOptionIsABadArgumentAndHelpSucceeds) {
    TempDir dir;
    Process bad({bin("coordinator"), "--no-such-option"}, dir / "bad.log");
    EXPECT_EQ(bad.wait(30s), 2) << bad.log();
    Process help({bin("coordinator"), "--help"}, dir / "help.log");
    EXPECT_EQ(help.wait(30s), 0);
    EXPECT_NE(help.log().find("Exit codes"), std::string::npos);
}

// configs/pour_box.yaml, the walls example: 600 beads poured into an open box (an inverted box
// wall), in vacuum, through the whole stack. Checked against what must hold physically:
//  - no particle leaves the box or sinks into its walls (the SDF contact holds them);
//  - the pour comes to rest;
//  - the whole_box probe keeps every particle (mass conservation), and the bed's mean solid
//    fraction falls in the range of random sphere packings.
TEST(PourBoxScene, PourComesToRestInsideTheBoxAsARandomPacking) {
    TempDir dir;
#ifdef GRANAIR_SANITIZED
    // Under ASan/UBSan the 0.25 s pour takes ~200 s (vs 7 s): run its first 0.05 s (the beads
    // land and pile up: contacts, walls and probes all run) and check only what holds then.
    const auto r = run_scene(dir, "configs/pour_box.yaml", {"scene.duration=0.05"});
    constexpr bool kWholePour = false;
#else
    const auto r = run_scene(dir, "configs/pour_box.yaml", {});
    constexpr bool kWholePour = true;
#endif
    ASSERT_EQ(r.code, 0) << r.log;
    io::ResultsReader results(dir / "out/results.h5");
    const auto last = results.particle_frame(results.particle_frame_count() - 1);
    ASSERT_EQ(last.id.size(), 600u);
    constexpr double kSide = 0.01;  // m, the box's inner width (configs/pour_box.yaml)
    double volume = 0, sum_z = 0, max_speed = 0, max_wall_overlap = 0;
    for (std::size_t i = 0; i < last.id.size(); ++i) {
        const double rad = last.radius[i];
        const double* x = &last.position[3 * i];
        for (int a = 0; a < 2; ++a)
            max_wall_overlap =
                std::max({max_wall_overlap, (rad - x[a]) / rad, (x[a] + rad - kSide) / rad});
        max_wall_overlap = std::max(max_wall_overlap, (rad - x[2]) / rad);
        const double* v = &last.velocity[3 * i];
        max_speed = std::max(max_speed, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
        volume += 4.0 / 3.0 * std::numbers::pi * rad * rad * rad;
        sum_z += x[2];
    }
    // Resting overlaps: the bed's weight over ~6 layers is ~6 m g = 8e-5 N per contact, an
    // overlap F/k = 4e-7 m = 0.08 % of r at k = 200 N/m; force chains carry a few times the mean.
    // 1 % of r is far above that and far below a particle pushed into a wall.
    if (!kWholePour) {
        // Mid-pour, impacts compress contacts by up to v sqrt(m/k) = 0.7 m/s * 8e-5 s = 6e-5 m
        // (11 % of r): no particle may be pushed through a wall, r itself.
        EXPECT_LT(max_wall_overlap, 1.0);
    } else {
        EXPECT_LT(max_wall_overlap, 0.01);
    }
    const auto whole = results.probe_series("whole_box");
    ASSERT_GT(whole.size(), 10u);
    for (std::size_t k = 0; k < whole.size(); ++k)
        ASSERT_EQ(whole.count[k], 600) << "sample " << k;
    EXPECT_EQ(r.summary["probes"]["whole_box"]["count"], 600);
    if (!kWholePour) return;
    // At rest: below 1 % of the impact speed sqrt(2 g h) = 0.7 m/s of the pour.
    EXPECT_LT(max_speed, 0.007);
    // A bed of height H has mean centre height H/2, so its solid fraction is V / (A 2 <z>).
    // Random sphere packings lie between random loose (~0.55) and random close (0.64) packing;
    // walls 10 diameters apart loosen the layer next to them (about 0.5 d of each face at
    // ~0.4), which lowers a bed's mean by up to ~0.05: [0.50, 0.64].
    const double phi = volume / (kSide * kSide * 2.0 * sum_z / 600.0);
    EXPECT_GT(phi, 0.50);
    EXPECT_LT(phi, 0.64);
}

}  // namespace
}  // namespace granair::testing
