// liggghts-node: a DEM node on LIGGGHTS 3.8, under `mpirun -np N liggghts-node --connect ...`
// (or alone, N = 1). Rank 0 speaks the protocol (node_main, the command line every node shares);
// the other ranks serve the Engine's broadcast operations. See docs/liggghts-node.md.
#include <mpi.h>

#include <cstdio>

#include "common/node/node_runtime.hpp"
#include "liggghts-node/engine.hpp"
#include "liggghts-node/liggghts_solver.hpp"

int main(int argc, char** argv) {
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
