#pragma once
// The scene: everything a run needs, as plain structs with SI units. Loaded and validated by
// load_scene() (scene_loader.hpp); the schema (every key, unit, default, range) is defined
// once in scene_schema.cpp and rendered into docs/scene.md by `coordinator --scene-reference`.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/core/model_options.hpp"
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
    double radius = 0;      // m: the radius (monodisperse), or the smallest radius
    double radius_max = 0;  // m: > radius for radii uniform in [radius, radius_max]; 0: mono
    double density = 0;     // kg/m^3
    Box region;             // initial positions: a jittered lattice inside this box
    // dem.particles.positions_file, read by the loader: count positions inside region (empty:
    // the lattice). The path as written, resolved against the scene file's directory.
    std::string positions_file;
    std::vector<Vec3> positions;
    std::vector<double> radii;  // m, one per position when the file has a radius column
    // m/s at tick 0 (after the settle): every particle's (dem.particles.velocity), or each
    // one's from the file's vx,vy,vz columns (one per position; empty: none).
    Vec3 velocity = Vec3::Zero();
    std::vector<Vec3> velocities;
    bool has_initial_velocity() const { return !velocities.empty() || !velocity.isZero(0); }
    std::uint64_t seed = 1;
    double settle_time = 0;  // s the DEM runs alone (walls at their t = 0 place) before tick 0
    // dem.coarse_grain l: count, radius, radius_max and radii above are the parcels' (the
    // scene's count / l^3 rounded, l x its radii); particle_count is the scene's count.
    double coarse_grain = 1;
    std::int64_t particle_count = 0;
    double min_radius() const { return radius; }
    double max_radius() const { return radius_max > radius ? radius_max : radius; }
};

// One pairing of the contact law, eq. (4)-(6).
struct ContactPairing {
    double stiffness = 0;             // N/m, k_n
    double restitution = 0;           // e in (0, 1]
    double friction = 0;              // mu >= 0
    double tangential_stiffness = 0;  // N/m, k_t; 0: 2/7 k_n
};

// The velocity the contact dashpots see (dem.contact.dashpot).
enum class Dashpot { half_step, implicit };
struct ContactScene {
    ContactPairing particle_particle;
    ContactPairing particle_wall;
    Dashpot dashpot = Dashpot::half_step;
    // dem.contact.stiffness_scale, in (0, 1]: already applied to both pairings' stiffness and
    // tangential_stiffness (as dem.coarse_grain's l), kept for messages.
    double stiffness_scale = 1;
};

// A velocity knot of a wall's prescribed translation (geometry/motion.hpp).
struct VelocityKnot {
    double time = 0;  // s
    Vec3 velocity = Vec3::Zero();
};

enum class WallShape { plane, box, cylinder, sphere, csg };
// How a csg wall's parts combine (geometry/csg.hpp): difference is the first part less the
// union of the others.
enum class CsgOp { union_of, intersection, difference };

// A wall: one primitive solid (geometry/primitives.hpp), optionally inverted (the solid is
// everything outside the shape: a container), rotated then translated, and moved.
struct WallScene {
    std::string name;
    WallShape shape = WallShape::plane;
    Vec3 point = Vec3::Zero();         // plane: a point on it (m)
    Vec3 normal = Vec3::UnitZ();       // plane: outward normal, into the free space
    Vec3 centre = Vec3::Zero();        // box, cylinder, sphere (m)
    Vec3 half_extents = Vec3::Zero();  // box (m)
    Vec3 axis = Vec3::UnitZ();         // cylinder
    double radius = 0;                 // cylinder, sphere (m)
    double half_length = 0;            // cylinder (m)
    bool inverted = false;             // true: particles live inside the shape
    CsgOp op = CsgOp::union_of;        // csg: how `parts` combine
    std::vector<WallScene> parts;      // csg: primitives (shape and inverted only)
    bool gas = true;                   // immersed in the gas too (with a gas section)
    std::vector<VelocityKnot> motion;  // empty: static; a body's part: the body's motion
    std::string body;                  // bodies[].name of the rigid body it is a part of; ""
    std::string source_place;          // "file:line" of the item, for messages
};

enum class FluidForce { per_substep, fixed };
enum class LoadBalance { speed, work };     // dem.load_balance
enum class ThreadTeam { adaptive, fixed };  // dem.thread_team

// A node's own configuration (dem.liggghts.*): files it reads, which the coordinator ships
// in Setup.node_config. `input` names the file of `files` that is its input deck; "" when the
// scene names none.
struct NodeFile {
    std::string name;     // a plain file name, unique among `files`
    std::string content;  // its bytes
};
struct NodeFiles {
    std::string input;
    std::vector<NodeFile> files;
    bool empty() const { return input.empty(); }
};

struct DemScene {
    double dt = 0;                  // s, one tick (resolved when the file says auto)
    bool dt_auto = false;           // the file said dt: auto (t_c / N of the lightest contact)
    double steps_per_contact = 50;  // N of dt: auto (dem.steps_per_contact), >= 20
    Vec3 gravity{0, 0, -9.81};      // m/s^2
    std::int64_t threads = 1;       // 0: every core
    double neighbor_skin = 0;       // m; 0: 0.1 x the largest diameter
    FluidForce fluid_force = FluidForce::per_substep;
    LoadBalance load_balance = LoadBalance::speed;
    ThreadTeam thread_team = ThreadTeam::adaptive;
    ContactScene contact;
    ParticleSet particles;
    std::vector<WallScene> walls;
    NodeFiles liggghts;  // dem.liggghts.*
    // dem.periodic.x/y/z (scene_periodic.cpp): the particles' period along each axis, [lo, hi)
    // where `on`.
    struct PeriodicAxis {
        bool on = false;
        double lo = 0, hi = 0;  // m
    };
    std::array<PeriodicAxis, 3> periodic{};
    bool any_periodic() const { return periodic[0].on || periodic[1].on || periodic[2].on; }
};

// A probe: a time series computed from the particle state (coordinator/probes.hpp).
enum class ProbeKind { count_in_box, mean_velocity_in_box, particle, gas_pressure_in_box };
struct ProbeScene {
    std::string name;
    ProbeKind kind = ProbeKind::count_in_box;
    Box region;                     // count_in_box, mean_velocity_in_box
    std::uint64_t particle_id = 0;  // particle
};

// One face of the gas domain (gas.boundaries.<face>).
enum class GasBoundaryType { wall, inlet, outlet, periodic };
struct SpeedKnot {
    double time = 0;   // s
    double speed = 0;  // m/s
};
struct GasBoundary {
    GasBoundaryType type = GasBoundaryType::wall;
    double speed = 0;  // inlet: m/s into the domain (superficial; the mean if parabolic)
    core::InletProfile profile = core::InletProfile::uniform;  // inlet: across the face
    double pressure = 0;                                       // outlet: Pa
    std::vector<SpeedKnot> speed_knots;  // inlet: the speed in time; empty: `speed` throughout
};

struct GasScene {
    double density = 1.2;       // kg/m^3
    double viscosity = 1.8e-5;  // Pa s
    Grid grid;
    double dt = 0;  // s, the largest CFD step; divides coupling.interval * dem.dt
    // The model options (common/core/model_options.hpp); their defaults are the schema's.
    core::DragLaw drag_law = core::DragLaw::gidaspow;                               // gas.drag
    core::VoidFractionModel void_fraction_model = core::VoidFractionModel::kernel;  // .model
    double void_fraction_floor = 0.1;   // gas.void_fraction.floor
    double pressure_tolerance = 1e-10;  // gas.pressure_tolerance: relative residual, in (0, 1)
    core::ImmersedForcing immersed_forcing = core::ImmersedForcing::sharp;
    core::ContinuityForm continuity = core::ContinuityForm::void_fraction_rate;  // gas.continuity
    std::array<GasBoundary, 6> boundaries{};  // x_min, x_max, y_min, y_max, z_min, z_max
};

enum class CouplingOrder { serial, parallel };
// coupling.feedback: whether the particles act back on the gas.
enum class Feedback { two_way, one_way };

struct Coupling {
    std::int64_t interval = 1;  // ticks (DEM steps) per coupling interval
    CouplingOrder order = CouplingOrder::serial;
    Feedback feedback = Feedback::two_way;  // one_way: the gas sees no particles
    bool drag = true;                       // coupling.forces.drag: the drag term runs
    bool pressure_gradient = true;          // coupling.forces.pressure_gradient: -V grad p runs
};

struct Output {
    std::int64_t particle_interval = 0;    // ticks between particle frames; 0: none
    std::int64_t field_interval = 0;       // ticks between gas field frames; 0: none
    std::int64_t probe_interval = 0;       // ticks between probe samples; 0: none
    std::int64_t checkpoint_interval = 0;  // ticks between checkpoints; 0: none
    std::vector<ProbeScene> probes;
    // Fill ratio (output.fill_ratio): two count_in_box probes, "" when off.
    std::string fill_die_probe, fill_bulk_probe;
};

enum class Launch { spawn, external };
enum class Transport { ipc, tcp };
// A setting that is on, off, or chosen by the coordinator from where the nodes run.
enum class AutoSwitch { automatic, on, off };

// The program of a node the coordinator starts (nodes.dem.program, nodes.cfd.program).
struct NodeProgram {
    std::string program;         // a bare name (found next to the coordinator) or a path
    bool bare = true;            // no '/' in what the scene wrote
    std::int64_t mpi_ranks = 1;  // above 1: started under mpirun -np mpi_ranks (DEM only)
    std::string key;             // "nodes.dem.program", for messages
    std::string where;           // "scene.yaml:12", or the file alone when left at its default
    std::string ranks_where;     // the same for nodes.dem.mpi_ranks
};

struct Nodes {
    NodeProgram dem{"dem-node", true, 1, "nodes.dem.program", "", ""};
    NodeProgram cfd{"cfd-node", true, 1, "nodes.cfd.program", "", ""};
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
    // nodes.curve (external nodes): the coordinator's secret key file and the nodes' authorized
    // keys (file or directory), resolved against the scene file's directory; "": no CURVE.
    std::string curve_secret_key, curve_authorized_keys;
};

// What a run does when particles leave the gas domain or are found inside a wall
// (scene.on_lost_particles, coordinator/lost_particles.hpp).
enum class OnLostParticles { warn, fail };

// The preset of knobs a scene leaves out (scene.fidelity, common/config/fidelity.hpp).
enum class Fidelity { quick, design, reference };

// A rule the scene passes with a warning (common/config/cell_size_rule.hpp): the coordinator
// logs it at load and lists it in summary.json (scene_warnings).
struct SceneWarning {
    std::string rule;               // e.g. "gas_cell_size"
    std::vector<std::string> keys;  // the keys it is about
    std::string message;            // the whole text: places, keys and numbers
};

struct Scene {
    std::string name;
    OnLostParticles on_lost_particles = OnLostParticles::warn;
    Fidelity fidelity = Fidelity::design;
    std::string source;  // the scene file's path, for messages
    // The sections kept in files of their own (`dem: {file: dem.yaml}`), in the order the
    // scene names them: section name and the file's path (relative to the working directory).
    std::vector<std::pair<std::string, std::string>> included_files;
    double duration = 0;  // s of simulated time
    DemScene dem;
    std::optional<GasScene> gas;  // absent: vacuum, no cfd-node is started
    Coupling coupling;
    Output output;
    Nodes nodes;

    std::vector<SceneWarning> warnings;  // in the order the rules were checked

    // Derived schedule (filled by the loader after validation).
    std::int64_t end_tick = 0;                // duration / dem.dt
    std::int64_t cfd_steps_per_interval = 0;  // coupling.interval * dem.dt / gas.dt
};

}  // namespace granair::config
