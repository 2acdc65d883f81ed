#pragma once
// Session: one run of a scene. Starts (or waits for) the nodes the scene needs, shakes hands,
// sends each its part of the scene, drives the coupling schedule, writes results.h5 and
// summary.json, and shuts every node down — also when something fails.
//
// Call order: construct, then run() once; run() returns the process exit code and never
// throws. Faults it detects, each ending the run with a message naming node, tick and what:
// a node that dies (exit or signal), stops sending heartbeats (heartbeat_timeout), stops
// making progress (progress_timeout), sends a malformed or unexpected message, replies with
// the wrong tick, or reports an Error; a handshake that does not complete in time.
#include <memory>
#include <string>
#include <vector>

#include "common/config/scene.hpp"

namespace granair::coordinator {

// Process exit codes of the coordinator.
enum ExitCode : int {
    exit_done = 0,
    exit_bad_input = 2,    // bad scene or arguments; no node was started
    exit_failed = 3,       // a node or the protocol failed
    exit_interrupted = 4,  // SIGINT / SIGTERM
};

enum class ProgressMode { automatic, always, never };

struct Checkpoint;

struct SessionOptions {
    std::string out_dir = "out";
    std::string dem_command;  // the dem-node program (and arguments, split on spaces)
    std::string cfd_command;  // the cfd-node program
    // What goes before dem_command (mpirun and its flags, node_command.hpp); empty: nothing.
    std::vector<std::string> dem_launcher;
    std::string trace_dir;  // spawned nodes get --trace DIR/<name>.trace; "" = none
    ProgressMode progress = ProgressMode::automatic;
    bool quiet_nodes = false;            // pass --quiet to spawned nodes
    std::vector<std::string> overrides;  // the scene's --set, for the checkpoints' manifest
    // `--restart`: the checkpoint the run resumes from (checked by check_restart()); null: a
    // run from tick 0.
    std::shared_ptr<const Checkpoint> restart;
};

int run_session(const config::Scene& scene, const SessionOptions& options);

// Installs SIGINT/SIGTERM handlers that make a running session stop cleanly.
void install_interrupt_handlers();

}  // namespace granair::coordinator
