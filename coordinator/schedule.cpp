// The coupling schedule's intervals (schedule.hpp).
#include "coordinator/schedule.hpp"

#include <algorithm>

#include "coordinator/fault.hpp"

namespace granair::coordinator {

ScheduleSpec ScheduleSpec::of(const config::Scene& scene) {
    ScheduleSpec s;
    s.order = !scene.gas                                              ? Order::vacuum
              : scene.coupling.order == config::CouplingOrder::serial ? Order::serial
                                                                      : Order::parallel;
    s.interval = scene.coupling.interval;
    s.cfd_steps = scene.cfd_steps_per_interval;
    s.end_tick = scene.end_tick;
    s.particle_interval = scene.output.particle_interval;
    s.field_interval = scene.output.field_interval;
    s.probe_interval = scene.output.probe_interval;
    s.has_probes = !scene.output.probes.empty();
    s.checkpoint_interval = scene.output.checkpoint_interval;
    s.has_gas_probes =
        std::any_of(scene.output.probes.begin(), scene.output.probes.end(),
                    [](const auto& p) { return p.kind == config::ProbeKind::gas_pressure_in_box; });
    return s;
}

CouplingSchedule::CouplingSchedule(const ScheduleSpec& spec) : spec_(spec) {
    // Samples are taken at coupling ticks only (the scene loader checks this too).
    if (const auto k = spec_.probe_interval; k > 0 && k % spec_.interval != 0)
        throw RunError(core::detail::concat("output.probe_interval ", k,
                                            " is not a multiple of coupling.interval ",
                                            spec_.interval));
}

bool CouplingSchedule::particle_frame_due(std::int64_t t) const {
    const auto k = spec_.particle_interval;
    return k > 0 && (t % k == 0 || t == spec_.end_tick);
}

bool CouplingSchedule::field_frame_due(std::int64_t t) const {
    const auto k = spec_.field_interval;
    return spec_.order != ScheduleSpec::Order::vacuum && k > 0 &&
           (t % k == 0 || t == spec_.end_tick);
}

bool CouplingSchedule::probe_due(std::int64_t t) const {
    const auto k = spec_.probe_interval;
    return k > 0 && spec_.has_probes && t % k == 0;
}

bool CouplingSchedule::gas_fields_due(std::int64_t t) const {
    return field_frame_due(t) || (probe_due(t) && spec_.has_gas_probes);
}

Interval CouplingSchedule::first() const {
    Interval iv;
    Request dem;
    dem.node = v1::ROLE_DEM;
    dem.send_particle_state = true;
    dem.kinematics_only = !particle_frame_due(0);
    iv.batches.push_back({dem});
    const bool gas = spec_.order != ScheduleSpec::Order::vacuum;
    if (gas) {
        Request cfd;
        cfd.node = v1::ROLE_CFD;
        cfd.forward = Forward::particle_state;
        cfd.forward_tick = 0;
        cfd.send_fields = gas_fields_due(0);
        cfd.send_fluid_forces = true;
        iv.batches.push_back({cfd});
    }
    iv.outputs.particle_frame = particle_frame_due(0);
    iv.outputs.probe_sample = probe_due(0);
    iv.outputs.field_frame = field_frame_due(0);
    iv.outputs.keep_state = true;
    iv.outputs.fields_first = gas;
    return iv;
}

std::int64_t CouplingSchedule::next_target(std::int64_t t) const {
    if (spec_.order != ScheduleSpec::Order::vacuum) return t + spec_.interval;
    const std::int64_t chunk = std::max<std::int64_t>(spec_.interval, spec_.end_tick / 200);
    std::int64_t target = std::min(spec_.end_tick, t + chunk);
    for (const auto k : {spec_.particle_interval, spec_.has_probes ? spec_.probe_interval : 0,
                         spec_.checkpoint_interval})
        if (k > 0) target = std::min(target, (t / k + 1) * k);
    return target;
}

Interval CouplingSchedule::next() {
    if (finished()) throw InternalError("the coupling schedule has no interval after its end");
    if (!started_) {
        started_ = true;
        return first();
    }
    Interval iv;
    iv.from = tick_;
    iv.to = next_target(tick_);
    const std::int64_t t = iv.from, target = iv.to;
    iv.outputs.particle_frame = particle_frame_due(target);
    iv.outputs.probe_sample = probe_due(target);
    iv.outputs.field_frame = field_frame_due(target);
    // The DEM's state, at output and probe ticks and at the end (for the summary).
    const bool state =
        iv.outputs.particle_frame || iv.outputs.probe_sample || target == spec_.end_tick;
    iv.outputs.keep_state = state;
    if (spec_.order == ScheduleSpec::Order::vacuum) {
        Request dem;
        dem.node = v1::ROLE_DEM;
        dem.target_tick = target;
        dem.substeps = target - t;
        dem.send_particle_state = state;
        dem.kinematics_only = state && !iv.outputs.particle_frame;
        iv.batches.push_back({dem});
    } else {
        // With gas the DEM sends its state every interval (the gas maps it onto its grid) and
        // the gas sends the fluid forces for the next.
        const bool serial = spec_.order == ScheduleSpec::Order::serial;
        Request dem;
        dem.node = v1::ROLE_DEM;
        dem.forward = Forward::fluid_forces;
        dem.forward_tick = t;
        dem.target_tick = target;
        dem.substeps = spec_.interval;
        dem.send_particle_state = true;
        dem.kinematics_only = !iv.outputs.particle_frame;
        Request cfd;
        cfd.node = v1::ROLE_CFD;
        cfd.forward = Forward::particle_state;
        cfd.forward_tick = serial ? target : t;
        cfd.target_tick = target;
        cfd.substeps = spec_.cfd_steps;
        cfd.send_fields = gas_fields_due(target);
        cfd.send_fluid_forces = true;
        if (serial) {
            iv.batches.push_back({dem});
            iv.batches.push_back({cfd});
        } else {
            iv.batches.push_back({dem, cfd});
        }
    }
    tick_ = target;
    return iv;
}

}  // namespace granair::coordinator
