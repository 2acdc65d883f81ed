// Unit tests of sections kept in files of their own (`dem: {file: dem.yaml}`, document.hpp,
// "Included files"): the scene loads as if the file's YAML were written in place; every message
// about a key of an included file names that file, the key's line in it and the full key; --set
// reaches those keys; and an include that cannot be (missing, a folder, the wrong kind of YAML,
// beside other keys, nested, a cycle, a file named twice, a section that may not be split, a
// scene read from text) is an InputError naming the scene file, the `file:` line and the path.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "common/config/scene_loader.hpp"
#include "common/core/check.hpp"

namespace granair::config {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// A vacuum scene's parts, with one wall (a floor plane) and a sphere, so a walls file has
// two items. t_c for k = 100 N/m, e = 0.5, r = 1 mm, 2500 kg/m^3 is 7.36e-4 s
// (scene_loader_test.cpp's kVacuum): dt = 1e-5 s passes the t_c/20 rule.
const std::string kDem = R"(dt: 1.0e-5
contact:
  particle_particle: {stiffness: 100, restitution: 0.5, friction: 0.5}
  particle_wall: {stiffness: 100, restitution: 0.5, friction: 0.5}
particles:
  count: 100
  radius: 1.0e-3
  density: 2500
  region: {min: [0, 0, 0], max: [0.01, 0.01, 0.01]}
)";
const std::string kWalls = R"(- {name: floor, shape: plane, point: [0, 0, 0], normal: [0, 0, 1]}
- name: ball
  shape: sphere
  centre: [0.005, 0.005, 0.02]
  radius: 0.002
)";
const std::string kScene = R"(scene:
  duration: 0.01
dem: {file: dem.yaml}
walls: {file: walls.yaml}
)";

// The same scene written in one file: the reference an included one must load to.
std::string single_file() {
    std::string dem;
    for (std::size_t at = 0; at < kDem.size();) {
        const std::size_t end = kDem.find('\n', at);
        dem += "  " + kDem.substr(at, end - at + 1);
        at = end + 1;
    }
    return "scene:\n  duration: 0.01\ndem:\n" + dem + "walls:\n" + kWalls;
}

// The 1-based line of the first line of `text` that contains `marker`.
int line_of(const std::string& text, const std::string& marker) {
    const std::size_t at = text.find(marker);
    EXPECT_NE(at, std::string::npos) << marker;
    return 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
}

// `text` with the first `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
}

// A folder of its own per test, holding the scene and its parts; removed at the end.
class IncludedFiles : public ::testing::Test {
  protected:
    IncludedFiles()
        : dir_(fs::path(::testing::TempDir()) /
               ("granair_included_" +
                std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()))) {
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        write("dem.yaml", kDem);
        write("walls.yaml", kWalls);
        write("scene.yaml", kScene);
    }
    ~IncludedFiles() override { fs::remove_all(dir_); }

    void write(const std::string& name, const std::string& text) const {
        fs::create_directories((dir_ / name).parent_path());
        std::ofstream(dir_ / name) << text;
    }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }

    // The InputError's message of loading scene.yaml ("" and a test failure if it loads).
    std::string error_of(const std::vector<std::string>& overrides = {}) const {
        try {
            load_scene(path("scene.yaml"), overrides);
        } catch (const core::InputError& e) {
            return e.what();
        }
        ADD_FAILURE() << "the scene loaded, but an InputError was expected";
        return "";
    }

    fs::path dir_;
};

TEST_F(IncludedFiles, TheSplitSceneLoadsAsTheSingleFileOne) {
    write("single.yaml", single_file());
    const Scene split = load_scene(path("scene.yaml"));
    const Scene single = load_scene(path("single.yaml"));
    EXPECT_EQ(split.dem.dt, single.dem.dt);
    EXPECT_EQ(split.dem.particles.count, single.dem.particles.count);
    EXPECT_EQ(split.dem.particles.radius, single.dem.particles.radius);
    EXPECT_EQ(split.dem.contact.particle_wall.stiffness,
              single.dem.contact.particle_wall.stiffness);
    ASSERT_EQ(split.dem.walls.size(), 2u);
    ASSERT_EQ(single.dem.walls.size(), 2u);
    EXPECT_EQ(split.dem.walls[1].name, "ball");
    EXPECT_EQ(split.dem.walls[1].radius, single.dem.walls[1].radius);
    EXPECT_EQ(split.end_tick, single.end_tick);
    // The scene records which sections came from which file, in the scene's order.
    using Pair = std::pair<std::string, std::string>;
    EXPECT_EQ(split.included_files,
              (std::vector<Pair>{{"dem", path("dem.yaml")}, {"walls", path("walls.yaml")}}));
    EXPECT_TRUE(single.included_files.empty());
}

TEST_F(IncludedFiles, AnErrorInAnIncludedFileNamesThatFileItsLineAndTheFullKey) {
    // A value out of range, deep in the dem file.
    const std::string bad = replaced(kDem,
                                     "{stiffness: 100, restitution: 0.5, friction: 0.5}\n  "
                                     "particle_wall",
                                     "{stiffness: -1, restitution: 0.5, friction: 0.5}\n  "
                                     "particle_wall");
    write("dem.yaml", bad);
    EXPECT_THAT(error_of(),
                StartsWith(path("dem.yaml") + ":" + std::to_string(line_of(bad, "stiffness: -1")) +
                           ": dem.contact.particle_particle.stiffness: -1"));
    // An unknown key, with the suggestion a key of the scene file gets.
    const std::string typo = replaced(kDem, "  radius: 1.0e-3", "  radius: 1.0e-3\n  densty: 1");
    write("dem.yaml", typo);
    EXPECT_THAT(error_of(),
                StartsWith(path("dem.yaml") + ":" + std::to_string(line_of(typo, "densty")) +
                           ": dem.particles.densty: unknown key (did you mean "
                           "'dem.particles.density'?)"));
    // A required key left out: its section's line in the file, as in a scene file.
    write("dem.yaml", replaced(kDem, "  density: 2500\n", ""));
    EXPECT_THAT(error_of(),
                StartsWith(path("dem.yaml") + ":" + std::to_string(line_of(kDem, "particles:")) +
                           ": dem.particles.density: required key is missing"));
    write("dem.yaml", kDem);
    // A walls item: the item's index from 0 and its key's line in walls.yaml.
    const std::string walls = replaced(kWalls, "radius: 0.002", "radius: big");
    write("walls.yaml", walls);
    EXPECT_THAT(error_of(), StartsWith(path("walls.yaml") + ":" +
                                       std::to_string(line_of(walls, "radius: big")) +
                                       ": walls[1].radius: expected a number, got 'big'"));
    // A YAML syntax error in the included file names it.
    write("walls.yaml", "- {name: floor\n");
    EXPECT_THAT(error_of(), StartsWith(path("walls.yaml") + ":"));
    EXPECT_THAT(error_of(), HasSubstr("YAML syntax error"));
}

TEST_F(IncludedFiles, OverridesReachTheKeysOfIncludedFiles) {
    const Scene scene =
        load_scene(path("scene.yaml"), {"dem.particles.count=7", "walls[1].radius=0.003"});
    EXPECT_EQ(scene.dem.particles.count, 7);
    EXPECT_EQ(scene.dem.walls.at(1).radius, 0.003);
    // An override's error names the override, as for a key of the scene file.
    EXPECT_THAT(error_of({"dem.dt=abc"}),
                StartsWith("--set dem.dt=abc: dem.dt: expected a number or 'auto'"));
    // Only items the walls file wrote can be reached by index.
    EXPECT_THAT(error_of({"walls[2].radius=1"}), HasSubstr("walls has 2 items"));
    // An override does not include a file.
    EXPECT_EQ(error_of({"dem={file: other.yaml}"}),
              "--set dem={file: other.yaml}: dem.file: only the scene file names the file of a "
              "section; --set changes its keys");
}

TEST_F(IncludedFiles, AFileThatCannotBeReadOrIsTheWrongKindIsRefusedAtTheFileLine) {
    const std::string scene = path("scene.yaml");
    const std::string line = std::to_string(line_of(kScene, "dem: {file"));
    write("scene.yaml", replaced(kScene, "dem.yaml", "missing.yaml"));
    EXPECT_EQ(error_of(), scene + ":" + line + ": dem.file: cannot read '" + path("missing.yaml") +
                              "': no such file");
    fs::create_directories(dir_ / "folder.yaml");
    write("scene.yaml", replaced(kScene, "dem.yaml", "folder.yaml"));
    EXPECT_EQ(error_of(), scene + ":" + line + ": dem.file: cannot read '" + path("folder.yaml") +
                              "': it is a folder");
    // A section's file holds a mapping, a list's file a list.
    write("scene.yaml", replaced(kScene, "dem.yaml", "walls.yaml"));
    EXPECT_THAT(error_of(), StartsWith(scene + ":" + line + ": dem.file: '" + path("walls.yaml") +
                                       "' holds a list of 2 items; as the file of dem it must "
                                       "hold the section's keys (a mapping)"));
    write("scene.yaml", kScene);
    write("walls.yaml", "name: floor\n");
    EXPECT_THAT(error_of(), StartsWith(scene + ":" + std::to_string(line_of(kScene, "walls: {")) +
                                       ": walls.file: '" + path("walls.yaml") +
                                       "' holds a mapping; as the file of walls it must hold the "
                                       "list"));
    // An empty file is an empty section: its required keys are missing, named in that file.
    write("walls.yaml", kWalls);
    write("dem.yaml", "");
    EXPECT_THAT(error_of(), StartsWith(path("dem.yaml") + ": dem."));
    EXPECT_THAT(error_of(), HasSubstr("required key is missing"));
    // The file's path is not a name.
    write("scene.yaml", replaced(kScene, "{file: dem.yaml}", "{file: [a, b]}"));
    EXPECT_EQ(error_of(), scene + ":" + line +
                              ": dem.file: expected the path of a YAML file, got a list of 2 "
                              "items");
}

TEST_F(IncludedFiles, FileBesideOtherKeysNestingCyclesAndTwiceAreRefused) {
    const std::string scene = path("scene.yaml");
    // Beside other keys: at the other key's line.
    const std::string beside =
        replaced(kScene, "dem: {file: dem.yaml}", "dem:\n  file: dem.yaml\n  threads: 2");
    write("scene.yaml", beside);
    EXPECT_THAT(error_of(), StartsWith(scene + ":" + std::to_string(line_of(beside, "threads")) +
                                       ": dem: 'file:' names the file that holds the whole "
                                       "section; it cannot stand beside other keys (here "
                                       "'threads')"));
    // Nesting: a `file:` at the top of an included file, at its line there.
    write("scene.yaml", kScene);
    write("dem.yaml", "file: other.yaml\n");
    EXPECT_THAT(error_of(),
                StartsWith(path("dem.yaml") +
                           ":1: dem.file: includes do not nest: this file (the "
                           "dem of " +
                           scene + ":" + std::to_string(line_of(kScene, "dem: {")) + ")"));
    write("dem.yaml", kDem);
    // A cycle: the scene names itself (by another spelling of its path).
    const std::string cycle = replaced(kScene, "{file: dem.yaml}", "{file: ./scene.yaml}");
    write("scene.yaml", cycle);
    EXPECT_EQ(error_of(), scene + ":" + std::to_string(line_of(cycle, "dem: {")) + ": dem.file: '" +
                              scene + "' is this scene file itself: an include cycle");
    // One file for two sections.
    const std::string twice = kScene + "gas: {file: dem.yaml}\n";
    write("scene.yaml", twice);
    EXPECT_EQ(error_of(), scene + ":" + std::to_string(line_of(twice, "gas: {")) + ": gas.file: '" +
                              path("dem.yaml") + "' is already the file of dem");
    // A section that stays in the scene file.
    const std::string output = kScene + "output: {file: output.yaml}\n";
    write("scene.yaml", output);
    EXPECT_EQ(error_of(), scene + ":" + std::to_string(line_of(output, "output: {")) +
                              ": output: only dem, walls, gas may be kept in a file of their own "
                              "({file: PATH}); write output here");
    // A section written twice, once from a file: the message points at both places.
    const std::string dup = kScene + "dem:\n  threads: 2\n";
    write("scene.yaml", dup);
    EXPECT_THAT(error_of(),
                StartsWith(scene + ":" + std::to_string(line_of(dup, "dem:\n")) +
                           ": dem: duplicate section (first at " + path("dem.yaml") + ")"));
}

TEST_F(IncludedFiles, PathsAreRelativeToTheFileTheyAreWrittenIn) {
    // The dem file in a subfolder: its own file name is relative to the scene's folder, and the
    // positions file it names relative to the dem file's.
    write("scene.yaml", replaced(kScene, "dem.yaml", "parts/dem.yaml"));
    std::string csv = "x,y,z\n";
    for (int i = 0; i < 3; ++i)
        csv += "0.001," + std::to_string(0.001 + 0.003 * i) + ",0.002\n";
    write("parts/start.csv", csv);
    write("parts/dem.yaml", replaced(replaced(kDem, "count: 100", "count: 3"),
                                     "  radius:", "  positions_file: start.csv\n  radius:"));
    const Scene scene = load_scene(path("scene.yaml"));
    ASSERT_EQ(scene.dem.particles.positions.size(), 3u);
    EXPECT_EQ(scene.dem.particles.positions[2].y(), 0.007);
    EXPECT_EQ(scene.included_files.at(0).second, path("parts/dem.yaml"));
}

TEST(IncludedFilesFromText, ASceneReadFromTextIncludesOnlyThroughAReader) {
    const std::string text = "scene: {duration: 0.01}\ndem: {file: dem.yaml}\n";
    try {
        load_scene_text(text, "text.yaml");
        ADD_FAILURE() << "loaded";
    } catch (const core::InputError& e) {
        EXPECT_STREQ(e.what(),
                     "text.yaml:2: dem.file: this scene is not read from a file, so it cannot "
                     "include one ('dem.yaml')");
    }
    // A reader serves the file's text by the path the messages name (the scene's folder: none).
    const FileReader reader = [](const std::string& path,
                                 std::string& why) -> std::optional<std::string> {
        if (path == "dem.yaml") return kDem;
        why = "not served";
        return std::nullopt;
    };
    EXPECT_EQ(load_scene_text(text, "text.yaml", {}, &reader).dem.particles.count, 100);
}

}  // namespace
}  // namespace granair::config
