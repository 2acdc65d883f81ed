// schedule.hpp: dem.dt against the contact duration, and the schedule of the intervals.
#include "common/config/schedule.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "common/config/format.hpp"
#include "common/config/radius_words.hpp"
#include "common/config/scene_schema.hpp"
#include "common/core/time_step.hpp"

namespace granair::config {

std::optional<std::int64_t> whole_multiple(double ratio) {
    if (!(ratio >= 0.5 && ratio < 9.0e15)) return std::nullopt;
    auto n = std::llround(ratio);
    if (std::abs(ratio - static_cast<double>(n)) > kScheduleTolerance * static_cast<double>(n)) {
        return std::nullopt;
    }
    return n;
}

namespace {

std::string format_ratio(double ratio) {
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%.12g", ratio);
    return buffer;
}

std::string tolerance_note() {
    return " (to a relative " + format_number(kScheduleTolerance) + ")";
}

// "dem.dt = 1e-5 s", and which rule chose it when the file said auto.
std::string dt_text(const Scene& scene) {
    return "dem.dt = " + format_number(scene.dem.dt) + " s" +
           (scene.dem.dt_auto
                ? " (auto: t_c/" + format_number(scene.dem.steps_per_contact) + " rounded down)"
                : "");
}

// `value` (> 0) rounded down to 3 significant digits, written: a bound one can use.
std::string format_down(double value) {
    const double scale = std::pow(10.0, std::floor(std::log10(value)) - 2);
    return format_number(std::floor(value / scale * (1 + 1e-12)) * scale, 3);
}

// dem.dt's largest value (the top of its range in the schema): auto never exceeds it.
double largest_dt() {
    return scene_schema().find_key("dem.dt")->range.max.value();
}

}  // namespace

void resolve_time_step(const Document& document, Scene& scene) {
    const ParticleSet& p = scene.dem.particles;
    const double r = p.min_radius();
    const double m = 4.0 / 3.0 * std::numbers::pi * r * r * r * p.density;
    const ContactPairing& pp = scene.dem.contact.particle_particle;
    const ContactPairing& pw = scene.dem.contact.particle_wall;
    const core::ShortestContact shortest =
        core::shortest_contact({pp.stiffness, pp.restitution}, {pw.stiffness, pw.restitution}, m);
    const bool wall = shortest.against_wall;
    const double t_c = shortest.duration;
    // A radius so small that the mass or the contact duration underflows (1e-200 m: m = 0 kg)
    // leaves no time step to check or choose.
    if (!(m > 0 && std::isfinite(m) && t_c > 0 && std::isfinite(t_c))) {
        fail(document.place_of("dem.particles.radius"), "dem.particles.radius",
             (p.coarse_grain == 1 ? format_number(r) + " m"
                                  : parcel_radius_words(p, "dem.particles.radius", r)) +
                 " with dem.particles.density = " + format_number(p.density) + " kg/m^3 gives a " +
                 body_word(p) + " mass of " + format_number(m) + " kg and a contact duration of " +
                 format_number(t_c) + " s: no time step can resolve it");
    }

    if (scene.dem.dt_auto) {
        scene.dem.dt =
            std::min(core::auto_time_step(t_c, scene.dem.steps_per_contact), largest_dt());
        if (!(scene.dem.dt > 0))
            fail(document.place_of("dem.dt"), "dem.dt",
                 "auto gives " + format_number(scene.dem.dt) +
                     " s for t_c = " + format_number(t_c) + " s (" +
                     (p.coarse_grain == 1 ? "dem.particles.radius " + format_number(r) + " m"
                                          : parcel_radius_words(p, "dem.particles.radius", r)) +
                     "): not a usable step");
        return;
    }
    if (core::within_time_step_limit(scene.dem.dt, t_c)) return;
    const double limit = core::max_time_step(t_c);
    const std::string pairing = wall ? "particle_wall" : "particle_particle";
    const std::string who = wall ? "the lightest particle against a wall (r = "
                                 : "two of the lightest particles in contact (r = ";
    const std::string mass = wall ? " kg, m_eff = m; t_c = " : " kg each, m_eff = m/2; t_c = ";
    const std::string bound = format_down(limit);
    fail(document.place_of_pair("dem.dt", "dem.contact." + pairing + ".stiffness"), "dem.dt",
         format_number(scene.dem.dt) + " s exceeds t_c/" + format_number(core::kDtLimitDivisor) +
             " = " + bound + " s, the limit for " + who + format_number(r, 3) + " m, m = " +
             format_number(m, 3) + mass + format_number(t_c, 3) + " s with dem.contact." + pairing +
             (p.coarse_grain > 1 ? ", the parcels of dem.coarse_grain " +
                                       format_number(p.coarse_grain) + " and their stiffness"
                                 : std::string()) +
             (scene.dem.contact.stiffness_scale < 1
                  ? ", the stiffness x dem.contact.stiffness_scale " +
                        format_number(scene.dem.contact.stiffness_scale)
                  : std::string()) +
             "); use at most " + bound + " s or 'auto' (t_c/" +
             format_number(core::kDtAutoDivisor) + ")");
}

void check_schedule(const Document& document, Scene& scene) {
    const double dt = scene.dem.dt;
    const double ticks = scene.duration / dt;
    constexpr double kMaxTicks = 1e15;
    if (ticks > kMaxTicks) {
        fail(document.place_of_pair("scene.duration", "dem.dt"), "scene.duration",
             format_number(scene.duration) + " s is " + format_ratio(ticks) + " ticks of " +
                 dt_text(scene) + ", more than " + format_number(kMaxTicks));
    }
    // The settle runs settle_time / dem.dt DEM steps before tick 0, under the same bound as the
    // run's ticks: 1e300 s would overflow the step counter and settle for nothing.
    const double settle_steps = scene.dem.particles.settle_time / dt;
    if (settle_steps > kMaxTicks) {
        fail(document.place_of_pair("dem.particles.settle_time", "dem.dt"),
             "dem.particles.settle_time",
             format_number(scene.dem.particles.settle_time) + " s is " +
                 format_ratio(settle_steps) + " steps of " + dt_text(scene) + ", more than " +
                 format_number(kMaxTicks));
    }
    auto end_tick = whole_multiple(ticks);
    if (!end_tick) {
        double n = std::max(1.0, std::round(ticks));
        fail(document.place_of_pair("scene.duration", "dem.dt"), "scene.duration",
             format_number(scene.duration) + " s is not a whole number of " + dt_text(scene) +
                 " steps (ratio " + format_ratio(ticks) + ")" + tolerance_note() +
                 "; e.g. scene.duration = " + format_number(n * dt) + " s");
    }
    scene.end_tick = *end_tick;

    const std::int64_t interval = scene.coupling.interval;
    if (scene.end_tick % interval != 0) {
        std::int64_t below = scene.end_tick / interval * interval;
        std::int64_t above = below + interval;
        std::string suggestion =
            below > 0 ? format_number(static_cast<double>(below) * dt) + " s or " : "";
        suggestion += format_number(static_cast<double>(above) * dt) + " s";
        fail(document.place_of_pair("scene.duration", "coupling.interval"), "scene.duration",
             format_number(scene.duration) + " s is " + std::to_string(scene.end_tick) +
                 " ticks of " + dt_text(scene) + ", not a multiple of coupling.interval = " +
                 std::to_string(interval) + " ticks; e.g. scene.duration = " + suggestion);
    }

    scene.cfd_steps_per_interval = 0;
    if (scene.gas) {
        const double interval_s = static_cast<double>(interval) * dt;
        const double gas_dt = scene.gas->dt;
        const double ratio = interval_s / gas_dt;
        const std::string product = "coupling.interval x dem.dt = " + std::to_string(interval) +
                                    " x " + format_number(dt) +
                                    " s = " + format_number(interval_s) + " s" +
                                    (scene.dem.dt_auto ? " (dem.dt: auto)" : "");
        auto steps = whole_multiple(ratio);
        if (!steps && ratio < 1) {
            fail(document.place_of_pair("gas.dt", "coupling.interval"), "gas.dt",
                 format_number(gas_dt) + " s is longer than one coupling interval: " + product);
        }
        if (!steps) {
            double more = std::ceil(ratio);
            fail(document.place_of_pair("gas.dt", "coupling.interval"), "gas.dt",
                 product + " is not a whole multiple of gas.dt = " + format_number(gas_dt) +
                     " s (ratio " + format_ratio(ratio) + ")" + tolerance_note() +
                     "; e.g. gas.dt = " + format_number(interval_s / more) + " s (" +
                     format_number(more) + " steps per interval)");
        }
        scene.cfd_steps_per_interval = *steps;
    }

    const std::pair<const char*, std::int64_t> outputs[] = {
        {"output.particle_interval", scene.output.particle_interval},
        {"output.field_interval", scene.output.field_interval},
        {"output.probe_interval", scene.output.probe_interval},
        {"output.checkpoint_interval", scene.output.checkpoint_interval},
    };
    for (const auto& [key, every] : outputs) {
        if (every % interval != 0) {
            fail(document.place_of_pair(key, "coupling.interval"), key,
                 std::to_string(every) + " ticks is not a multiple of coupling.interval = " +
                     std::to_string(interval) + " ticks (0 turns this output off)");
        }
    }
}

}  // namespace granair::config
