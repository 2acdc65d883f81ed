// The command line that starts a node (node_command.hpp).
#include "coordinator/node_command.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "common/core/check.hpp"
#include "common/messaging/spawn_secret.hpp"

namespace granair::coordinator {

namespace {
bool executable_file(const std::filesystem::path& p) {
    std::error_code ec;
    return std::filesystem::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}
}  // namespace

std::string resolve_program(const config::NodeProgram& p, const std::string& exe_dir) {
    const std::filesystem::path path =
        p.bare ? std::filesystem::path(exe_dir) / p.program : std::filesystem::path(p.program);
    std::error_code ec;
    const std::string where = p.where + ": " + p.key + ": ";
    if (!std::filesystem::exists(path, ec))
        throw core::InputError(where + "no program '" + path.string() + "'" +
                               (p.bare ? " (a bare name is looked for next to the coordinator; "
                                         "give a path otherwise)"
                                       : ""));
    if (!executable_file(path))
        throw core::InputError(where + "'" + path.string() + "' is not an executable file");
    return path.string();
}

std::string find_on_path(const std::string& name, const std::string& path) {
    std::size_t from = 0;
    while (from <= path.size()) {
        const std::size_t colon = std::min(path.find(':', from), path.size());
        const std::string dir = path.substr(from, colon - from);
        const std::filesystem::path candidate =
            std::filesystem::path(dir.empty() ? "." : dir) / name;
        if (executable_file(candidate)) return candidate.string();
        from = colon + 1;
    }
    return "";
}

std::vector<std::string> mpi_launcher(std::int64_t ranks, const std::string& where) {
    if (ranks <= 1) return {};
    const char* path = std::getenv("PATH");
    const std::string mpirun = find_on_path("mpirun", path ? path : "");
    if (mpirun.empty())
        throw core::InputError(where + ": nodes.dem.mpi_ranks: " + std::to_string(ranks) +
                               " ranks need mpirun, and there is none on PATH (Debian: "
                               "openmpi-bin)");
    std::vector<std::string> argv{mpirun,
                                  "-np",
                                  std::to_string(ranks),
                                  "--oversubscribe",
                                  "-x",
                                  std::string(messaging::kSpawnSecretVariable)};
    // OpenMPI refuses to start as root unless told; a container's CI runs as root.
    if (::geteuid() == 0) argv.push_back("--allow-run-as-root");
    return argv;
}

}  // namespace granair::coordinator
