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
const std::string kVacuum = R"(scene:
  duration: 0.01
dem:
  dt: 1.0e-5
  particles:
    count: 100
    radius: 1.0e-3
    density: 2500
    region:
      min: [0, 0, 0]
      max: [0.01, 0.01, 0.01]
)";

// Every key set, none to its default.
const std::string kFull = R"(scene:
  name: full
  duration: 0.02
dem:
  dt: 2.0e-5
  gravity: [0, -9.81, 0]
  particles:
    count: 1e3
    radius: 5.0e-4
    density: 7800
    region:
      min: [-0.01, -0.02, -0.03]
      max: [0.01, 0.02, 0.03]
    seed: 42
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

    const Scene with_gas =
        load_scene_text(replace(kFull, "  density: 1.0\n  viscosity: 2.0e-5\n", ""), "test.yaml");
    ASSERT_TRUE(with_gas.gas.has_value());
    EXPECT_EQ(with_gas.gas->density, GasScene{}.density);
    EXPECT_EQ(with_gas.gas->viscosity, GasScene{}.viscosity);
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
}

TEST(SceneLoader, ExampleSceneOfTheReferenceLoads) {
    const Scene scene = load_scene_text(std::string(example_scene_yaml()), "example.yaml");
    EXPECT_EQ(scene.name, "settling_box");
    ASSERT_TRUE(scene.gas.has_value());
    EXPECT_EQ(scene.end_tick, 10000);
    EXPECT_EQ(scene.cfd_steps_per_interval, 2);
}

TEST(SceneLoader, ClosedRangeEndIsAllowed) {
    // dem.dt range (0, 0.01]: 0.01 itself is allowed (one tick of 0.01 s).
    const Scene scene = load_scene_text(replace(kVacuum, "dt: 1.0e-5", "dt: 0.01"), "test.yaml");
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

TEST(SceneLoader, MissingFileIsAnInputError) {
    try {
        load_scene("/nonexistent/granair/scene.yaml");
        ADD_FAILURE() << "expected an InputError";
    } catch (const core::InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("/nonexistent/granair/scene.yaml"));
    }
}

// ---- Errors in the file --------------------------------------------------------------------

TEST(SceneLoaderErrors, YamlSyntaxErrorNamesTheLine) {
    const std::string text = replace(kVacuum, "count: 100", "count: 100: 3");
    EXPECT_THAT(load_error(text), StartsWith(at(text, "count:") + "YAML syntax error"));
}

TEST(SceneLoaderErrors, UnknownKeySuggestsTheClosest) {
    const std::string text = replace(kVacuum, "  dt: 1.0e-5", "  dtt: 1.0e-5");
    EXPECT_EQ(load_error(text), at(text, "dtt:") + "dem.dtt: unknown key (did you mean 'dem.dt'?)");

    const std::string nested = replace(kVacuum, "    radius:", "    raduis:");
    EXPECT_EQ(load_error(nested), at(nested, "raduis:") +
                                      "dem.particles.raduis: unknown key (did you mean "
                                      "'dem.particles.radius'?)");
}

TEST(SceneLoaderErrors, UnknownKeyWithoutCloseMatchListsTheSection) {
    const std::string text = kVacuum + "  time_step: 1\n";
    EXPECT_EQ(load_error(text), at(text, "time_step:") +
                                    "dem.time_step: unknown key (section 'dem' holds: dt, "
                                    "gravity, particles)");

    const std::string section = kVacuum + "solver:\n  kind: x\n";
    EXPECT_THAT(load_error(section),
                StartsWith(at(section, "solver:") + "solver: unknown section (the sections are: "
                                                    "scene, dem, gas, coupling, output, nodes)"));
}

TEST(SceneLoaderErrors, DuplicateKeyNamesBothLines) {
    const std::string text = replace(kVacuum, "  dt: 1.0e-5\n", "  dt: 1.0e-5\n  dt: 2.0e-5\n");
    EXPECT_EQ(load_error(text), at(text, "dt: 2.0e-5") + "dem.dt: duplicate key (first at line " +
                                    std::to_string(line_of(text, "dt: 1.0e-5")) + ")");
}

TEST(SceneLoaderErrors, WrongTypeShowsWhatWasWritten) {
    const std::string number = replace(kVacuum, "dt: 1.0e-5", "dt: abc");
    EXPECT_EQ(load_error(number), at(number, "dt: abc") + "dem.dt: expected a number, got 'abc'");

    const std::string integer = replace(kVacuum, "count: 100", "count: 1.5");
    EXPECT_EQ(load_error(integer),
              at(integer, "count:") + "dem.particles.count: expected an integer, got '1.5'");

    const std::string vec = replace(kVacuum, "min: [0, 0, 0]", "min: [0, 0]");
    EXPECT_EQ(load_error(vec), at(vec, "min:") +
                                   "dem.particles.region.min: expected a list of 3 numbers [x, y, "
                                   "z], got a list of 2 items");

    const std::string component = replace(kVacuum, "min: [0, 0, 0]", "min: [0, q, 0]");
    EXPECT_THAT(load_error(component),
                StartsWith(at(component, "min:") + "dem.particles.region.min: expected a list of "
                                                   "3 numbers [x, y, z], got 'q' as y"));

    const std::string section = replace(kVacuum, "dem:\n", "dem: 5\nxdem:\n");
    EXPECT_EQ(load_error(section),
              at(section, "dem: 5") + "dem: expected a section (a mapping of keys), got '5'");
}

TEST(SceneLoaderErrors, MissingRequiredKeyNamesItsSection) {
    const std::string text = replace(kVacuum, "    radius: 1.0e-3\n", "");
    EXPECT_EQ(load_error(text), at(text, "  particles:") +
                                    "dem.particles.radius: required key is missing (in section "
                                    "'dem.particles')");
}

TEST(SceneLoaderErrors, MissingSectionNamesTheFile) {
    const std::string text = replace(kVacuum, "scene:\n  duration: 0.01\n", "");
    EXPECT_EQ(load_error(text), "test.yaml: scene.duration: required key is missing");
    EXPECT_EQ(load_error(""), "test.yaml: scene.duration: required key is missing");
}

TEST(SceneLoaderErrors, OutOfRangeShowsTheRangeAndUnit) {
    const std::string dt = replace(kVacuum, "dt: 1.0e-5", "dt: -1");
    EXPECT_EQ(load_error(dt), at(dt, "dt: -1") + "dem.dt: -1 is out of range (0, 0.01] (s)");

    const std::string count = replace(kVacuum, "count: 100", "count: 0");
    EXPECT_EQ(load_error(count),
              at(count, "count: 0") + "dem.particles.count: 0 is out of range [1, 100000000]");

    const std::string duration = replace(kVacuum, "duration: 0.01", "duration: 0");
    EXPECT_EQ(load_error(duration),
              at(duration, "duration: 0") + "scene.duration: 0 is out of range (0, inf) (s)");

    const std::string cells = replace(kFull, "cells: [8, 16, 32]", "cells: [8, 0, 32]");
    EXPECT_EQ(load_error(cells),
              at(cells, "cells:") + "gas.grid.cells: component y = 0 is out of range [1, 4096]");

    const std::string viscosity = replace(kFull, "viscosity: 2.0e-5", "viscosity: 11");
    EXPECT_EQ(load_error(viscosity),
              at(viscosity, "viscosity:") + "gas.viscosity: 11 is out of range (0, 10] (Pa s)");
}

TEST(SceneLoaderErrors, WrongChoiceSuggestsTheClosest) {
    const std::string text = replace(kFull, "order: parallel", "order: paralel");
    EXPECT_EQ(load_error(text), at(text, "order:") +
                                    "coupling.order: expected one of 'serial', 'parallel', got "
                                    "'paralel' (did you mean 'parallel'?)");
}

TEST(SceneLoaderErrors, RegionMinMustBeBelowMax) {
    const std::string text = replace(kVacuum, "max: [0.01, 0.01, 0.01]", "max: [0.01, 0.01, 0]");
    EXPECT_EQ(load_error(text), at(text, "max:") +
                                    "dem.particles.region: min [0, 0, 0] must be below max "
                                    "[0.01, 0.01, 0] in every component, but z: 0 >= 0 (m)");
}

TEST(SceneLoaderErrors, GasGridMinMustBeBelowMax) {
    const std::string text = replace(kFull, "max: [0.02, 0.04, 0.06]", "max: [-0.03, 0.04, 0.06]");
    EXPECT_EQ(load_error(text), at(text, "max: [-0.03") +
                                    "gas.grid: min [-0.02, -0.04, -0.06] must be below max "
                                    "[-0.03, 0.04, 0.06] in every component, but x: -0.02 >= "
                                    "-0.03 (m)");
}

TEST(SceneLoaderErrors, HeartbeatTimeoutMustExceedInterval) {
    const std::string text = replace(kFull, "heartbeat_timeout: 5", "heartbeat_timeout: 0.5");
    EXPECT_EQ(load_error(text), at(text, "heartbeat_timeout:") +
                                    "nodes.heartbeat_timeout: 0.5 s must exceed "
                                    "nodes.heartbeat_interval = 0.5 s");
}

TEST(SceneLoaderErrors, ExternalLaunchNeedsAnEndpoint) {
    const std::string text = replace(kFull, "  endpoint: tcp://127.0.0.1:5555\n", "");
    EXPECT_THAT(load_error(text),
                StartsWith(at(text, "launch: external") +
                           "nodes.endpoint: required when nodes.launch is 'external'"));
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
    // A key of the absent gas section creates it; its other required keys are then missing.
    EXPECT_EQ(load_error(kVacuum, {"gas.dt=1e-4"}),
              "--set gas.dt=1e-4: gas.grid.cells: required key is missing (in section 'gas')");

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

TEST(SceneLoaderOverrides, BadValuesNameTheOverride) {
    EXPECT_EQ(load_error(kVacuum, {"dem.dt=abc"}),
              "--set dem.dt=abc: dem.dt: expected a number, got 'abc'");
    EXPECT_EQ(load_error(kVacuum, {"dem.dt=1"}),
              "--set dem.dt=1: dem.dt: 1 is out of range (0, 0.01] (s)");
    EXPECT_EQ(load_error(kVacuum, {"dem.dt="}),
              "--set dem.dt=: dem.dt: expected a number, got nothing");
    EXPECT_THAT(load_error(kVacuum, {"dem.gravity=[1, 2"}),
                StartsWith("--set dem.gravity=[1, 2: dem.gravity: the value is not valid YAML"));
    EXPECT_EQ(load_error(kVacuum, {"dem.particles=5"}),
              "--set dem.particles=5: dem.particles: expected a section (a mapping of keys), "
              "got '5'");
}

TEST(SceneLoaderOverrides, MalformedOrUnknownOverridesAreNamed) {
    EXPECT_EQ(load_error(kVacuum, {"dem.dt"}), "--set dem.dt: expected path.to.key=value");
    EXPECT_EQ(load_error(kVacuum, {"=1"}), "--set =1: the key before '=' is empty");
    EXPECT_EQ(load_error(kVacuum, {"dem.dtt=1e-5"}),
              "--set dem.dtt=1e-5: dem.dtt: unknown key (did you mean 'dem.dt'?)");
    EXPECT_EQ(load_error(kVacuum, {"dem={dtt: 1e-5}"}),
              "--set dem={dtt: 1e-5}: dem.dtt: unknown key (did you mean 'dem.dt'?)");
}

TEST(SceneLoaderOverrides, ScheduleErrorsPointAtTheOverride) {
    // The file is consistent; the override of coupling.interval breaks it.
    EXPECT_THAT(load_error(kVacuum, {"coupling.interval=3"}),
                StartsWith("--set coupling.interval=3: scene.duration: "));
}

// ---- Schedule ------------------------------------------------------------------------------

TEST(SceneLoaderSchedule, DurationMustBeWholeTicks) {
    const std::string text = replace(kVacuum, "duration: 0.01", "duration: 0.010005");
    EXPECT_THAT(load_error(text),
                StartsWith(at(text, "duration:") +
                           "scene.duration: 0.010005 s is not a whole number of dem.dt = 1e-5 s "
                           "steps (ratio 1000.5) (to a relative 1e-9); e.g. scene.duration = "));
}

TEST(SceneLoaderSchedule, EndTickMustBeAMultipleOfTheCouplingInterval) {
    const std::string text = kVacuum + "coupling:\n  interval: 3\n";
    EXPECT_EQ(load_error(text), at(text, "duration:") +
                                    "scene.duration: 0.01 s is 1000 ticks of dem.dt = 1e-5 s, not "
                                    "a multiple of coupling.interval = 3 ticks; e.g. "
                                    "scene.duration = 0.00999 s or 0.01002 s");
}

TEST(SceneLoaderSchedule, GasDtMustDivideTheCouplingInterval) {
    const std::string text = replace(kFull, "dt: 5.0e-5", "dt: 3.0e-5");
    EXPECT_EQ(load_error(text), at(text, "dt: 3.0e-5") +
                                    "gas.dt: coupling.interval x dem.dt = 10 x 2e-5 s = 0.0002 s "
                                    "is not a whole multiple of gas.dt = 3e-5 s (ratio "
                                    "6.66666666667) (to a relative 1e-9); e.g. gas.dt = "
                                    "2.85714285714e-5 s (7 steps per interval)");
}

TEST(SceneLoaderSchedule, GasDtMustNotExceedTheCouplingInterval) {
    const std::string text = replace(kFull, "dt: 5.0e-5", "dt: 4.0e-4");
    EXPECT_EQ(load_error(text), at(text, "dt: 4.0e-4") +
                                    "gas.dt: 0.0004 s is longer than one coupling interval: "
                                    "coupling.interval x dem.dt = 10 x 2e-5 s = 0.0002 s");
}

TEST(SceneLoaderSchedule, OutputIntervalsMustBeMultiplesOfTheCouplingInterval) {
    const std::string text = replace(kFull, "particle_interval: 100", "particle_interval: 15");
    EXPECT_EQ(load_error(text), at(text, "particle_interval:") +
                                    "output.particle_interval: 15 ticks is not a multiple of "
                                    "coupling.interval = 10 ticks (0 turns this output off)");

    const std::string field = replace(kFull, "field_interval: 200", "field_interval: 205");
    EXPECT_THAT(load_error(field),
                StartsWith(at(field, "field_interval:") + "output.field_interval: 205 ticks"));
}

// ---- Schema and reference ------------------------------------------------------------------

TEST(SceneSchema, EveryKeyIsDescribedAndInATopLevelSection) {
    for (const KeySpec& key : scene_keys()) {
        SCOPED_TRACE(std::string(key.path));
        EXPECT_FALSE(key.description.empty());
        std::string_view top = key.path.substr(0, key.path.find('.'));
        EXPECT_NE(find_section(top), nullptr);
        EXPECT_EQ(find_key(key.path), &key);
        EXPECT_EQ(key.type == ValueType::choice, !key.choices.empty());
    }
    EXPECT_TRUE(is_section("dem.particles.region"));
    EXPECT_FALSE(is_section("dem.dt"));
    EXPECT_FALSE(is_section("dem.part"));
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
    for (const KeySpec& key : scene_keys()) {
        EXPECT_THAT(markdown, HasSubstr("| `" + std::string(key.path) + "` |"));
    }
    for (const SectionSpec& section : scene_sections()) {
        EXPECT_THAT(markdown, HasSubstr("### `" + std::string(section.name) + "`"));
    }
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
