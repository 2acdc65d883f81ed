#pragma once
// The DEM particle model of Yao et al. (2018), section 2.1 (docs/references.md): spheres with the
// linear spring-dashpot contact law of eq. (2)-(6) (contact_model.hpp) against each other and
// against walls given as signed distance functions (eq. 14, common/geometry), gravity, and the
// fluid forces of eq. (1) and (7) supplied by the coupling.
//
// Call order: construct (the particles from particle_filling's fill(), or given), optionally
// settle(), then step() repeatedly; between steps the coupling may replace the fluid forces
// (set_fluid_drag / set_fixed_fluid_force / set_pressure_gradient), which then hold until
// replaced.
//
// Time integration: velocity Verlet (as LIGGGHTS's nve/sphere), per step of dt:
//   v += dt/2 F/m; w += dt/2 T/I; x += dt v; (forces at the new x, with the half-step v, w);
//   v += dt/2 F/m; w += dt/2 T/I.
// Drag of mode per_substep enters both half kicks exactly: v follows the solution of
// m dv/dt = F_other + beta (u - v) over each half step (F_other, beta, u held), so a particle
// whose relaxation time m/beta is below dt stays stable (it relaxes to u + F_other/beta instead
// of oscillating).
//
// Storage is structure-of-arrays, 3 x N column-major matrices: particle s's position is
// position().col(s). Slots are reordered at each neighbour-list rebuild, sorted by cell with the
// domain's longest axis slowest (the pair loop sweeps along it, its partners in a window of slots
// that moves with it); id()[s] is the stable id of slot s (ids are 0..N-1, assigned at creation).
// Use by_id() for arrays in id order.
//
// Periodic axes (DemParameters::periodic, periodic.hpp): position() is wrapped into the period
// at each neighbour build (between builds a centre may stray past a face by less than the
// skin); by_id() always wraps.
//
// Threads: the pair loop, wall contacts and integration run on `threads` OpenMP threads. Results
// with different thread counts agree to round-off (the force sums are added in another order).
//
// The implementation: one file per concern under dem-node/physics/, internal to the model
// (namespace detail); model_state.hpp lists the parts and the file that owns each.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/core/grid.hpp"
#include "common/geometry/motion.hpp"
#include "common/geometry/sdf.hpp"
#include "dem-node/physics/contact_model.hpp"
#include "dem-node/physics/particle_filling.hpp"
#include "dem-node/physics/particles.hpp"
#include "dem-node/physics/periodic.hpp"

namespace granair::dem {

using core::GridShape;
using core::Vec3;

// A wall: a static shape at its t = 0 place, translated by `motion` (geometry/motion.hpp).
struct Wall {
    std::string name;
    geometry::Sdf shape;
    geometry::Motion motion;  // at rest by default
};

enum class FluidForceMode {
    per_substep,  // drag beta (u - v) with the particle's current v at every step
    fixed,        // a fixed force per particle over the interval
};

// DemParameters::start_overlap for a restart from a settled packing (a positions file): its
// contacts overlap by about 1 % of r; deeper ones mean a wrong file.
inline constexpr double kStartOverlap = 0.1;

inline constexpr int kMaxStepsPerSweep = 8;  // DemParameters::steps_per_sweep, at most

struct DemParameters {
    double dt = 0;                     // s
    Vec3 gravity = Vec3(0, 0, -9.81);  // m/s^2
    double density = 0;                // kg/m^3, of every particle
    ContactSettings contacts{ContactParams(1, 1, 0), ContactParams(1, 1, 0)};
    double skin = 0;  // m, Verlet skin; 0: 0.1 x the largest diameter
    int threads = 1;  // 0: every core (omp_get_max_threads); OpenMP may give fewer (threads())
    // With threads > 1, shift the slot ranges at each neighbour build towards the threads that
    // ran faster over the last interval (the cores of a shared machine need not run at one
    // speed). Then two runs differ at round-off (which slot's forces are deferred depends on
    // the timing); false: ranges by work alone, reproducible bit for bit.
    bool balance_by_speed = true;
    // With threads > 1: run the steps on one thread while that measures faster than on all
    // (another process sharing a core), probing the other team now and then (team_choice.hpp).
    // Switching rebuilds the lists, so runs differ at round-off; false: always `threads`.
    bool adaptive_threads = false;
    // Tests of the switch: with adaptive_threads, change the team every this many steps (0: by
    // the measured times).
    std::int64_t team_switch_every = 0;
    FluidForceMode fluid_force = FluidForceMode::per_substep;
    // The deepest overlap (particle-particle or particle-wall) allowed at the start, relative to
    // the smaller radius. 1e-9: none but round-off (a fill() lattice, hand-placed particles);
    // a restart from a settled packing (kStartOverlap) carries its weight on overlaps of ~1 %.
    double start_overlap = 1e-9;
    // With no fluid forces, steps() kicks and moves each particle in the force pass, as soon as
    // its force is complete: one pass over the particles per step instead of two. false: a
    // separate kick pass. Both give the same numbers bit for bit.
    bool fuse_kick = true;
    // With fused kicks on one thread (walls at rest or moved by their Motion, not shapes that
    // move of themselves), run up to this many steps in one sweep over the particles where a
    // bound on the speeds shows that no neighbour build can fall between them: each trails the
    // one before by the window of partners and finds its data in cache. 1: a sweep per step.
    // The same numbers bit for bit either way.
    int steps_per_sweep = 4;
    // Periodic axes (periodic.hpp); none by default. Each period must exceed twice the pair
    // cut-off, 2 (2 r_max + skin), so that a pair has one nearest image.
    PeriodicBox periodic;
};

// Per-particle fluid coupling, indexed by particle id (row k is id k), held until replaced.
struct FluidDrag {
    Eigen::VectorXd beta;                // kg/s, drag coefficient: F = beta (u - v)
    Eigen::Matrix3Xd gas_velocity;       // m/s, u at the particle
    Eigen::Matrix3Xd pressure_gradient;  // Pa/m, force -V_s grad p
};

// Particle arrays in id order (row/column k is id k).
struct ParticlesById {
    Eigen::Matrix3Xd position, velocity, angular_velocity, force;
    Eigen::VectorXd radius;
};

// Counters for logs and benchmarks.
struct DemCounters {
    std::int64_t steps = 0;
    std::int64_t neighbor_builds = 0;
    std::int64_t pairs = 0;            // in the neighbour list now
    std::int64_t contacts = 0;         // particle-particle contacts at the last step
    std::int64_t wall_contacts = 0;    // particle-wall contacts at the last step
    std::int64_t distance_checks = 0;  // of the last neighbour-list build
    std::int64_t grouped_steps = 0;    // steps run in a sweep with others (steps_per_sweep)
};

class DemModel {
  public:
    // Throws core::InputError for invalid parameters (naming them), for dt above
    // the time-step rule's limit (common/core/time_step.hpp: t_c/20 of the lightest particle's
    // shortest contact; the message gives the limit), and for particles that
    // overlap each other or a wall at the start.
    DemModel(const DemParameters& params, FilledParticles particles, std::vector<Wall> walls);
    ~DemModel();
    DemModel(DemModel&&) noexcept;
    DemModel& operator=(DemModel&&) = delete;

    // One step of dt at time t = time(); walls are where their motion puts them at t + dt.
    void step();
    // `count` steps, the same numbers as `count` step() calls with one pass over the particles
    // fewer per step; after_each (may be empty) runs after every step, while the velocities
    // are half a step off (fine for progress reports and counters(), not for reading the
    // state: where several steps ran in one sweep, DemParameters::steps_per_sweep, their calls
    // come after the last of them, each seeing its own step's counters).
    void steps(std::int64_t count, const std::function<void()>& after_each = {});
    // Runs steps without advancing time() (walls at rest at their t = 0 place: their contacts
    // see no wall velocity, whatever their motion) for `duration` s
    // or until every particle stayed below `speed_tolerance` m/s over a whole run of 100 steps
    // (checked after each: a particle at the top of a bounce is slow only there); returns the
    // simulated time spent. progress (may be empty) runs after each run of up to 100 steps with
    // the simulated time spent so far (at the last call, the value returned).
    double settle(double duration, double speed_tolerance = 0,
                  const std::function<void(double spent)>& progress = {});

    // Fluid forces from the coupling (see FluidDrag). set_fluid_drag needs mode per_substep,
    // set_fixed_fluid_force (3 x N, N, by id) mode fixed. set_pressure_gradient takes the
    // gradient per cell of `grid` (3 values per cell; empty: none) applied as -V_s grad p in the
    // cell holding the particle's centre; it adds to the per-particle forces.
    void set_fluid_drag(FluidDrag drag);
    void set_fixed_fluid_force(Eigen::Matrix3Xd force_by_id);
    void set_pressure_gradient(const GridShape& grid, std::vector<double> grad_p);

    // Void fraction of each cell of `grid` with each particle's volume in the cell holding its
    // centre (cell-centre model): eps = 1 - sum V_s / V_cell, at least 0.
    std::vector<double> void_fraction(const GridShape& grid) const;

    // Initial velocity of a particle (m/s), by id, e.g. for impact tests. Before the first step:
    // the forces of the step in progress keep the dashpot force of the old velocity.
    void set_velocity(std::int64_t id, const Vec3& v);
    void set_angular_velocity(std::int64_t id, const Vec3& w);

    std::int64_t size() const { return static_cast<std::int64_t>(particles_.id.size()); }
    double dt() const { return params_.dt; }
    double time() const { return time_; }
    // Slot order (see the class comment).
    const std::vector<std::uint64_t>& id() const { return particles_.id; }
    const Eigen::Matrix3Xd& position() const { return particles_.position; }
    const Eigen::Matrix3Xd& velocity() const { return particles_.velocity; }
    const Eigen::Matrix3Xd& angular_velocity() const { return particles_.angular_velocity; }
    // N: contacts and gravity of the last step (by_id() adds the fluid forces).
    const Eigen::Matrix3Xd& force() const { return particles_.force; }
    const Eigen::VectorXd& radius() const { return particles_.radius; }
    const Eigen::VectorXd& mass() const { return particles_.mass; }
    std::int64_t slot_of(std::int64_t id) const {
        return particles_.slot_of_id[static_cast<std::size_t>(id)];
    }
    ParticlesById by_id() const;

    // Energies (J): translational + rotational kinetic; gravitational potential -m g.x;
    // elastic energy stored in the normal and tangential springs of current contacts.
    double kinetic_energy() const;
    double potential_energy() const;
    double elastic_energy() const;

    // state_io.cpp: everything the next step reads, as bytes (a checkpoint), and back into a
    // model built from the same parameters, walls and particle count on as many threads: it
    // then runs on bit for bit as the model that saved it. restore_state throws
    // core::InputError for a state of another format, size or thread count.
    std::string save_state() const;
    void restore_state(const std::string& bytes);

    const std::vector<Wall>& walls() const { return walls_; }
    const DemCounters& counters() const { return counters_; }
    const DemParameters& parameters() const { return params_; }
    // The threads the model runs on: DemParameters::threads, or fewer where OpenMP gives fewer
    // (OMP_THREAD_LIMIT, a model built inside another parallel region).
    // With DemParameters::adaptive_threads, the team of the last step: 1 or threads.
    int threads() const { return threads_; }
    int max_threads() const { return max_threads_; }
    // How the team was chosen (adaptive_threads): probes, switches, seconds per step measured.
    struct TeamStats {
        std::int64_t probes = 0, switches = 0;
        double seconds_per_step_one = 0, seconds_per_step_all = 0;  // 0: not measured
    };
    TeamStats team_stats() const;

  private:
    // Everything else the model keeps: the neighbour lists, the thread ranges, the force pass's
    // scratch, the fluid forces and the bounds of several steps per sweep (model_state.hpp).
    struct Impl;
    struct Drift {
        double max_speed2;        // largest squared speed of the drift
        std::int64_t non_finite;  // particles with a non-finite speed
    };
    // integrator.cpp: `count` steps, the clock advancing with them (move_clock) or not (settle).
    void run(std::int64_t count, bool move_clock, const std::function<void()>& after_each);
    // v += h F/m, w += h T/I (fluid forces and drag included); then x += drift v if drift > 0.
    Drift kick(double h, double drift);
    // After a sweep of `group` steps in run() (drifts[k]: step k's): checks the speed bound,
    // advances the clock and the travel over the steps after the first, counts the steps and
    // runs after_each for each; throws where a step left a speed non-finite, after the steps
    // before it.
    void finish_sweep(int group, const Drift* drifts, bool move_clock,
                      const std::function<void()>& after_each);
    // sweep_bound.cpp: how many of the next steps, 1 to `most`, may run in one sweep, given the
    // last drift's top speed (m/s) and the walls' time at each of them.
    int steps_for_one_sweep(double speed, int most, const double* wall_times);
    // neighbor_build.cpp: the lists anew at the walls' time wall_time (the slots reordered).
    void rebuild_neighbors(double wall_time);
    // Whether a pair or a particle and a wall may have closed the skin since the last build.
    bool needs_rebuild(double wall_time);
    // force_pass.cpp: contacts (and gravity if init; else force holds it already) into force
    // and torque. With fused_kick (no fluid forces only), each particle, once its force is
    // complete, also gets the next step's kick of dt and drift of dt (what kick(dt, dt) does),
    // and its force restarts from gravity; returns that kick's Drift (zero without fused_kick).
    // With sweep_steps > 1 (fused_kick, one range; steps_for_one_sweep() said so): that many
    // steps in one sweep, step k's walls at wall_times[k] (wall_times[0] = wall_time); drifts[k]
    // is step k's Drift, and the last is returned.
    Drift compute_forces(double wall_time, bool init, bool fused_kick = false, int sweep_steps = 1,
                         const double* wall_times = nullptr, Drift* drifts = nullptr);
    // state_io.cpp: one walk over the saved state for both directions (io(x) writes or reads x).
    template <class IO>
    void state_io(IO& io);
    // diagnostics.cpp: throws the error of an unstable step, naming the particle in `slot` and
    // the time.
    [[noreturn]] void throw_non_finite(std::int32_t slot) const;

    std::unique_ptr<Impl> impl_;
    DemParameters params_;
    double time_ = 0;
    std::vector<Wall> walls_;
    detail::Particles particles_;  // by slot (particles.hpp)
    DemCounters counters_;
    int threads_ = 1;
    int max_threads_ = 1;
    // neighbor_build.cpp: the ranges, histories and force-pass scratch for a team of `threads`
    // (their contents start empty: a rebuild or a restored state fills them); threads_ is the
    // caller's to set.
    void resize_team(int threads);
};

}  // namespace granair::dem
