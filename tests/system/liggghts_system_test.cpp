// System tests of liggghts-node: the real coordinator with liggghts-node (alone and under
// `mpirun -np 2`), outputs read back from results.h5, against closed forms:
//  - free fall: LIGGGHTS' velocity Verlet (fix nve/sphere) samples the parabola exactly,
//    x_n = x_0 + g (n dt)^2 / 2, v_n = g n dt, with every particle kept and 1 and 2 ranks alike;
//    and the start packing is dem-node's (both use granair's fill, particle_filling.hpp);
//  - collisions with a wall moving at V into particles at rest: in the wall's frame a particle
//    comes in at V and leaves at e V, so it ends at (1 + e_w) V (e_w the particle-wall
//    restitution); with e_w = 1 a particle driven into a second one at rest leaves that one at
//    (1 + e_p) V (momentum and the definition of e_p: A at 2V hits B: B gets (1 + e_p) V, A keeps
//    (1 - e_p) V, the wall catches A again and sends it off at (1 + e_p) V too, so they never
//    meet again). These check the damping mapping (deck.hpp) through LIGGGHTS itself;
//  - a pour of 600 beads with contacts gives the same particles on 1 and 2 ranks.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "tests/support/free_fall_layer.hpp"
#include "tests/support/results_reader.hpp"
#include "tests/support/test_support.hpp"

namespace granair::testing {
namespace {

// mpirun as tests and CI run it: as root in a container, 2 ranks on however many cores, ranks
// that wait yielding the core (OpenMPI polls otherwise, which starves a loaded machine).
std::string mpirun_node(int ranks) {
    if (ranks == 1) return bin("liggghts-node");
    return std::string(GRANAIR_MPIEXEC) +
           " --allow-run-as-root --oversubscribe --mca mpi_yield_when_idle 1 -np " +
           std::to_string(ranks) + " " + bin("liggghts-node");
}

SceneRun run_with(const TempDir& dir, const std::string& scene, const std::string& node,
                  const std::vector<std::string>& sets = {}) {
    std::vector<std::string> args = set_args(sets);
    if (!node.empty()) {
        args.push_back("--dem-node");
        args.push_back(node);
    }
    return run_coordinator(dir, write_scene(dir, scene), args, 240s);
}

constexpr double kDt = 1e-5;
constexpr double kG = -9.81;

// 16 spheres in one lattice layer, no walls, no contacts (the layer falls as one): gravity alone.
const std::string kHeader = "scene: {name: liggghts_free_fall, duration: 0.01}\n";
const std::string kOutput = "output:\n  particle_interval: 100\n";
const std::string kFreeFall = kHeader + kFreeFallLayerDem + kOutput;

TEST(LiggghtsNode, FreeFallIsTheVerletParabolaOnOneAndTwoRanksFromDemNodesPacking) {
    TempDir dem_dir;
    const SceneRun dem = run_with(dem_dir, kFreeFall, "");
    ASSERT_EQ(dem.code, 0) << dem.log;
    const io::ParticleFrame dem0 = io::ResultsReader(dem_dir / "out/results.h5").particle_frame(0);

    std::vector<std::vector<io::ParticleFrame>> by_ranks;
    for (int ranks : {1, 2}) {
        TempDir dir;
        const SceneRun r = run_with(dir, kFreeFall, mpirun_node(ranks));
        ASSERT_EQ(r.code, 0) << r.log;
        io::ResultsReader results(dir / "out/results.h5");
        ASSERT_EQ(results.particle_frame_count(), 11u);  // ticks 0, 100, ..., 1000
        std::vector<io::ParticleFrame> frames;
        for (std::size_t f = 0; f < results.particle_frame_count(); ++f)
            frames.push_back(results.particle_frame(f));
        const io::ParticleFrame& first = frames[0];
        // The same start as dem-node: granair's own fill with the same seed, to the bit.
        ASSERT_EQ(first.id, dem0.id);
        EXPECT_EQ(first.position, dem0.position);
        EXPECT_EQ(first.radius, dem0.radius);
        double worst_x = 0, worst_v = 0;
        for (const io::ParticleFrame& fr : frames) {
            // Every particle kept, in id order 0..15 (LIGGGHTS' tags 1..16).
            ASSERT_EQ(fr.id.size(), 16u) << "tick " << fr.tick;
            for (std::size_t i = 0; i < 16; ++i)
                ASSERT_EQ(fr.id[i], i);
            const double t = static_cast<double>(fr.tick) * kDt;
            for (std::size_t i = 0; i < 16; ++i) {
                worst_x = std::max(worst_x, std::abs(fr.position[3 * i + 2] -
                                                     (first.position[3 * i + 2] + kG * t * t / 2)));
                worst_x = std::max(worst_x, std::abs(fr.position[3 * i] - first.position[3 * i]));
                worst_v = std::max(worst_v, std::abs(fr.velocity[3 * i + 2] - kG * t));
            }
        }
        // 1e-12 m and m/s: round-off of 1000 steps at z ~ 1e-2 m is ~1e-15; symplectic Euler
        // (the other common scheme) would be off by g dt^2 n / 2 = 4.9e-8 m at n = 100.
        EXPECT_LT(worst_x, 1e-12) << ranks << " ranks";
        EXPECT_LT(worst_v, 1e-12) << ranks << " ranks";
        by_ranks.push_back(std::move(frames));
    }
    // Particles that never touch go through the same arithmetic on either decomposition.
    for (std::size_t f = 0; f < by_ranks[0].size(); ++f) {
        EXPECT_EQ(by_ranks[0][f].position, by_ranks[1][f].position) << "frame " << f;
        EXPECT_EQ(by_ranks[0][f].velocity, by_ranks[1][f].velocity) << "frame " << f;
    }
}

// The launch docs/liggghts-node.md gives for other hosts, on this one: the coordinator with
// `nodes.launch: external` on a tcp endpoint with CURVE keys, and the node started apart from
// it by mpirun (2 ranks) with --connect, --curve-key and --server-key. Rank 0 joins with its
// authorized key, and the layer falls on the Verlet parabola as in the spawned runs above.
TEST(LiggghtsNode, JoinsAnExternalRunOverCurveUnderItsOwnMpirunAsAcrossHosts) {
    TempDir dir;
    for (const char* name : {"coordinator", "dem"}) {
        Process keys({bin("coordinator"), "--make-keys", dir / name}, dir / "keys.log");
        ASSERT_EQ(keys.wait(10s), 0) << keys.log();
    }
    const std::string scene = kHeader +
                              "nodes: {launch: external, endpoint: 'tcp://127.0.0.1:*', "
                              "handshake_timeout: 60, curve: {secret_key: coordinator.key, "
                              "authorized_keys: dem.pub}}\n" +
                              kFreeFallLayerDem + kOutput;
    Process coord = start_coordinator(dir, write_scene(dir, scene));
    const std::string log_path = dir / "coordinator.log";
    const std::string marker = "coordinator at ";
    ASSERT_TRUE(
        wait_until([&] { return read_file(log_path).find(marker) != std::string::npos; }, 20s))
        << read_file(log_path);
    const std::string log = read_file(log_path);
    const std::size_t at = log.find(marker) + marker.size();
    const std::string endpoint = log.substr(at, log.find_first_of(" \n", at) - at);
    ASSERT_EQ(endpoint.rfind("tcp://127.0.0.1:", 0), 0u) << endpoint;
    Process node(
        {GRANAIR_MPIEXEC, "--allow-run-as-root", "--oversubscribe", "--mca", "mpi_yield_when_idle",
         "1", "-np", "2", bin("liggghts-node"), "--connect", endpoint, "--curve-key",
         dir / "dem.key", "--server-key", dir / "coordinator.pub"},
        dir / "node.log");
    const SceneRun r = finish_run(coord, dir, 240s);
    ASSERT_EQ(r.code, 0) << r.log << node.log();
    EXPECT_EQ(node.wait(30s), 0) << node.log();  // mpirun ends with its ranks
    ASSERT_EQ(r.summary["nodes"].size(), 1u);
    EXPECT_NE(r.summary["nodes"][0]["software"].get<std::string>().find("liggghts-node"),
              std::string::npos);
    io::ResultsReader results(dir / "out/results.h5");
    ASSERT_EQ(results.particle_frame_count(), 11u);
    const io::ParticleFrame first = results.particle_frame(0);
    const io::ParticleFrame last = results.particle_frame(10);
    ASSERT_EQ(last.id.size(), 16u);
    const double t = static_cast<double>(last.tick) * kDt;
    for (std::size_t i = 0; i < 16; ++i)
        // 1e-12 m: as in the free-fall test above (round-off ~1e-15 m).
        EXPECT_NEAR(last.position[3 * i + 2], first.position[3 * i + 2] + kG * t * t / 2, 1e-12)
            << "particle " << i;
}

constexpr double kV = 0.1;  // m/s, the wall's speed

// A plane wall at x = -1.1 mm moving at +kV into particles of r = 1 mm at rest on the x axis
// (positions.csv), no gravity. k = 100 N/m, m = 1.05e-5 kg: t_c = 1.0 ms against the wall,
// 0.72 ms between particles, so dt = 2e-6 s resolves a contact in 360-520 steps.
std::string collision_scene(double e_wall, double e_particle, int count) {
    return R"(scene: {name: liggghts_collision, duration: 0.012}
dem:
  dt: 2.0e-6
  gravity: [0, 0, 0]
  contact:
    particle_particle: {stiffness: 100, restitution: )" +
           std::to_string(e_particle) + R"(, friction: 0.5}
    particle_wall: {stiffness: 100, restitution: )" +
           std::to_string(e_wall) + R"(, friction: 0.5}
  particles:
    count: )" +
           std::to_string(count) +
           R"(
    radius: 1.0e-3
    density: 2500
    region: {min: [-0.0015, -0.0015, -0.0015], max: [0.004, 0.0015, 0.0015]}
    positions_file: positions.csv
walls:
  - {name: pusher, shape: plane, point: [-0.0011, 0, 0], normal: [1, 0, 0],
     motion: [{time: 0, velocity: [0.1, 0, 0]}]}
output:
  particle_interval: 1000
)";
}

// The final x velocities by id.
std::vector<double> final_vx(const TempDir& dir) {
    io::ResultsReader results(dir / "out/results.h5");
    const io::ParticleFrame last = results.particle_frame(results.particle_frame_count() - 1);
    EXPECT_EQ(last.tick, 6000);
    std::vector<double> vx(last.id.size());
    for (std::size_t i = 0; i < last.id.size(); ++i)
        vx.at(last.id[i]) = last.velocity[3 * i];
    return vx;
}

// Against the closed form, 1 % of (1 + e) V: the discrete contact (its start and end fall between
// steps) leaves an error of order dt / t_c in e: at 72 steps per contact both dem-node and
// liggghts-node give e = 0.4916 for 0.5 on this scene, at 360 steps about 0.3 %. A gamma off by
// the factor sqrt(2) that confusing m_eff = m with m / 2 gives would move e = 0.5 to 0.38 or 0.61.
constexpr double kRestitutionTolerance = 0.01;
// Against dem-node on the same scene (the same law and integrator): particle pairs 1e-4 of the
// speed (they agree to 6 digits); against a damped wall 2e-3, dt / t_c: the wall is an exact
// plane there and a mesh moved at initial_integrate here, so a contact with the wall may start
// and end a step apart in the two codes (measured: 9e-4).
constexpr double kPeerTolerance = 1e-4;
constexpr double kPeerWallTolerance = 2e-3;

// The collision scene with the start `positions` (CSV rows) run by `node` ("": dem-node); the
// final x velocities by id.
std::vector<double> collide(const std::string& positions, double e_wall, double e_particle,
                            int count, const std::string& node) {
    TempDir dir;
    write_file(dir / "positions.csv", "x,y,z\n" + positions);
    const SceneRun r = run_with(dir, collision_scene(e_wall, e_particle, count), node);
    EXPECT_EQ(r.code, 0) << r.log;
    return r.code == 0 ? final_vx(dir) : std::vector<double>{};
}

TEST(LiggghtsNode, MovingWallSendsAParticleOffWithTheWallRestitution) {
    const auto vx = collide("0,0,0\n", 0.5, 0.5, 1, mpirun_node(1));
    ASSERT_EQ(vx.size(), 1u);
    EXPECT_NEAR(vx[0] / kV, 1.5, 1.5 * kRestitutionTolerance);
    const auto peer = collide("0,0,0\n", 0.5, 0.5, 1, "");
    ASSERT_EQ(peer.size(), 1u);
    EXPECT_NEAR(vx[0] / peer[0], 1.0, kPeerWallTolerance);
}

TEST(LiggghtsNode, ParticleDrivenIntoAnotherOnTwoRanksGivesTheParticleRestitution) {
    const auto vx = collide("0,0,0\n0.0025,0,0\n", 1.0, 0.5, 2, mpirun_node(2));
    ASSERT_EQ(vx.size(), 2u);
    EXPECT_NEAR(vx[1] / kV, 1.5, 1.5 * kRestitutionTolerance);  // B: (1 + e_p) V
    EXPECT_NEAR(vx[0] / kV, 1.5, 1.5 * kRestitutionTolerance);  // A, after the wall's second push
    const auto peer = collide("0,0,0\n0.0025,0,0\n", 1.0, 0.5, 2, "");
    ASSERT_EQ(peer.size(), 2u);
    EXPECT_NEAR(vx[0] / peer[0], 1.0, kPeerTolerance);
    EXPECT_NEAR(vx[1] / peer[1], 1.0, kPeerTolerance);
}

TEST(LiggghtsNode, PourWithContactsGivesTheSameParticlesOnOneAndTwoRanks) {
    std::vector<io::ParticleFrame> last;
    for (int ranks : {1, 2}) {
        TempDir dir;
        const SceneRun r =
            run_coordinator(dir, source("configs/pour_box.yaml"),
                            {"--set", "scene.duration=0.02", "--set",
                             "output.particle_interval=10000", "--dem-node", mpirun_node(ranks)},
                            240s);
        ASSERT_EQ(r.code, 0) << r.log;
        io::ResultsReader results(dir / "out/results.h5");
        last.push_back(results.particle_frame(results.particle_frame_count() - 1));
        ASSERT_EQ(last.back().tick, 10000);
        ASSERT_EQ(last.back().id.size(), 600u);  // every bead kept
    }
    double worst = 0;
    for (std::size_t k = 0; k < last[0].position.size(); ++k)
        worst = std::max(worst, std::abs(last[0].position[k] - last[1].position[k]));
    // 1e-9 m (2e-6 of a radius): the ranks sum a particle's contact forces in another order, so
    // the runs part at round-off (1e-16 m) and the difference grows in the contacts, but in
    // 0.02 s of a pour (the beads have just landed) it stays many orders below a radius; a
    // contact or wall handled differently on the second rank would move beads by micrometres.
    EXPECT_LT(worst, 1e-9);
}

// The scene's own LIGGGHTS deck (dem.liggghts.input, shipped in Setup.node_config) runs after
// granair's commands: `fix freeze` there zeroes the force gravity's fix put on the particles
// before it, so the free-fall scene's layer stays where it started, to the bit, while the same
// scene without the deck falls g t^2 / 2 (0.49 mm in 0.01 s).
TEST(LiggghtsNode, TheScenesDeckRunsAfterGranairsCommands) {
    TempDir dir;
    write_file(dir / "freeze.in", "fix user_freeze all freeze\n");
    const std::string with_deck = kHeader + kFreeFallLayerDem + "  liggghts: {input: freeze.in}\n" +
                                  kOutput + "nodes: {dem: {program: liggghts-node}}\n";
    const SceneRun r = run_coordinator(dir, write_scene(dir, with_deck), {}, 240s);
    ASSERT_EQ(r.code, 0) << r.log;
    io::ResultsReader results(dir / "out/results.h5");
    const auto first = results.particle_frame(0);
    const auto last = results.particle_frame(results.particle_frame_count() - 1);
    ASSERT_DOUBLE_EQ(last.time, 0.01);
    ASSERT_EQ(first.position.size(), last.position.size());
    for (std::size_t i = 0; i < first.position.size(); ++i)
        EXPECT_EQ(first.position[i], last.position[i]) << "component " << i;

    TempDir plain_dir;
    const SceneRun plain = run_with(plain_dir, kFreeFall, mpirun_node(1));
    ASSERT_EQ(plain.code, 0) << plain.log;
    io::ResultsReader fell(plain_dir / "out/results.h5");
    const auto end = fell.particle_frame(fell.particle_frame_count() - 1);
    // Velocity Verlet samples the parabola exactly under a constant force: round-off only.
    EXPECT_NEAR(end.position[2] - fell.particle_frame(0).position[2], 0.5 * kG * 0.01 * 0.01,
                1e-12);
}

// liggghts-node runs LIGGGHTS' half-step dashpot only: a scene asking for the implicit one is
// refused at the handshake (exit 3), naming the model it lacks and the key.
TEST(LiggghtsNode, AnImplicitDashpotIsRefusedAtTheHandshakeNamingTheModelAndTheKey) {
    TempDir dir;
    const SceneRun r = run_with(dir, kFreeFall, mpirun_node(1), {"dem.contact.dashpot=implicit"});
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_NE(r.log.find("cannot take part in this scene: it does not implement the model "
                         "'dashpot_implicit' (dem.contact.dashpot: implicit; "
                         "dem.contact.dashpot: half_step runs on every DEM node)"),
              std::string::npos)
        << r.log;
}

// A coarse-grained scene (dem.coarse_grain > 1, docs/coarse-graining.md) needs the model
// coarse_grain, which liggghts-node does not declare (its particles and contact law may come from
// the deck): it is refused at the handshake, naming the model, before any Setup. The region is
// raised to 0.5 mm so that a parcel (0.2 mm across) fits it (the loader refuses one that does
// not, before any node starts).
TEST(LiggghtsNode, ACoarseGrainedSceneIsRefusedAtTheHandshakeNamingTheModel) {
    TempDir dir;
    const SceneRun r =
        run_with(dir, kFreeFall, mpirun_node(1),
                 {"dem.coarse_grain=2", "dem.particles.region.max=[0.00043, 0.00043, 0.0105]"});
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_THAT(r.log, ::testing::HasSubstr("cannot take part in this scene"));
    EXPECT_THAT(r.log, ::testing::HasSubstr("coarse_grain"));
}

// Periodic particle boundaries (dem.periodic) need the model periodic_particles, which
// liggghts-node does not declare (the deck's boundary is LIGGGHTS' own): refused at the
// handshake, naming the model and the key, never run in an open box.
TEST(LiggghtsNode, APeriodicSceneIsRefusedAtTheHandshakeNamingTheModel) {
    TempDir dir;
    const SceneRun r = run_with(dir, kFreeFall, mpirun_node(1), {"dem.periodic.x=[0, 0.00043]"});
    EXPECT_EQ(r.code, 3) << r.log;
    EXPECT_THAT(r.log, ::testing::HasSubstr("cannot take part in this scene: it does not "
                                            "implement the model 'periodic_particles' "
                                            "(dem.periodic)"));
}

}  // namespace
}  // namespace granair::testing
