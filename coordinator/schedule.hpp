#pragma once
// The coupling schedule: the exact sequence of requests the coordinator makes of its nodes,
// interval by interval, and the outputs that fall due after each. Pure: no sockets, no
// processes, no wall clock; the session carries out what it yields, in order.
//
// Terms (docs/architecture.md, "The clock"): a tick is one DEM step; n = coupling.interval
// ticks; m = cfd_steps_per_interval, the CFD steps of one interval; the run ends at end_tick.
// X@k below is the data of tick k.
//
// First interval, from tick 0 to tick 0 (every order): the DEM advances to 0 in 0 substeps and
// sends its state; with gas, the CFD then gets that state@0 forwarded, advances to 0 in 0
// substeps and sends its fluid forces (and its fields when they are due at 0).
// Then each interval from t to t + n, one batch after the other:
//   serial:   [DEM: forces@t, Advance{t+n, n}, sends its state]
//             [CFD: state@t+n, Advance{t+n, m}, sends its forces (and its fields if due)]
//   parallel: [DEM: forces@t, Advance{t+n, n}, sends its state;
//              CFD: state@t, Advance{t+n, m}, sends its forces (and its fields if due)]
//             (sent together: the gas works one interval behind the particles)
//   vacuum:   [DEM: Advance{T, T-t}] with no data forwarded, straight to the next tick T that
//             is a particle-frame or probe tick, or end_tick, at most max(n, end_tick / 200)
//             ticks ahead (so that the progress line moves); the DEM sends its state only when
//             an output at T (or the end) needs it. No CFD node takes part.
//
// Every DEM request that asks for the state sets kinematics_only unless a particle frame falls
// at its target: the angular velocities and forces only a frame records stay in the DEM.
// Outputs at an interval's end tick T: a particle frame when output.particle_interval (> 0)
// divides T or T = end_tick; a field frame (with gas) when output.field_interval (> 0) divides
// T or T = end_tick; a probe sample when the scene has probes and output.probe_interval (> 0)
// divides T.
//
// Call order: construct (throws RunError when output.probe_interval is not a multiple of
// coupling.interval), then next() until finished(); the last interval ends at end_tick.
#include <cstdint>
#include <vector>

#include "common/config/scene.hpp"
#include "granair/v1/session.pb.h"

namespace granair::coordinator {

// What the schedule needs of a scene.
struct ScheduleSpec {
    enum class Order { serial, parallel, vacuum };
    Order order = Order::serial;
    std::int64_t interval = 1;   // n: ticks per coupling interval
    std::int64_t cfd_steps = 1;  // m: CFD steps per interval (with gas)
    std::int64_t end_tick = 0;
    std::int64_t particle_interval = 0, field_interval = 0, probe_interval = 0;  // 0: none
    bool has_probes = false;               // output.probes is not empty
    bool has_gas_probes = false;           // one of them samples the gas (needs the CFD's fields)
    std::int64_t checkpoint_interval = 0;  // 0: none; in vacuum an advance ends at each one

    // vacuum when the scene has no gas, else its coupling.order.
    static ScheduleSpec of(const config::Scene& scene);
};

// The data forwarded to a node before its Advance.
enum class Forward { nothing, particle_state, fluid_forces };

// One Advance to one node, and what precedes it.
struct Request {
    v1::Role node = v1::ROLE_DEM;
    Forward forward = Forward::nothing;
    std::int64_t forward_tick = -1;  // the tick of the forwarded data; -1 with nothing
    std::int64_t target_tick = 0;
    std::int64_t substeps = 0;
    bool send_particle_state = false, send_fields = false, send_fluid_forces = false;
    // DEM: the state may leave out the angular velocities and forces (Advance.kinematics_only):
    // set unless a particle frame (which records them) falls at target_tick.
    bool kinematics_only = false;
    bool operator==(const Request&) const = default;
};

// Requests sent together, each forward followed by its Advance, in this order; the next batch
// starts once every node of this one has answered Advanced.
using Batch = std::vector<Request>;

// What the coordinator writes at an interval's end tick, from the data the batches asked for.
struct Outputs {
    bool particle_frame = false;  // the DEM's state into results.h5
    bool probe_sample = false;    // every probe evaluated on it (and on the CFD's fields)
    bool field_frame = false;     // the CFD's fields into results.h5
    // The DEM's state of this tick becomes the run's latest (summary.json): at tick 0, and at
    // every tick that writes particles or probes, and at end_tick.
    bool keep_state = false;
    // The field frame is written before the particles (at tick 0, where the gas's initial
    // state is computed after the particles'); elsewhere after them. It matters only to what
    // a run that fails in between leaves in results.h5.
    bool fields_first = false;
    bool operator==(const Outputs&) const = default;
};

struct Interval {
    std::int64_t from = 0, to = 0;  // ticks; the first interval has from == to == 0
    std::vector<Batch> batches;
    Outputs outputs;
};

class CouplingSchedule {
  public:
    explicit CouplingSchedule(const ScheduleSpec& spec);

    bool finished() const { return started_ && tick_ >= spec_.end_tick; }
    // The next interval; throws InternalError when finished().
    Interval next();
    // Goes on from `tick` (a checkpoint's, an interval's end): the next interval starts there,
    // as it did in the run that wrote the checkpoint.
    void resume_at(std::int64_t tick) {
        started_ = true;
        tick_ = tick;
    }
    // Whether a checkpoint is written at `tick`, an interval's end: a multiple of
    // checkpoint_interval before end_tick.
    bool checkpoint_due(std::int64_t tick) const {
        return spec_.checkpoint_interval > 0 && tick > 0 && tick < spec_.end_tick &&
               tick % spec_.checkpoint_interval == 0;
    }

  private:
    bool particle_frame_due(std::int64_t tick) const;
    bool field_frame_due(std::int64_t tick) const;
    bool probe_due(std::int64_t tick) const;
    // The CFD must send its fields at `tick`: a field frame, or a probe of the gas, is due.
    bool gas_fields_due(std::int64_t tick) const;
    Interval first() const;
    std::int64_t next_target(std::int64_t from) const;

    ScheduleSpec spec_;
    bool started_ = false;
    std::int64_t tick_ = 0;  // where the last interval yielded ended
};

}  // namespace granair::coordinator
