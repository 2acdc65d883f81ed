#pragma once
// A node's own files and program, read by the scene builder:
//  - dem.liggghts.input and dem.liggghts.files: a LIGGGHTS input deck and the files it reads,
//    read here (regular files only, bounded sizes) so that the coordinator ships their bytes in
//    Setup.node_config; each is named by its plain file name, unique among them;
//  - nodes.dem.program, nodes.cfd.program and nodes.dem.mpi_ranks, with where each program was
//    written, for the coordinator's message when it cannot find the program.
// A relative path is resolved against the scene file's directory (Document::source()). Errors
// are core::InputError at the key's place, naming the path tried.
#include <cstddef>

#include "common/config/document.hpp"
#include "common/config/scene.hpp"
#include "common/config/values.hpp"

namespace granair::config {

// The bounds on dem.liggghts.*: files, bytes of each, bytes in all.
inline constexpr std::size_t kMaxNodeFiles = 64;
inline constexpr std::size_t kMaxNodeFileBytes = std::size_t{64} << 20;
inline constexpr std::size_t kMaxNodeConfigBytes = std::size_t{256} << 20;

// dem.liggghts.*: empty (input "") when the scene names no deck.
NodeFiles read_liggghts_files(const Document& document, const Values& values);

// nodes.dem.program, nodes.dem.mpi_ranks and nodes.cfd.program into `nodes`.
void read_node_programs(const Document& document, const Values& values, Nodes& nodes);

}  // namespace granair::config
