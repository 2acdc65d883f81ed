#pragma once
// NodeRuntime: the protocol side of a node process (session.proto's sequence): connects to
// the coordinator, says Hello, runs heartbeats on a second connection, and drives a
// NodeSolver through Setup / Advance / Shutdown. node_main() adds the command line that
// every node shares:
//   NODE --connect ENDPOINT [--name NAME] [--trace FILE] [--wait SECONDS] [--quiet]
#include <functional>
#include <memory>
#include <string>

#include "common/node/node_solver.hpp"

namespace granair::node {

struct NodeOptions {
    std::string endpoint;    // the coordinator's endpoint
    std::string name;        // node name, unique in a run
    std::string trace_path;  // "" = no trace
    double wait_s = 60;      // how long to wait for the coordinator's Welcome
    std::string software;    // "granair dem-node 0.1.0"
    // CURVE (--curve-key, --server-key): this node's secret key file and the coordinator's
    // public key file; "": a plain connection.
    std::string curve_key, server_key;
};

// Exit codes of a node process.
enum NodeExit : int {
    exit_ok = 0,        // shut down by the coordinator
    exit_failed = 1,    // the solver failed; an Error was sent
    exit_usage = 2,     // bad command line
    exit_rejected = 3,  // the coordinator refused the handshake
    exit_lost = 4,      // no coordinator (never answered, or went silent)
    exit_protocol = 5,  // the coordinator broke the protocol
};

// Runs the node to the end; returns its exit code. Never throws.
int run_node(const NodeOptions& options, NodeSolver& solver);

// main() of a node executable: parses the command line, builds the solver, runs it.
int node_main(int argc, char** argv, const std::string& program, const std::string& default_name,
              const std::function<std::unique_ptr<NodeSolver>()>& make_solver);

}  // namespace granair::node
