// liggghts-node: a DEM node on LIGGGHTS 3.8, under `mpirun -np N liggghts-node --connect ...`
// (or alone, N = 1). Rank 0 speaks the protocol (node_main, the command line every node shares);
// the other ranks serve the Engine's broadcast operations. See docs/liggghts-node.md.
#include <dirent.h>
#include <mpi.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "common/node/node_runtime.hpp"
#include "liggghts-node/engine.hpp"
#include "liggghts-node/liggghts_solver.hpp"

namespace {

// Closes the regular files this process inherited (fds >= 3): the coordinator hands down none
// (child_process.cpp), but another launcher's open output would otherwise stay locked by this
// process, which outlives its parent by LIGGGHTS' and MPI's shutdown. Sockets, pipes and devices
// are left alone (a launcher may pass them).
void close_inherited_files() {
    std::vector<int> fds;
    if (DIR* d = ::opendir("/proc/self/fd")) {
        while (const dirent* e = ::readdir(d)) {
            char* end = nullptr;
            const long fd = std::strtol(e->d_name, &end, 10);
            if (end != e->d_name && *end == '\0' && fd >= 3 && fd != ::dirfd(d))
                fds.push_back(static_cast<int>(fd));
        }
        ::closedir(d);
    }
    for (const int fd : fds) {
        struct stat st {};
        if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) ::close(fd);
    }
}

}  // namespace

int main(int argc, char** argv) {
    close_inherited_files();
    // Only the main thread calls MPI (the runtime's heartbeat thread does not).
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    int rc = 0;
    {
        granair::lig::Engine engine(MPI_COMM_WORLD);
        if (engine.rank() == 0) {
            rc = granair::node::node_main(argc, argv, "liggghts-node", "dem", [&] {
                return std::make_unique<granair::lig::LiggghtsSolver>(engine);
            });
            engine.close();
        } else {
            engine.serve();
        }
    }
    MPI_Finalize();
    return rc;
}
