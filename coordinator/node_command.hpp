#pragma once
// The command line that starts a node: its program (the scene's nodes.<role>.program, or the
// coordinator's --dem-node / --cfd-node), under mpirun when nodes.dem.mpi_ranks is above 1.
#include <cstdint>
#include <string>
#include <vector>

#include "common/config/scene.hpp"

namespace granair::coordinator {

// The program `p` names: a bare name is the file of that name in `exe_dir` (where the
// coordinator and the nodes are built side by side), anything else the path the scene gave.
// Throws core::InputError "<where>: <key>: ..." naming the path tried when it is not an
// executable regular file.
std::string resolve_program(const config::NodeProgram& p, const std::string& exe_dir);

// What goes before the node's program for `ranks` processes: nothing for 1; else
// {mpirun, -np, N, --oversubscribe, -x, GRANAIR_NODE_SECRET} (plus --allow-run-as-root when
// this process is root), mpirun being the first on PATH. --oversubscribe: more ranks than
// cores is the user's choice (and a CI machine's two cores); -x forwards the spawn secret to
// ranks on other hosts too (local ranks inherit mpirun's environment). Throws core::InputError
// naming `where` (nodes.dem.mpi_ranks) when no mpirun is on PATH.
std::vector<std::string> mpi_launcher(std::int64_t ranks, const std::string& where);

// The first executable `name` in the directories of `path` (a PATH value); "" when none.
std::string find_on_path(const std::string& name, const std::string& path);

}  // namespace granair::coordinator
