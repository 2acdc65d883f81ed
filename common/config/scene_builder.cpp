// scene_builder.hpp: the Scene from the validated values, and the checks between keys.
#include "common/config/scene_builder.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "common/config/cell_size_rule.hpp"
#include "common/config/format.hpp"
#include "common/config/node_files.hpp"
#include "common/config/positions_file.hpp"
#include "common/config/scene_choices.hpp"
#include "common/config/schedule.hpp"

namespace granair::config {

namespace {

// ---- Checks shared by the sections ---------------------------------------------------------

// `box` (written as `prefix`.min and `prefix`.max) has min below max in every component.
void check_box(const Document& document, const std::string& prefix, const Box& box) {
    for (int i = 0; i < 3; ++i) {
        if (box.min[i] < box.max[i]) continue;
        fail(document.place_of_pair(prefix + ".max", prefix + ".min"), prefix,
             "min " + format_vec(box.min) + " must be below max " + format_vec(box.max) +
                 " in every component, but " + kAxis[i] + ": " + format_number(box.min[i]) +
                 " >= " + format_number(box.max[i]) + " (m)");
    }
}

// Refuses an empty name and one already taken in the same list (`seen`: name -> key).
void check_name(const Document& document, const std::string& key, const std::string& name,
                std::map<std::string, std::string>& seen) {
    if (name.empty()) fail(document.place_of(key), key, "must not be empty");
    auto [first, fresh] = seen.emplace(name, key);
    if (fresh) return;
    const Place where = document.place_of(first->second);
    fail(document.place_of(key), key,
         "'" + name + "' is already the name of " + parent_of(first->second) +
             (where.line > 0 ? " (line " + std::to_string(where.line) + ")" : "") +
             "; names must be unique");
}

// A probe's name is the name of its HDF5 group /series/<name>: '/' would nest groups, '.' and
// '..' name the group itself or its parent, and control characters print badly in messages.
void check_series_name(const Document& document, const std::string& key, const std::string& name) {
    const bool plain = std::all_of(name.begin(), name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
    });
    if (plain && name != "." && name != "..") return;
    fail(document.place_of(key), key,
         "'" + name +
             "' is not a series name: use letters, digits, '_', '-' and '.' (not '.' "
             "or '..' alone)");
}

void check_nonzero(const Document& document, const std::string& key, const Vec3& v) {
    if (v.x() != 0 || v.y() != 0 || v.z() != 0) return;
    fail(document.place_of(key), key, format_vec(v) + " is zero; it gives a direction");
}

// ---- dem -----------------------------------------------------------------------------------

ContactPairing contact_pairing(const Values& values, const std::string& prefix) {
    return {values.number(prefix + ".stiffness"), values.number(prefix + ".restitution"),
            values.number(prefix + ".friction"), values.number(prefix + ".tangential_stiffness")};
}

// The parcels of dem.coarse_grain l (docs/coarse-graining.md): the scene's count / l^3 rounded
// to the nearest whole number, at least 1, of l times its radii (so each weighs l^3 particles).
void make_parcels(const Document& document, ParticleSet& particles) {
    const double l = particles.coarse_grain;
    particles.particle_count = particles.count;
    if (l == 1) return;
    const double parcels = std::round(static_cast<double>(particles.count) / (l * l * l));
    if (parcels < 1)
        fail(document.place_of_pair("dem.particles.count", "dem.coarse_grain"),
             "dem.particles.count",
             std::to_string(particles.count) + " particles make no parcel of dem.coarse_grain " +
                 format_number(l) + " (" + format_number(l * l * l) +
                 " particles each): lower dem.coarse_grain or raise the count");
    particles.count = static_cast<std::int64_t>(parcels);
    particles.radius *= l;
    particles.radius_max *= l;
}

// The largest ratio the scene allows: a parcel (diameter 2 l r_max) must fit the region the
// particles are filled into along every axis, or the fill cannot place one.
void check_parcels_fit(const Document& document, const ParticleSet& particles) {
    const double l = particles.coarse_grain;
    if (l == 1) return;
    const Vec3 extent = particles.region.max - particles.region.min;
    const double narrowest = extent.minCoeff();
    const double diameter = 2 * particles.max_radius();  // of a parcel: l times the scene's
    if (diameter <= narrowest) return;
    fail(document.place_of_pair("dem.coarse_grain", "dem.particles.region.min"), "dem.coarse_grain",
         format_number(l) + " makes parcels " + format_number(diameter) +
             " m across, wider than dem.particles.region is along its narrowest axis (" +
             format_number(narrowest) + " m): no parcel fits to be placed; lower " +
             "dem.coarse_grain to at most " +
             format_number(std::floor(100 * l * narrowest / diameter) / 100) +
             " or widen the region");
}

// dem.fluid_force: fixed holds each particle's gas force over the coupling interval T, computed
// from its velocity at the interval's start: an explicit (Euler) step of m dv/dt = gamma (u - v),
// which grows an error by |1 - T gamma / m| per interval and diverges for T > 2 m / gamma. The
// smallest gamma any gas.drag law gives a particle is 0.96 times Stokes' 3 pi mu d (Di Felice's
// Cd -> 23.04 / Re as Re -> 0, against Stokes' 24 / Re; the Ergun and Wen-Yu laws give more), so
// T > 2 m / (0.96 x 3 pi mu d) = 2 tau_S / 0.96, tau_S = rho_p d^2 / (18 mu), is unstable for
// the smallest particles whatever their cell. A parcel (dem.coarse_grain l) has l^3 the mass and
// l^3 the gas force of one particle: the particle's tau.
void check_fixed_force_interval(const Document& document, const Scene& scene) {
    if (!scene.gas || scene.dem.fluid_force != FluidForce::fixed) return;
    const ParticleSet& p = scene.dem.particles;
    const double d = 2 * p.min_radius() / p.coarse_grain;  // of one particle of the powder
    const double tau = p.density * d * d / (18 * scene.gas->viscosity);
    const double limit = 2 * tau / 0.96;
    const double interval = static_cast<double>(scene.coupling.interval) * scene.dem.dt;
    if (interval <= limit) return;
    const auto most = static_cast<std::int64_t>(std::floor(limit / scene.dem.dt));
    fail(document.place_of_pair("coupling.interval", "dem.fluid_force"), "coupling.interval",
         std::to_string(scene.coupling.interval) + " ticks = " + format_number(interval) +
             " s with dem.fluid_force: fixed exceeds 2 tau / 0.96 = " + format_number(limit, 3) +
             " s, tau = rho_p d^2 / (18 mu) = " + format_number(tau, 3) +
             " s the relaxation time of the smallest particles in Stokes flow: the fixed force "
             "is an explicit step of their drag over the interval and diverges beyond it; use "
             "dem.fluid_force: per_substep (the drag in every DEM step) or at most " +
             std::to_string(std::max<std::int64_t>(most, 1)) + " ticks");
}

ParticleSet build_particles(const Document& document, const Values& values) {
    ParticleSet particles;
    particles.count = values.integer("dem.particles.count");
    particles.radius = values.number("dem.particles.radius");
    particles.radius_max = values.number("dem.particles.radius_max");
    particles.coarse_grain = values.number("dem.coarse_grain");
    particles.density = values.number("dem.particles.density");
    particles.region = {values.vec("dem.particles.region.min"),
                        values.vec("dem.particles.region.max")};
    particles.seed = static_cast<std::uint64_t>(values.integer("dem.particles.seed"));
    particles.settle_time = values.number("dem.particles.settle_time");
    check_box(document, "dem.particles.region", particles.region);
    if (particles.radius_max != 0 && !(particles.radius_max > particles.radius)) {
        fail(document.place_of_pair("dem.particles.radius_max", "dem.particles.radius"),
             "dem.particles.radius_max",
             format_number(particles.radius_max) +
                 " m must exceed dem.particles.radius = " + format_number(particles.radius) +
                 " m (radii uniform between the two), or be 0 (every particle of that radius)");
    }
    make_parcels(document, particles);
    particles.positions_file = values.text("dem.particles.positions_file");
    if (particles.positions_file.empty()) check_parcels_fit(document, particles);
    if (!particles.positions_file.empty()) {
        StartPositions start = read_positions(document, particles);
        particles.positions = std::move(start.positions);
        particles.radii = std::move(start.radii);
        particles.velocities = std::move(start.velocities);
    }
    particles.velocity = values.vec("dem.particles.velocity");
    if (!particles.velocities.empty() && document.written("dem.particles.velocity"))
        fail(document.place_of("dem.particles.velocity"), "dem.particles.velocity",
             "the positions file '" + particles.positions_file +
                 "' gives each particle its velocity (vx,vy,vz); leave this key out");
    return particles;
}

// ---- walls ---------------------------------------------------------------------------------

// The shape of wall or part `item` (walls[i], walls[i].parts[j]) and its inverted flag.
void read_shape(const Document& document, const Values& values, const std::string& item,
                WallScene& w) {
    w.shape = values.choice<WallShape>(item + ".shape");
    // Which keys each shape takes was checked with the values (KeySpec::when_values).
    if (values.has(item + ".point")) w.point = values.vec(item + ".point");
    if (values.has(item + ".normal")) {
        w.normal = values.vec(item + ".normal");
        check_nonzero(document, item + ".normal", w.normal);
    }
    if (values.has(item + ".centre")) w.centre = values.vec(item + ".centre");
    if (values.has(item + ".half_extents")) w.half_extents = values.vec(item + ".half_extents");
    if (values.has(item + ".axis")) {
        w.axis = values.vec(item + ".axis");
        check_nonzero(document, item + ".axis", w.axis);
    }
    if (values.has(item + ".radius")) w.radius = values.number(item + ".radius");
    if (values.has(item + ".half_length")) w.half_length = values.number(item + ".half_length");
    w.inverted = values.flag(item + ".inverted");
}

// A csg wall's op and parts (at least one, two for a difference); parts only on a csg wall.
void read_parts(const Document& document, const Values& values, const std::string& item,
                WallScene& w) {
    const std::string list = item + ".parts";
    const std::size_t count = document.item_count(list);
    if (w.shape != WallShape::csg) {
        if (count > 0)
            fail(document.lists().at(list).place, list,
                 "only a csg wall has parts; this wall is a " + values.text(item + ".shape"));
        return;
    }
    w.op = values.choice<CsgOp>(item + ".op");
    const std::size_t needed = w.op == CsgOp::difference ? 2 : 1;
    if (count < needed)
        fail(count > 0 ? document.lists().at(list).place : document.place_of(item + ".shape"), list,
             "a csg wall of op " + values.text(item + ".op") + " needs at least " +
                 std::to_string(needed) + (needed == 1 ? " part" : " parts") + ", got " +
                 std::to_string(count));
    for (std::size_t j = 0; j < count; ++j) {
        WallScene part;
        read_shape(document, values, item_path(list, j), part);
        w.parts.push_back(std::move(part));
    }
}

// The velocity knots of the list `motion` (walls[i].motion, bodies[i].motion).
std::vector<VelocityKnot> read_motion(const Document& document, const Values& values,
                                      const std::string& motion) {
    std::vector<VelocityKnot> knots;
    for (std::size_t j = 0; j < document.item_count(motion); ++j) {
        const std::string knot = item_path(motion, j);
        VelocityKnot k{values.number(knot + ".time"), values.vec(knot + ".velocity")};
        if (!knots.empty() && !(k.time > knots.back().time)) {
            fail(document.place_of(knot + ".time"), knot + ".time",
                 format_number(k.time) + " s is not after " + item_path(motion, j - 1) +
                     ".time = " + format_number(knots.back().time) +
                     " s; knot times must increase strictly");
        }
        knots.push_back(k);
    }
    return knots;
}

// bodies: name -> (item path, motion).
struct Body {
    std::string item;
    std::vector<VelocityKnot> motion;
    bool has_walls = false;
};
std::map<std::string, Body> build_bodies(const Document& document, const Values& values) {
    std::map<std::string, Body> bodies;
    std::map<std::string, std::string> names;
    for (std::size_t i = 0; i < document.item_count("bodies"); ++i) {
        const std::string item = item_path("bodies", i);
        const std::string name = values.text(item + ".name");
        check_name(document, item + ".name", name, names);
        bodies[name] = {item, read_motion(document, values, item + ".motion")};
    }
    return bodies;
}

// A wall of a body (walls[i].body) takes the body's motion, and may not have one of its own:
// two motions of one rigid body could be overridden apart.
void join_body(const Document& document, const std::string& item, WallScene& wall,
               std::map<std::string, Body>& bodies) {
    const std::string key = item + ".body";
    const auto it = bodies.find(wall.body);
    if (it == bodies.end()) {
        std::string known;
        for (const auto& [name, body] : bodies)
            known += (known.empty() ? "'" : ", '") + name + "'";
        fail(document.place_of(key), key,
             "'" + wall.body + "' is not a body of bodies (" +
                 (known.empty() ? std::string("none is given") : "they are " + known) + ")");
    }
    if (document.item_count(item + ".motion") > 0)
        fail(document.lists().at(item + ".motion").place, item + ".motion",
             "this wall is a part of body '" + wall.body + "' (" + key +
                 "), which moves as one: give the motion once, in " + it->second.item +
                 ".motion, and none here");
    wall.motion = it->second.motion;
    it->second.has_walls = true;
}

std::vector<WallScene> build_walls(const Document& document, const Values& values) {
    std::map<std::string, Body> bodies = build_bodies(document, values);
    std::vector<WallScene> walls;
    std::map<std::string, std::string> names;
    for (std::size_t i = 0; i < document.item_count("walls"); ++i) {
        const std::string item = item_path("walls", i);
        WallScene w;
        w.name = values.text(item + ".name");
        check_name(document, item + ".name", w.name, names);
        read_shape(document, values, item, w);
        read_parts(document, values, item, w);
        w.gas = values.flag(item + ".gas");
        w.motion = read_motion(document, values, item + ".motion");
        w.body = values.text(item + ".body");
        if (!w.body.empty()) join_body(document, item, w, bodies);
        w.source_place = document.section_place(item).prefix();
        walls.push_back(std::move(w));
    }
    for (const auto& [name, body] : bodies)
        if (!body.has_walls)
            fail(document.place_of(body.item + ".name"), body.item + ".name",
                 "body '" + name + "' has no walls: name it in the walls[].body of its parts");
    return walls;
}

// ---- gas -----------------------------------------------------------------------------------

// gas.boundaries: each face's type, with speed and profile only on inlets and pressure only on
// outlets, and periodic faces in pairs.
std::array<GasBoundary, 6> gas_boundaries(const Document& document, const Values& values) {
    std::array<GasBoundary, 6> out{};
    for (std::size_t f = 0; f < kGasFaces.size(); ++f) {
        const std::string at = std::string("gas.boundaries.") + kGasFaces[f];
        GasBoundary& b = out[f];
        b.type = values.choice<GasBoundaryType>(at + ".type");
        b.speed = values.number(at + ".speed");
        b.profile = values.choice<core::InletProfile>(at + ".profile");
        b.pressure = values.number(at + ".pressure");
        const bool inlet = b.type == GasBoundaryType::inlet;
        const std::string knots = at + ".speed_knots";
        for (std::size_t j = 0; j < document.item_count(knots); ++j) {
            const std::string knot = item_path(knots, j);
            const SpeedKnot k{values.number(knot + ".time"), values.number(knot + ".speed")};
            if (!b.speed_knots.empty() && !(k.time > b.speed_knots.back().time))
                fail(document.place_of(knot + ".time"), knot + ".time",
                     format_number(k.time) + " s is not after " + item_path(knots, j - 1) +
                         ".time = " + format_number(b.speed_knots.back().time) +
                         " s; knot times must increase strictly");
            b.speed_knots.push_back(k);
        }
        if (!b.speed_knots.empty() && !inlet)
            fail(document.lists().at(knots).place, knots,
                 "applies only to an inlet; this face is " + values.text(at + ".type"));
        if (!b.speed_knots.empty() && document.written(at + ".speed"))
            fail(document.place_of(at + ".speed"), at + ".speed",
                 "give the inlet's speed either as speed or as " + knots + ", not both");
        for (const auto& [key, applies] :
             {std::pair{std::string(".speed"), inlet}, std::pair{std::string(".profile"), inlet},
              std::pair{std::string(".pressure"), b.type == GasBoundaryType::outlet}}) {
            if (!applies && document.written(at + key))
                fail(document.place_of(at + key), at + key,
                     "applies only to " +
                         std::string(key == ".pressure" ? "an outlet" : "an inlet") +
                         "; this face is " + values.text(at + ".type"));
        }
    }
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const bool lo = out[2 * axis].type == GasBoundaryType::periodic;
        const bool hi = out[2 * axis + 1].type == GasBoundaryType::periodic;
        if (lo != hi) {
            const std::string face =
                std::string("gas.boundaries.") + kGasFaces[2 * axis + (lo ? 1 : 0)];
            fail(document.place_of(face + ".type"), face + ".type",
                 std::string("must be periodic too: gas.boundaries.") +
                     kGasFaces[2 * axis + (lo ? 0 : 1)] +
                     " is periodic, and a periodic axis wraps both faces");
        }
    }
    return out;
}

GasScene build_gas(const Document& document, const Values& values) {
    GasScene gas;
    gas.density = values.number("gas.density");
    gas.viscosity = values.number("gas.viscosity");
    gas.dt = values.number("gas.dt");
    const Int3& cells = values.int3("gas.grid.cells");
    std::copy(cells.begin(), cells.end(), gas.grid.cells);
    gas.grid.box = {values.vec("gas.grid.min"), values.vec("gas.grid.max")};
    check_box(document, "gas.grid", gas.grid.box);
    gas.drag_law = values.choice<core::DragLaw>("gas.drag");
    gas.void_fraction_model = values.choice<core::VoidFractionModel>("gas.void_fraction.model");
    gas.void_fraction_floor = values.number("gas.void_fraction.floor");
    gas.pressure_tolerance = values.number("gas.pressure_tolerance");
    gas.immersed_forcing = values.choice<core::ImmersedForcing>("gas.immersed_forcing");
    gas.continuity = values.choice<core::ContinuityForm>("gas.continuity");
    gas.boundaries = gas_boundaries(document, values);
    return gas;
}

// ---- output --------------------------------------------------------------------------------

std::vector<ProbeScene> build_probes(const Document& document, const Values& values,
                                     std::int64_t particle_count) {
    std::vector<ProbeScene> probes;
    std::map<std::string, std::string> names;
    for (std::size_t i = 0; i < document.item_count("output.probes"); ++i) {
        const std::string item = item_path("output.probes", i);
        ProbeScene probe;
        probe.name = values.text(item + ".name");
        check_name(document, item + ".name", probe.name, names);
        check_series_name(document, item + ".name", probe.name);
        probe.kind = values.choice<ProbeKind>(item + ".kind");
        if (probe.kind == ProbeKind::gas_pressure_in_box && !document.has_section("gas"))
            fail(document.place_of(item + ".kind"), item + ".kind",
                 "gas_pressure_in_box needs a gas section (this scene is in vacuum)");
        // Which keys each kind takes was checked with the values (KeySpec::when_values).
        if (values.has(item + ".min")) {
            probe.region = {values.vec(item + ".min"), values.vec(item + ".max")};
            check_box(document, item, probe.region);
        }
        if (values.has(item + ".id")) {
            const std::int64_t id = values.integer(item + ".id");
            if (id >= particle_count) {
                fail(document.place_of_pair(item + ".id", "dem.particles.count"), item + ".id",
                     std::to_string(id) + " is not a particle: dem.particles.count" +
                         std::string(values.number("dem.coarse_grain") > 1
                                         ? " / dem.coarse_grain^3 (parcels) = "
                                         : " = ") +
                         std::to_string(particle_count) + " (ids 0 to " +
                         std::to_string(particle_count - 1) + ")");
            }
            probe.particle_id = static_cast<std::uint64_t>(id);
        }
        probes.push_back(std::move(probe));
    }
    return probes;
}

Output build_output(const Document& document, const Values& values, std::int64_t particle_count) {
    Output output;
    output.particle_interval = values.integer("output.particle_interval");
    output.field_interval = values.integer("output.field_interval");
    output.probe_interval = values.integer("output.probe_interval");
    output.checkpoint_interval = values.integer("output.checkpoint_interval");
    output.probes = build_probes(document, values, particle_count);
    if (!output.probes.empty() && output.probe_interval == 0) {
        // Point at the interval if it is written (0), else at the list.
        Place place = document.written("output.probe_interval")
                          ? document.place_of("output.probe_interval")
                          : document.lists().at("output.probes").place;
        fail(place, "output.probe_interval",
             "is 0 (no samples), but output.probes lists " + std::to_string(output.probes.size()) +
                 (output.probes.size() == 1 ? " probe" : " probes") +
                 "; set the ticks between samples (a multiple of coupling.interval)");
    }

    // output.fill_ratio: both or neither, each a count_in_box probe.
    output.fill_die_probe = values.text("output.fill_ratio.die");
    output.fill_bulk_probe = values.text("output.fill_ratio.bulk");
    for (const char* key : {"output.fill_ratio.die", "output.fill_ratio.bulk"}) {
        const std::string& name = values.text(key);
        if (name.empty() && output.fill_die_probe.empty()) continue;
        const auto it = std::find_if(output.probes.begin(), output.probes.end(),
                                     [&](const ProbeScene& p) { return p.name == name; });
        if (it == output.probes.end() || it->kind != ProbeKind::count_in_box)
            fail(document.place_of(key), key,
                 (name.empty() ? std::string("is required with output.fill_ratio.die")
                               : "'" + name + "' is not a count_in_box probe of output.probes"));
    }
    return output;
}

// ---- nodes ---------------------------------------------------------------------------------

// nodes.curve: both keys or neither, only for external nodes, and required where the endpoint
// is reachable from other hosts (docs/protocol.md, "Security").
void check_curve(const Document& document, const Values& values, Nodes& nodes) {
    const std::string dir = std::filesystem::path(document.source()).parent_path().string();
    auto resolved = [&](const std::string& key) {
        std::filesystem::path p(values.text(key));
        if (!p.empty() && p.is_relative() && !dir.empty()) p = std::filesystem::path(dir) / p;
        return p.string();
    };
    nodes.curve_secret_key = resolved("nodes.curve.secret_key");
    nodes.curve_authorized_keys = resolved("nodes.curve.authorized_keys");
    const bool secret = !nodes.curve_secret_key.empty();
    if (secret != !nodes.curve_authorized_keys.empty()) {
        const std::string missing =
            secret ? "nodes.curve.authorized_keys" : "nodes.curve.secret_key";
        fail(document.place_of(secret ? "nodes.curve.secret_key" : "nodes.curve.authorized_keys"),
             missing,
             "required with " +
                 std::string(secret ? "nodes.curve.secret_key" : "nodes.curve.authorized_keys"));
    }
    if (secret && nodes.launch != Launch::external)
        fail(document.place_of("nodes.curve.secret_key"), "nodes.curve.secret_key",
             "only for nodes.launch: external (spawned nodes prove themselves by a secret of "
             "their own)");
    const std::string& ep = nodes.endpoint;
    const bool loopback = ep.starts_with("ipc://") || ep.starts_with("tcp://127.") ||
                          ep.starts_with("tcp://localhost:") || ep.starts_with("tcp://[::1]:");
    if (nodes.launch == Launch::external && !secret && !loopback)
        fail(document.place_of("nodes.endpoint"), "nodes.endpoint",
             "'" + ep +
                 "' may be reached from other hosts: it needs nodes.curve (secret_key "
                 "and authorized_keys; coordinator --make-keys NAME writes a key pair), or a "
                 "loopback or ipc:// endpoint");
}

Nodes build_nodes(const Document& document, const Values& values) {
    Nodes nodes;
    nodes.launch = values.choice<Launch>("nodes.launch");
    nodes.transport = values.choice<Transport>("nodes.transport");
    nodes.endpoint = values.text("nodes.endpoint");
    nodes.handshake_timeout = values.number("nodes.handshake_timeout");
    nodes.heartbeat_interval = values.number("nodes.heartbeat_interval");
    nodes.heartbeat_timeout = values.number("nodes.heartbeat_timeout");
    nodes.progress_timeout = values.number("nodes.progress_timeout");
    nodes.checksum_arrays = values.choice<AutoSwitch>("nodes.checksum_arrays");
    nodes.shared_memory = values.choice<AutoSwitch>("nodes.shared_memory");
    if (nodes.launch == Launch::external && nodes.endpoint.empty()) {
        // Point at the endpoint if it is written (empty), else at where 'external' is.
        Place place = document.written("nodes.endpoint")
                          ? document.place_of("nodes.endpoint")
                          : document.place_of_pair("nodes.launch", "nodes.endpoint");
        fail(place, "nodes.endpoint",
             "required when nodes.launch is 'external' (where the coordinator binds)");
    }
    check_curve(document, values, nodes);
    read_node_programs(document, values, nodes);
    if (!(nodes.heartbeat_timeout > nodes.heartbeat_interval)) {
        fail(document.place_of_pair("nodes.heartbeat_timeout", "nodes.heartbeat_interval"),
             "nodes.heartbeat_timeout",
             format_number(nodes.heartbeat_timeout) + " s must exceed nodes.heartbeat_interval = " +
                 format_number(nodes.heartbeat_interval) + " s");
    }
    return nodes;
}

// coupling.feedback and coupling.forces: what does not follow from the schema's choices. Each
// switch away from its default needs a gas section (without one there is no gas force to
// switch), and at least one force must act on the particles (with neither, the gas would
// carry no information to the particles: one-way it would be a run without gas at the cost
// of one, two-way particles that push the gas and feel nothing back).
void build_interactions(const Document& document, const Values& values, Scene& scene) {
    Coupling& c = scene.coupling;
    c.feedback = values.choice<Feedback>("coupling.feedback");
    c.drag = values.flag("coupling.forces.drag");
    c.pressure_gradient = values.flag("coupling.forces.pressure_gradient");
    if (!scene.gas) {
        const std::pair<const char*, bool> switched[] = {
            {"coupling.feedback", c.feedback != Feedback::two_way},
            {"coupling.forces.drag", !c.drag},
            {"coupling.forces.pressure_gradient", !c.pressure_gradient}};
        for (const auto& [key, off] : switched)
            if (off)
                fail(document.place_of(key), key,
                     "switches a gas-particle interaction off, but this scene has no gas "
                     "section (in vacuum there is none to switch)");
        return;
    }
    if (!c.drag && !c.pressure_gradient)
        fail(document.place_of_pair("coupling.forces.drag", "coupling.forces.pressure_gradient"),
             "coupling.forces.drag",
             "false with coupling.forces.pressure_gradient also false: no gas force would act "
             "on the particles" +
                 std::string(c.feedback == Feedback::one_way
                                 ? " and, with coupling.feedback: one_way, they none on the gas "
                                   "(leave out the gas section for a run without gas)"
                                 : " while they still displace the gas (two_way): keep one of "
                                   "the two, or leave out the gas section"));
}

}  // namespace

Scene build_scene(const Document& document, const Values& values) {
    Scene scene;
    scene.source = document.source();
    for (const Document::Included& file : document.included())
        scene.included_files.emplace_back(file.section, file.file);
    scene.name = values.text("scene.name");
    scene.duration = values.number("scene.duration");
    scene.on_lost_particles = values.choice<OnLostParticles>("scene.on_lost_particles");
    scene.fidelity = values.choice<Fidelity>("scene.fidelity");

    DemScene& dem = scene.dem;
    dem.gravity = values.vec("dem.gravity");
    dem.threads = values.integer("dem.threads");
    dem.neighbor_skin = values.number("dem.neighbor_skin");
    dem.fluid_force = values.choice<FluidForce>("dem.fluid_force");
    dem.load_balance = values.choice<LoadBalance>("dem.load_balance");
    dem.thread_team = values.choice<ThreadTeam>("dem.thread_team");
    dem.contact.particle_particle = contact_pairing(values, "dem.contact.particle_particle");
    dem.contact.particle_wall = contact_pairing(values, "dem.contact.particle_wall");
    dem.contact.dashpot = values.choice<Dashpot>("dem.contact.dashpot");
    dem.contact.stiffness_scale = values.number("dem.contact.stiffness_scale");
    dem.particles = build_particles(document, values);
    // The softened contacts (dem.contact.stiffness_scale s) and the parcels' (docs/
    // coarse-graining.md: l): k_n and k_t of both pairings scale by s l, e and mu stay; the
    // time step below then follows the scaled stiffness.
    for (ContactPairing* c : {&dem.contact.particle_particle, &dem.contact.particle_wall}) {
        c->stiffness *= dem.contact.stiffness_scale;
        c->tangential_stiffness *= dem.contact.stiffness_scale;
        c->stiffness *= dem.particles.coarse_grain;
        c->tangential_stiffness *= dem.particles.coarse_grain;
    }
    dem.dt_auto = values.is_auto("dem.dt");
    if (!dem.dt_auto) dem.dt = values.number("dem.dt");
    dem.steps_per_contact = static_cast<double>(values.integer("dem.steps_per_contact"));
    if (!dem.dt_auto && document.written("dem.steps_per_contact"))
        fail(document.place_of("dem.steps_per_contact"), "dem.steps_per_contact",
             "only with dem.dt: auto (dem.dt = " + format_number(dem.dt) +
                 " s sets the step itself)");
    resolve_time_step(document, scene);  // needs the particles and the contact law
    dem.walls = build_walls(document, values);
    dem.liggghts = read_liggghts_files(document, values);

    if (document.has_section("gas")) scene.gas = build_gas(document, values);
    build_periodic(document, values, scene);

    scene.coupling.interval = values.integer("coupling.interval");
    scene.coupling.order = values.choice<CouplingOrder>("coupling.order");
    build_interactions(document, values, scene);
    check_fixed_force_interval(document, scene);

    scene.output = build_output(document, values, dem.particles.count);
    scene.nodes = build_nodes(document, values);

    check_schedule(document, scene);
    scene.warnings = check_gas_cell_size(document, scene);
    return scene;
}

}  // namespace granair::config
