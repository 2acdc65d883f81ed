// node_solver.hpp: the defaults of a solver without checkpoints.
#include "common/node/node_solver.hpp"

#include "common/core/check.hpp"

namespace granair::node {

std::string NodeSolver::save_state() const {
    throw core::Error("this node cannot save its state (it has no checkpoints)");
}

void NodeSolver::restore_state(const std::string& /*state*/, std::int64_t /*tick*/) {
    throw core::Error("this node cannot restore a state (it has no checkpoints)");
}

}  // namespace granair::node
