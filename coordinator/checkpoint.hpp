#pragma once
// Checkpoints (output.checkpoint_interval) and `coordinator --restart DIR`: what the coordinator
// keeps of a run at an interval's end so that a run resumed from it ends bit for bit as the run
// that never stopped, its files, and the checks before a restart.
//
// A generation is the folder OUT/checkpoint/<tick, 12 digits>/ holding
//   dem.state, cfd.state   each node's NodeState bytes, as the node sent them
//   coordinator.state      the data the coordinator holds for the next interval (the DEM's
//                          state and the CFD's fluid forces, each a whole message), its frame
//                          numbers, the particle count and the probes' first and latest samples
//   manifest.json          the format, tick, scene (file, --set overrides, digests of each
//                          node's Setup and of the schedule), the coordinator's and each node's
//                          build, and every file's size and XXH3
// Each file is written as a temp file, fsynced and renamed into place; the manifest goes last, so
// a generation without one (a crash while writing) is incomplete and ignored. The two newest
// complete generations are kept: older ones are removed only after the new manifest is in place.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/config/scene.hpp"
#include "common/messaging/message.hpp"
#include "coordinator/summary.hpp"

namespace granair::coordinator {

// A message the coordinator holds to forward in a later interval, with the tick it is of.
struct HeldMessage {
    std::int64_t tick = -1;
    std::optional<messaging::Message> message;
};

struct NodeCheckpoint {
    std::string role;    // "dem", "cfd" (role_label)
    std::string format;  // NodeState.format
    std::string build;   // NodeState.build
    std::string state;   // NodeState.state
};

// The parts of a scene a checkpoint must match, each as a digest: a restart refuses another
// scene naming the part that differs.
struct SceneDigests {
    std::string dem, cfd, schedule;  // cfd "" without gas
    bool operator==(const SceneDigests&) const = default;
};
SceneDigests scene_digests(const config::Scene& scene);

struct Checkpoint {
    std::int64_t tick = 0;
    std::string scene_name, scene_file;  // scene_file absolute
    std::vector<std::string> overrides;  // the run's --set
    SceneDigests digests;
    std::string coordinator_build;
    std::vector<NodeCheckpoint> nodes;
    HeldMessage dem_state, forces;
    std::uint64_t particle_count = 0;
    std::uint64_t particle_frames = 0, field_frames = 0;  // frames written up to the tick
    std::map<std::string, ProbeSummary> probe_first, probe_latest;
    std::string folder;  // where it was read from (read_checkpoint)

    const NodeCheckpoint* node(const std::string& role) const;
};

// OUT/checkpoint/<tick>/ as described above; then prunes to two generations. Throws core::Error
// naming the file on a write failure.
void write_checkpoint(const std::string& out_dir, const Checkpoint& c);

// Removes OUT/checkpoint (the generations of an earlier run in this folder, which a restart
// would otherwise take for this run's); returns whether there was one.
bool clear_checkpoints(const std::string& out_dir);

// `dir`: a run's output folder (its newest complete generation is read) or one generation's
// folder. Verifies the manifest and every file's size and checksum; throws core::InputError
// naming the folder and the file that is missing or damaged.
Checkpoint read_checkpoint(const std::string& dir);

// The checks of `coordinator --restart`, before any node starts (each a core::InputError that
// says which): the scene against the checkpoint's digests (naming the part that differs), this
// coordinator's build, and the node programs' builds (`programs`: role -> the program that
// will be started, "" for a node started by hand, which checks its own build on restore).
void check_restart(const Checkpoint& c, const config::Scene& scene,
                   const std::map<std::string, std::string>& programs);

}  // namespace granair::coordinator
