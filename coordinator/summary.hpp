#pragma once
// summary.json: what a run did, for people and scripts. Keys (all times in seconds):
//   status ("done", "failed", "interrupted"), error (when not done), run_id, scene,
//   scene_file, scene_includes {<section>: the file it was read from} ({} when the scene is one
//   file), sim_time_target_s, sim_time_reached_s, ticks_reached, wall_time_s,
//   coupling {order, interval, cfd_steps_per_interval}, particles {count, final_tick,
//   mean_position; with dem.coarse_grain l > 1 also coarse_grain (l) and represents (count
//   l^3): count is then the parcels}, results_file,
//   probes {<probe name>: {kind, tick, time (s), and by kind: count, mass (kg) |
//   count, mean_velocity [3] (m/s) | position [3] (m), velocity [3] (m/s) | count (gas cells),
//   pressure (Pa)}}: each probe's
//   latest sample (coordinator/probes.hpp); a probe never sampled is left out; {} without
//   probes,
//   fill_ratio {value, die_mass_kg, die_volume_m3, bulk_density_kg_m3} (with output.fill_ratio),
//   models {<model>: <what ran>}: the models of the resolved scene (models_of below),
//   knobs {<scene key>: <resolved value>}: every speed-against-accuracy knob as it ran
//   (knobs_of below),
//   scene_warnings [{rule, keys [...], message}]: the rules the scene passed with a warning at
//   load (config::SceneWarning; [] when none),
//   coordinator {messages_sent, messages_received, bytes_sent, bytes_received, messaging_s,
//   serialization_s},
//   nodes [{name, role, pid, host, software, exit, compute_s, steps, messages_sent,
//   messages_received, bytes_sent, bytes_received, messaging_s, serialization_s, wall_s}]
// A node's counters are its own (sent in Bye); a node that never said Bye (it failed) has
// only what the coordinator saw (compute_s and steps from its Advanced replies, and
// coordinator_messages_to / _from).
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/config/scene.hpp"
#include "common/core/types.hpp"
#include "common/messaging/endpoint.hpp"
#include "coordinator/probes.hpp"
#include "granair/v1/session.pb.h"

namespace granair::coordinator {

struct NodeSummary {
    std::string name, role, host, software, exit;
    long pid = 0;
    double compute_s = 0;
    std::int64_t steps = 0;
    std::optional<v1::NodeCounters> counters;
    std::uint64_t coordinator_messages_to = 0, coordinator_messages_from = 0;
};

struct ProbeSummary {
    std::string name;
    std::int64_t tick = 0;
    double time = 0;  // s
    ProbeValue value;
};

// What summary.json says of the run's lost particles (lost_particles.hpp).
struct LostSummary {
    std::int64_t latest = 0;          // in the last state checked
    std::int64_t most = 0;            // the most in any one state
    std::int64_t first_tick = -1;     // the first state with any; -1: none
    std::int64_t outside_domain = 0;  // of the state with the most
    std::int64_t inside_wall = 0;
};

struct SummaryData {
    std::string status, error, run_id, scene, scene_file, coupling_order, results_file;
    std::vector<std::pair<std::string, std::string>> scene_includes;  // Scene::included_files
    double sim_time_target_s = 0, sim_time_reached_s = 0, wall_time_s = 0;
    std::int64_t ticks_reached = 0, coupling_interval = 0, cfd_steps_per_interval = 0;
    std::uint64_t particle_count = 0;
    double coarse_grain = 1;  // dem.coarse_grain: particle_count is parcels of l^3 particles
    std::int64_t final_tick = -1;
    std::optional<core::Vec3> mean_position;
    messaging::ChannelStats coordinator;
    std::vector<NodeSummary> nodes;
    std::vector<ProbeSummary> probes;  // in scene order
    // output.fill_ratio: mass in the die at the end / (die volume x bulk density at tick 0).
    struct FillRatio {
        double value = 0, die_mass_kg = 0, die_volume_m3 = 0, bulk_density_kg_m3 = 0;
    };
    std::optional<FillRatio> fill_ratio;
    LostSummary lost_particles;
    std::vector<config::SceneWarning> scene_warnings;         // Scene::warnings
    std::vector<std::pair<std::string, std::string>> models;  // models_of(scene)
    std::string knobs_json;                                   // knobs_of(scene), a JSON object
};

// The models a run of `scene` runs, in this order (summary.json's object lists them by name),
// each with what it is (an option's name, "on" or "off", a count):
//   contact          hooke_history (eq. 2-6), or liggghts_deck (the deck's own law)
//   dashpot          dem.contact.dashpot (not with a deck)
//   gas              on, off (vacuum: no cfd-node; nothing below)
//   feedback         coupling.feedback: two_way, one_way
//   drag             gas.drag (gidaspow, di_felice), or off (coupling.forces.drag: false)
//   pressure_gradient  on, off (coupling.forces.pressure_gradient)
//   fluid_force      dem.fluid_force: per_substep, fixed
//   void_fraction    gas.void_fraction.model, or off (one_way: eps = 1, nothing deposited)
//   continuity       gas.continuity (two_way only: one-way the gas continuity has no eps)
//   immersed_walls   the number of walls with gas: true; immersed_forcing with any
//   particle_walls   the number of walls with gas: false (when any)
//   coarse_grain     l (when above 1); periodic: the periodic axes, "x", "xy", ... (when any)
std::vector<std::pair<std::string, std::string>> models_of(const config::Scene& scene);

// The knobs of docs/scene.md ("Speed against accuracy: the knobs") as the run resolved them, as
// the text of a JSON object keyed by scene key: dem.dt (s) and dem.dt_over_contact_duration
// (dt / t_c of the lightest contact), dem.steps_per_contact (with dem.dt: auto),
// dem.contact.stiffness_scale, dem.coarse_grain, dem.threads and dem.thread_team ("fixed"
// where dem.load_balance: work fixes it), coupling.interval, coupling.order; with gas also
// dem.fluid_force, gas.grid.cells, gas.cell_over_diameter (the smallest cell edge over the
// largest particle or parcel diameter), gas.void_fraction.model, gas.drag and
// gas.pressure_tolerance.
std::string knobs_of(const config::Scene& scene);

// Writes atomically (temp file + rename). Throws core::Error naming the path.
void write_summary_json(const std::string& path, const SummaryData& data);

}  // namespace granair::coordinator
