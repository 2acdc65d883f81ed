#pragma once
// The memory a run needs, estimated from the scene before any node starts, against the memory
// this machine has free: a scene whose particles or cells would not fit is refused up front
// (exit 2) instead of growing until the kernel or a handshake timeout ends it.
//
// The estimate is linear: a base for the processes plus bytes per particle and per gas cell,
// for all processes together (coordinator, dem-node, cfd-node on this host), measured as the
// sum of the processes' peak resident memory (VmHWM) at two sizes and fitted, then rounded up:
//   vacuum, per particle:    719 B measured (1e5 and 4e5 particles)   -> kBytesPerParticle
//   with gas, per particle: 2502 B measured (2e4 and 8e4 particles: the DEM, the CFD's
//                           mapping and the coordinator's forwarded states) -> kBytesPerGasParticle
//   per gas cell:            742 B measured (32^3 and 64^3 cells)      -> kBytesPerCell
// (bench/peak_rss.py; docs/architecture.md, "Output safety and bounded input"). A node started
// elsewhere (nodes.launch: external) uses another machine's memory, so only the coordinator's
// share would be here; the check is then skipped.
#include <cstdint>
#include <optional>
#include <string>

#include "common/config/scene.hpp"

namespace granair::coordinator {

inline constexpr double kBytesBase = 128.0 * 1024 * 1024;
inline constexpr double kBytesPerParticle = 800;
inline constexpr double kBytesPerGasParticle = 2600;
inline constexpr double kBytesPerCell = 800;

// Bytes the run of `scene` needs on this host (all its processes), by the rule above.
double estimate_memory_bytes(const config::Scene& scene);

// MemAvailable of /proc/meminfo in bytes; nullopt when it cannot be read.
std::optional<double> available_memory_bytes();

// Throws core::InputError naming the particles, the cells, the estimate and the memory
// available when the estimate exceeds `available` (default: available_memory_bytes(); no
// check when unknown, or with nodes.launch: external).
void check_memory(const config::Scene& scene,
                  std::optional<double> available = available_memory_bytes());

}  // namespace granair::coordinator
