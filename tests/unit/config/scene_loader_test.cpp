// Unit tests of the scene schema, loader and reference (common/config).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/config/scene_loader.hpp"
#include "common/config/scene_schema.hpp"
#include "common/core/check.hpp"

namespace granair::config {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// A vacuum scene with only the required keys: 0.01 s of 1e-5 s ticks (the division gives
// 999.9999999999999, so this also checks the rounding tolerance).
// The contact is soft so that dt = 1e-5 s and the 2e-5 s of some overrides pass the dem.dt
// check: m = 4/3 pi (1e-3 m)^3 2500 kg/m^3 = 1.0472e-5 kg; e = 0.5 gives
// zeta = ln 2 / sqrt(pi^2 + ln^2 2) = 0.215453, sqrt(1 - zeta^2) = 0.976514;
// particle-particle (m_eff = m/2 = 5.23599e-6 kg, k = 100 N/m): omega0 = sqrt(k / m_eff) =
// 4370.19 rad/s, t_c = pi / (4370.19 x 0.976514) = 7.36157e-4 s; particle-wall (m_eff = m):
// t_c = sqrt(2) x 7.36157e-4 = 1.04108e-3 s. So t_c = 7.36157e-4 s and t_c/20 = 3.68079e-5 s.
const std::string kVacuum = R"(scene:
  duration: 0.01
dem:
  dt: 1.0e-5
  contact:
    particle_particle: {stiffness: 100, restitution: 0.5, friction: 0.5}
    particle_wall: {stiffness: 100, restitution: 0.5, friction: 0.5}
  particles:
    count: 100
    radius: 1.0e-3
    density: 2500
    region:
      min: [0, 0, 0]
      max: [0.01, 0.01, 0.01]
)";

// Every key set, none to its default (but walls[0].inverted: it checks the default of an item
// key), every wall shape and probe kind.
// dem.dt = 2e-5 s passes: m = 4/3 pi (5e-4 m)^3 7800 kg/m^3 = 4.08407e-6 kg;
// particle-particle (m_eff = m/2, k = 100 N/m, e = 0.5): omega0 = sqrt(100 / 2.04204e-6) =
// 6997.9 rad/s, t_c = pi / (6997.9 x 0.976514) = 4.5973e-4 s; particle-wall (m_eff = m,
// k = 200 N/m, e = 0.8: zeta = 0.0708501, sqrt(1 - zeta^2) = 0.997487): omega0 = 6997.9 rad/s,
// t_c = pi / (6997.9 x 0.997487) = 4.50064e-4 s. t_c/20 = 2.25032e-5 s >= 2e-5 s.
const std::string kFull = R"(scene:
  name: full
  duration: 0.02
dem:
  dt: 2.0e-5
  gravity: [0, -9.81, 0]
  threads: 4
  load_balance: work
  neighbor_skin: 1.0e-4
  fluid_force: fixed
  contact:
    particle_particle:
      stiffness: 100
      restitution: 0.5
      friction: 0.5
      tangential_stiffness: 30
    particle_wall:
      stiffness: 200
      restitution: 0.8
      friction: 0.4
      tangential_stiffness: 60
  particles:
    count: 1e3
    radius: 5.0e-4
    radius_max: 6.0e-4
    density: 7800
    region:
      min: [-0.01, -0.02, -0.03]
      max: [0.01, 0.02, 0.03]
    seed: 42
    settle_time: 0.05
walls:
  - name: floor
    shape: plane
    point: [0, 0, -0.03]
    normal: [0, 0, 2]
  - name: bin
    shape: box
    centre: [0, 0, 0.001]
    half_extents: [0.01, 0.02, 0.03]
    inverted: true
    gas: false
  - name: drum
    shape: cylinder
    centre: [0, 0, 0.01]
    axis: [1, 0, 0]
    radius: 0.005
    half_length: 0.002
    inverted: false
    motion:
      - {time: 0, velocity: [0, 0, 0]}
      - {time: 0.01, velocity: [0, 0, -0.5]}
  - {name: ball, shape: sphere, centre: [0.005, 0, 0], radius: 0.001, inverted: true}
gas:
  density: 1.0
  viscosity: 2.0e-5
  dt: 5.0e-5
  grid:
    cells: [8, 16, 32]
    min: [-0.02, -0.04, -0.06]
    max: [0.02, 0.04, 0.06]
coupling:
  interval: 10
  order: parallel
output:
  particle_interval: 100
  field_interval: 200
  probe_interval: 50
  probes:
    - {name: top, kind: count_in_box, min: [-0.01, -0.02, 0.02], max: [0.01, 0.02, 0.03]}
    - name: flow
      kind: mean_velocity_in_box
      min: [-0.01, -0.02, -0.03]
      max: [0.01, 0.02, -0.02]
    - {name: p7, kind: particle, id: 7}
nodes:
  launch: external
  transport: tcp
  endpoint: tcp://127.0.0.1:5555
  handshake_timeout: 20
  heartbeat_interval: 0.5
  heartbeat_timeout: 5
  progress_timeout: 60
)";

// 1-based number of the first line of `text` that contains `needle`.
int line_of(const std::string& text, const std::string& needle) {
    auto at = text.find(needle);
    if (at == std::string::npos) {
        ADD_FAILURE() << "'" << needle << "' is not in the scene text";
        return -1;
    }
    return 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
}

// "test.yaml:<line of needle>: "
std::string at(const std::string& text, const std::string& needle) {
    return "test.yaml:" + std::to_string(line_of(text, needle)) + ": ";
}

// `text` with its one occurrence of `from` replaced by `to`.
std::string replace(std::string text, const std::string& from, const std::string& to) {
    auto where = text.find(from);
    if (where == std::string::npos || text.find(from, where + 1) != std::string::npos) {
        ADD_FAILURE() << "'" << from << "' is not in the scene text exactly once";
        return text;
    }
    return text.replace(where, from.size(), to);
}

// The message of the InputError that loading throws; the test fails if it loads.
std::string load_error(const std::string& text, const std::vector<std::string>& overrides = {}) {
    try {
        load_scene_text(text, "test.yaml", overrides);
    } catch (const core::InputError& e) {
        return e.what();
    }
    ADD_FAILURE() << "the scene loaded, but an InputError was expected";
    return {};
}

// ---- Valid scenes --------------------------------------------------------------------------

TEST(SceneLoader, VacuumSceneLoadsRequiredValuesAndDefaults) {
    const Scene scene = load_scene_text(kVacuum, "test.yaml");
    EXPECT_EQ(scene.source, "test.yaml");
    EXPECT_EQ(scene.name, "scene");
    EXPECT_DOUBLE_EQ(scene.duration, 0.01);
    EXPECT_DOUBLE_EQ(scene.dem.dt, 1e-5);
    EXPECT_EQ(scene.dem.gravity, Vec3(0, 0, -9.81));
    EXPECT_EQ(scene.dem.particles.count, 100);
    EXPECT_DOUBLE_EQ(scene.dem.particles.radius, 1e-3);
    EXPECT_DOUBLE_EQ(scene.dem.particles.density, 2500);
    EXPECT_EQ(scene.dem.particles.region.min, Vec3(0, 0, 0));
    EXPECT_EQ(scene.dem.particles.region.max, Vec3(0.01, 0.01, 0.01));
    EXPECT_EQ(scene.dem.particles.seed, 1u);
    EXPECT_FALSE(scene.gas.has_value());
    EXPECT_EQ(scene.coupling.interval, 1);
    EXPECT_EQ(scene.coupling.order, CouplingOrder::serial);
    EXPECT_EQ(scene.output.particle_interval, 0);
    EXPECT_EQ(scene.output.field_interval, 0);
    EXPECT_EQ(scene.nodes.launch, Launch::spawn);
    EXPECT_EQ(scene.nodes.transport, Transport::ipc);
    EXPECT_EQ(scene.nodes.endpoint, "");
    EXPECT_DOUBLE_EQ(scene.nodes.handshake_timeout, 10);
    EXPECT_DOUBLE_EQ(scene.nodes.heartbeat_interval, 0.2);
    EXPECT_DOUBLE_EQ(scene.nodes.heartbeat_timeout, 10);
    EXPECT_DOUBLE_EQ(scene.nodes.progress_timeout, 30);
    EXPECT_EQ(scene.nodes.checksum_arrays, AutoSwitch::automatic);
    EXPECT_EQ(scene.end_tick, 1000);
    EXPECT_EQ(scene.cfd_steps_per_interval, 0);
    // The keys of the contact, threads, load balance, skin, fluid force, radii, settling, walls
    // and probes with their defaults.
    EXPECT_FALSE(scene.dem.dt_auto);
    EXPECT_EQ(scene.dem.threads, 1);
    EXPECT_EQ(scene.dem.neighbor_skin, 0.0);
    EXPECT_EQ(scene.dem.fluid_force, FluidForce::per_substep);
    EXPECT_EQ(scene.dem.load_balance, LoadBalance::speed);
    EXPECT_EQ(scene.dem.contact.particle_particle.stiffness, 100.0);
    EXPECT_EQ(scene.dem.contact.particle_particle.restitution, 0.5);
    EXPECT_EQ(scene.dem.contact.particle_particle.friction, 0.5);
    EXPECT_EQ(scene.dem.contact.particle_particle.tangential_stiffness, 0.0);
    EXPECT_EQ(scene.dem.contact.particle_wall.tangential_stiffness, 0.0);
    EXPECT_EQ(scene.dem.particles.radius_max, 0.0);
    EXPECT_EQ(scene.dem.particles.max_radius(), 1e-3);
    EXPECT_EQ(scene.dem.particles.settle_time, 0.0);
    EXPECT_TRUE(scene.dem.walls.empty());
    EXPECT_EQ(scene.output.probe_interval, 0);
    EXPECT_TRUE(scene.output.probes.empty());
}

TEST(SceneLoader, SchemaDefaultsAgreeWithSceneStructDefaults) {
    // scene.hpp and the schema both state the defaults; a scene built in code must not differ
    // from a loaded one.
    const Scene loaded = load_scene_text(kVacuum, "test.yaml");
    const Scene code;
    EXPECT_EQ(loaded.dem.gravity, code.dem.gravity);
    EXPECT_EQ(loaded.dem.particles.seed, code.dem.particles.seed);
    EXPECT_EQ(loaded.coupling.interval, code.coupling.interval);
    EXPECT_EQ(loaded.coupling.order, code.coupling.order);
    EXPECT_EQ(loaded.output.particle_interval, code.output.particle_interval);
    EXPECT_EQ(loaded.output.field_interval, code.output.field_interval);
    EXPECT_EQ(loaded.nodes.launch, code.nodes.launch);
    EXPECT_EQ(loaded.nodes.transport, code.nodes.transport);
    EXPECT_EQ(loaded.nodes.handshake_timeout, code.nodes.handshake_timeout);
    EXPECT_EQ(loaded.nodes.heartbeat_interval, code.nodes.heartbeat_interval);
    EXPECT_EQ(loaded.nodes.heartbeat_timeout, code.nodes.heartbeat_timeout);
    EXPECT_EQ(loaded.nodes.progress_timeout, code.nodes.progress_timeout);
    EXPECT_EQ(loaded.dem.dt_auto, code.dem.dt_auto);
    EXPECT_EQ(loaded.dem.threads, code.dem.threads);
    EXPECT_EQ(loaded.dem.neighbor_skin, code.dem.neighbor_skin);
    EXPECT_EQ(loaded.dem.fluid_force, code.dem.fluid_force);
    EXPECT_EQ(loaded.dem.load_balance, code.dem.load_balance);
    EXPECT_EQ(loaded.dem.contact.particle_particle.tangential_stiffness,
              ContactPairing{}.tangential_stiffness);
    EXPECT_EQ(loaded.dem.contact.particle_wall.tangential_stiffness,
              ContactPairing{}.tangential_stiffness);
    EXPECT_EQ(loaded.dem.particles.radius_max, code.dem.particles.radius_max);
    EXPECT_EQ(loaded.dem.particles.settle_time, code.dem.particles.settle_time);
    EXPECT_EQ(loaded.output.probe_interval, code.output.probe_interval);
    // Item defaults: walls[0] of kFull does not write inverted, nor motion.
    const Scene full = load_scene_text(kFull, "test.yaml");
    EXPECT_EQ(full.dem.walls.at(0).inverted, WallScene{}.inverted);
    EXPECT_EQ(full.dem.walls.at(0).gas, WallScene{}.gas);
    EXPECT_EQ(full.dem.walls.at(0).motion.size(), WallScene{}.motion.size());

    const Scene with_gas =
        load_scene_text(replace(kFull, "  density: 1.0\n  viscosity: 2.0e-5\n", ""), "test.yaml");
    ASSERT_TRUE(with_gas.gas.has_value());
    EXPECT_EQ(with_gas.gas->density, GasScene{}.density);
    EXPECT_EQ(with_gas.gas->viscosity, GasScene{}.viscosity);
    EXPECT_EQ(with_gas.gas->drag_law, GasScene{}.drag_law);
    EXPECT_EQ(with_gas.gas->void_fraction_model, GasScene{}.void_fraction_model);
    EXPECT_EQ(with_gas.gas->void_fraction_floor, GasScene{}.void_fraction_floor);
    EXPECT_EQ(with_gas.gas->immersed_forcing, GasScene{}.immersed_forcing);
    EXPECT_EQ(with_gas.gas->continuity, core::ContinuityForm::void_fraction_rate);
    for (const GasBoundary& b : with_gas.gas->boundaries) {
        EXPECT_EQ(b.type, GasBoundary{}.type);
        EXPECT_EQ(b.speed, GasBoundary{}.speed);
        EXPECT_EQ(b.pressure, GasBoundary{}.pressure);
        EXPECT_EQ(b.profile, GasBoundary{}.profile);
    }
}

// The gas models and the six domain faces (gas.boundaries.<face>).
TEST(SceneLoader, GasModelsAndBoundariesLoad) {
    const std::string text = replace(kFull, "  dt: 5.0e-5\n",
                                     "  dt: 5.0e-5\n  drag: di_felice\n"
                                     "  void_fraction: {model: centre, floor: 0.3}\n"
                                     "  immersed_forcing: blended\n"
                                     "  continuity: solids_flux\n"
                                     "  boundaries:\n"
                                     "    x_min: {type: periodic}\n    x_max: {type: periodic}\n"
                                     "    z_min: {type: inlet, speed: 0.66, profile: parabolic}\n"
                                     "    z_max: {type: outlet, pressure: 101325}\n");
    const Scene scene = load_scene_text(text, "test.yaml");
    const GasScene& gas = *scene.gas;
    EXPECT_EQ(gas.drag_law, core::DragLaw::di_felice);
    EXPECT_EQ(gas.void_fraction_model, core::VoidFractionModel::centre);
    EXPECT_DOUBLE_EQ(gas.void_fraction_floor, 0.3);
    EXPECT_EQ(gas.immersed_forcing, core::ImmersedForcing::blended);
    EXPECT_EQ(gas.continuity, core::ContinuityForm::solids_flux);
    EXPECT_EQ(gas.boundaries[0].type, GasBoundaryType::periodic);
    EXPECT_EQ(gas.boundaries[1].type, GasBoundaryType::periodic);
    EXPECT_EQ(gas.boundaries[2].type, GasBoundaryType::wall);
    EXPECT_EQ(gas.boundaries[4].type, GasBoundaryType::inlet);
    EXPECT_DOUBLE_EQ(gas.boundaries[4].speed, 0.66);
    EXPECT_EQ(gas.boundaries[4].profile, core::InletProfile::parabolic);
    EXPECT_EQ(gas.boundaries[5].profile, core::InletProfile::uniform);
    EXPECT_EQ(gas.boundaries[5].type, GasBoundaryType::outlet);
    EXPECT_DOUBLE_EQ(gas.boundaries[5].pressure, 101325);
}

TEST(SceneLoader, FullSceneLoadsEveryValue) {
    const Scene scene = load_scene_text(kFull, "test.yaml");
    EXPECT_EQ(scene.name, "full");
    EXPECT_DOUBLE_EQ(scene.duration, 0.02);
    EXPECT_DOUBLE_EQ(scene.dem.dt, 2e-5);
    EXPECT_EQ(scene.dem.gravity, Vec3(0, -9.81, 0));
    EXPECT_EQ(scene.dem.particles.count, 1000);  // written 1e3
    EXPECT_DOUBLE_EQ(scene.dem.particles.radius, 5e-4);
    EXPECT_DOUBLE_EQ(scene.dem.particles.density, 7800);
    EXPECT_EQ(scene.dem.particles.region.min, Vec3(-0.01, -0.02, -0.03));
    EXPECT_EQ(scene.dem.particles.region.max, Vec3(0.01, 0.02, 0.03));
    EXPECT_EQ(scene.dem.particles.seed, 42u);
    ASSERT_TRUE(scene.gas.has_value());
    EXPECT_DOUBLE_EQ(scene.gas->density, 1.0);
    EXPECT_DOUBLE_EQ(scene.gas->viscosity, 2e-5);
    EXPECT_DOUBLE_EQ(scene.gas->dt, 5e-5);
    EXPECT_EQ(scene.gas->grid.cells[0], 8);
    EXPECT_EQ(scene.gas->grid.cells[1], 16);
    EXPECT_EQ(scene.gas->grid.cells[2], 32);
    EXPECT_EQ(scene.gas->grid.box.min, Vec3(-0.02, -0.04, -0.06));
    EXPECT_EQ(scene.gas->grid.box.max, Vec3(0.02, 0.04, 0.06));
    EXPECT_EQ(scene.coupling.interval, 10);
    EXPECT_EQ(scene.coupling.order, CouplingOrder::parallel);
    EXPECT_EQ(scene.output.particle_interval, 100);
    EXPECT_EQ(scene.output.field_interval, 200);
    EXPECT_EQ(scene.nodes.launch, Launch::external);
    EXPECT_EQ(scene.nodes.transport, Transport::tcp);
    EXPECT_EQ(scene.nodes.endpoint, "tcp://127.0.0.1:5555");
    EXPECT_DOUBLE_EQ(scene.nodes.handshake_timeout, 20);
    EXPECT_DOUBLE_EQ(scene.nodes.heartbeat_interval, 0.5);
    EXPECT_DOUBLE_EQ(scene.nodes.heartbeat_timeout, 5);
    EXPECT_DOUBLE_EQ(scene.nodes.progress_timeout, 60);
    EXPECT_EQ(scene.end_tick, 1000);             // 0.02 s / 2e-5 s
    EXPECT_EQ(scene.cfd_steps_per_interval, 4);  // 10 x 2e-5 s / 5e-5 s

    EXPECT_FALSE(scene.dem.dt_auto);
    EXPECT_EQ(scene.dem.threads, 4);
    EXPECT_EQ(scene.dem.load_balance, LoadBalance::work);
    EXPECT_DOUBLE_EQ(scene.dem.neighbor_skin, 1e-4);
    EXPECT_EQ(scene.dem.fluid_force, FluidForce::fixed);
    const ContactPairing& pp = scene.dem.contact.particle_particle;
    EXPECT_DOUBLE_EQ(pp.stiffness, 100);
    EXPECT_DOUBLE_EQ(pp.restitution, 0.5);
    EXPECT_DOUBLE_EQ(pp.friction, 0.5);
    EXPECT_DOUBLE_EQ(pp.tangential_stiffness, 30);
    const ContactPairing& pw = scene.dem.contact.particle_wall;
    EXPECT_DOUBLE_EQ(pw.stiffness, 200);
    EXPECT_DOUBLE_EQ(pw.restitution, 0.8);
    EXPECT_DOUBLE_EQ(pw.friction, 0.4);
    EXPECT_DOUBLE_EQ(pw.tangential_stiffness, 60);
    EXPECT_DOUBLE_EQ(scene.dem.particles.radius_max, 6e-4);
    EXPECT_DOUBLE_EQ(scene.dem.particles.max_radius(), 6e-4);
    EXPECT_DOUBLE_EQ(scene.dem.particles.settle_time, 0.05);

    ASSERT_EQ(scene.dem.walls.size(), 4u);
    const WallScene& floor = scene.dem.walls[0];
    EXPECT_EQ(floor.name, "floor");
    EXPECT_EQ(floor.shape, WallShape::plane);
    EXPECT_EQ(floor.point, Vec3(0, 0, -0.03));
    EXPECT_EQ(floor.normal, Vec3(0, 0, 2));  // as written; the DEM normalises
    EXPECT_FALSE(floor.inverted);
    EXPECT_TRUE(floor.motion.empty());
    EXPECT_EQ(floor.source_place, "test.yaml:" + std::to_string(line_of(kFull, "- name: floor")));
    const WallScene& bin = scene.dem.walls[1];
    EXPECT_EQ(bin.name, "bin");
    EXPECT_EQ(bin.shape, WallShape::box);
    EXPECT_EQ(bin.centre, Vec3(0, 0, 0.001));
    EXPECT_EQ(bin.half_extents, Vec3(0.01, 0.02, 0.03));
    EXPECT_TRUE(bin.inverted);
    EXPECT_FALSE(bin.gas);
    const WallScene& drum = scene.dem.walls[2];
    EXPECT_EQ(drum.shape, WallShape::cylinder);
    EXPECT_EQ(drum.centre, Vec3(0, 0, 0.01));
    EXPECT_EQ(drum.axis, Vec3(1, 0, 0));
    EXPECT_DOUBLE_EQ(drum.radius, 0.005);
    EXPECT_DOUBLE_EQ(drum.half_length, 0.002);
    EXPECT_FALSE(drum.inverted);
    ASSERT_EQ(drum.motion.size(), 2u);
    EXPECT_DOUBLE_EQ(drum.motion[0].time, 0);
    EXPECT_EQ(drum.motion[0].velocity, Vec3(0, 0, 0));
    EXPECT_DOUBLE_EQ(drum.motion[1].time, 0.01);
    EXPECT_EQ(drum.motion[1].velocity, Vec3(0, 0, -0.5));
    const WallScene& ball = scene.dem.walls[3];
    EXPECT_EQ(ball.name, "ball");
    EXPECT_EQ(ball.shape, WallShape::sphere);
    EXPECT_EQ(ball.centre, Vec3(0.005, 0, 0));
    EXPECT_DOUBLE_EQ(ball.radius, 0.001);
    EXPECT_TRUE(ball.inverted);
    EXPECT_EQ(ball.source_place, "test.yaml:" + std::to_string(line_of(kFull, "{name: ball")));

    EXPECT_EQ(scene.output.probe_interval, 50);
    ASSERT_EQ(scene.output.probes.size(), 3u);
    EXPECT_EQ(scene.output.probes[0].name, "top");
    EXPECT_EQ(scene.output.probes[0].kind, ProbeKind::count_in_box);
    EXPECT_EQ(scene.output.probes[0].region.min, Vec3(-0.01, -0.02, 0.02));
    EXPECT_EQ(scene.output.probes[0].region.max, Vec3(0.01, 0.02, 0.03));
    EXPECT_EQ(scene.output.probes[1].name, "flow");
    EXPECT_EQ(scene.output.probes[1].kind, ProbeKind::mean_velocity_in_box);
    EXPECT_EQ(scene.output.probes[1].region.max, Vec3(0.01, 0.02, -0.02));
    EXPECT_EQ(scene.output.probes[2].name, "p7");
    EXPECT_EQ(scene.output.probes[2].kind, ProbeKind::particle);
    EXPECT_EQ(scene.output.probes[2].particle_id, 7u);
}

TEST(SceneLoader, ExampleSceneOfTheReferenceLoads) {
    const Scene scene = load_scene_text(std::string(example_scene_yaml()), "example.yaml");
    EXPECT_EQ(scene.name, "settling_box");
    ASSERT_TRUE(scene.gas.has_value());
    // dt: auto. m = 4/3 pi (5e-4 m)^3 2500 kg/m^3 = 1.309e-6 kg; particle-particle: m_eff =
    // 6.545e-7 kg, k = 1000 N/m, e = 0.9 (zeta = 0.0335206, sqrt(1 - zeta^2) = 0.999438):
    // omega0 = sqrt(1000 / 6.545e-7) = 39088.1 rad/s, t_c = pi / (39088.1 x 0.999438) =
    // 8.0417e-5 s; the wall pairing (m_eff = m) is longer. t_c/50 = 1.608e-6 s -> 1e-6 s.
    EXPECT_TRUE(scene.dem.dt_auto);
    EXPECT_EQ(scene.dem.dt, 1e-6);
    EXPECT_EQ(scene.end_tick, 100000);           // 0.1 s / 1e-6 s
    EXPECT_EQ(scene.cfd_steps_per_interval, 1);  // 50 x 1e-6 s / 5e-5 s
    EXPECT_EQ(scene.dem.walls.size(), 2u);
    EXPECT_EQ(scene.output.probes.size(), 2u);
}

TEST(SceneLoader, ClosedRangeEndIsAllowed) {
    // dem.dt range (0, 0.01]: 0.01 itself is allowed (one tick of 0.01 s). It needs a very soft
    // contact: k = 1e-3 N/m is 1e5 times softer than kVacuum's, so t_c = 7.36157e-4 s x
    // sqrt(1e5) = 0.232793 s and t_c/20 = 0.0116 s >= 0.01 s.
    const Scene scene = load_scene_text(replace(kVacuum, "dt: 1.0e-5", "dt: 0.01"), "test.yaml",
                                        {"dem.contact.particle_particle.stiffness=1e-3",
                                         "dem.contact.particle_wall.stiffness=1e-3"});
    EXPECT_EQ(scene.end_tick, 1);
}

TEST(SceneLoader, ReadsAFileAndNamesItInErrors) {
    const auto path = std::filesystem::path(::testing::TempDir()) / "granair_scene_test.yaml";
    {
        std::ofstream file(path);
        file << kVacuum;
    }
    EXPECT_EQ(load_scene(path.string()).source, path.string());
    try {
        load_scene(path.string(), {"dem.dt=-1"});
        ADD_FAILURE() << "expected an InputError";
    } catch (const core::InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("dem.dt: -1 is out of range"));
    }
    {
        std::ofstream file(path);
        file << replace(kVacuum, "dt: 1.0e-5", "dt: x");
    }
    try {
        load_scene(path.string());
        ADD_FAILURE() << "expected an InputError";
    } catch (const core::InputError& e) {
        EXPECT_THAT(e.what(), StartsWith(path.string() + ":4: dem.dt: expected a number"));
    }
    std::filesystem::remove(path);
}

// dem.particles.positions_file: read relative to the scene file; its errors name the CSV's line
// (a bad number, a position outside the region) or the key's line (a missing file, the count).
TEST(SceneLoader, PositionsFileIsReadRelativeToTheSceneAndItsErrorsNameTheLine) {
    const auto dir = std::filesystem::path(::testing::TempDir()) / "granair_positions_test";
    std::filesystem::create_directories(dir);
    const auto scene_path = dir / "scene.yaml";
    auto write = [](const std::filesystem::path& p, const std::string& text) {
        std::ofstream file(p);
        file << text;
    };
    const std::string scene_text =
        replace(replace(kVacuum, "count: 100", "count: 3"),
                "    region:", "    positions_file: start.csv\n    region:");
    write(scene_path, scene_text);
    write(dir / "start.csv", "x,y,z\n0.001,0.002,0.003\n0.005, 0.005, 0.005\n0.009,0.008,0.007\n");
    const Scene scene = load_scene(scene_path.string());
    ASSERT_EQ(scene.dem.particles.positions.size(), 3u);
    EXPECT_EQ(scene.dem.particles.positions[0], Vec3(0.001, 0.002, 0.003));
    EXPECT_EQ(scene.dem.particles.positions[2], Vec3(0.009, 0.008, 0.007));

    auto error_of = [&](const std::string& csv) {
        write(dir / "start.csv", csv);
        try {
            load_scene(scene_path.string());
        } catch (const core::InputError& e) {
            return std::string(e.what());
        }
        ADD_FAILURE() << "the scene loaded, but an InputError was expected";
        return std::string();
    };
    const std::string csv = (dir / "start.csv").string();
    EXPECT_THAT(error_of("x,y,z\n0.001,0.002,0.003\n0.005,oops,0.005\n0.009,0.008,0.007\n"),
                StartsWith(csv + ":3: y is not a finite number: 'oops'"));
    EXPECT_THAT(error_of("x,y,z\n0.001,0.002,0.003\n0.005,0.005\n0.009,0.008,0.007\n"),
                StartsWith(csv + ":3: expected three numbers"));
    EXPECT_THAT(error_of("x,y,z\n0.001,0.002,0.003\n0.005,0.005,0.005\n0.009,0.008,0.017\n"),
                StartsWith(csv + ":4: position [0.009, 0.008, 0.017] lies outside"));
    EXPECT_THAT(error_of("a,b,c\n"),
                StartsWith(csv + ":1: the header must be x,y,z or x,y,z,radius"));
    const std::string key_line =
        scene_path.string() + ":" +
        std::to_string(1 + std::count(scene_text.begin(),
                                      scene_text.begin() + scene_text.find("positions_file"),
                                      '\n'));
    EXPECT_THAT(error_of("x,y,z\n0.001,0.002,0.003\n"),
                StartsWith(key_line + ": dem.particles.positions_file: '" + csv +
                           "' holds 1 positions; dem.particles.count is 3"));
    std::filesystem::remove(dir / "start.csv");
    try {
        load_scene(scene_path.string());
        ADD_FAILURE() << "a missing positions file loaded";
    } catch (const core::InputError& e) {
        EXPECT_THAT(e.what(), StartsWith(key_line +
                                         ": dem.particles.positions_file: cannot read "
                                         "the positions file '" +
                                         csv + "'"));
    }
    std::filesystem::remove_all(dir);
}

// A positions file with a radius column (a polydisperse packing written back): the particles
// keep those radii; a radius outside [radius, radius_max] is refused at its line, since the
// time-step rule the loader checked holds only inside it.
TEST(SceneLoader, PositionsFileMayGiveEachParticleItsRadius) {
    const auto dir = std::filesystem::path(::testing::TempDir()) / "granair_radii_test";
    std::filesystem::create_directories(dir);
    const auto scene_path = dir / "scene.yaml";
    const auto write = [](const std::filesystem::path& p, const std::string& text) {
        std::ofstream file(p);
        file << text;
    };
    write(scene_path, replace(replace(replace(kVacuum, "count: 100", "count: 2"), "radius: 1.0e-3",
                                      "radius: 1.0e-3\n    radius_max: 1.5e-3"),
                              "    region:", "    positions_file: start.csv\n    region:"));
    write(dir / "start.csv", "x,y,z,radius\n0.001,0.002,0.003,0.00125\n0.005,0.005,0.005,0.0015\n");
    const Scene scene = load_scene(scene_path.string());
    EXPECT_EQ(scene.dem.particles.radii, (std::vector<double>{0.00125, 0.0015}));
    EXPECT_EQ(scene.dem.particles.positions[1], Vec3(0.005, 0.005, 0.005));
    write(dir / "start.csv", "x,y,z,radius\n0.001,0.002,0.003,0.00125\n0.005,0.005,0.005,0.002\n");
    try {
        load_scene(scene_path.string());
        ADD_FAILURE() << "a radius above radius_max loaded";
    } catch (const core::InputError& e) {
        EXPECT_THAT(e.what(), StartsWith((dir / "start.csv").string() +
                                         ":3: radius 0.002 m lies outside [0.001, 0.0015] m"));
    }
    write(dir / "start.csv", "x,y,z,radius\n0.001,0.002,0.003\n0.005,0.005,0.005,0.0015\n");
    EXPECT_THROW(load_scene(scene_path.string()), core::InputError);  // a row without its radius
    std::filesystem::remove_all(dir);
}

TEST(SceneLoader, MissingFileIsAnInputError) {
    try {
        load_scene("/nonexistent/granair/scene.yaml");
        ADD_FAILURE() << "expected an InputError";
    } catch (const core::InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("/nonexistent/granair/scene.yaml"));
    }
}

// ---- Overrides -----------------------------------------------------------------------------

TEST(SceneLoaderOverrides, ChangeValuesAndTheLastOneWins) {
    const Scene scene = load_scene_text(
        kVacuum, "test.yaml",
        {"dem.dt=1e-5", "dem.dt=2e-5", "dem.gravity=[1, 2, 3]", " scene.name =my run",
         "coupling.order=parallel", "dem.particles.region={max: [1, 1, 1]}"});
    EXPECT_DOUBLE_EQ(scene.dem.dt, 2e-5);
    EXPECT_EQ(scene.end_tick, 500);
    EXPECT_EQ(scene.dem.gravity, Vec3(1, 2, 3));
    EXPECT_EQ(scene.name, "my run");
    EXPECT_EQ(scene.coupling.order, CouplingOrder::parallel);
    EXPECT_EQ(scene.dem.particles.region.min, Vec3(0, 0, 0));  // merged, not replaced
    EXPECT_EQ(scene.dem.particles.region.max, Vec3(1, 1, 1));
}

TEST(SceneLoaderOverrides, CreateTheGasSection) {
    // A key of the absent gas section creates it; its other required keys must then be set too
    // (the table's case CreateTheGasSection_OtherKeysMissing).
    const Scene scene =
        load_scene_text(kVacuum, "test.yaml",
                        {"coupling.interval=10", "gas.dt=5e-5",
                         "gas.grid={cells: [4, 4, 4], min: [0, 0, 0], max: [0.01, 0.01, 0.01]}"});
    ASSERT_TRUE(scene.gas.has_value());
    EXPECT_DOUBLE_EQ(scene.gas->dt, 5e-5);
    EXPECT_DOUBLE_EQ(scene.gas->density, 1.2);
    EXPECT_EQ(scene.gas->grid.cell_count(), 64);
    EXPECT_EQ(scene.cfd_steps_per_interval, 2);
}

// ---- dem.dt against the contact duration ---------------------------------------------------
// t_c values are those worked out above kVacuum: 7.36157e-4 s for two particles (k = 100 N/m,
// m_eff = m/2), sqrt(2) x that = 1.04108e-3 s against a wall (same k, m_eff = m). A k that is
// c times larger divides t_c by sqrt(c).

TEST(SceneLoaderDt, AutoIsTcOver50RoundedDownTo125) {
    // kVacuum: t_c = 7.36157e-4 s (particle-particle); / 50 = 1.47231e-5 s -> 1e-5 s.
    const Scene one = load_scene_text(replace(kVacuum, "dt: 1.0e-5", "dt: auto"), "test.yaml");
    EXPECT_TRUE(one.dem.dt_auto);
    EXPECT_EQ(one.dem.dt, 1e-5);
    EXPECT_EQ(one.end_tick, 1000);

    // Particle-particle k = 25 N/m: t_c = 2 x 7.36157e-4 = 1.47231e-3 s; the wall (k = 100)
    // is now shorter, 1.04108e-3 s; / 50 = 2.08217e-5 s -> 2e-5 s.
    const Scene two = load_scene_text(
        kVacuum, "test.yaml", {"dem.dt=auto", "dem.contact.particle_particle.stiffness=25"});
    EXPECT_TRUE(two.dem.dt_auto);
    EXPECT_EQ(two.dem.dt, 2e-5);
    EXPECT_EQ(two.end_tick, 500);

    // Both k = 4 N/m: t_c = 5 x 7.36157e-4 = 3.68079e-3 s (particle-particle, the wall's is
    // sqrt(2) longer); / 50 = 7.36157e-5 s -> 5e-5 s.
    const Scene five = load_scene_text(kVacuum, "test.yaml",
                                       {"dem.dt=auto", "dem.contact.particle_particle.stiffness=4",
                                        "dem.contact.particle_wall.stiffness=4"});
    EXPECT_EQ(five.dem.dt, 5e-5);
    EXPECT_EQ(five.end_tick, 200);

    // Very soft (k = 1e-3 N/m): t_c = 0.232793 s, / 50 = 4.66e-3 s -> 2e-3 s (not above 0.01).
    const Scene soft =
        load_scene_text(kVacuum, "test.yaml",
                        {"dem.dt=auto", "dem.contact.particle_particle.stiffness=1e-3",
                         "dem.contact.particle_wall.stiffness=1e-3"});
    EXPECT_EQ(soft.dem.dt, 2e-3);
    EXPECT_EQ(soft.end_tick, 5);
}

TEST(SceneLoaderDt, AutoUsesTheSmallestRadius) {
    // radius_max does not change t_c: the lightest particle (r = 1e-3 m) sets it.
    const Scene scene =
        load_scene_text(kVacuum, "test.yaml", {"dem.dt=auto", "dem.particles.radius_max=5e-3"});
    EXPECT_EQ(scene.dem.dt, 1e-5);
    // A radius 4 times larger: m x 64, t_c x 8 = 5.88926e-3 s, / 50 = 1.17785e-4 s -> 1e-4 s.
    const Scene big = load_scene_text(
        kVacuum, "test.yaml",
        {"dem.dt=auto", "dem.particles.radius=4e-3", "dem.particles.region.max=[0.1, 0.1, 0.1]"});
    EXPECT_EQ(big.dem.dt, 1e-4);
}

TEST(SceneLoaderDt, JustBelowTheLimitOfAStifferWallPasses) {
    // A wall of k = 400 N/m limits dem.dt to t_c/20 = 2.60271e-5 s (the table's case
    // TooLargeIsRefusedNamingTheLimit_AgainstAStifferWall). At the limit it passes: 2.5e-5 s <
    // 2.60271e-5 s (0.01 s = 400 ticks of it).
    EXPECT_EQ(load_scene_text(kVacuum, "test.yaml",
                              {"dem.dt=2.5e-5", "dem.contact.particle_wall.stiffness=400"})
                  .end_tick,
              400);
}

// ---- The other dem keys --------------------------------------------------------------------

TEST(SceneLoaderDem, ZeroThreadsMeansEveryCore) {
    const Scene every_core = load_scene_text(kVacuum, "test.yaml", {"dem.threads=0"});
    EXPECT_EQ(every_core.dem.threads, 0);
}

TEST(SceneLoaderDem, RadiusMaxAndSettleTimeLoad) {
    const Scene scene = load_scene_text(
        kVacuum, "test.yaml", {"dem.particles.radius_max=2e-3", "dem.particles.settle_time=0.2"});
    EXPECT_DOUBLE_EQ(scene.dem.particles.radius_max, 2e-3);
    EXPECT_DOUBLE_EQ(scene.dem.particles.settle_time, 0.2);
}

// ---- walls ---------------------------------------------------------------------------------

// kVacuum with `walls` (the text after "walls:\n").
std::string with_walls(const std::string& items) {
    return kVacuum + "walls:\n" + items;
}

// The two motion knots at 0.5 s: the second is not after the first.
std::string lid_with_repeated_knot_time() {
    return with_walls(
        "  - name: lid\n"
        "    shape: plane\n"
        "    point: [0, 0, 1]\n"
        "    normal: [0, 0, -1]\n"
        "    motion:\n"
        "      - {time: 0, velocity: [0, 0, 0]}\n"
        "      - {time: 0.5, velocity: [0, 0, -1]}\n"
        "      - {time: 0.5, velocity: [0, 0, 0]}\n");
}

// Two sphere walls, s (radius 1) and t (radius 2), for overrides of list items.
std::string two_spheres() {
    return with_walls(
        "  - {name: s, shape: sphere, centre: [0, 0, 0], radius: 1}\n"
        "  - {name: t, shape: sphere, centre: [0, 0, 0], radius: 2}\n");
}

TEST(SceneLoaderWalls, EachShapeInBlockOrFlowStyle) {
    const Scene scene = load_scene_text(
        with_walls("  - {name: p, shape: plane, point: [0, 0, 1], normal: [1, 0, 0]}\n"
                   "  - name: b\n"
                   "    shape: box\n"
                   "    centre: [1, 2, 3]\n"
                   "    half_extents: [0.1, 0.2, 0.3]\n"
                   "  - {name: c, shape: cylinder, centre: [0, 0, 0], axis: [0, 1, 0], radius: "
                   "0.5, half_length: 2}\n"
                   "  - {name: s, shape: sphere, centre: [0, 0, 0], radius: 0.25, inverted: "
                   "true}\n"),
        "test.yaml");
    ASSERT_EQ(scene.dem.walls.size(), 4u);
    EXPECT_EQ(scene.dem.walls[0].shape, WallShape::plane);
    EXPECT_EQ(scene.dem.walls[0].normal, Vec3(1, 0, 0));
    EXPECT_EQ(scene.dem.walls[1].shape, WallShape::box);
    EXPECT_EQ(scene.dem.walls[1].half_extents, Vec3(0.1, 0.2, 0.3));
    EXPECT_EQ(scene.dem.walls[2].shape, WallShape::cylinder);
    EXPECT_DOUBLE_EQ(scene.dem.walls[2].half_length, 2);
    EXPECT_EQ(scene.dem.walls[3].shape, WallShape::sphere);
    EXPECT_TRUE(scene.dem.walls[3].inverted);
    // An empty or null list: no walls.
    EXPECT_TRUE(load_scene_text(with_walls("  []\n"), "test.yaml").dem.walls.empty());
    EXPECT_TRUE(load_scene_text(kVacuum + "walls:\n", "test.yaml").dem.walls.empty());
}

TEST(SceneLoaderWalls, MotionKnotTimesThatIncreaseLoad) {
    const Scene scene =
        load_scene_text(replace(lid_with_repeated_knot_time(), "{time: 0.5, velocity: [0, 0, 0]}",
                                "{time: 0.75, velocity: [0, 0, 0]}"),
                        "test.yaml");
    ASSERT_EQ(scene.dem.walls.at(0).motion.size(), 3u);
    EXPECT_DOUBLE_EQ(scene.dem.walls[0].motion[2].time, 0.75);
    EXPECT_EQ(scene.dem.walls[0].motion[1].velocity, Vec3(0, 0, -1));
}

TEST(SceneLoaderWalls, OverridesReachItemsAndReplaceLists) {
    const std::string text = two_spheres();
    const Scene scene =
        load_scene_text(text, "test.yaml", {"walls[1].radius=3", "walls[0]={inverted: true}"});
    EXPECT_DOUBLE_EQ(scene.dem.walls.at(1).radius, 3);
    EXPECT_TRUE(scene.dem.walls.at(0).inverted);
    EXPECT_DOUBLE_EQ(scene.dem.walls.at(0).radius, 1);  // merged

    const Scene replaced = load_scene_text(
        text, "test.yaml",
        {"walls=[{name: floor, shape: plane, point: [0, 0, 0], normal: [0, 0, 1]}]"});
    ASSERT_EQ(replaced.dem.walls.size(), 1u);
    EXPECT_EQ(replaced.dem.walls[0].name, "floor");
    EXPECT_EQ(replaced.dem.walls[0].source_place,
              "--set walls=[{name: floor, shape: plane, point: [0, 0, 0], normal: [0, 0, 1]}]");
    EXPECT_TRUE(load_scene_text(text, "test.yaml", {"walls=[]"}).dem.walls.empty());
}

// ---- probes --------------------------------------------------------------------------------

// kVacuum with probes sampled every 10 ticks.
std::string with_probes(const std::string& items) {
    return kVacuum + "output:\n  probe_interval: 10\n  probes:\n" + items;
}

TEST(SceneLoaderProbes, TheLastParticleIdIsAProbeTarget) {
    // kVacuum has 100 particles: ids 0 to 99.
    const std::string id = with_probes("    - {name: a, kind: particle, id: 99}\n");
    EXPECT_EQ(load_scene_text(id, "test.yaml").output.probes.at(0).particle_id, 99u);
}

// ---- Scenes that do not load: one table ----------------------------------------------------
//
// Each case is a scene text (`scene`, each of `edits` replacing its first string, found exactly
// once, by its second), the --set overrides, and what the InputError must say. Its message is
// "test.yaml:<line>: " + `message`, with the line of the first line of the text that holds `at`,
// or `message` alone when `at` is empty (an override's error names the override; a missing
// section names the file). "{line}" in `message` stands for the line of `other_line` (a
// duplicate's first place). `match`: the message is exactly that, starts with it or holds it.

enum class Match { is, starts_with, contains };

struct SceneErrorCase {
    std::string name;  // the test's name: the old test's, then which of its cases
    std::string scene;
    std::vector<std::pair<std::string, std::string>> edits = {};
    std::vector<std::string> overrides = {};
    std::string at = {};
    Match match = Match::is;
    std::string message;
    std::string other_line = {};
};

void PrintTo(const SceneErrorCase& c, std::ostream* os) {
    *os << c.name;
}

class SceneTextError : public ::testing::TestWithParam<SceneErrorCase> {};

TEST_P(SceneTextError, NamesThePlaceAndTheProblem) {
    const SceneErrorCase& c = GetParam();
    std::string text = c.scene;
    for (const auto& [from, to] : c.edits)
        text = replace(text, from, to);
    std::string expected = c.message;
    if (const auto mark = expected.find("{line}"); mark != std::string::npos)
        expected.replace(mark, 6, std::to_string(line_of(text, c.other_line)));
    if (!c.at.empty()) expected = at(text, c.at) + expected;
    const std::string error = load_error(text, c.overrides);
    switch (c.match) {
        case Match::is:
            EXPECT_EQ(error, expected) << "scene:\n" << text;
            break;
        case Match::starts_with:
            EXPECT_THAT(error, StartsWith(expected)) << "scene:\n" << text;
            break;
        case Match::contains:
            EXPECT_THAT(error, HasSubstr(expected)) << "scene:\n" << text;
            break;
    }
}

std::string case_name(const ::testing::TestParamInfo<SceneErrorCase>& info) {
    return info.param.name;
}

// gas.boundaries and the gas model keys.
INSTANTIATE_TEST_SUITE_P(
    SceneLoader, SceneTextError,
    ::testing::Values(
        SceneErrorCase{
            .name = "GasBoundaryErrorsNameTheFaceAndLine_SpeedOnAWall",
            .scene = kFull,
            .edits = {{"  dt: 5.0e-5\n", "  dt: 5.0e-5\n  boundaries:\n    y_max: {speed: 1}\n"}},
            .at = "y_max:",
            .match = Match::starts_with,
            .message = "gas.boundaries.y_max.speed: applies only to an inlet; this "
                       "face is wall"},
        SceneErrorCase{.name = "GasBoundaryErrorsNameTheFaceAndLine_HalfPeriodic",
                       .scene = kFull,
                       .edits = {{"  dt: 5.0e-5\n",
                                  "  dt: 5.0e-5\n  boundaries:\n    z_max: {type: periodic}\n"}},
                       .match = Match::contains,
                       .message = "gas.boundaries.z_min.type: must be periodic too"},
        SceneErrorCase{.name = "GasBoundaryErrorsNameTheFaceAndLine_VoidFractionFloor",
                       .scene = kFull,
                       .overrides = {"gas.void_fraction.floor=1"},
                       .match = Match::contains,
                       .message = "gas.void_fraction.floor: 1 is out of range"},
        SceneErrorCase{.name = "GasBoundaryErrorsNameTheFaceAndLine_UnknownDrag",
                       .scene = kFull,
                       .overrides = {"gas.drag=stokes"},
                       .match = Match::contains,
                       .message = "gas.drag"}),
    case_name);

// Errors in the file: YAML, keys, types, ranges, choices, consistency.
INSTANTIATE_TEST_SUITE_P(
    SceneLoaderErrors, SceneTextError,
    ::testing::Values(
        SceneErrorCase{.name = "YamlSyntaxErrorNamesTheLine",
                       .scene = kVacuum,
                       .edits = {{"count: 100", "count: 100: 3"}},
                       .at = "count:",
                       .match = Match::starts_with,
                       .message = "YAML syntax error"},
        SceneErrorCase{.name = "UnknownKeySuggestsTheClosest",
                       .scene = kVacuum,
                       .edits = {{"  dt: 1.0e-5", "  dtt: 1.0e-5"}},
                       .at = "dtt:",
                       .message = "dem.dtt: unknown key (did you mean 'dem.dt'?)"},
        SceneErrorCase{.name = "UnknownKeySuggestsTheClosest_Nested",
                       .scene = kVacuum,
                       .edits = {{"    radius:", "    raduis:"}},
                       .at = "raduis:",
                       .message = "dem.particles.raduis: unknown key (did you mean "
                                  "'dem.particles.radius'?)"},
        SceneErrorCase{.name = "UnknownKeyWithoutCloseMatchListsTheSection",
                       .scene = kVacuum + "  time_step: 1\n",
                       .at = "time_step:",
                       .message = "dem.time_step: unknown key (section 'dem' holds: dt, "
                                  "steps_per_contact, gravity, threads, thread_team, load_balance, "
                                  "neighbor_skin, fluid_force, "
                                  "coarse_grain, periodic, contact, particles, liggghts)"},
        SceneErrorCase{.name = "UnknownKeyWithoutCloseMatchListsTheSection_Section",
                       .scene = kVacuum + "solver:\n  kind: x\n",
                       .at = "solver:",
                       .match = Match::starts_with,
                       .message = "solver: unknown section (the sections are: scene, dem, walls, "
                                  "bodies, gas, coupling, output, nodes)"},
        SceneErrorCase{.name = "DuplicateKeyNamesBothLines",
                       .scene = kVacuum,
                       .edits = {{"  dt: 1.0e-5\n", "  dt: 1.0e-5\n  dt: 2.0e-5\n"}},
                       .at = "dt: 2.0e-5",
                       .message = "dem.dt: duplicate key (first at line {line})",
                       .other_line = "dt: 1.0e-5"},
        SceneErrorCase{.name = "WrongTypeShowsWhatWasWritten_Number",
                       .scene = kVacuum,
                       .edits = {{"dt: 1.0e-5", "dt: abc"}},
                       .at = "dt: abc",
                       .message = "dem.dt: expected a number or 'auto', got 'abc'"},
        SceneErrorCase{.name = "WrongTypeShowsWhatWasWritten_Integer",
                       .scene = kVacuum,
                       .edits = {{"count: 100", "count: 1.5"}},
                       .at = "count:",
                       .message = "dem.particles.count: expected an integer, got '1.5'"},
        SceneErrorCase{.name = "WrongTypeShowsWhatWasWritten_VectorLength",
                       .scene = kVacuum,
                       .edits = {{"min: [0, 0, 0]", "min: [0, 0]"}},
                       .at = "min:",
                       .message = "dem.particles.region.min: expected a list of 3 numbers [x, y, "
                                  "z], got a list of 2 items"},
        SceneErrorCase{.name = "WrongTypeShowsWhatWasWritten_VectorComponent",
                       .scene = kVacuum,
                       .edits = {{"min: [0, 0, 0]", "min: [0, q, 0]"}},
                       .at = "min:",
                       .match = Match::starts_with,
                       .message = "dem.particles.region.min: expected a list of 3 numbers [x, y, "
                                  "z], got 'q' as y"},
        SceneErrorCase{.name = "WrongTypeShowsWhatWasWritten_Section",
                       .scene = kVacuum,
                       .edits = {{"dem:\n", "dem: 5\nxdem:\n"}},
                       .at = "dem: 5",
                       .message = "dem: expected a section (a mapping of keys), got '5'"},
        SceneErrorCase{.name = "MissingRequiredKeyNamesItsSection",
                       .scene = kVacuum,
                       .edits = {{"    radius: 1.0e-3\n", ""}},
                       .at = "  particles:",
                       .message = "dem.particles.radius: required key is missing (in section "
                                  "'dem.particles')"},
        SceneErrorCase{.name = "MissingSectionNamesTheFile",
                       .scene = kVacuum,
                       .edits = {{"scene:\n  duration: 0.01\n", ""}},
                       .message = "test.yaml: scene.duration: required key is missing"},
        SceneErrorCase{.name = "MissingSectionNamesTheFile_EmptyText",
                       .scene = "",
                       .message = "test.yaml: scene.duration: required key is missing"},
        SceneErrorCase{.name = "OutOfRangeShowsTheRangeAndUnit_DemDt",
                       .scene = kVacuum,
                       .edits = {{"dt: 1.0e-5", "dt: -1"}},
                       .at = "dt: -1",
                       .message = "dem.dt: -1 is out of range (0, 0.01] (s)"},
        SceneErrorCase{.name = "OutOfRangeShowsTheRangeAndUnit_Count",
                       .scene = kVacuum,
                       .edits = {{"count: 100", "count: 0"}},
                       .at = "count: 0",
                       .message = "dem.particles.count: 0 is out of range [1, 100000000]"},
        SceneErrorCase{.name = "OutOfRangeShowsTheRangeAndUnit_Duration",
                       .scene = kVacuum,
                       .edits = {{"duration: 0.01", "duration: 0"}},
                       .at = "duration: 0",
                       .message = "scene.duration: 0 is out of range (0, inf) (s)"},
        SceneErrorCase{.name = "OutOfRangeShowsTheRangeAndUnit_GridCells",
                       .scene = kFull,
                       .edits = {{"cells: [8, 16, 32]", "cells: [8, 0, 32]"}},
                       .at = "cells:",
                       .message = "gas.grid.cells: component y = 0 is out of range [1, 4096]"},
        SceneErrorCase{.name = "OutOfRangeShowsTheRangeAndUnit_Viscosity",
                       .scene = kFull,
                       .edits = {{"viscosity: 2.0e-5", "viscosity: 11"}},
                       .at = "viscosity:",
                       .message = "gas.viscosity: 11 is out of range (0, 10] (Pa s)"},
        SceneErrorCase{.name = "WrongChoiceSuggestsTheClosest",
                       .scene = kFull,
                       .edits = {{"order: parallel", "order: paralel"}},
                       .at = "order:",
                       .message = "coupling.order: expected one of 'serial', 'parallel', got "
                                  "'paralel' (did you mean 'parallel'?)"},
        SceneErrorCase{.name = "RegionMinMustBeBelowMax",
                       .scene = kVacuum,
                       .edits = {{"max: [0.01, 0.01, 0.01]", "max: [0.01, 0.01, 0]"}},
                       .at = "max:",
                       .message = "dem.particles.region: min [0, 0, 0] must be below max [0.01, "
                                  "0.01, 0] in every component, but z: 0 >= 0 (m)"},
        SceneErrorCase{.name = "GasGridMinMustBeBelowMax",
                       .scene = kFull,
                       .edits = {{"max: [0.02, 0.04, 0.06]", "max: [-0.03, 0.04, 0.06]"}},
                       .at = "max: [-0.03",
                       .message = "gas.grid: min [-0.02, -0.04, -0.06] must be below max [-0.03, "
                                  "0.04, 0.06] in every component, but x: -0.02 >= -0.03 (m)"},
        SceneErrorCase{.name = "HeartbeatTimeoutMustExceedInterval",
                       .scene = kFull,
                       .edits = {{"heartbeat_timeout: 5", "heartbeat_timeout: 0.5"}},
                       .at = "heartbeat_timeout:",
                       .message = "nodes.heartbeat_timeout: 0.5 s must exceed "
                                  "nodes.heartbeat_interval = 0.5 s"},
        SceneErrorCase{.name = "ExternalLaunchNeedsAnEndpoint",
                       .scene = kFull,
                       .edits = {{"  endpoint: tcp://127.0.0.1:5555\n", ""}},
                       .at = "launch: external",
                       .match = Match::starts_with,
                       .message = "nodes.endpoint: required when nodes.launch is 'external'"}),
    case_name);

// --set: each error names the override it comes from.
INSTANTIATE_TEST_SUITE_P(
    SceneLoaderOverrides, SceneTextError,
    ::testing::Values(
        // A key of the absent gas section creates it; its other required keys are then missing.
        SceneErrorCase{.name = "CreateTheGasSection_OtherKeysMissing",
                       .scene = kVacuum,
                       .overrides = {"gas.dt=1e-4"},
                       .message = "--set gas.dt=1e-4: gas.grid.cells: required key is missing (in "
                                  "section 'gas')"},
        SceneErrorCase{.name = "BadValuesNameTheOverride_NotANumber",
                       .scene = kVacuum,
                       .overrides = {"dem.dt=abc"},
                       .message = "--set dem.dt=abc: dem.dt: expected a number or 'auto', got "
                                  "'abc'"},
        SceneErrorCase{.name = "BadValuesNameTheOverride_OutOfRange",
                       .scene = kVacuum,
                       .overrides = {"dem.dt=1"},
                       .message = "--set dem.dt=1: dem.dt: 1 is out of range (0, 0.01] (s)"},
        SceneErrorCase{.name = "BadValuesNameTheOverride_Empty",
                       .scene = kVacuum,
                       .overrides = {"dem.dt="},
                       .message = "--set dem.dt=: dem.dt: expected a number or 'auto', got "
                                  "nothing"},
        SceneErrorCase{.name = "BadValuesNameTheOverride_NotYaml",
                       .scene = kVacuum,
                       .overrides = {"dem.gravity=[1, 2"},
                       .match = Match::starts_with,
                       .message = "--set dem.gravity=[1, 2: dem.gravity: the value is not valid "
                                  "YAML"},
        SceneErrorCase{.name = "BadValuesNameTheOverride_SectionSetToAValue",
                       .scene = kVacuum,
                       .overrides = {"dem.particles=5"},
                       .message = "--set dem.particles=5: dem.particles: expected a section (a "
                                  "mapping of keys), got '5'"},
        SceneErrorCase{.name = "MalformedOrUnknownOverridesAreNamed_NoEquals",
                       .scene = kVacuum,
                       .overrides = {"dem.dt"},
                       .message = "--set dem.dt: expected path.to.key=value"},
        SceneErrorCase{.name = "MalformedOrUnknownOverridesAreNamed_NoKey",
                       .scene = kVacuum,
                       .overrides = {"=1"},
                       .message = "--set =1: the key before '=' is empty"},
        SceneErrorCase{.name = "MalformedOrUnknownOverridesAreNamed_UnknownKey",
                       .scene = kVacuum,
                       .overrides = {"dem.dtt=1e-5"},
                       .message = "--set dem.dtt=1e-5: dem.dtt: unknown key (did you mean "
                                  "'dem.dt'?)"},
        SceneErrorCase{.name = "MalformedOrUnknownOverridesAreNamed_UnknownKeyInAMapping",
                       .scene = kVacuum,
                       .overrides = {"dem={dtt: 1e-5}"},
                       .message = "--set dem={dtt: 1e-5}: dem.dtt: unknown key (did you mean "
                                  "'dem.dt'?)"},
        // The file is consistent; the override of coupling.interval breaks it.
        SceneErrorCase{.name = "ScheduleErrorsPointAtTheOverride",
                       .scene = kVacuum,
                       .overrides = {"coupling.interval=3"},
                       .match = Match::starts_with,
                       .message = "--set coupling.interval=3: scene.duration: "}),
    case_name);

// The schedule: whole ticks, whole coupling intervals, whole gas steps.
INSTANTIATE_TEST_SUITE_P(
    SceneLoaderSchedule, SceneTextError,
    ::testing::Values(
        SceneErrorCase{.name = "DurationMustBeWholeTicks",
                       .scene = kVacuum,
                       .edits = {{"duration: 0.01", "duration: 0.010005"}},
                       .at = "duration:",
                       .match = Match::starts_with,
                       .message = "scene.duration: 0.010005 s is not a whole number of dem.dt = "
                                  "1e-5 s steps (ratio 1000.5) (to a relative 1e-9); e.g. "
                                  "scene.duration = "},
        SceneErrorCase{.name = "EndTickMustBeAMultipleOfTheCouplingInterval",
                       .scene = kVacuum + "coupling:\n  interval: 3\n",
                       .at = "duration:",
                       .message = "scene.duration: 0.01 s is 1000 ticks of dem.dt = 1e-5 s, not a "
                                  "multiple of coupling.interval = 3 ticks; e.g. scene.duration = "
                                  "0.00999 s or 0.01002 s"},
        SceneErrorCase{.name = "GasDtMustDivideTheCouplingInterval",
                       .scene = kFull,
                       .edits = {{"dt: 5.0e-5", "dt: 3.0e-5"}},
                       .at = "dt: 3.0e-5",
                       .message = "gas.dt: coupling.interval x dem.dt = 10 x 2e-5 s = 0.0002 s is "
                                  "not a whole multiple of gas.dt = 3e-5 s (ratio 6.66666666667) "
                                  "(to a relative 1e-9); e.g. gas.dt = 2.85714285714e-5 s (7 "
                                  "steps per interval)"},
        SceneErrorCase{.name = "GasDtMustNotExceedTheCouplingInterval",
                       .scene = kFull,
                       .edits = {{"dt: 5.0e-5", "dt: 4.0e-4"}},
                       .at = "dt: 4.0e-4",
                       .message = "gas.dt: 0.0004 s is longer than one coupling interval: "
                                  "coupling.interval x dem.dt = 10 x 2e-5 s = 0.0002 s"},
        SceneErrorCase{.name = "OutputIntervalsMustBeMultiplesOfTheCouplingInterval_Particles",
                       .scene = kFull,
                       .edits = {{"particle_interval: 100", "particle_interval: 15"}},
                       .at = "particle_interval:",
                       .message = "output.particle_interval: 15 ticks is not a multiple of "
                                  "coupling.interval = 10 ticks (0 turns this output off)"},
        SceneErrorCase{.name = "OutputIntervalsMustBeMultiplesOfTheCouplingInterval_Fields",
                       .scene = kFull,
                       .edits = {{"field_interval: 200", "field_interval: 205"}},
                       .at = "field_interval:",
                       .match = Match::starts_with,
                       .message = "output.field_interval: 205 ticks"}),
    case_name);

// dem.dt against the contact duration (t_c as worked out above kVacuum and SceneLoaderDt).
INSTANTIATE_TEST_SUITE_P(
    SceneLoaderDt, SceneTextError,
    ::testing::Values(
        // t_c/20 = 7.36157e-4 s / 20 = 3.68079e-5 s, written rounded down: 3.68e-5 s;
        // m = 1.0472e-5 kg, t_c = 0.000736 s to 3 digits.
        SceneErrorCase{.name = "TooLargeIsRefusedNamingTheLimit",
                       .scene = kVacuum,
                       .edits = {{"dt: 1.0e-5", "dt: 1.0e-4"}},
                       .at = "dt: 1.0e-4",
                       .message = "dem.dt: 0.0001 s exceeds t_c/20 = 3.68e-5 s, the limit for two "
                                  "of the lightest particles in contact (r = 0.001 m, m = 1.05e-5 "
                                  "kg each, m_eff = m/2; t_c = 0.000736 s with "
                                  "dem.contact.particle_particle); use at most 3.68e-5 s or "
                                  "'auto' (t_c/50)"},
        // A stiffer wall (k = 400 N/m, 4 x 100): t_c = 1.04108e-3 s / 2 = 5.20542e-4 s, shorter
        // than the particles' 7.36157e-4 s; t_c/20 = 2.60271e-5 s -> 2.6e-5 s. The override of
        // the stiffness is what broke the file's dt, so the message points at it.
        SceneErrorCase{.name = "TooLargeIsRefusedNamingTheLimit_AgainstAStifferWall",
                       .scene = kVacuum,
                       .edits = {{"dt: 1.0e-5", "dt: 5.0e-5"}},
                       .overrides = {"dem.contact.particle_wall.stiffness=400"},
                       .message = "--set dem.contact.particle_wall.stiffness=400: dem.dt: 5e-5 s "
                                  "exceeds t_c/20 = 2.6e-5 s, the limit for the lightest particle "
                                  "against a wall (r = 0.001 m, m = 1.05e-5 kg, m_eff = m; t_c = "
                                  "0.000521 s with dem.contact.particle_wall); use at most 2.6e-5 "
                                  "s or 'auto' (t_c/50)"},
        // k = 4 N/m for both: dt = 5e-5 s (SceneLoaderDt.AutoIsTcOver50RoundedDownTo125); 0.01 s
        // = 200 ticks, not a multiple of 3.
        SceneErrorCase{.name = "ScheduleErrorsWithAutoNameDemDt",
                       .scene = kVacuum + "coupling:\n  interval: 3\n",
                       .edits = {{"dt: 1.0e-5", "dt: auto"}},
                       .overrides = {"dem.contact.particle_particle.stiffness=4",
                                     "dem.contact.particle_wall.stiffness=4"},
                       .match = Match::contains,
                       .message = "scene.duration: 0.01 s is 200 ticks of dem.dt = 5e-5 s (auto: "
                                  "t_c/50 rounded down), not a multiple of coupling.interval = 3 "
                                  "ticks"},
        SceneErrorCase{.name = "ScheduleErrorsWithAutoNameDemDt_NotANumber",
                       .scene = kVacuum,
                       .overrides = {"dem.dt=abc"},
                       .match = Match::contains,
                       .message = "dem.dt"}),
    case_name);

// The other dem keys: contact, threads, skin, fluid force, radii, settling.
INSTANTIATE_TEST_SUITE_P(
    SceneLoaderDem, SceneTextError,
    ::testing::Values(
        SceneErrorCase{.name = "ContactKeysAreRequiredAndChecked_MissingFriction",
                       .scene = kVacuum,
                       .edits = {{"{stiffness: 100, restitution: 0.5, friction: 0.5}\n    "
                                  "particle_wall",
                                  "{stiffness: 100, restitution: 0.5}\n    particle_wall"}},
                       .at = "particle_particle:",
                       .message = "dem.contact.particle_particle.friction: required key is "
                                  "missing (in section 'dem.contact.particle_particle')"},
        SceneErrorCase{.name = "ContactKeysAreRequiredAndChecked_MissingContact",
                       .scene = kVacuum,
                       .edits = {{"  contact:\n    particle_particle: {stiffness: 100, "
                                  "restitution: 0.5, friction: 0.5}\n    particle_wall: "
                                  "{stiffness: 100, restitution: 0.5, friction: 0.5}\n",
                                  ""}},
                       .at = "dem:",
                       .message = "dem.contact.particle_particle.stiffness: required key is "
                                  "missing (in section 'dem')"},
        SceneErrorCase{.name = "ContactKeysAreRequiredAndChecked_Restitution",
                       .scene = kVacuum,
                       .overrides = {"dem.contact.particle_wall.restitution=0"},
                       .message = "--set dem.contact.particle_wall.restitution=0: "
                                  "dem.contact.particle_wall.restitution: 0 is out of range (0, "
                                  "1]: e = 0 (a perfectly plastic impact) has no linear "
                                  "spring-dashpot: the damping ratio of eq. (5), -ln e / sqrt(pi^2 "
                                  "+ ln^2 e), needs ln e, which diverges at 0; for a nearly "
                                  "plastic impact write a small e such as 0.01"},
        SceneErrorCase{.name = "ContactKeysAreRequiredAndChecked_Stiffness",
                       .scene = kVacuum,
                       .overrides = {"dem.contact.particle_particle.stiffness=0"},
                       .message = "--set dem.contact.particle_particle.stiffness=0: "
                                  "dem.contact.particle_particle.stiffness: 0 is out of range (0, "
                                  "inf) (N/m)"},
        SceneErrorCase{.name = "ContactKeysAreRequiredAndChecked_Friction",
                       .scene = kVacuum,
                       .overrides = {"dem.contact.particle_particle.friction=-0.1"},
                       .message = "--set dem.contact.particle_particle.friction=-0.1: "
                                  "dem.contact.particle_particle.friction: -0.1 is out of range "
                                  "[0, inf)"},
        SceneErrorCase{.name = "ContactKeysAreRequiredAndChecked_TangentialStiffness",
                       .scene = kVacuum,
                       .overrides = {"dem.contact.particle_wall.tangential_stiffness=-1"},
                       .message = "--set dem.contact.particle_wall.tangential_stiffness=-1: "
                                  "dem.contact.particle_wall.tangential_stiffness: -1 is out of "
                                  "range [0, inf) (N/m)"},
        SceneErrorCase{.name = "ThreadsSkinAndFluidForceAreChecked_NegativeThreads",
                       .scene = kVacuum,
                       .overrides = {"dem.threads=-1"},
                       .message = "--set dem.threads=-1: dem.threads: -1 is out of range [0, "
                                  "1024]"},
        SceneErrorCase{.name = "ThreadsSkinAndFluidForceAreChecked_FractionalThreads",
                       .scene = kVacuum,
                       .overrides = {"dem.threads=1.5"},
                       .message = "--set dem.threads=1.5: dem.threads: expected an integer, got "
                                  "'1.5'"},
        SceneErrorCase{.name = "ThreadsSkinAndFluidForceAreChecked_NegativeSkin",
                       .scene = kVacuum,
                       .overrides = {"dem.neighbor_skin=-1e-5"},
                       .message = "--set dem.neighbor_skin=-1e-5: dem.neighbor_skin: -1e-5 is out "
                                  "of range [0, inf) (m)"},
        SceneErrorCase{.name = "ThreadsSkinAndFluidForceAreChecked_FluidForce",
                       .scene = kVacuum,
                       .overrides = {"dem.fluid_force=fix"},
                       .message = "--set dem.fluid_force=fix: dem.fluid_force: expected one of "
                                  "'per_substep', 'fixed', got 'fix' (did you mean 'fixed'?)"},
        SceneErrorCase{.name = "ThreadsSkinAndFluidForceAreChecked_LoadBalance",
                       .scene = kVacuum,
                       .overrides = {"dem.load_balance=speeds"},
                       .message = "--set dem.load_balance=speeds: dem.load_balance: expected one "
                                  "of 'speed', 'work', got 'speeds' (did you mean 'speed'?)"},
        SceneErrorCase{
            .name = "RadiusMaxMustExceedRadius",
            .scene = kVacuum,
            .edits = {{"    radius: 1.0e-3\n", "    radius: 1.0e-3\n    radius_max: 1.0e-3\n"}},
            .at = "radius_max:",
            .message = "dem.particles.radius_max: 0.001 m must exceed "
                       "dem.particles.radius = 0.001 m (radii uniform between the two), "
                       "or be 0 (every particle of that radius)"},
        SceneErrorCase{.name = "SettleTimeIsNotNegative",
                       .scene = kVacuum,
                       .overrides = {"dem.particles.settle_time=-1"},
                       .message = "--set dem.particles.settle_time=-1: dem.particles.settle_time: "
                                  "-1 is out of range [0, inf) (s)"}),
    case_name);

// walls: shape keys, item errors, names, motion knots, overrides of items.
INSTANTIATE_TEST_SUITE_P(
    SceneLoaderWalls, SceneTextError,
    ::testing::Values(
        SceneErrorCase{
            .name = "ShapeSpecificKeysAreRequired_Sphere",
            .scene = with_walls("  - {name: p, shape: plane, point: [0, 0, 0], normal: [0, 0, 1]}\n"
                                "  - name: s\n"
                                "    shape: sphere\n"
                                "    centre: [0, 0, 0]\n"),
            .at = "- name: s",
            .message = "walls[1].radius: required key is missing (shape 'sphere' "
                       "needs centre, radius)"},
        SceneErrorCase{.name = "ShapeSpecificKeysAreRequired_Cylinder",
                       .scene = with_walls("  - {name: c, shape: cylinder, centre: [0, 0, 0], "
                                           "radius: 1, half_length: 1}\n"),
                       .at = "- {name: c",
                       .message = "walls[0].axis: required key is missing (shape 'cylinder' needs "
                                  "centre, axis, radius, half_length)"},
        SceneErrorCase{.name = "ShapeSpecificKeysAreRefusedElsewhere",
                       .scene = with_walls("  - name: p\n"
                                           "    shape: plane\n"
                                           "    point: [0, 0, 0]\n"
                                           "    normal: [0, 0, 1]\n"
                                           "    radius: 0.1\n"),
                       .at = "radius: 0.1",
                       .message = "walls[0].radius: not used by shape 'plane' (it takes point, "
                                  "normal)"},
        SceneErrorCase{.name = "ShapeSpecificKeysAreRequired_Box",
                       .scene = with_walls("  - {name: b, shape: box, centre: [0, 0, 0]}\n"),
                       .at = "- {name: b",
                       .message = "walls[0].half_extents: required key is missing (shape 'box' "
                                  "needs centre, half_extents)"},
        SceneErrorCase{
            .name = "ItemErrorsNameTheItemAndItsLine_UnknownKey",
            .scene = with_walls("  - {name: s, shape: sphere, centre: [0, 0, 0], radius: 1}\n"
                                "  - {name: t, shape: sphere, centre: [0, 0, 0], raduis: 1}\n"),
            .at = "name: t",
            .message = "walls[1].raduis: unknown key (did you mean 'walls[1].radius'?)"},
        SceneErrorCase{.name = "ItemErrorsNameTheItemAndItsLine_UnknownKeyWithoutCloseMatch",
                       .scene = with_walls("  - {name: s, shape: sphere, colour: red}\n"),
                       .at = "name: s",
                       .message = "walls[0].colour: unknown key (item 'walls[0]' holds: name, "
                                  "shape, op, point, normal, centre, half_extents, axis, radius, "
                                  "half_length, inverted, gas, body, motion, parts)"},
        SceneErrorCase{.name = "ItemErrorsNameTheItemAndItsLine_NoShape",
                       .scene = with_walls("  - name: s\n    radius: 1\n"),
                       .at = "- name: s",
                       .message = "walls[0].shape: required key is missing (in item 'walls[0]')"},
        SceneErrorCase{
            .name = "ItemErrorsNameTheItemAndItsLine_BadShape",
            .scene = with_walls("  - {name: c, shape: cylindre, centre: [0, 0, 0], radius: 1}\n"),
            .at = "- {name: c",
            .message = "walls[0].shape: expected one of 'plane', 'box', 'cylinder', "
                       "'sphere', 'csg', got 'cylindre' (did you mean 'cylinder'?)"},
        SceneErrorCase{
            .name = "ItemErrorsNameTheItemAndItsLine_OutOfRange",
            .scene = with_walls("  - {name: s, shape: sphere, centre: [0, 0, 0], radius: 1}\n"
                                "  - name: t\n"
                                "    shape: sphere\n"
                                "    centre: [0, 0, 0]\n"
                                "    radius: -2\n"),
            .at = "radius: -2",
            .message = "walls[1].radius: -2 is out of range (0, inf) (m)"},
        SceneErrorCase{.name = "ItemErrorsNameTheItemAndItsLine_ZeroNormal",
                       .scene = with_walls(
                           "  - {name: p, shape: plane, point: [0, 0, 0], normal: [0, 0, 0]}\n"),
                       .at = "- {name: p",
                       .message = "walls[0].normal: [0, 0, 0] is zero; it gives a direction"},
        SceneErrorCase{.name = "ItemErrorsNameTheItemAndItsLine_NotAMapping",
                       .scene = with_walls("  - plane\n"),
                       .at = "- plane",
                       .message = "walls[0]: expected a mapping of keys (an item {key: value, "
                                  "...}), got 'plane'"},
        SceneErrorCase{.name = "ItemErrorsNameTheItemAndItsLine_NotAList",
                       .scene = kVacuum + "walls:\n  name: floor\n",
                       .at = "walls:",
                       .message = "walls: expected a list (items written '- {...}' or [{...}, "
                                  "...]), got a mapping"},
        SceneErrorCase{.name = "ItemErrorsNameTheItemAndItsLine_IndexedKeyInAFile",
                       .scene = kVacuum + "walls[0]:\n  name: floor\n",
                       .at = "walls[0]:",
                       .message = "walls[0]: indexed keys are for --set; in a file, write the "
                                  "items as a YAML list"},
        SceneErrorCase{.name = "NamesAreUnique",
                       .scene = with_walls(
                           "  - {name: floor, shape: plane, point: [0, 0, 0], normal: [0, 0, 1]}\n"
                           "  - {name: lid, shape: plane, point: [0, 0, 1], normal: [0, 0, -1]}\n"
                           "  - {name: floor, shape: sphere, centre: [0, 0, 0], radius: 1}\n"),
                       .at = "name: floor, shape: sphere",
                       .message = "walls[2].name: 'floor' is already the name of walls[0] (line "
                                  "{line}); names must be unique",
                       .other_line = "name: floor"},
        SceneErrorCase{
            .name = "NamesAreNotEmpty",
            .scene = with_walls("  - {name: '', shape: sphere, centre: [0, 0, 0], radius: 1}\n"),
            .at = "name: ''",
            .message = "walls[0].name: must not be empty"},
        SceneErrorCase{.name = "MotionKnotTimesIncreaseStrictly",
                       .scene = lid_with_repeated_knot_time(),
                       .at = "{time: 0.5, velocity: [0, 0, 0]}",
                       .message = "walls[0].motion[2].time: 0.5 s is not after "
                                  "walls[0].motion[1].time = 0.5 s; knot times must increase "
                                  "strictly"},
        SceneErrorCase{.name = "MotionKnotTimesIncreaseStrictly_MissingVelocity",
                       .scene = lid_with_repeated_knot_time(),
                       .edits = {{"{time: 0.5, velocity: [0, 0, 0]}", "{time: 0.7}"}},
                       .at = "{time: 0.7}",
                       .message = "walls[0].motion[2].velocity: required key is missing (in item "
                                  "'walls[0].motion[2]')"},
        SceneErrorCase{.name = "MotionKnotTimesIncreaseStrictly_NegativeTime",
                       .scene = lid_with_repeated_knot_time(),
                       .edits = {{"{time: 0, velocity", "{time: -1, velocity"}},
                       .at = "time: -1",
                       .message = "walls[0].motion[0].time: -1 is out of range [0, inf) (s)"},
        SceneErrorCase{.name = "OverridesReachItems_NoSuchItem",
                       .scene = two_spheres(),
                       .overrides = {"walls[2].radius=1"},
                       .message = "--set walls[2].radius=1: walls[2]: no such item: walls has 2 "
                                  "items (add items in the file, or set the whole list: --set "
                                  "'walls=[{...}, ...]')"},
        SceneErrorCase{.name = "OverridesReachItems_NoWalls",
                       .scene = kVacuum,
                       .overrides = {"walls[0].radius=1"},
                       .message = "--set walls[0].radius=1: walls[0]: no such item: walls has 0 "
                                  "items (add items in the file, or set the whole list: --set "
                                  "'walls=[{...}, ...]')"},
        SceneErrorCase{.name = "OverridesReachItems_UnknownKey",
                       .scene = two_spheres(),
                       .overrides = {"walls[0].raduis=1"},
                       .message = "--set walls[0].raduis=1: walls[0].raduis: unknown key (did you "
                                  "mean 'walls[0].radius'?)"},
        SceneErrorCase{.name = "OverridesReachItems_NotANumber",
                       .scene = two_spheres(),
                       .overrides = {"walls[1].radius=x"},
                       .message = "--set walls[1].radius=x: walls[1].radius: expected a number, "
                                  "got 'x'"},
        SceneErrorCase{.name = "OverridesReachItems_NoIndex",
                       .scene = two_spheres(),
                       .overrides = {"walls[].radius=1"},
                       .message = "--set walls[].radius=1: walls[].radius: unknown key (an item "
                                  "of a list is named by its index from 0: walls[0].radius)"}),
    case_name);

// output.probes: kind keys, boxes, ids, names, the probe interval.
INSTANTIATE_TEST_SUITE_P(
    SceneLoaderProbes, SceneTextError,
    ::testing::Values(
        SceneErrorCase{
            .name = "ErrorsNameTheProbe_BoxWithoutMax",
            .scene = with_probes("    - {name: a, kind: count_in_box, min: [0, 0, 0]}\n"),
            .at = "- {name: a",
            .message = "output.probes[0].max: required key is missing (kind "
                       "'count_in_box' needs min, max)"},
        SceneErrorCase{.name = "ErrorsNameTheProbe_IdForABox",
                       .scene = with_probes("    - {name: a, kind: mean_velocity_in_box, min: [0, "
                                            "0, 0], max: [1, 1, 1], id: 3}\n"),
                       .at = "- {name: a",
                       .message = "output.probes[0].id: not used by kind 'mean_velocity_in_box' "
                                  "(it takes min, max)"},
        SceneErrorCase{.name = "ErrorsNameTheProbe_InvertedBox",
                       .scene = with_probes(
                           "    - {name: a, kind: count_in_box, min: [0, 0, 0], max: [1, 0, 1]}\n"),
                       .at = "- {name: a",
                       .message = "output.probes[0]: min [0, 0, 0] must be below max [1, 0, 1] in "
                                  "every component, but y: 0 >= 0 (m)"},
        // kVacuum has 100 particles: ids 0 to 99.
        SceneErrorCase{.name = "ErrorsNameTheProbe_NoSuchParticle",
                       .scene = with_probes("    - {name: a, kind: particle, id: 100}\n"),
                       .at = "- {name: a",
                       .message = "output.probes[0].id: 100 is not a particle: "
                                  "dem.particles.count = 100 (ids 0 to 99)"},
        SceneErrorCase{.name = "ErrorsNameTheProbe_NameTwice",
                       .scene = with_probes("    - {name: a, kind: particle, id: 1}\n"
                                            "    - {name: a, kind: particle, id: 2}\n"),
                       .at = "id: 2",
                       .message = "output.probes[1].name: 'a' is already the name of "
                                  "output.probes[0] (line {line}); names must be unique",
                       .other_line = "id: 1"},
        SceneErrorCase{.name = "ErrorsNameTheProbe_UnknownKind",
                       .scene = with_probes("    - {name: a, kind: counter}\n"),
                       .at = "- {name: a",
                       .match = Match::starts_with,
                       .message = "output.probes[0].kind: expected one of"},
        SceneErrorCase{
            .name = "ProbesNeedAProbeInterval",
            .scene = kVacuum + "output:\n  probes:\n    - {name: a, kind: particle, id: 1}\n",
            .at = "probes:",
            .message = "output.probe_interval: is 0 (no samples), but output.probes "
                       "lists 1 probe; set the ticks between samples (a multiple of "
                       "coupling.interval)"},
        SceneErrorCase{.name = "ProbesNeedAProbeIntervalThatFitsTheCouplingInterval",
                       .scene = with_probes("    - {name: a, kind: particle, id: 1}\n") +
                                "coupling:\n  interval: 4\n",
                       .at = "probe_interval:",
                       .message = "output.probe_interval: 10 ticks is not a multiple of "
                                  "coupling.interval = 4 ticks (0 turns this output off)"}),
    case_name);

// ---- Schema and reference ------------------------------------------------------------------

TEST(SceneSchema, EveryKeyIsDescribedAndInATopLevelSection) {
    for (const KeySpec& key : scene_schema().keys()) {
        SCOPED_TRACE(std::string(key.path));
        EXPECT_FALSE(key.description.empty());
        EXPECT_NE(scene_schema().find_section(top_section(key.path)), nullptr);
        EXPECT_EQ(scene_schema().find_key(key.path), &key);
        EXPECT_EQ(key.type == ValueType::choice, !key.choices.empty());
        // Every list a key is in is described.
        for (auto at = key.path.find('['); at != std::string_view::npos;
             at = key.path.find('[', at + 1)) {
            EXPECT_NE(scene_schema().find_list(key.path.substr(0, at)), nullptr);
        }
        if (!key.conditional()) continue;
        // A conditional key hangs on a choice sibling, and only on its choices.
        EXPECT_FALSE(key.default_yaml.has_value());
        const auto dot = key.path.rfind('.');
        const KeySpec* sibling = scene_schema().find_key(std::string(key.path.substr(0, dot + 1)) +
                                                         std::string(key.when_key));
        ASSERT_NE(sibling, nullptr);
        EXPECT_TRUE(sibling->required());
        for (std::string_view value : key.when_values) {
            EXPECT_NE(std::find(sibling->choices.begin(), sibling->choices.end(), value),
                      sibling->choices.end());
        }
    }
    for (const ListSpec& list : scene_schema().lists()) {
        EXPECT_FALSE(list.description.empty());
        EXPECT_TRUE(scene_schema().is_section(std::string(list.path) + "[]")) << list.path;
    }
    EXPECT_TRUE(scene_schema().is_section("dem.particles.region"));
    EXPECT_TRUE(scene_schema().is_section("walls[]"));
    EXPECT_FALSE(scene_schema().is_section("walls"));
    EXPECT_FALSE(scene_schema().is_section("dem.dt"));
    EXPECT_FALSE(scene_schema().is_section("dem.part"));
    EXPECT_EQ(top_section("walls[].motion[].time"), "walls");
    EXPECT_EQ(schema_path("walls[12].motion[0].time"), "walls[].motion[].time");
    EXPECT_EQ(schema_path("dem.dt"), "dem.dt");
    EXPECT_EQ(schema_path("walls[].name"), std::nullopt);
    EXPECT_EQ(schema_path("walls[a].name"), std::nullopt);
    EXPECT_EQ(schema_path("walls[0"), std::nullopt);
    EXPECT_EQ(schema_path("walls]"), std::nullopt);
}

TEST(SceneSchema, NumbersAndRangesAreWrittenPlainly) {
    EXPECT_EQ(format_number(1e-5), "1e-5");
    EXPECT_EQ(format_number(0.00105), "0.00105");
    EXPECT_EQ(format_number(1e8), "100000000");
    EXPECT_EQ(format_number(1e20), "1e20");
    EXPECT_EQ(format_number(0.1 + 0.2), "0.3");
    EXPECT_EQ((Range{0.0, 0.01, true, false}).to_string(), "(0, 0.01]");
    EXPECT_EQ((Range{0.0, std::nullopt, false, false}).to_string(), "[0, inf)");
    EXPECT_TRUE((Range{0.0, 0.01, true, false}).contains(0.01));
    EXPECT_FALSE((Range{0.0, 0.01, true, false}).contains(0.0));
}

TEST(SceneReference, ListsEveryKeyAndSection) {
    const std::string markdown = scene_reference_markdown();
    for (const KeySpec& key : scene_schema().keys()) {
        EXPECT_THAT(markdown, HasSubstr("| `" + std::string(key.path) + "` |"));
    }
    for (const SectionSpec& section : scene_schema().sections()) {
        EXPECT_THAT(markdown, HasSubstr("### `" + std::string(section.name) + "`"));
    }
    for (const ListSpec& list : scene_schema().lists()) {
        EXPECT_THAT(markdown, HasSubstr("| `" + std::string(list.path) +
                                        "` | list of mappings | - | `[]` |"));
    }
    EXPECT_THAT(markdown, HasSubstr("| `walls[].radius` | number | m | **required** for shape "
                                    "`cylinder` or `sphere`, refused for the others |"));
    EXPECT_THAT(markdown, HasSubstr("| `dem.dt` | number or `auto` | s | **required** |"));
    EXPECT_THAT(markdown, HasSubstr(std::string(example_scene_yaml())));
}

TEST(SceneReference, DocsSceneMdIsUpToDate) {
    const std::string path = std::string(GRANAIR_SOURCE_DIR) + "/docs/scene.md";
    std::ifstream file(path);
    ASSERT_TRUE(file.good()) << "cannot read " << path;
    std::ostringstream text;
    text << file.rdbuf();
    const std::string expected = scene_reference_markdown();
    if (text.str() != expected) {
        const auto fresh = std::filesystem::path(::testing::TempDir()) / "scene.md";
        std::ofstream(fresh) << expected;
        FAIL() << path << " differs from scene_reference_markdown(); the current text is in "
               << fresh << " (or run `coordinator --scene-reference > docs/scene.md`)";
    }
}

}  // namespace
}  // namespace granair::config
