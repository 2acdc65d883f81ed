#pragma once
// The scene: everything a run needs, as plain structs with SI units. Loaded and validated by
// load_scene() (scene_loader.hpp); the schema (every key, unit, default, range) is defined
// once in scene_schema.cpp and rendered into docs/scene.md by `coordinator --scene-reference`.
#include <cstdint>
#include <optional>
#include <string>

#include "common/core/types.hpp"

namespace granair::config {

using core::Vec3;

struct Box {
    Vec3 min = Vec3::Zero();
    Vec3 max = Vec3::Zero();
};

struct Grid {
    std::int64_t cells[3] = {1, 1, 1};
    Box box;  // the grid covers box exactly; spacing = (max - min) / cells
    Vec3 spacing() const {
        return {(box.max.x() - box.min.x()) / static_cast<double>(cells[0]),
                (box.max.y() - box.min.y()) / static_cast<double>(cells[1]),
                (box.max.z() - box.min.z()) / static_cast<double>(cells[2])};
    }
    std::int64_t cell_count() const { return cells[0] * cells[1] * cells[2]; }
};

struct ParticleSet {
    std::int64_t count = 0;
    double radius = 0;   // m
    double density = 0;  // kg/m^3
    Box region;          // initial positions: a jittered lattice inside this box
    std::uint64_t seed = 1;
};

struct DemScene {
    double dt = 0;              // s, one tick
    Vec3 gravity{0, 0, -9.81};  // m/s^2
    ParticleSet particles;
};

struct GasScene {
    double density = 1.2;       // kg/m^3
    double viscosity = 1.8e-5;  // Pa s
    Grid grid;
    double dt = 0;  // s, one CFD step; divides coupling.interval * dem.dt
};

enum class CouplingOrder { serial, parallel };

struct Coupling {
    std::int64_t interval = 1;  // ticks (DEM steps) per coupling interval
    CouplingOrder order = CouplingOrder::serial;
};

struct Output {
    std::int64_t particle_interval = 0;  // ticks between particle frames; 0: none
    std::int64_t field_interval = 0;     // ticks between gas field frames; 0: none
};

enum class Launch { spawn, external };
enum class Transport { ipc, tcp };
// A setting that is on, off, or chosen by the coordinator from where the nodes run.
enum class AutoSwitch { automatic, on, off };

struct Nodes {
    Launch launch = Launch::spawn;
    Transport transport = Transport::ipc;  // for spawned nodes
    std::string endpoint;                  // external: where the coordinator binds
    double handshake_timeout = 10;         // s, for every node to say Hello and be Ready
    double heartbeat_interval = 0.2;       // s
    double heartbeat_timeout = 10;         // s of silence after which a node is dead
    double progress_timeout = 30;          // s without progress after which a node is hung
    // Checksum bulk arrays; automatic: only for an endpoint that is not ipc:// or loopback.
    AutoSwitch checksum_arrays = AutoSwitch::automatic;
    // Large arrays through shared memory; automatic: for nodes on the coordinator's host.
    AutoSwitch shared_memory = AutoSwitch::automatic;
};

struct Scene {
    std::string name;
    std::string source;   // the scene file's path, for messages
    double duration = 0;  // s of simulated time
    DemScene dem;
    std::optional<GasScene> gas;  // absent: vacuum, no cfd-node is started
    Coupling coupling;
    Output output;
    Nodes nodes;

    // Derived schedule (filled by the loader after validation).
    std::int64_t end_tick = 0;                // duration / dem.dt
    std::int64_t cfd_steps_per_interval = 0;  // coupling.interval * dem.dt / gas.dt
};

}  // namespace granair::config
