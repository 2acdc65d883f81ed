// dem-node: the particle solver process. See `dem-node --help`.
#include "common/node/node_runtime.hpp"
#include "dem-node/dem_adapter.hpp"

int main(int argc, char** argv) {
    return granair::node::node_main(argc, argv, "dem-node", "dem",
                                    [] { return std::make_unique<granair::dem::DemSolver>(); });
}
