#include "common/config/scene_schema.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace granair::config {

namespace {

// Range builders: the brackets say which ends are included.
Range any() {
    return {};
}
Range closed(double lo, double hi) {
    return {lo, hi, false, false};
}  // [lo, hi]
Range open_closed(double lo, double hi) {
    return {lo, hi, true, false};
}  // (lo, hi]
Range at_least(double lo) {
    return {lo, std::nullopt, false, false};
}  // [lo, inf)
Range above(double lo) {
    return {lo, std::nullopt, true, false};
}  // (lo, inf)

std::vector<KeySpec> make_keys() {
    using T = ValueType;
    // clang-format off
    return {
        // path, type, unit, default (nullopt: required), range, choices; description
        {"scene.name",              T::string,  "",       "\"scene\"",     any(),                {},
         "Name of the run, used in logs and output file names."},
        {"scene.duration",          T::number,  "s",      std::nullopt,    above(0),             {},
         "Simulated time; a whole number of coupling intervals."},

        {"dem.dt",                  T::number,  "s",      std::nullopt,    open_closed(0, 0.01), {},
         "DEM time step: one tick, the unit of every interval below."},
        {"dem.gravity",             T::vec3,    "m/s^2",  "[0, 0, -9.81]", any(),                {},
         "Gravitational acceleration."},
        {"dem.particles.count",     T::integer, "",       std::nullopt,    closed(1, 1e8),       {},
         "Number of particles."},
        {"dem.particles.radius",    T::number,  "m",      std::nullopt,    open_closed(0, 1),    {},
         "Particle radius (all particles are equal spheres)."},
        {"dem.particles.density",   T::number,  "kg/m^3", std::nullopt,    open_closed(0, 1e5),  {},
         "Particle material density."},
        {"dem.particles.region.min",T::vec3,    "m",      std::nullopt,    any(),                {},
         "Lower corner of the box the particles start in (a jittered lattice)."},
        {"dem.particles.region.max",T::vec3,    "m",      std::nullopt,    any(),                {},
         "Upper corner of that box; above min in every component."},
        {"dem.particles.seed",      T::integer, "",       "1",             at_least(0),          {},
         "Seed of the initial-position jitter; equal seeds give equal runs."},

        {"gas.density",             T::number,  "kg/m^3", "1.2",           open_closed(0, 1e4),  {},
         "Gas density."},
        {"gas.viscosity",           T::number,  "Pa s",   "1.8e-5",        open_closed(0, 10),   {},
         "Gas dynamic viscosity."},
        {"gas.dt",                  T::number,  "s",      std::nullopt,    open_closed(0, 1),    {},
         "CFD time step; coupling.interval x dem.dt is a whole number of them."},
        {"gas.grid.cells",          T::int3,    "",       std::nullopt,    closed(1, 4096),      {},
         "Number of grid cells along x, y and z."},
        {"gas.grid.min",            T::vec3,    "m",      std::nullopt,    any(),                {},
         "Lower corner of the gas domain."},
        {"gas.grid.max",            T::vec3,    "m",      std::nullopt,    any(),                {},
         "Upper corner of the gas domain; above min in every component."},

        {"coupling.interval",       T::integer, "ticks",  "1",             closed(1, 1e6),       {},
         "DEM steps between exchanges with the gas."},
        {"coupling.order",          T::choice,  "",       "serial",        any(),
         {"serial", "parallel"},
         "serial: gas and particles advance one after the other; parallel: at the same time."},

        {"output.particle_interval",T::integer, "ticks",  "0",             at_least(0),          {},
         "Ticks between particle frames; 0: none. A multiple of coupling.interval."},
        {"output.field_interval",   T::integer, "ticks",  "0",             at_least(0),          {},
         "Ticks between gas field frames; 0: none. A multiple of coupling.interval."},

        {"nodes.launch",            T::choice,  "",       "spawn",         any(),
         {"spawn", "external"},
         "spawn: the coordinator starts the nodes; external: they are started separately."},
        {"nodes.transport",         T::choice,  "",       "ipc",           any(),
         {"ipc", "tcp"},
         "Transport between the coordinator and spawned nodes."},
        {"nodes.endpoint",          T::string,  "",       "\"\"",          any(),                {},
         "Where the coordinator binds; required when nodes.launch is external."},
        {"nodes.handshake_timeout", T::number,  "s",      "10",            open_closed(0, 3600), {},
         "Time for every node to say Hello and be Ready."},
        {"nodes.heartbeat_interval",T::number,  "s",      "0.2",           open_closed(0, 60),   {},
         "Time between heartbeats."},
        {"nodes.heartbeat_timeout", T::number,  "s",      "10",            open_closed(0, 3600), {},
         "Silence after which a node is dead; above heartbeat_interval."},
        {"nodes.progress_timeout",  T::number,  "s",      "30",           open_closed(0, 86400), {},
         "Time without progress after which a node is hung."},
        {"nodes.checksum_arrays",   T::choice,  "",       "auto",          any(),
         {"auto", "true", "false"},
         "Checksum bulk array frames, not only their lengths. auto: only for nodes on other "
         "hosts (bytes that stay in this host's memory cannot be corrupted in transit)."},
        {"nodes.shared_memory",     T::choice,  "",       "auto",          any(),
         {"auto", "true", "false"},
         "Send large arrays (particle states) through shared memory instead of the socket. "
         "auto: for nodes on the coordinator's host."},
    };
    // clang-format on
}

}  // namespace

std::string_view type_name(ValueType type) {
    switch (type) {
        case ValueType::number:
            return "number";
        case ValueType::integer:
            return "integer";
        case ValueType::string:
            return "string";
        case ValueType::choice:
            return "choice";
        case ValueType::vec3:
            return "vec3";
        case ValueType::int3:
            return "int3";
    }
    return "?";
}

bool Range::contains(double value) const {
    if (min && (min_open ? !(value > *min) : !(value >= *min))) return false;
    if (max && (max_open ? !(value < *max) : !(value <= *max))) return false;
    return true;
}

std::string Range::to_string() const {
    std::ostringstream text;
    if (min) {
        text << (min_open ? "(" : "[") << format_number(*min);
    } else {
        text << "(-inf";
    }
    text << ", ";
    if (max) {
        text << format_number(*max) << (max_open ? ")" : "]");
    } else {
        text << "inf)";
    }
    return text.str();
}

const std::vector<KeySpec>& scene_keys() {
    static const std::vector<KeySpec> keys = make_keys();
    return keys;
}

const std::vector<SectionSpec>& scene_sections() {
    static const std::vector<SectionSpec> sections = {
        {"scene", false, "The run as a whole."},
        {"dem", false, "The particles (DEM): time step, gravity and the initial particle set."},
        {"gas", true,
         "The gas (CFD) on a regular grid. Optional: without it, vacuum (no cfd-node)."},
        {"coupling", false, "How often and in which order the particles and the gas exchange."},
        {"output", false, "What is written to the results file, and how often."},
        {"nodes", false, "How the coordinator starts and watches the node processes."},
    };
    return sections;
}

const KeySpec* find_key(std::string_view path) {
    const auto& keys = scene_keys();
    auto it = std::find_if(keys.begin(), keys.end(),
                           [&](const KeySpec& key) { return key.path == path; });
    return it == keys.end() ? nullptr : &*it;
}

const SectionSpec* find_section(std::string_view name) {
    const auto& sections = scene_sections();
    auto it = std::find_if(sections.begin(), sections.end(),
                           [&](const SectionSpec& section) { return section.name == name; });
    return it == sections.end() ? nullptr : &*it;
}

bool is_section(std::string_view path) {
    if (path.empty()) return false;
    return std::any_of(scene_keys().begin(), scene_keys().end(), [&](const KeySpec& key) {
        return key.path.size() > path.size() && key.path.substr(0, path.size()) == path &&
               key.path[path.size()] == '.';
    });
}

std::vector<std::string> section_paths() {
    std::vector<std::string> paths;
    for (const KeySpec& key : scene_keys()) {
        for (std::size_t dot = key.path.find('.'); dot != std::string_view::npos;
             dot = key.path.find('.', dot + 1)) {
            std::string prefix(key.path.substr(0, dot));
            if (std::find(paths.begin(), paths.end(), prefix) == paths.end()) {
                paths.push_back(prefix);
            }
        }
    }
    return paths;
}

std::string format_number(double value) {
    if (std::isnan(value)) return "nan";
    if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%.12g", value);
    std::string text = buffer;
    // Shorten the exponent: "1e-05" -> "1e-5", "1e+08" -> "1e8".
    auto e = text.find('e');
    if (e != std::string::npos) {
        std::string mantissa = text.substr(0, e);
        std::string exponent = text.substr(e + 1);
        bool negative = exponent[0] == '-';
        std::size_t digits = exponent.find_first_not_of("+-0");
        exponent = digits == std::string::npos ? "0" : exponent.substr(digits);
        text = mantissa + "e" + (negative ? "-" : "") + exponent;
    }
    return text;
}

std::string_view example_scene_yaml() {
    return R"(# A box of glass beads settling in air.
scene:
  name: settling_box
  duration: 0.1             # s: 10000 ticks
dem:
  dt: 1.0e-5                # s
  gravity: [0, 0, -9.81]    # m/s^2
  particles:
    count: 1000
    radius: 0.5e-3          # m
    density: 2500           # kg/m^3
    region:
      min: [0.0, 0.0, 0.01] # m
      max: [0.02, 0.02, 0.03]
    seed: 7
gas:
  dt: 5.0e-5                # s: 2 CFD steps per coupling interval
  grid:
    cells: [10, 10, 20]
    min: [0, 0, 0]
    max: [0.02, 0.02, 0.04]
coupling:
  interval: 10              # ticks: exchange every 1e-4 s
output:
  particle_interval: 1000   # ticks: a frame every 0.01 s
  field_interval: 1000
)";
}

}  // namespace granair::config
