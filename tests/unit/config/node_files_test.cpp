// The node programs (nodes.dem.program, nodes.cfd.program, nodes.dem.mpi_ranks) and a node's own
// files (dem.liggghts.input, dem.liggghts.files) as the scene loader reads them
// (common/config/node_files.hpp): the bytes of the files found again, relative to the scene
// file, and every refusal naming the file, the line, the key and the path tried.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/config/node_files.hpp"
#include "common/config/scene_loader.hpp"
#include "common/core/check.hpp"

namespace granair::config {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A vacuum scene of the required keys (1e-5 s ticks: t_c of these soft contacts is 7.4e-4 s,
// tests/unit/config/scene_loader_test.cpp derives it), then `dem` and `nodes` lines. Line 1 is
// "scene:", the dem lines start at line 13.
std::string scene_text(const std::string& dem_extra, const std::string& nodes = "") {
    return "scene:\n  duration: 0.01\ndem:\n  dt: 1.0e-5\n  contact:\n"
           "    particle_particle: {stiffness: 100, restitution: 0.5, friction: 0.5}\n"
           "    particle_wall: {stiffness: 100, restitution: 0.5, friction: 0.5}\n"
           "  particles:\n    count: 10\n    radius: 1.0e-3\n    density: 2500\n"
           "    region: {min: [0, 0, 0], max: [0.01, 0.01, 0.01]}\n" +
           dem_extra + (nodes.empty() ? "" : "nodes:\n" + nodes);
}

class NodeFiles : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("granair-node-files-" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "meshes");
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string put(const std::string& name, const std::string& bytes) {
        std::ofstream(dir_ / name, std::ios::binary) << bytes;
        return (dir_ / name).string();
    }
    // Loads `text` written to dir/scene.yaml; the error message, or "" when it loads.
    Scene load(const std::string& text) { return load_scene(put("scene.yaml", text), {}); }
    std::string error(const std::string& text) {
        try {
            load(text);
        } catch (const core::InputError& e) {
            return e.what();
        }
        return "";
    }
    std::string scene_file() const { return (dir_ / "scene.yaml").string(); }
    fs::path dir_;
};

TEST_F(NodeFiles, WithoutTheKeysTheDefaultProgramsAndNoFiles) {
    const Scene s = load(scene_text(""));
    EXPECT_EQ(s.nodes.dem.program, "dem-node");
    EXPECT_TRUE(s.nodes.dem.bare);
    EXPECT_EQ(s.nodes.dem.mpi_ranks, 1);
    EXPECT_EQ(s.nodes.cfd.program, "cfd-node");
    EXPECT_TRUE(s.dem.liggghts.empty());
    EXPECT_TRUE(s.dem.liggghts.files.empty());
}

TEST_F(NodeFiles, AProgramPathIsTheScenesAndABareNameIsKeptForTheCoordinator) {
    const Scene s = load(scene_text(
        "", "  dem: {program: bin/my-dem, mpi_ranks: 3}\n  cfd: {program: liggghts-like}\n"));
    EXPECT_EQ(s.nodes.dem.program, (dir_ / "bin/my-dem").string());
    EXPECT_FALSE(s.nodes.dem.bare);
    EXPECT_EQ(s.nodes.dem.mpi_ranks, 3);
    EXPECT_EQ(s.nodes.cfd.program, "liggghts-like");
    EXPECT_TRUE(s.nodes.cfd.bare);
    // Where each was written (line 14: the "dem:" line of nodes), for the coordinator's messages.
    EXPECT_EQ(s.nodes.dem.where, scene_file() + ":14");
}

TEST_F(NodeFiles, RanksBelowOneAndAnEmptyProgramAreRefused) {
    EXPECT_THAT(error(scene_text("", "  dem: {mpi_ranks: 0}\n")),
                HasSubstr(scene_file() + ":14: nodes.dem.mpi_ranks: 0 is out of range [1, 4096]"));
    EXPECT_THAT(error(scene_text("", "  cfd: {program: ''}\n")),
                HasSubstr(scene_file() + ":14: nodes.cfd.program: must not be empty"));
}

TEST_F(NodeFiles, TheDeckAndItsFilesAreReadBesideTheSceneUnderTheirPlainNames) {
    const std::string deck = "atom_style granular\nread_data none\n";
    std::string mesh = "solid wall\n";
    mesh += std::string("\0\x01\xff", 3);  // bytes, not text: shipped as they are
    put("in.deck", deck);
    put("meshes/wall.stl", mesh);
    const Scene s =
        load(scene_text("  liggghts:\n    input: in.deck\n    files: [meshes/wall.stl]\n"));
    ASSERT_EQ(s.dem.liggghts.files.size(), 2u);
    EXPECT_EQ(s.dem.liggghts.input, "in.deck");
    EXPECT_EQ(s.dem.liggghts.files[0].name, "in.deck");
    EXPECT_EQ(s.dem.liggghts.files[0].content, deck);
    EXPECT_EQ(s.dem.liggghts.files[1].name, "wall.stl");
    EXPECT_EQ(s.dem.liggghts.files[1].content, mesh);
}

// A dem section in a file of its own (dem: {file: parts/dem.yaml}) names its deck relative to
// that file, as every path in it is (docs/scene.md, "Sections in files of their own").
TEST_F(NodeFiles, ADeckNamedInAnIncludedSectionIsFoundBesideThatFile) {
    fs::create_directories(dir_ / "parts");
    put("parts/in.deck", "fix user all freeze\n");
    const std::string full = scene_text("  liggghts:\n    input: in.deck\n");
    // The dem section as its own file, the scene file naming it.
    const std::string dem = full.substr(full.find("dem:\n") + 5);
    std::string indented;
    std::size_t from = 0;
    while (from < dem.size()) {
        const std::size_t end = dem.find('\n', from);
        indented += dem.substr(from + 2, end - from - 2) + "\n";  // one level less
        from = end + 1;
    }
    put("parts/dem.yaml", indented);
    const Scene s = load(full.substr(0, full.find("dem:\n")) + "dem: {file: parts/dem.yaml}\n");
    ASSERT_EQ(s.dem.liggghts.files.size(), 1u);
    EXPECT_EQ(s.dem.liggghts.files[0].content, "fix user all freeze\n");
}

TEST_F(NodeFiles, AMissingFileIsNamedWithTheKeyAndThePathTried) {
    put("in.deck", "x");
    const std::string e =
        error(scene_text("  liggghts:\n    input: in.deck\n    files: [meshes/none.stl]\n"));
    EXPECT_THAT(e, HasSubstr(scene_file() + ":15: dem.liggghts.files: the file '" +
                             (dir_ / "meshes/none.stl").string() + "' does not exist"));
    EXPECT_THAT(error(scene_text("  liggghts: {input: gone.deck}\n")),
                HasSubstr(scene_file() + ":13: dem.liggghts.input: the file '" +
                          (dir_ / "gone.deck").string() + "' does not exist"));
}

TEST_F(NodeFiles, ADirectoryTwoFilesOfOneNameAndFilesWithoutADeckAreRefused) {
    put("in.deck", "x");
    put("wall.stl", "a");
    put("meshes/wall.stl", "b");
    EXPECT_THAT(error(scene_text("  liggghts: {input: meshes}\n")),
                HasSubstr("dem.liggghts.input: '" + (dir_ / "meshes").string() +
                          "' is not a regular file"));
    EXPECT_THAT(
        error(scene_text("  liggghts: {input: in.deck, files: [wall.stl, meshes/wall.stl]}\n")),
        HasSubstr("dem.liggghts.files: 'meshes/wall.stl' has the file name 'wall.stl' of "
                  "'wall.stl'"));
    EXPECT_THAT(error(scene_text("  liggghts: {files: [wall.stl]}\n")),
                HasSubstr(":13: dem.liggghts.files: needs dem.liggghts.input"));
    EXPECT_THAT(error(scene_text("  liggghts: {input: in.deck, files: wall.stl}\n")),
                HasSubstr("dem.liggghts.files: expected a list of strings [a, b, ...], got "
                          "'wall.stl'"));
}

TEST_F(NodeFiles, AFileAboveTheBoundIsRefusedBeforeItIsRead) {
    put("in.deck", "x");
    // A sparse file one byte above the bound: its size is known without writing 64 MiB.
    const fs::path big = dir_ / "big.stl";
    std::ofstream(big).close();
    fs::resize_file(big, kMaxNodeFileBytes + 1);
    EXPECT_THAT(error(scene_text("  liggghts: {input: in.deck, files: [big.stl]}\n")),
                HasSubstr("dem.liggghts.files: '" + big.string() + "' is " +
                          std::to_string(kMaxNodeFileBytes + 1) + " bytes, above the limit of " +
                          std::to_string(kMaxNodeFileBytes) + " bytes"));
}

}  // namespace
}  // namespace granair::config
