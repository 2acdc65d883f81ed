// summary.json from a SummaryData (summary.hpp).
#include "coordinator/summary.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "common/config/scene_choices.hpp"
#include "common/core/check.hpp"
#include "common/core/time_step.hpp"
#include "common/messaging/names.hpp"

namespace granair::coordinator {

std::vector<std::pair<std::string, std::string>> models_of(const config::Scene& scene) {
    std::vector<std::pair<std::string, std::string>> m;
    const auto on = [](bool b) { return std::string(b ? "on" : "off"); };
    const auto name = [](auto option) { return std::string(core::option_name(option)); };
    if (scene.dem.liggghts.empty()) {
        m.emplace_back("contact", messaging::models::contact_hooke_history);
        m.emplace_back("dashpot", name(scene.dem.contact.dashpot));
    } else {
        m.emplace_back("contact", "liggghts_deck");
    }
    m.emplace_back("gas", on(scene.gas.has_value()));
    if (scene.gas) {
        const config::GasScene& gas = *scene.gas;
        const bool two_way = scene.coupling.feedback == config::Feedback::two_way;
        m.emplace_back("feedback", name(scene.coupling.feedback));
        m.emplace_back("drag", scene.coupling.drag ? name(gas.drag_law) : "off");
        m.emplace_back("pressure_gradient", on(scene.coupling.pressure_gradient));
        m.emplace_back("fluid_force", name(scene.dem.fluid_force));
        m.emplace_back("void_fraction", two_way ? name(gas.void_fraction_model) : "off");
        if (two_way) m.emplace_back("continuity", name(gas.continuity));
        const auto immersed = std::count_if(scene.dem.walls.begin(), scene.dem.walls.end(),
                                            [](const config::WallScene& w) { return w.gas; });
        m.emplace_back("immersed_walls", std::to_string(immersed));
        if (immersed > 0) m.emplace_back("immersed_forcing", name(gas.immersed_forcing));
        const auto particle_only = static_cast<std::ptrdiff_t>(scene.dem.walls.size()) - immersed;
        if (particle_only > 0) m.emplace_back("particle_walls", std::to_string(particle_only));
    }
    if (scene.dem.particles.coarse_grain > 1) {
        std::ostringstream l;
        l << scene.dem.particles.coarse_grain;
        m.emplace_back("coarse_grain", l.str());
    }
    std::string axes;
    for (std::size_t a = 0; a < 3; ++a)
        if (scene.dem.periodic[a].on) axes += "xyz"[a];
    if (!axes.empty()) m.emplace_back("periodic", axes);
    return m;
}

std::string knobs_of(const config::Scene& scene) {
    using nlohmann::json;
    const auto name = [](auto option) { return std::string(core::option_name(option)); };
    const config::DemScene& dem = scene.dem;
    const config::ParticleSet& p = dem.particles;
    const double r = p.min_radius();
    const double m = 4.0 / 3.0 * std::numbers::pi * r * r * r * p.density;
    const config::ContactPairing& pp = dem.contact.particle_particle;
    const config::ContactPairing& pw = dem.contact.particle_wall;
    const double t_c =
        core::shortest_contact({pp.stiffness, pp.restitution}, {pw.stiffness, pw.restitution}, m)
            .duration;
    json k;
    k["scene.fidelity"] = name(scene.fidelity);
    k["dem.dt"] = dem.dt;
    k["dem.dt_over_contact_duration"] = dem.dt / t_c;
    if (dem.dt_auto) k["dem.steps_per_contact"] = dem.steps_per_contact;
    k["dem.contact.stiffness_scale"] = dem.contact.stiffness_scale;
    k["dem.coarse_grain"] = p.coarse_grain;
    k["dem.threads"] = dem.threads;
    k["dem.thread_team"] = dem.load_balance == config::LoadBalance::work
                               ? name(config::ThreadTeam::fixed)
                               : name(dem.thread_team);
    k["coupling.interval"] = scene.coupling.interval;
    k["coupling.order"] = name(scene.coupling.order);
    if (scene.gas) {
        const config::GasScene& gas = *scene.gas;
        k["dem.fluid_force"] = name(dem.fluid_force);
        k["gas.grid.cells"] = {gas.grid.cells[0], gas.grid.cells[1], gas.grid.cells[2]};
        k["gas.cell_over_diameter"] = gas.grid.spacing().minCoeff() / (2 * p.max_radius());
        k["gas.void_fraction.model"] = name(gas.void_fraction_model);
        k["gas.drag"] = name(gas.drag_law);
        k["gas.pressure_tolerance"] = gas.pressure_tolerance;
    }
    return k.dump();
}

void write_summary_json(const std::string& path, const SummaryData& d) {
    using nlohmann::json;
    json j;
    j["status"] = d.status;
    if (!d.error.empty()) j["error"] = d.error;
    j["run_id"] = d.run_id;
    j["scene"] = d.scene;
    j["scene_file"] = d.scene_file;
    j["scene_includes"] = json::object();
    for (const auto& [section, file] : d.scene_includes)
        j["scene_includes"][section] = file;
    j["sim_time_target_s"] = d.sim_time_target_s;
    j["sim_time_reached_s"] = d.sim_time_reached_s;
    j["ticks_reached"] = d.ticks_reached;
    j["wall_time_s"] = d.wall_time_s;
    j["coupling"] = {{"order", d.coupling_order},
                     {"interval", d.coupling_interval},
                     {"cfd_steps_per_interval", d.cfd_steps_per_interval}};
    json particles = {{"count", d.particle_count}};
    if (d.final_tick >= 0) particles["final_tick"] = d.final_tick;
    if (d.coarse_grain > 1) {
        particles["coarse_grain"] = d.coarse_grain;
        particles["represents"] = static_cast<double>(d.particle_count) * d.coarse_grain *
                                  d.coarse_grain * d.coarse_grain;
    }
    if (d.mean_position)
        particles["mean_position"] = {d.mean_position->x(), d.mean_position->y(),
                                      d.mean_position->z()};
    j["particles"] = particles;
    const LostSummary& lost = d.lost_particles;
    j["lost_particles"] = {{"latest", lost.latest},
                           {"most", lost.most},
                           {"outside_domain", lost.outside_domain},
                           {"inside_wall", lost.inside_wall}};
    if (lost.first_tick >= 0) j["lost_particles"]["first_tick"] = lost.first_tick;
    j["results_file"] = d.results_file;
    const auto vec = [](const core::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); };
    json probes = json::object();
    for (const auto& p : d.probes) {
        json e = {{"kind", probe_kind_name(p.value.kind)}, {"tick", p.tick}, {"time", p.time}};
        switch (p.value.kind) {
            case config::ProbeKind::count_in_box:
                e["count"] = p.value.count;
                e["mass"] = p.value.mass;
                break;
            case config::ProbeKind::mean_velocity_in_box:
                e["count"] = p.value.count;
                e["mean_velocity"] = vec(p.value.mean_velocity);
                break;
            case config::ProbeKind::particle:
                e["position"] = vec(p.value.position);
                e["velocity"] = vec(p.value.velocity);
                break;
            case config::ProbeKind::gas_pressure_in_box:
                e["count"] = p.value.count;
                e["pressure"] = p.value.pressure;
                break;
        }
        probes[p.name] = e;
    }
    j["probes"] = probes;
    if (d.fill_ratio)
        j["fill_ratio"] = {{"value", d.fill_ratio->value},
                           {"die_mass_kg", d.fill_ratio->die_mass_kg},
                           {"die_volume_m3", d.fill_ratio->die_volume_m3},
                           {"bulk_density_kg_m3", d.fill_ratio->bulk_density_kg_m3}};
    j["models"] = json::object();
    for (const auto& [model, what] : d.models)
        j["models"][model] = what;
    j["knobs"] = d.knobs_json.empty() ? json::object() : json::parse(d.knobs_json);
    j["scene_warnings"] = json::array();
    for (const config::SceneWarning& w : d.scene_warnings)
        j["scene_warnings"].push_back({{"rule", w.rule}, {"keys", w.keys}, {"message", w.message}});
    const auto& c = d.coordinator;
    j["coordinator"] = {
        {"messages_sent", c.messages_sent}, {"messages_received", c.messages_received},
        {"bytes_sent", c.bytes_sent},       {"bytes_received", c.bytes_received},
        {"messaging_s", c.messaging_s},     {"serialization_s", c.serialization_s}};
    j["nodes"] = json::array();
    for (const auto& n : d.nodes) {
        json e = {{"name", n.name},
                  {"role", n.role},
                  {"pid", n.pid},
                  {"host", n.host},
                  {"software", n.software},
                  {"compute_s", n.compute_s},
                  {"steps", n.steps},
                  {"coordinator_messages_to", n.coordinator_messages_to},
                  {"coordinator_messages_from", n.coordinator_messages_from}};
        if (!n.exit.empty()) e["exit"] = n.exit;
        if (n.counters) {
            const auto& k = *n.counters;
            e["compute_s"] = k.compute_s();
            e["steps"] = k.steps();
            e["messages_sent"] = k.messages_sent();
            e["messages_received"] = k.messages_received();
            e["bytes_sent"] = k.bytes_sent();
            e["bytes_received"] = k.bytes_received();
            e["messaging_s"] = k.messaging_s();
            e["serialization_s"] = k.serialization_s();
            e["wall_s"] = k.wall_s();
        }
        j["nodes"].push_back(e);
    }
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp);
        core::check(out.good(), "cannot write '", tmp, "': ", std::strerror(errno));
        out << j.dump(2) << "\n";
        out.close();  // a full disk shows when the buffer is written out, here
        if (out.fail()) {
            const int err = errno;
            std::remove(tmp.c_str());
            throw core::Error("cannot write '" + tmp + "': " + std::strerror(err));
        }
    }
    core::check(std::rename(tmp.c_str(), path.c_str()) == 0, "cannot rename '", tmp, "' to '", path,
                "'");
}

}  // namespace granair::coordinator
