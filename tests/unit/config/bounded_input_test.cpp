// Unit tests of the scene loader's bounds on input that would otherwise crash it or silently do
// nothing: a radius whose mass underflows, a settle longer than any step counter, a null
// override of a section, a probe name that is not an HDF5 group name, a positions file that is
// a device or a folder, a scene file or an included one larger than kMaxSceneFileBytes (a
// device among them). Each is an InputError naming the place and the key.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "common/config/scene_loader.hpp"
#include "common/core/check.hpp"

namespace granair::config {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// A vacuum scene whose dt is auto (the path where the radius decides the step).
const std::string kScene = R"(scene:
  duration: 0.01
dem:
  dt: auto
  contact:
    particle_particle: {stiffness: 100, restitution: 0.5, friction: 0.5}
    particle_wall: {stiffness: 100, restitution: 0.5, friction: 0.5}
  particles:
    count: 4
    radius: 1.0e-3
    density: 2500
    region: {min: [0, 0, 0], max: [0.01, 0.01, 0.01]}
)";

// The InputError's message of loading `text` with `overrides` ("" and a test failure if it
// loads). Any other exception escapes and fails the test.
std::string error_of(const std::string& text, const std::vector<std::string>& overrides) {
    try {
        load_scene_text(text, "scene.yaml", overrides);
    } catch (const core::InputError& e) {
        return e.what();
    }
    ADD_FAILURE() << "the scene loaded, but an InputError was expected";
    return "";
}

TEST(BoundedInput, ARadiusWhoseMassUnderflowsIsAnInputErrorNamingTheKey) {
    // m = 4/3 pi (1e-200)^3 rho underflows to 0: the contact duration is 0 and dt: auto's
    // rounding used to throw std::out_of_range from std::stod.
    EXPECT_THAT(error_of(kScene, {"dem.particles.radius=1e-200"}),
                StartsWith("--set dem.particles.radius=1e-200: dem.particles.radius: 1e-200 m"));
    // The same with an explicit dt (the message used to say "t_c/20 = nan").
    EXPECT_THAT(error_of(kScene, {"dem.particles.radius=1e-200", "dem.dt=1e-5"}),
                HasSubstr("dem.particles.radius: 1e-200 m"));
}

TEST(BoundedInput, ASettleTimeBeyondTheStepBoundIsRefused) {
    // 1e300 s / dt is far above the 1e15 steps the run's own ticks may have.
    EXPECT_THAT(error_of(kScene, {"dem.particles.settle_time=1e300"}),
                StartsWith("--set dem.particles.settle_time=1e300: dem.particles.settle_time: "
                           "1e300 s is"));
    EXPECT_NO_THROW(load_scene_text(kScene, "scene.yaml", {"dem.particles.settle_time=0.1"}));
}

TEST(BoundedInput, ANullOverrideOfASectionIsRefused) {
    EXPECT_THAT(error_of(kScene, {"scene=~"}), StartsWith("--set scene=~: scene: a section"));
    EXPECT_THAT(error_of(kScene, {"dem.particles=null"}),
                StartsWith("--set dem.particles=null: dem.particles: a section"));
    // A mapping still merges.
    EXPECT_EQ(load_scene_text(kScene, "scene.yaml", {"scene={name: x}"}).name, "x");
}

TEST(BoundedInput, AProbeNameThatIsNotAGroupNameIsRefused) {
    const std::string probes = kScene + R"(output:
  probe_interval: 10
  probes:
    - {name: NAME, kind: count_in_box, min: [0, 0, 0], max: [1, 1, 1]}
)";
    const auto with = [&](const std::string& name) {
        std::string t = probes;
        t.replace(t.find("NAME"), 4, name);
        return t;
    };
    // The item's line: after kScene's lines, output:, probe_interval: and probes:.
    const auto line = std::count(kScene.begin(), kScene.end(), '\n') + 4;
    for (const char* name : {"\"a/b\"", "\".\"", "\"..\"", "\"a b\""})
        EXPECT_THAT(error_of(with(name), {}),
                    StartsWith("scene.yaml:" + std::to_string(line) + ": output.probes[0].name: '"))
            << name;
    EXPECT_EQ(load_scene_text(with("die_1.mass-x"), "scene.yaml").output.probes.at(0).name,
              "die_1.mass-x");
}

TEST(BoundedInput, APositionsFileThatIsADeviceOrAFolderIsRefusedAtOnce) {
    const auto dir = std::filesystem::path(::testing::TempDir()) / "granair_bounded_input_test";
    std::filesystem::create_directories(dir / "folder.csv");
    const auto scene = dir / "scene.yaml";
    for (const std::string& file : {std::string("/dev/zero"), (dir / "folder.csv").string()}) {
        std::string text = kScene;
        text.replace(text.find("    region:"), 0, "    positions_file: " + file + "\n");
        std::ofstream(scene) << text;
        try {
            load_scene(scene.string());  // /dev/zero used to be read for ever
            ADD_FAILURE() << file << " loaded";
        } catch (const core::InputError& e) {
            EXPECT_THAT(e.what(), HasSubstr("dem.particles.positions_file: the positions file '" +
                                            file + "' is not a regular file"));
        }
    }
    std::filesystem::remove_all(dir);
}

TEST(BoundedInput, AnIncludedFileOrASceneFileAboveTheBoundIsRefused) {
    const auto dir = std::filesystem::path(::testing::TempDir()) / "granair_bounded_include_test";
    std::filesystem::create_directories(dir);
    const auto scene = dir / "scene.yaml";
    // kScene's dem section, moved to a file of its own.
    std::string dem = kScene.substr(kScene.find("dem:\n") + 5);
    for (std::size_t at = 0; at < dem.size(); at = dem.find('\n', at) + 1)
        dem.erase(at, 2);
    std::ofstream(dir / "dem.yaml") << dem;
    // A comment pads the file to exactly the bound: it is read whole (parsing 16 MiB of YAML
    // would take a minute under the sanitizers, so the reader alone); one byte more is refused.
    const auto padded = [&](std::size_t bytes) {
        std::string text = dem + "#";
        text.resize(bytes - 1, 'x');
        return text + "\n";
    };
    std::ofstream(dir / "big.yaml") << padded(kMaxSceneFileBytes);
    std::string why;
    const auto at_bound = read_scene_file((dir / "big.yaml").string(), why);
    ASSERT_TRUE(at_bound.has_value()) << why;
    EXPECT_EQ(*at_bound, padded(kMaxSceneFileBytes));
    std::ofstream(scene) << "scene: {duration: 0.01}\ndem: {file: dem.yaml}\n";
    EXPECT_EQ(load_scene(scene.string()).dem.particles.count, 4);
    std::ofstream(scene) << "scene: {duration: 0.01}\ndem: {file: big.yaml}\n";
    std::ofstream(dir / "big.yaml") << padded(kMaxSceneFileBytes + 1);
    const std::string line2 = scene.string() + ":2: dem.file: cannot read '";
    const auto error_of_scene = [&]() -> std::string {
        try {
            load_scene(scene.string());
        } catch (const core::InputError& e) {
            return e.what();
        }
        return "loaded";
    };
    EXPECT_EQ(error_of_scene(),
              line2 + (dir / "big.yaml").string() + "': it is larger than 16 MiB");
    // A device is read no further than the bound (/dev/zero used to be read for ever).
    std::ofstream(scene) << "scene: {duration: 0.01}\ndem: {file: /dev/zero}\n";
    EXPECT_EQ(error_of_scene(), line2 + "/dev/zero': it is larger than 16 MiB");
    // The scene file itself is bounded the same way.
    try {
        load_scene("/dev/zero");
        ADD_FAILURE() << "/dev/zero loaded";
    } catch (const core::InputError& e) {
        EXPECT_STREQ(e.what(), "cannot read scene file '/dev/zero': it is larger than 16 MiB");
    }
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace granair::config
