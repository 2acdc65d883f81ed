// results.h5 frames and probe series, summary.json and the fill ratio (recorder.hpp).
#include "coordinator/recorder.hpp"

#include <algorithm>
#include <filesystem>

#include "common/core/check.hpp"
#include "common/core/log.hpp"
#include "common/messaging/names.hpp"
#include "coordinator/fault.hpp"
#include "coordinator/scene_to_setup.hpp"
#include "granair/v1/exchange.pb.h"

namespace granair::coordinator {
namespace {

namespace arrays = messaging::arrays;
using messaging::Message;

io::ProbeSeriesKind series_kind(config::ProbeKind kind) {
    switch (kind) {
        case config::ProbeKind::mean_velocity_in_box:
            return io::ProbeSeriesKind::mean_velocity_in_box;
        case config::ProbeKind::particle:
            return io::ProbeSeriesKind::particle;
        case config::ProbeKind::gas_pressure_in_box:
            return io::ProbeSeriesKind::gas_pressure_in_box;
        default:
            return io::ProbeSeriesKind::count_in_box;
    }
}

io::ProbeSample probe_sample(std::int64_t tick, double time, const ProbeValue& v) {
    io::ProbeSample s;
    s.tick = tick;
    s.time = time;
    s.count = v.count;
    s.mass = v.mass;
    s.pressure = v.pressure;
    s.mean_velocity = v.mean_velocity;
    s.position = v.position;
    s.velocity = v.velocity;
    return s;
}

double box_volume(const config::Output& output, const std::string& probe) {
    for (const auto& p : output.probes)
        if (p.name == probe) return (p.region.max - p.region.min).prod();
    return 0.0;
}

}  // namespace

// A write to results.h5 that failed (a full disk: ENOSPC; the file-size limit: EFBIG) ends
// the run as "output_failed"; what was flushed before stays readable.
template <typename Write>
void Recorder::write_results(std::int64_t tick, const char* what, Write&& write) {
    core::check(!output_failed_, "results.h5 failed earlier; nothing more is written to it");
    try {
        write();
    } catch (const RunError&) {
        throw;
    } catch (const std::exception& e) {
        output_failed_ = true;
        std::string reason = e.what();  // HDF5's message of a failed write spans lines
        std::replace(reason.begin(), reason.end(), '\n', ' ');
        throw RunError(core::detail::concat("writing the ", what, " of tick ", tick, " to ",
                                            out_dir_, "/results.h5 failed: ", reason,
                                            " (the file keeps what was written before)"),
                       "output_failed");
    }
}

std::optional<SummaryData::FillRatio> fill_ratio(const config::Output& output,
                                                 const ProbeValue* die_latest,
                                                 const ProbeValue* bulk_first) {
    if (output.fill_die_probe.empty() || !die_latest || !bulk_first) return std::nullopt;
    SummaryData::FillRatio f;
    f.die_mass_kg = die_latest->mass;
    f.die_volume_m3 = box_volume(output, output.fill_die_probe);
    f.bulk_density_kg_m3 = bulk_first->mass / box_volume(output, output.fill_bulk_probe);
    if (!(f.bulk_density_kg_m3 > 0)) return std::nullopt;
    f.value = f.die_mass_kg / (f.die_volume_m3 * f.bulk_density_kg_m3);
    return f;
}

core::Vec3 mean_position(std::span<const double> xyz) {
    core::Vec3 mean = core::Vec3::Zero();
    const std::size_t np = xyz.size() / 3;
    for (std::size_t i = 0; i < np; ++i)
        mean += core::Vec3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    if (np) mean /= static_cast<double>(np);
    return mean;
}

io::ProbeSeriesSpec series_spec(const config::ProbeScene& probe) {
    io::ProbeSeriesSpec spec;
    spec.name = probe.name;
    spec.kind = series_kind(probe.kind);
    spec.region_min = probe.region.min;
    spec.region_max = probe.region.max;
    spec.particle_id = probe.particle_id;
    return spec;
}

Recorder::Recorder(const config::Scene& scene, std::string out_dir)
    : scene_(scene), out_dir_(std::move(out_dir)), lost_(scene) {}

void Recorder::open() {
    std::error_code ec;
    std::filesystem::create_directories(out_dir_, ec);
    core::check(!ec, "cannot create the output directory '", out_dir_, "': ", ec.message());
    write_results(0, "header", [&] { results_ = std::make_unique<io::ResultsWriter>(out_dir_); });
}

void Recorder::particles(std::int64_t tick, const Message& m, bool frame, bool probes,
                         const Message* gas_fields) {
    const auto ps = m.parse<v1::ParticleState>();
    const auto count = static_cast<std::int64_t>(ps.count());
    io::ParticleFrameView f;
    f.tick = tick;
    f.time = static_cast<double>(tick) * scene_.dem.dt;
    f.count = ps.count();
    f.id = m.array(arrays::id, v1::UINT64, 1, count).as_u64().data();
    f.position = m.array(arrays::position, v1::FLOAT64, 3, count).as_f64().data();
    f.velocity = m.array(arrays::velocity, v1::FLOAT64, 3, count).as_f64().data();
    // A frame's state has the angular velocities; another may leave them out (kinematics_only).
    if (frame || m.find(arrays::angular_velocity))
        f.angular_velocity =
            m.array(arrays::angular_velocity, v1::FLOAT64, 3, count).as_f64().data();
    f.radius = m.array(arrays::radius, v1::FLOAT64, 1, count).as_f64().data();
    if (m.find(arrays::force))
        f.force = m.array(arrays::force, v1::FLOAT64, 3, count).as_f64().data();
    if (frame) write_results(tick, "particle frame", [&] { results_->write_particles(f); });
    last_state_ = m;
    lost_.check(tick, f.time, m.array(arrays::id, v1::UINT64, 1, count).as_u64(),
                m.array(arrays::position, v1::FLOAT64, 3, count).as_f64());
    if (probes) {
        const ParticleArrays state{m.array(arrays::id, v1::UINT64, 1, count).as_u64(),
                                   m.array(arrays::position, v1::FLOAT64, 3, count).as_f64(),
                                   m.array(arrays::velocity, v1::FLOAT64, 3, count).as_f64(),
                                   m.array(arrays::radius, v1::FLOAT64, 1, count).as_f64()};
        sample_probes(tick, f.time, state, gas_fields);
    }
    if (frame) flush_probes();  // a frame on disk comes with every sample up to its tick
}

// Evaluates every probe on the state of `tick`, keeps the samples for results.h5 (written by
// flush_probes: when kProbeFlushInterval of wall time has passed since the last write, at every
// frame, checkpoint and the end) and the latest values for summary.json.
void Recorder::sample_probes(std::int64_t tick, double time, const ParticleArrays& state,
                             const Message* gas_fields) {
    std::vector<ProbeValue> values;
    values.reserve(scene_.output.probes.size());
    for (const auto& probe : scene_.output.probes) {
        try {
            if (probe.kind == config::ProbeKind::gas_pressure_in_box) {
                core::check(gas_fields != nullptr, "probe '", probe.name,
                            "': no gas fields at tick ", tick);
                const auto g = gas_grid(scene_);
                values.push_back(evaluate_gas_probe(
                    probe, g,
                    gas_fields->array(arrays::pressure, v1::FLOAT64, 1, g.count()).as_f64()));
                continue;
            }
            values.push_back(evaluate_probe(probe, state, scene_.dem.particles.density));
        } catch (const core::Error& e) {
            throw RunError(core::detail::concat(e.what(), " at tick ", tick));
        }
    }
    pending_.resize(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
        const auto& probe = scene_.output.probes[i];
        probe_latest_[probe.name] = {probe.name, tick, time, values[i]};
        if (tick == 0) probe_first_[probe.name] = {probe.name, tick, time, values[i]};
        pending_[i].push_back(probe_sample(tick, time, values[i]));
    }
    pending_tick_ = tick;
    if (std::chrono::steady_clock::now() - last_probe_flush_ >= kProbeFlushInterval) flush_probes();
}

void Recorder::flush_probes() {
    last_probe_flush_ = std::chrono::steady_clock::now();
    if (!results_ || output_failed_ || pending_tick_ < 0) return;
    write_results(pending_tick_, "probe samples", [&] {
        for (std::size_t i = 0; i < pending_.size(); ++i)
            results_->append_probes(series_spec(scene_.output.probes[i]), pending_[i]);
        results_->flush();
    });
    for (auto& samples : pending_)
        samples.clear();
    pending_tick_ = -1;
}

void Recorder::fields(std::int64_t tick, const Message& gas_fields) {
    const auto g = gas_grid(scene_);
    io::FieldFrameView f;
    f.tick = tick;
    f.time = static_cast<double>(tick) * scene_.dem.dt;
    for (int a = 0; a < 3; ++a)
        f.cells[a] = g.cells[a];
    f.origin = g.origin;
    f.spacing = g.spacing;
    for (const auto& a : gas_fields.arrays) {
        if (a.descriptor().dtype() != v1::FLOAT64 ||
            a.count() != static_cast<std::uint64_t>(g.count()))
            continue;
        f.fields.push_back({a.name(), static_cast<int>(a.components()), a.as_f64().data()});
    }
    write_results(tick, "field frame", [&] { results_->write_fields(f); });
    flush_probes();
}

void Recorder::close() {
    if (!results_ || output_failed_) return;  // after a failed write, flushing fails again
    try {
        flush_probes();
        results_->close();
    } catch (const std::exception& e) {
        core::log_error(e.what());
    }
}

std::optional<SummaryData::FillRatio> Recorder::fill_ratio() const {
    const auto& o = scene_.output;
    const auto die = probe_latest_.find(o.fill_die_probe);
    const auto bulk = probe_first_.find(o.fill_bulk_probe);
    return coordinator::fill_ratio(o, die == probe_latest_.end() ? nullptr : &die->second.value,
                                   bulk == probe_first_.end() ? nullptr : &bulk->second.value);
}

void Recorder::write_summary(SummaryData d) const {
    if (last_state_) {
        d.mean_position =
            mean_position(last_state_->array(arrays::position, v1::FLOAT64, 3).as_f64());
        d.final_tick = last_state_->parse<v1::ParticleState>().tick();
    }
    for (const auto& probe : scene_.output.probes)
        if (auto it = probe_latest_.find(probe.name); it != probe_latest_.end())
            d.probes.push_back(it->second);
    d.fill_ratio = fill_ratio();
    d.lost_particles = lost_.summary();
    d.results_file = results_ ? results_->h5_path() : "";
    try {
        write_summary_json(out_dir_ + "/summary.json", d);
    } catch (const std::exception& e) {
        core::log_error("summary.json was not written: ", e.what());
    }
}

}  // namespace granair::coordinator
