// Checkpoints and `coordinator --restart` end to end, with the real coordinator and nodes: a run
// resumed from a checkpoint (once, twice, after kill -9) ends with the same arrays, bit for bit,
// as the run that never stopped (its last particle and field frames read back from results.h5,
// and summary.json's numbers), in serial and parallel order, in air and in vacuum, on two DEM
// threads balanced by work; a damaged checkpoint, one of another scene and one of another build
// are refused before any node starts (exit 2) naming which; two generations are kept and an
// incomplete one is ignored; a polydisperse packing written with its radii starts again as it
// was.
#include <gtest/gtest.h>

#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/support/results_reader.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// 200 polydisperse beads poured into a box (gravity raised so they land and touch within the
// run: contacts, contact histories and neighbour rebuilds all live at the checkpoints), 2000
// ticks, a checkpoint every 500. With gas: a 4 x 4 x 8 grid open at the top.
std::string scene_text(bool gas) {
    std::string s = R"(scene:
  name: checkpoint_pour
  duration: 0.004
dem:
  dt: 2.0e-6
  gravity: [0, 0, -500]
  contact:
    particle_particle: {stiffness: 200, restitution: 0.5, friction: 0.5}
    particle_wall: {stiffness: 200, restitution: 0.5, friction: 0.5}
  particles:
    count: 200
    radius: 0.45e-3
    radius_max: 0.55e-3
    density: 2500
    region: {min: [0.0005, 0.0005, 0.0005], max: [0.0095, 0.0095, 0.0075]}
    seed: 3
walls:
  - {name: box, shape: box, centre: [0.005, 0.005, 0.02], half_extents: [0.005, 0.005, 0.02], inverted: true}
coupling:
  interval: 50
output:
  particle_interval: 500
  checkpoint_interval: 500
  probe_interval: 500
  probes:
    - {name: bottom, kind: count_in_box, min: [0, 0, 0], max: [0.01, 0.01, 0.003]}
)";
    if (gas)
        s += R"(  field_interval: 1000
gas:
  density: 1.2
  viscosity: 1.8e-5
  dt: 1.0e-4
  grid:
    cells: [4, 4, 8]
    min: [0.0, 0.0, 0.0]
    max: [0.01, 0.01, 0.02]
  boundaries:
    z_max: {type: outlet}
)";
    return s;
}

std::string generation(const TempDir& dir, std::int64_t tick) {
    char name[32];
    std::snprintf(name, sizeof name, "out/checkpoint/%012lld", static_cast<long long>(tick));
    return dir / name;
}

// A restart in its own folder `dir` (outputs in dir/out) from `from`.
SceneRun restart(const TempDir& dir, const std::string& from,
                 const std::vector<std::string>& sets = {}) {
    std::vector<std::string> args = set_args(sets);
    args.insert(args.end(), {"--restart", from});
    Process p = start_coordinator(dir, "", args);
    return finish_run(p, dir, 120s);
}

// start_coordinator passes the scene first; a restart names none (the checkpoint's is used).
SceneRun run(const TempDir& dir, const std::string& scene, const std::vector<std::string>& sets) {
    return run_coordinator(dir, scene, set_args(sets), 120s);
}

// The last particle frame, the last field frame (with gas) and the probe series' last sample
// of two runs: equal bit for bit, and of the same frame number and tick.
void expect_same_end(const std::string& reference, const std::string& resumed, bool gas) {
    io::ResultsReader a(reference + "/results.h5"), b(resumed + "/results.h5");
    ASSERT_GT(b.particle_frame_count(), 0u);
    const auto pa = a.particle_frame(a.particle_frame_count() - 1);
    const auto pb = b.particle_frame(b.particle_frame_count() - 1);
    EXPECT_EQ(pa.tick, pb.tick);
    EXPECT_EQ(pa.id, pb.id);
    // operator== on vectors of doubles: exact, as bit for bit is the claim.
    EXPECT_TRUE(pa.position == pb.position);
    EXPECT_TRUE(pa.velocity == pb.velocity);
    EXPECT_TRUE(pa.angular_velocity == pb.angular_velocity);
    EXPECT_TRUE(pa.radius == pb.radius);
    EXPECT_TRUE(pa.force == pb.force);
    // The frames are numbered on from the checkpoint: the last frame has the same name.
    for (const auto* name : {"/particles/000004"})
        EXPECT_EQ(a.contains(name), b.contains(name)) << name;
    if (gas) {
        ASSERT_GT(b.field_frame_count(), 0u);
        const auto fa = a.field_frame(a.field_frame_count() - 1);
        const auto fb = b.field_frame(b.field_frame_count() - 1);
        EXPECT_EQ(fa.tick, fb.tick);
        EXPECT_EQ(fa.names, fb.names);
        EXPECT_TRUE(fa.data == fb.data);
    }
    const auto sa = a.probe_series("bottom"), sb = b.probe_series("bottom");
    ASSERT_GT(sb.size(), 0u);
    EXPECT_EQ(sa.tick.back(), sb.tick.back());
    EXPECT_EQ(sa.count.back(), sb.count.back());
    EXPECT_EQ(sa.mass.back(), sb.mass.back());
}

void expect_same_summary(const json& a, const json& b) {
    EXPECT_EQ(a["status"], "done");
    EXPECT_EQ(b["status"], "done");
    EXPECT_EQ(a["ticks_reached"], b["ticks_reached"]);
    EXPECT_EQ(a["particles"], b["particles"]);  // count, final tick, mean position: exact
    EXPECT_EQ(a["probes"], b["probes"]);
}

// The reference run and a restart from its checkpoint at tick 1000 (of four: 500 ... 2000),
// then (twice) a second restart from the first restart's own newest checkpoint (tick 1500).
void check_restarts(const std::vector<std::string>& sets, bool gas, bool twice) {
    TempDir a;
    const auto full = run(a, write_scene(a, scene_text(gas)), sets);
    ASSERT_EQ(full.code, 0) << full.log;
    TempDir b;
    const auto once = restart(b, generation(a, 1000));
    ASSERT_EQ(once.code, 0) << once.log;
    EXPECT_NE(once.log.find("resuming from the checkpoint"), std::string::npos) << once.log;
    expect_same_end(a / "out", b / "out", gas);
    expect_same_summary(full.summary, once.summary);
    if (!twice) return;
    TempDir c;
    const auto again = restart(c, b / "out");  // its newest: tick 1500
    ASSERT_EQ(again.code, 0) << again.log;
    EXPECT_NE(again.log.find("000000001500 at tick 1500"), std::string::npos) << again.log;
    expect_same_end(a / "out", c / "out", gas);
    expect_same_summary(full.summary, again.summary);
}

TEST(Checkpoint, AirSerialOnTwoThreadsByWorkResumesBitForBitOnceAndTwice) {
    check_restarts({"dem.threads=2", "dem.load_balance=work"}, true, true);
}

TEST(Checkpoint, AirParallelResumesBitForBit) {
    check_restarts({"coupling.order=parallel"}, true, false);
}

TEST(Checkpoint, VacuumResumesBitForBitTwice) {
    check_restarts({}, false, true);
}

// The realistic case: the coordinator is killed (SIGKILL, its nodes die with it) once a
// checkpoint is on disk, and the run is resumed from what it left.
TEST(Checkpoint, AfterKillNineTheRunResumesBitForBit) {
    TempDir ref;
    const std::string text = scene_text(true);
    // Twice as long as the other tests' runs, so the kill at the first checkpoint (tick 500)
    // comes well before the end.
    const std::vector<std::string> longer = {"scene.duration=0.008"};
    const auto full = run(ref, write_scene(ref, text), longer);
    ASSERT_EQ(full.code, 0) << full.log;
    TempDir a;
    Process p = start_coordinator(a, write_scene(a, text), set_args(longer));
    ASSERT_TRUE(wait_until([&] { return fs::exists(generation(a, 500) + "/manifest.json"); }, 60s))
        << p.log();
    p.signal(SIGKILL);
    ASSERT_TRUE(p.wait(10s).has_value());
    ASSERT_FALSE(fs::exists(a / "out/summary.json")) << "the run ended before the kill";
    TempDir b;
    const auto resumed = restart(b, a / "out");
    ASSERT_EQ(resumed.code, 0) << resumed.log;
    expect_same_end(ref / "out", b / "out", true);
    expect_same_summary(full.summary, resumed.summary);
}

// Two generations are kept, each complete, and none of an earlier run in the folder; an
// incomplete newer one (a crash between its temp files and its manifest) is ignored by a
// restart, which resumes from the newest complete one.
TEST(Checkpoint, KeepsTwoGenerationsAndIgnoresAnIncompleteOne) {
    TempDir a;
    // A generation an earlier run left in the folder goes when this run starts (a restart
    // would otherwise take it for this run's newest).
    fs::create_directories(generation(a, 1750));
    write_file(generation(a, 1750) + "/manifest.json", "{}");
    const auto full = run(a, write_scene(a, scene_text(false)), {});
    ASSERT_EQ(full.code, 0) << full.log;
    std::vector<std::string> kept;
    for (const auto& e : fs::directory_iterator(a / "out/checkpoint"))
        kept.push_back(e.path().filename().string());
    std::sort(kept.begin(), kept.end());
    EXPECT_EQ(kept, (std::vector<std::string>{"000000001000", "000000001500"}));
    for (const auto& k : kept)
        EXPECT_TRUE(fs::exists(a / ("out/checkpoint/" + k + "/manifest.json"))) << k;
    const std::string stale = generation(a, 1750);
    fs::create_directories(stale);
    write_file(stale + "/dem.state.tmp", "half a state");
    write_file(stale + "/manifest.json.tmp", "{");
    TempDir b;
    const auto resumed = restart(b, a / "out");
    ASSERT_EQ(resumed.code, 0) << resumed.log;
    EXPECT_NE(resumed.log.find("000000001500 at tick 1500"), std::string::npos) << resumed.log;
    expect_same_end(a / "out", b / "out", false);
}

// Refused before any node starts, exit 2, naming what is wrong.
TEST(Checkpoint, ADamagedForeignOrOtherBuildCheckpointIsRefusedSayingWhich) {
    TempDir a;
    const auto full = run(a, write_scene(a, scene_text(false)), {});
    ASSERT_EQ(full.code, 0) << full.log;
    const std::string gen = generation(a, 1500);
    const auto refused = [&](const std::vector<std::string>& sets, const std::string& says) {
        TempDir b;
        const auto r = restart(b, a / "out", sets);
        EXPECT_EQ(r.code, 2) << r.log;
        EXPECT_NE(r.log.find(says), std::string::npos) << r.log;
        EXPECT_EQ(r.log.find("started dem node"), std::string::npos) << r.log;
    };
    // Another scene: the same file with another seed.
    refused({"dem.particles.seed=4"}, "is of another scene: 'checkpoint_pour'");
    refused({"dem.particles.seed=4"}, "differs in its DEM part");
    refused({"output.checkpoint_interval=250"}, "differs in its schedule");
    // Another build of the dem-node: the manifest says so.
    const std::string manifest_text = read_file(gen + "/manifest.json");
    json m = json::parse(manifest_text);
    for (auto& n : m["nodes"])
        if (n["role"] == "dem") n["build"] = "0123456789abcdef";
    write_file(gen + "/manifest.json", m.dump(2));
    refused({}, "was written by another build of the dem-node (build 0123456789abcdef");
    write_file(gen + "/manifest.json", manifest_text);
    // A damaged state file: one byte flipped.
    std::string state = read_file(gen + "/dem.state");
    state[state.size() / 2] ^= 0x20;
    write_file(gen + "/dem.state", state);
    refused({}, "dem.state' is damaged: its XXH3 is");
    // A damaged manifest.
    write_file(gen + "/manifest.json", manifest_text.substr(0, manifest_text.size() / 2));
    refused({}, "manifest.json' is damaged: it does not parse");
}

// A node started by hand (nodes.launch: external) is not the coordinator's to check: the node
// compares RestoreState.build with its own and refuses the state of another build (exit 3).
TEST(Checkpoint, ANodeStartedByHandRefusesTheStateOfAnotherBuild) {
    TempDir a;
    const auto full = run(a, write_scene(a, scene_text(false)), {});
    ASSERT_EQ(full.code, 0) << full.log;
    const std::string manifest = generation(a, 1500) + "/manifest.json";
    json m = json::parse(read_file(manifest));
    for (auto& n : m["nodes"])
        if (n["role"] == "dem") n["build"] = "0123456789abcdef";
    write_file(manifest, m.dump(2));
    TempDir b;
    const std::string endpoint = "ipc://" + (b / "c.sock");
    Process coordinator =
        start_coordinator(b, "",
                          {"--restart", a / "out", "--set", "nodes.launch=external", "--set",
                           "nodes.endpoint=" + endpoint});
    Process node({bin("dem-node"), "--connect", endpoint}, b / "dem.log");
    const auto r = finish_run(coordinator, b, 60s);
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_NE(r.log.find("the checkpoint's dem state was written by build 0123456789abcdef; "
                         "this dem-node is build"),
              std::string::npos)
        << r.log;
    EXPECT_EQ(node.wait(10s), 1) << node.log();  // NodeExit: solver failed, Error sent
}

// A restart writes to another folder than the run it resumes (that one keeps its frames).
TEST(Checkpoint, ARestartIntoTheRunsOwnFolderIsRefused) {
    TempDir a;
    const auto full = run(a, write_scene(a, scene_text(false)), {});
    ASSERT_EQ(full.code, 0) << full.log;
    Process p = start_coordinator(a, "", {"--restart", a / "out"});
    const auto r = finish_run(p, a, 60s);
    EXPECT_EQ(r.code, 2) << r.log;
    EXPECT_NE(r.log.find("is the folder of the run the checkpoint is of"), std::string::npos)
        << r.log;
}

// A settled polydisperse packing written as x,y,z,radius (from results.h5's last frame) starts
// a run with the same radii and positions: no overlap beyond what the packing had.
TEST(PositionsFile, APolydispersePackingWithItsRadiiStartsAsItWas) {
    TempDir a;
    const auto pour = run(a, write_scene(a, scene_text(false)), {});
    ASSERT_EQ(pour.code, 0) << pour.log;
    io::ResultsReader packing_file(a / "out/results.h5");
    const auto packing = packing_file.particle_frame(packing_file.particle_frame_count() - 1);
    const std::size_t n = packing.id.size();
    std::string csv = "x,y,z,radius\n";
    for (std::size_t i = 0; i < n; ++i) {
        char line[160];
        std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g\n", packing.position[3 * i],
                      packing.position[3 * i + 1], packing.position[3 * i + 2], packing.radius[i]);
        csv += line;
    }
    TempDir b;
    write_file(b / "packing.csv", csv);
    std::string text = scene_text(false);
    const std::string region = "    region:";
    text.replace(text.find(region), region.size(), "    positions_file: packing.csv\n" + region);
    const std::string box = "{min: [0.0005, 0.0005, 0.0005], max: [0.0095, 0.0095, 0.0075]}";
    text.replace(text.find(box), box.size(), "{min: [0, 0, 0], max: [0.01, 0.01, 0.02]}");
    const auto start = run(b, write_scene(b, text), {"scene.duration=0.0001"});
    ASSERT_EQ(start.code, 0) << start.log;
    io::ResultsReader out(b / "out/results.h5");
    const auto first = out.particle_frame(0);
    ASSERT_EQ(first.id.size(), n);
    // Rows in the file's order are ids 0..n-1; the packing's frame is in id order too.
    EXPECT_TRUE(first.radius == packing.radius);  // %.17g round-trips a double exactly
    EXPECT_TRUE(first.position == packing.position);
    const auto deepest = [&](const io::ParticleFrame& f) {
        double worst = 0;
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t j = i + 1; j < n; ++j) {
                double d2 = 0;
                for (int k = 0; k < 3; ++k)
                    d2 += std::pow(f.position[3 * i + k] - f.position[3 * j + k], 2);
                worst = std::max(worst, f.radius[i] + f.radius[j] - std::sqrt(d2));
            }
        return worst;
    };
    EXPECT_EQ(deepest(first), deepest(packing));
    EXPECT_GT(deepest(packing), 0);  // a packing that touches: the radii matter
}

}  // namespace
}  // namespace granair::testing
