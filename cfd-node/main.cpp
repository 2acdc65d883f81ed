// cfd-node: the gas solver process. See `cfd-node --help`.
#include "cfd-node/cfd_adapter.hpp"
#include "common/node/node_runtime.hpp"

int main(int argc, char** argv) {
    return granair::node::node_main(argc, argv, "cfd-node", "cfd",
                                    [] { return std::make_unique<granair::cfd::CfdSolver>(); });
}
