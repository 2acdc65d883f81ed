// scene_schema.hpp: the scene's table (every key, section and list of a scene file) and the
// example scene of the reference. Only data: the lookups are Schema's (schema.cpp).
#include "common/config/scene_schema.hpp"

#include <algorithm>
#include <deque>
#include <string>

#include "common/config/scene_choices.hpp"
#include "common/core/model_options.hpp"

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

// Why dem.contact.*.restitution stops above 0 (the message of a value out of range).
constexpr std::string_view kRestitutionWhy =
    "e = 0 (a perfectly plastic impact) has no linear spring-dashpot: the damping ratio of "
    "eq. (5), -ln e / sqrt(pi^2 + ln^2 e), needs ln e, which diverges at 0; for a nearly "
    "plastic impact write a small e such as 0.01";

// The keys of the six faces of the gas domain, gas.boundaries.<face>.{type, speed, profile,
// pressure} (their paths live in static storage: KeySpec holds string views).
std::vector<KeySpec> boundary_keys() {
    static const std::vector<std::string> paths = [] {
        std::vector<std::string> p;
        for (const char* face : kGasFaces)
            for (const char* key : {"type", "speed", "profile", "pressure", "speed_knots[].time",
                                    "speed_knots[].speed"})
                p.push_back(std::string("gas.boundaries.") + face + "." + key);
        return p;
    }();
    std::vector<KeySpec> keys;
    for (std::size_t i = 0; i < paths.size(); i += 6) {
        keys.push_back({paths[i], ValueType::choice, "", "wall", any(),
                        core::option_names<GasBoundaryType>(),
                        "This face of the gas domain: wall (no slip, at rest), inlet (gas "
                        "enters at speed), outlet (at pressure) or periodic (then the opposite "
                        "face too)."});
        keys.push_back({paths[i + 1],
                        ValueType::number,
                        "m/s",
                        "0",
                        any(),
                        {},
                        "Inlet only: the superficial gas velocity into the domain (volume "
                        "flux per area; the gas itself moves at speed / eps)."});
        keys.push_back({paths[i + 2], ValueType::choice, "", "uniform", any(),
                        core::option_names<core::InletProfile>(),
                        "Inlet only: uniform, or parabolic across the face (zero on its edges "
                        "along each axis that is not periodic; speed is then the mean)."});
        keys.push_back({paths[i + 3],
                        ValueType::number,
                        "Pa",
                        "0",
                        any(),
                        {},
                        "Outlet only: the pressure on the face (the full pressure, as the gas "
                        "solver's, which includes the hydrostatic part)."});
        keys.push_back({paths[i + 4],
                        ValueType::number,
                        "s",
                        std::nullopt,
                        at_least(0),
                        {},
                        "Time of the knot; the knots' times increase strictly."});
        keys.push_back({paths[i + 5],
                        ValueType::number,
                        "m/s",
                        std::nullopt,
                        any(),
                        {},
                        "The inlet's speed (as speed: superficial, the mean if parabolic) at "
                        "that time."});
    }
    return keys;
}

std::vector<KeySpec> make_listed_keys();
std::vector<ListSpec> make_fixed_lists();

// The keys of a csg wall's parts, walls[].parts[].<key>: the primitive keys of a wall (shape
// without csg, its dimensions, inverted), their paths in static storage.
std::vector<KeySpec> part_keys(const std::vector<KeySpec>& keys) {
    static const std::vector<std::string_view> primitives = [] {
        std::vector<std::string_view> p;
        for (const auto& [shape, name] : core::OptionNames<WallShape>::all)
            if (shape != WallShape::csg) p.push_back(name);
        return p;
    }();
    // A deque: the views taken of its strings stay valid as it grows.
    static std::deque<std::string> paths, descriptions;
    std::vector<KeySpec> out;
    std::size_t n = 0;
    for (const KeySpec& k : keys) {
        if (!k.path.starts_with("walls[].")) continue;
        const std::string_view leaf = k.path.substr(std::string_view("walls[].").size());
        if (leaf.find_first_of(".[") != std::string_view::npos || leaf == "name" || leaf == "gas" ||
            leaf == "op" || leaf == "body")
            continue;
        if (paths.size() <= n) {
            paths.push_back("walls[].parts[]." + std::string(leaf));
            descriptions.push_back("A part of a csg wall: as walls[]." + std::string(leaf) +
                                   (leaf == "shape" ? " (a primitive: not csg)." : "."));
        }
        KeySpec part = k;
        part.path = paths[n];
        part.description = descriptions[n];
        if (leaf == "shape") part.choices = primitives;
        std::erase(part.when_values, std::string_view("csg"));
        out.push_back(part);
        ++n;
    }
    return out;
}

// Every key: the listed ones with the face keys after gas.immersed_forcing and the parts' keys
// after the wall's.
std::vector<KeySpec> make_keys() {
    std::vector<KeySpec> keys = make_listed_keys();
    const std::vector<KeySpec> parts = part_keys(keys);
    const auto last_wall_key = std::find_if(keys.begin(), keys.end(), [](const KeySpec& k) {
        return k.path == "walls[].motion[].velocity";
    });
    keys.insert(last_wall_key + 1, parts.begin(), parts.end());
    const auto after = std::find_if(keys.begin(), keys.end(), [](const KeySpec& k) {
        return k.path == "gas.immersed_forcing";
    });
    const std::vector<KeySpec> faces = boundary_keys();
    keys.insert(after + 1, faces.begin(), faces.end());
    return keys;
}

std::vector<KeySpec> make_listed_keys() {
    using T = ValueType;
    // clang-format off
    return {
        // path, type, unit, default (nullopt: required), range, choices; description
        {"scene.name",              T::string,  "",       "\"scene\"",     any(),                {},
         "Name of the run, used in logs and output file names."},
        {"scene.duration",          T::number,  "s",      std::nullopt,    above(0),             {},
         "Simulated time; a whole number of coupling intervals."},
        {"scene.on_lost_particles", T::choice,  "",       "warn",          any(),
         core::option_names<OnLostParticles>(),
         "Particles lost: a particle centre outside the gas domain (with gas) or inside a wall's "
         "solid (it passed through), counted in every particle state the coordinator records "
         "(output and probe ticks, the end) and reported in summary.json. warn: logged; fail: "
         "the run stops at the first."},
        {"scene.fidelity",          T::choice,  "",       "design",        any(),
         core::option_names<Fidelity>(),
         "Preset of the speed-against-accuracy knobs the scene does not write (docs/scene.md, "
         "\"Presets\"; bench/trade_study.md): quick: dem.steps_per_contact 20, "
         "gas.pressure_tolerance 1e-6, coupling.order parallel; design: the defaults "
         "(50, 1e-10, serial); reference: 200, 1e-12, serial. A key the scene writes, or a "
         "--set, overrides its preset value; summary.json's knobs give what ran."},

        {"dem.dt",                  T::number_or_auto, "s", std::nullopt,  open_closed(0, 0.01), {},
         "DEM time step: one tick, the unit of every interval below. At most t_c/20, t_c being "
         "the contact duration of the lightest particle (dem.particles.radius) against another "
         "or a wall; auto: t_c/N (N: dem.steps_per_contact, 50 by default) rounded down to 1, "
         "2 or 5 x 10^k s (at most 0.01 s)."},
        {"dem.steps_per_contact",   T::integer, "",       "50",            closed(20, 1e6),      {},
         "With dem.dt: auto (refused with a number), N of dt = t_c/N: the DEM steps across the "
         "shortest contact. At least 20, the limit dem.dt keeps to. Cost: the DEM steps per "
         "simulated second are proportional to N (up to 2.5x more for the rounding); accuracy: a contact's restitution and "
         "duration err by ~1/N with dem.contact.dashpot: half_step, ~1/N^2 with implicit (the "
         "table under \"The time step and the schedule\"; bench/restitution.md)."},
        {"dem.gravity",             T::vec3,    "m/s^2",  "[0, 0, -9.81]", any(),                {},
         "Gravitational acceleration."},
        {"dem.threads",             T::integer, "",       "1",             closed(0, 1024),      {},
         "Threads of the DEM (at most, with dem.thread_team: adaptive); 0: one per core of the "
         "dem-node's host. With 1 a run is reproducible bit for bit; with more, see "
         "dem.load_balance and dem.thread_team."},
        {"dem.thread_team",         T::choice,  "",       "adaptive",      any(),
         core::option_names<ThreadTeam>(),
         "With dem.threads above 1 (and dem.load_balance: speed; work fixes the team). "
         "adaptive: the DEM times its steps and runs them on one thread while that is faster "
         "than on all (another process sharing a core makes the "
         "threads wait for each other at every step), measuring the other team now and then "
         "(at most ~1 % of the time is lost to that); runs then differ at round-off. fixed: "
         "always dem.threads, which on a shared machine can run several times slower than one "
         "thread (bench/dem_pour.md)."},
        {"dem.load_balance",        T::choice,  "",       "speed",         any(),
         core::option_names<LoadBalance>(),
         "How a DEM on several threads shares out the particles. speed: by counted work and "
         "the measured speed of each thread (faster where the cores differ in speed, but runs "
         "differ at round-off); work: by counted work alone, so a run is reproducible bit for "
         "bit at a given dem.threads (which it then always runs on: dem.thread_team fixed)."},
        {"dem.neighbor_skin",       T::number,  "m",      "0",             at_least(0),          {},
         "Skin of the neighbour list (pairs closer than the radii plus this are listed); "
         "0: 0.1 x the largest particle diameter."},
        {"dem.fluid_force",         T::choice,  "",       "per_substep",   any(),
         core::option_names<FluidForce>(),
         "per_substep: the gas force on each particle is recomputed every DEM step from the "
         "gas fields of the interval; fixed: one force per particle over the coupling interval, "
         "an explicit step of the drag: with gas, coupling.interval x dem.dt must be at most "
         "2 tau_S / 0.96, tau_S = rho_p d^2 / (18 mu) of the smallest particles, or it is "
         "refused (beyond, it diverges)."},
        {"dem.coarse_grain",        T::number,  "",       "1",             closed(1, 20),        {},
         "Coarse-graining ratio l (Sakai & Koshizuka 2009; docs/coarse-graining.md): each parcel "
         "of radius l r and l^3 times the mass stands for l^3 particles of the powder that "
         "dem.particles names; the contact stiffnesses act scaled by l, the gas force on a "
         "parcel is l^3 times that on one particle (the particle's diameter in Re and the "
         "drag law). Cost: ~l^-3 the particles and ~l times the time step (dem.dt: auto); "
         "accuracy: "
         "bulk flows hold while a parcel stays small against the flow's scales (an outlet, a "
         "gas cell, the bed); a wall's layering and a particle's own motion do not. 1: none."},
        {"dem.periodic.x",          T::interval, "m",     "[0, 0]",        any(),                {},
         "Periodic particle boundaries along x: [lo, hi] with hi - lo at least 4 particle "
         "diameters (and above twice 2 r_max + dem.neighbor_skin). A particle that leaves "
         "through one face comes back through the other, and particles touch across the faces "
         "(their nearest images); walls are not repeated (a floor must reach past the faces). "
         "With gas, gas.grid's x extent must be [lo, hi] and gas.boundaries.x_min/x_max "
         "periodic; the void fraction and drag then wrap round the faces. Stands for an "
         "infinite bed along x without side walls (no wall effect; the bed repeats with the "
         "period, so structures longer than it are cut off); cost: ~1.6x the DEM time per "
         "particle-step of the same bed between walls (bench/periodic.md). [0, 0]: not "
         "periodic."},
        {"dem.periodic.y",          T::interval, "m",     "[0, 0]",        any(),                {},
         "As dem.periodic.x, along y (gas: gas.boundaries.y_min/y_max)."},
        {"dem.periodic.z",          T::interval, "m",     "[0, 0]",        any(),                {},
         "As dem.periodic.x, along z (gas: gas.boundaries.z_min/z_max)."},
        {"dem.contact.particle_particle.stiffness", T::number, "N/m", std::nullopt, above(0), {},
         "Normal stiffness k_n of a contact between two particles."},
        {"dem.contact.particle_particle.restitution", T::number, "", std::nullopt,
         open_closed(0, 1), {},
         "Coefficient of restitution e of a particle-particle impact (1: elastic).", {}, {},
         kRestitutionWhy},
        {"dem.contact.particle_particle.friction", T::number, "", std::nullopt, at_least(0), {},
         "Coulomb friction coefficient mu between two particles."},
        {"dem.contact.particle_particle.tangential_stiffness", T::number, "N/m", "0",
         at_least(0), {},
         "Tangential stiffness k_t; 0: 2/7 of the normal stiffness."},
        {"dem.contact.particle_wall.stiffness", T::number, "N/m", std::nullopt, above(0), {},
         "Normal stiffness k_n of a contact between a particle and a wall."},
        {"dem.contact.particle_wall.restitution", T::number, "", std::nullopt,
         open_closed(0, 1), {},
         "Coefficient of restitution e of a particle-wall impact (1: elastic).", {}, {},
         kRestitutionWhy},
        {"dem.contact.particle_wall.friction", T::number, "", std::nullopt, at_least(0), {},
         "Coulomb friction coefficient mu between a particle and a wall."},
        {"dem.contact.particle_wall.tangential_stiffness", T::number, "N/m", "0",
         at_least(0), {},
         "Tangential stiffness k_t; 0: 2/7 of the normal stiffness."},
        {"dem.contact.stiffness_scale", T::number, "",    "1",             open_closed(0, 1),    {},
         "A factor s on the stiffness and tangential_stiffness of both pairings, applied before "
         "the time-step rule (dem.dt: auto follows it): contacts softer than the material's. "
         "Cost: t_c and dem.dt: auto grow by s^-1/2, the DEM steps fall by s^1/2 (s = 0.01: "
         "10x fewer). Accuracy: an impact's largest overlap (v sqrt(m_eff/k)) grows by s^-1/2, "
         "a contact's overlap under a steady load (F/k) by 1/s, and each contact lasts s^-1/2 "
         "as long; e and mu are kept. What that does to a bed or a fill is not yet measured. "
         "1: the stiffness as written."},
        {"dem.contact.dashpot",     T::choice,  "",       "half_step",     any(),
         core::option_names<Dashpot>(),
         "The velocity the contact dashpots (eq. 4, 6) see, for both pairings. half_step: the "
         "half-step velocity of velocity Verlet, as LIGGGHTS: first order in dem.dt, e errs by "
         "up to 1.6e-2 and the contact time by 1.1 % at t_c/50 (dt: auto), 8e-3 and 0.55 % at "
         "t_c/100. implicit: the step's own velocity, solved for the contact's force, the "
         "dashpot of a contact's first and last step weighted by its part of the step in "
         "contact: second order, e within 4e-4 (e >= 0.3; 4.6e-3 at e = 0.1) and the contact "
         "time within 0.13 % at t_c/50, 1e-4 and 0.034 % at t_c/100; costs ~9 % of a DEM step "
         "(bench/restitution.md). A DEM node without it (liggghts-node, python-dem-node) is "
         "refused at the handshake (model dashpot_implicit)."},
        {"dem.particles.count",     T::integer, "",       std::nullopt,    closed(1, 1e8),       {},
         "Number of particles (of the original powder; with dem.coarse_grain l the DEM moves "
         "count / l^3 parcels, rounded to the nearest whole number, at least 1)."},
        {"dem.particles.radius",    T::number,  "m",      std::nullopt,    open_closed(0, 1),    {},
         "Particle radius: of every particle, or the smallest one when radius_max is set (of "
         "the original powder; a parcel's radius is l x this)."},
        {"dem.particles.radius_max",T::number,  "m",      "0",             closed(0, 1),         {},
         "0: every particle has dem.particles.radius; else above it, and the radii are uniform "
         "in [radius, radius_max] (drawn from the seed)."},
        {"dem.particles.density",   T::number,  "kg/m^3", std::nullopt,    open_closed(0, 1e5),  {},
         "Particle material density."},
        {"dem.particles.region.min",T::vec3,    "m",      std::nullopt,    any(),                {},
         "Lower corner of the box the particles start in (a jittered lattice, or the positions "
         "of positions_file, which must lie in it)."},
        {"dem.particles.region.max",T::vec3,    "m",      std::nullopt,    any(),                {},
         "Upper corner of that box; above min in every component."},
        {"dem.particles.positions_file", T::string, "",   "\"\"",          any(),                {},
         "A CSV file of start positions (header x,y,z, then one particle a line, metres; relative "
         "to the scene file; or header x,y,z,radius, each particle then keeping its radius, "
         "which must lie in [radius, radius_max]; either header may end in vx,vy,vz, each "
         "particle's velocity at tick 0 in m/s, as dem.particles.velocity): "
         "dem.particles.count rows, every centre inside "
         "region, no two "
         "spheres overlapping by more than 10 % of the smaller radius (a settled packing "
         "restarts: its contacts overlap by ~1 %); with dem.coarse_grain the rows are the "
         "parcels and a radius column their radii (in [l radius, l radius_max]), as a "
         "coarse-grained run's frames write them. \"\": the jittered lattice in region."},
        {"dem.particles.velocity",  T::vec3,    "m/s",    "[0, 0, 0]",     any(),                {},
         "Velocity every particle has at tick 0: the settle (which starts from rest) runs "
         "first, then this replaces its velocities. [0, 0, 0]: none given, the particles keep "
         "what the settle left (at rest without one). The positions file's vx,vy,vz columns "
         "give each particle its own instead (then leave this out). A DEM node must implement "
         "the model initial_velocity for a scene that sets either. No effect on cost."},
        {"dem.particles.seed",      T::integer, "",       "1",             at_least(0),          {},
         "Seed of the initial-position jitter and the radii; equal seeds give equal runs."},
        {"dem.particles.settle_time", T::number, "s",     "0",             at_least(0),          {},
         "Time the DEM runs alone before tick 0 (walls at rest at their t = 0 place, their "
         "contacts seeing no wall velocity: a wall's motion starts at tick 0; no gas) so "
         "that the particles settle; 0: none."},

        {"dem.liggghts.input",      T::string,  "",       "\"\"",          any(),                {},
         "A LIGGGHTS input deck (relative to the scene file) for what this scene does not "
         "express (contact models, mesh walls, insertion), for a DEM node that takes one "
         "(nodes.dem.program: liggghts-node, docs/liggghts-node.md). The coordinator reads it and "
         "ships it in the Setup; a DEM node that does not declare the model liggghts_input is "
         "refused. \"\": none."},
        {"dem.liggghts.files",      T::string_list, "",   "[]",            any(),                {},
         "The files the deck reads (STL meshes, ...), relative to the scene file; each is shipped "
         "under its plain file name, which must be unique, and the deck names it so. Needs "
         "dem.liggghts.input. At most 64 files of 64 MiB, 256 MiB in all."},

        {"walls[].name",            T::string,  "",       std::nullopt,    any(),                {},
         "Name of the wall, in messages; unique, not empty."},
        {"walls[].shape",           T::choice,  "",       std::nullopt,    any(),
         core::option_names<WallShape>(),
         "The primitive: plane (a half-space), box (axis-aligned), cylinder (finite), sphere; or "
         "csg, a union, intersection or difference of primitives (walls[].op, walls[].parts): "
         "one solid, so one contact per particle where its parts meet (two walls that meet "
         "give a particle on their seam two contacts, twice the force). Needs nodes that "
         "implement the model csg_walls (dem-node, cfd-node; not liggghts-node, "
         "python-dem-node)."},
        {"walls[].op",              T::choice,  "",       std::nullopt,    any(),
         core::option_names<CsgOp>(),
         "How the parts combine: union (solid where any part is), intersection (where every "
         "part is) or difference (the first part less the others: a hole, an orifice). A "
         "union's distance is exact in the free space (contacts exact while a particle's "
         "centre is outside); intersection and difference are exact inside the solid but "
         "near a convex edge they create a particle feels a square corner, up to 0.29 r of "
         "spurious overlap at a 90 degree edge (common/geometry/csg.hpp): an orifice so cut "
         "discharges like a narrower one (0.68 of an exact rim's rate at 6 particle "
         "diameters, bench/coarse_grain.md). A difference removes the others only where they "
         "are: a hole's part must reach past the plate's faces by more than a particle's "
         "radius, or the particles meet a whole plate over it. The cost of a contact test "
         "grows with the number of parts.",
         "shape", {"csg"}},
        {"walls[].point",           T::vec3,    "m",      std::nullopt,    any(),                {},
         "A point on the plane.", "shape", {"plane"}},
        {"walls[].normal",          T::vec3,    "",       std::nullopt,    any(),                {},
         "Normal of the plane, pointing into the free space (the solid is behind it); not zero, "
         "any length.", "shape", {"plane"}},
        {"walls[].centre",          T::vec3,    "m",      std::nullopt,    any(),                {},
         "Centre of the box, cylinder or sphere.", "shape", {"box", "cylinder", "sphere"}},
        {"walls[].half_extents",    T::vec3,    "m",      std::nullopt,    above(0),             {},
         "Half the box's size along x, y and z.", "shape", {"box"}},
        {"walls[].axis",            T::vec3,    "",       std::nullopt,    any(),                {},
         "Direction of the cylinder's axis; not zero, any length.", "shape", {"cylinder"}},
        {"walls[].radius",          T::number,  "m",      std::nullopt,    above(0),             {},
         "Radius of the cylinder or sphere.", "shape", {"cylinder", "sphere"}},
        {"walls[].half_length",     T::number,  "m",      std::nullopt,    above(0),             {},
         "Half the cylinder's length along its axis.", "shape", {"cylinder"}},
        {"walls[].inverted",        T::choice,  "",       "false",         any(),
         {"true", "false"},
         "false: the shape is solid and the particles stay outside it; true: the particles live "
         "inside the shape (a container: box, drum, spherical shell)."},
        {"walls[].gas",             T::choice,  "",       "true",          any(),
         {"true", "false"},
         "With a gas section: true, the wall is immersed in the gas as well (the gas cannot "
         "pass it, and moves with it); false, only the particles see it (a gas distributor, "
         "or a container whose faces are the gas domain's own faces): the gas flows through "
         "it, and the void fraction keeps the particles' volume on their side of it (the gas "
         "node must implement void_fraction_walls)."},
        {"walls[].body",            T::string,  "",       "\"\"",          any(),                {},
         "The body (bodies[].name) this wall is a part of: it moves with the body's motion, "
         "and has no motion of its own. \"\": a wall of its own."},
        {"walls[].motion[].time",   T::number,  "s",      std::nullopt,    at_least(0),          {},
         "Time of the knot; the knots' times increase strictly."},
        {"walls[].motion[].velocity", T::vec3,  "m/s",    std::nullopt,    any(),                {},
         "Velocity of the wall at that time."},

        {"bodies[].name",           T::string,  "",       std::nullopt,    any(),                {},
         "Name of the body, which its walls name in walls[].body; unique, not empty."},
        {"bodies[].motion[].time",  T::number,  "s",      std::nullopt,    at_least(0),          {},
         "Time of the knot; the knots' times increase strictly."},
        {"bodies[].motion[].velocity", T::vec3, "m/s",    std::nullopt,    any(),                {},
         "Velocity of the body, and of each of its walls, at that time."},

        {"gas.density",             T::number,  "kg/m^3", "1.2",           open_closed(0, 1e4),  {},
         "Gas density."},
        {"gas.viscosity",           T::number,  "Pa s",   "1.8e-5",        open_closed(0, 10),   {},
         "Gas dynamic viscosity."},
        {"gas.dt",                  T::number,  "s",      std::nullopt,    open_closed(0, 1),    {},
         "Largest CFD time step; coupling.interval x dem.dt is a whole number of them. The gas "
         "takes smaller steps where its CFL (|u| dt / h <= 0.5) or viscous limit needs."},
        {"gas.grid.cells",          T::int3,    "",       std::nullopt,    closed(1, 4096),      {},
         "Number of grid cells along x, y and z."},
        {"gas.grid.min",            T::vec3,    "m",      std::nullopt,    any(),                {},
         "Lower corner of the gas domain."},
        {"gas.grid.max",            T::vec3,    "m",      std::nullopt,    any(),                {},
         "Upper corner of the gas domain; above min in every component."},
        {"gas.drag",                T::choice,  "",       "gidaspow",      any(),
         core::option_names<core::DragLaw>(),
         "Drag law: gidaspow (Yao et al. 2018, eq. 8-10: Ergun for eps <= 0.8, Wen-Yu with "
         "Schiller-Naumann above; discontinuous at 0.8: Ergun / Wen-Yu there is 1.02-1.24 for "
         "Re <= 30, 3.7 for Re >= 1000), di_felice (Di Felice "
         "1994) or gidaspow_blended (Huilin & Gidaspow 2003: the two blended by the weight "
         "phi = 1/2 + arctan(262.5 (eps - 0.8)) / pi, continuous at 0.8; phi < 0.0122 "
         "below eps = 0.7 and > 0.9878 above 0.9)."},
        {"gas.void_fraction.model", T::choice,  "",       "kernel",        any(),
         core::option_names<core::VoidFractionModel>(),
         "How particles fill cells: kernel (smooth, a tent kernel at least one particle "
         "diameter and one cell wide; eps changes smoothly as particles cross faces) or "
         "centre (all of a particle in the cell of its centre). Validity, with d the largest "
         "particle diameter and dx the smallest gas cell edge (checked at load, before the "
         "nodes start; a warning is logged and listed in summary.json's scene_warnings): "
         "kernel for dx >= d (its averaging width is 2 max(d, dx), and one particle fills at "
         "most pi/6 of a cell, so smaller cells still work but resolve the gas below the "
         "averaging: warned); centre for dx >= 3 d (a cell must average over several "
         "particles: warned below), refused where one particle alone would fill its cell "
         "below gas.void_fraction.floor (pi d^3/6 > (1 - floor) x cell volume). Cost: kernel "
         "spreads each particle over up to 27 cells (more below dx = d), centre over one "
         "(docs/references.md, \"Gas cell size and the void fraction\")."},
        {"gas.void_fraction.floor", T::number,  "",       "0.1",           Range{0, 1, true, true},
         {},
         "Smallest void fraction a cell gets (where particles overfill it); keeps the drag "
         "finite."},
        {"gas.pressure_tolerance",  T::number,  "",       "1e-10",         Range{0, 1, true, true},
         {},
         "Relative residual ||M p - b|| / ||b|| to which the pressure solve of every CFD step "
         "is converged (conjugate gradients, multigrid preconditioned): the gas continuity "
         "equation then holds to this fraction of its source. Cost: the CG iterations of a "
         "step (14-16 at 1e-10 from 32^3 to 128^3 cells, bench/gas_solver.md); a looser "
         "tolerance takes fewer. Needs a gas node of protocol 1.9 (an older one keeps 1e-10)."},
        {"gas.immersed_forcing",    T::choice,  "",       "sharp",         any(),
         core::option_names<core::ImmersedForcing>(),
         "How the walls act on the gas (they are immersed in the grid as signed distance "
         "functions): sharp (faces inside a wall take its velocity, ghost values put it at "
         "the wall) or blended (a penalty weighted by each face's solid fraction)."},
        {"gas.continuity",          T::choice,  "",       "void_fraction", any(),
         core::option_names<core::ContinuityForm>(),
         "The d(eps)/dt of the gas continuity equation: void_fraction (from the particles' "
         "void fraction at the ends of each step; gas volume conserved against it to the "
         "solver tolerance) or solids_flux (the divergence of the particles' volume flux: "
         "gas and particle volume conserved together, so a bed moving with a wall "
         "carries its gas along exactly; the shoe's walls in the die-filling scenes)."},

        {"coupling.interval",       T::integer, "ticks",  "1",             closed(1, 1e6),       {},
         "DEM steps between exchanges with the gas."},
        {"coupling.order",          T::choice,  "",       "serial",        any(),
         core::option_names<CouplingOrder>(),
         "serial: gas and particles advance one after the other; parallel: at the same time."},
        {"coupling.feedback",       T::choice,  "",       "two_way",       any(),
         core::option_names<Feedback>(),
         "Whether the particles act back on the gas (Elghobashi 1994; docs/references.md, "
         "\"One-way coupling\"). two_way: the gas sees the particles' void fraction and takes "
         "the drag's reaction as a momentum source. one_way: the gas moves the particles and "
         "they do not act back: the gas runs as if alone (void fraction 1 in every cell, no "
         "momentum source, no particle volume flux), and the drag on each particle is that of "
         "an isolated sphere (the drag law at eps = 1), valid for dilute flows (solids volume "
         "fraction below ~1e-6, mass loading well below 1). Saves the void-fraction and "
         "momentum deposit of every interval. Needs a gas section and a gas node that "
         "implements the model one_way_coupling (cfd-node)."},
        {"coupling.forces.drag",    T::choice,  "",       "true",          any(),
         {"true", "false"},
         "Whether the gas drag acts on the particles (and, two_way, its reaction on the gas). "
         "false: the drag is neither computed nor exchanged (the gas node sends no "
         "drag_coefficient or gas_velocity). Needs a gas section, coupling.forces."
         "pressure_gradient true, and nodes that implement the model fluid_force_terms "
         "(dem-node, cfd-node)."},
        {"coupling.forces.pressure_gradient", T::choice, "", "true",        any(),
         {"true", "false"},
         "Whether the pressure-gradient force -V_p grad p (eq. 1: buoyancy in still gas) acts "
         "on the particles. false: it is neither computed nor exchanged (no pressure_gradient "
         "array). Needs a gas section, coupling.forces.drag true, and nodes that implement "
         "the model fluid_force_terms."},

        {"output.particle_interval",T::integer, "ticks",  "0",             at_least(0),          {},
         "Ticks between particle frames; 0: none. A multiple of coupling.interval."},
        {"output.field_interval",   T::integer, "ticks",  "0",             at_least(0),          {},
         "Ticks between gas field frames; 0: none. A multiple of coupling.interval."},
        {"output.probe_interval",   T::integer, "ticks",  "0",             at_least(0),          {},
         "Ticks between probe samples; 0: none (then output.probes must be empty). A multiple "
         "of coupling.interval."},
        {"output.checkpoint_interval", T::integer, "ticks", "0",         at_least(0),          {},
         "Ticks between checkpoints (OUT/checkpoint/<tick>/: every node's whole state and the "
         "coordinator's, the two newest kept); `coordinator --restart OUT` resumes from the "
         "newest and ends bit for bit as the run that never stopped. 0: none. A multiple of "
         "coupling.interval."},
        {"output.probes[].name",    T::string,  "",       std::nullopt,    any(),                {},
         "Name of the probe's time series (the group /series/<name> in results.h5); unique, "
         "of letters, digits, '_', '-' and '.'."},
        {"output.probes[].kind",    T::choice,  "",       std::nullopt,    any(),
         core::option_names<ProbeKind>(),
         "count_in_box: the number of particles (parcels with dem.coarse_grain; the mass is "
         "physical either way) whose centre is in the box; "
         "mean_velocity_in_box: their mean velocity; particle: one particle's position and "
         "velocity; gas_pressure_in_box: the mean gas pressure over the cells whose centres are "
         "in the box (needs a gas section)."},
        {"output.probes[].min",     T::vec3,    "m",      std::nullopt,    any(),                {},
         "Lower corner of the box.", "kind",
         {"count_in_box", "mean_velocity_in_box", "gas_pressure_in_box"}},
        {"output.probes[].max",     T::vec3,    "m",      std::nullopt,    any(),                {},
         "Upper corner of the box; above min in every component.", "kind",
         {"count_in_box", "mean_velocity_in_box", "gas_pressure_in_box"}},
        {"output.probes[].id",      T::integer, "",       std::nullopt,    at_least(0),          {},
         "Id of the particle (of the parcel with dem.coarse_grain), below their count.", "kind",
         {"particle"}},
        {"output.fill_ratio.die",   T::string,  "",       "\"\"",          any(),                {},
         "A count_in_box probe over the die cavity: the fill ratio is its mass at the end over "
         "the mass of the full die at the bulk density of output.fill_ratio.bulk; \"\": none."},
        {"output.fill_ratio.bulk",  T::string,  "",       "\"\"",          any(),                {},
         "A count_in_box probe inside the settled powder at tick 0 (its mass over its box's "
         "volume is the bulk density); required with output.fill_ratio.die."},

        {"nodes.dem.program",       T::string,  "",       "dem-node",      any(),                {},
         "The DEM node program: a bare name (dem-node, liggghts-node, python-dem-node) is the "
         "program of that name next to the coordinator executable, anything else a path "
         "(relative to the scene file). The coordinator's --dem-node overrides it."},
        {"nodes.dem.mpi_ranks",     T::integer, "",       "1",             closed(1, 4096),      {},
         "Processes of the DEM node: above 1, the coordinator starts it as mpirun -np N "
         "--oversubscribe -x GRANAIR_NODE_SECRET PROGRAM ... (the mpirun on PATH; "
         "--allow-run-as-root added for root), for an MPI node such as liggghts-node, whose "
         "rank 0 speaks the protocol. A program that is not MPI-aware would run N times."},
        {"nodes.cfd.program",       T::string,  "",       "cfd-node",      any(),                {},
         "The CFD node program, as nodes.dem.program; the coordinator's --cfd-node overrides it."},
        {"nodes.launch",            T::choice,  "",       "spawn",         any(),
         core::option_names<Launch>(),
         "spawn: the coordinator starts the nodes; external: they are started separately."},
        {"nodes.transport",         T::choice,  "",       "ipc",           any(),
         core::option_names<Transport>(),
         "Transport between the coordinator and spawned nodes."},
        {"nodes.endpoint",          T::string,  "",       "\"\"",          any(),                {},
         "Where the coordinator binds; required when nodes.launch is external."},
        {"nodes.handshake_timeout", T::number,  "s",      "10",            open_closed(0, 3600), {},
         "Time for every node to say Hello, and then to be Ready; a node that reports its "
         "setup's progress (the dem-node while it settles the powder) may take longer, and is "
         "held to nodes.progress_timeout instead."},
        {"nodes.heartbeat_interval",T::number,  "s",      "0.2",           open_closed(0, 60),   {},
         "Time between heartbeats."},
        {"nodes.heartbeat_timeout", T::number,  "s",      "10",            open_closed(0, 3600), {},
         "Silence after which a node is dead; above heartbeat_interval."},
        {"nodes.progress_timeout",  T::number,  "s",      "30",           open_closed(0, 86400), {},
         "Time without progress after which a node is hung (in an Advance, or in a setup that "
         "reports its progress)."},
        {"nodes.checksum_arrays",   T::choice,  "",       "auto",          any(),
         core::option_names<AutoSwitch>(),
         "Checksum bulk array frames, not only their lengths. auto: only for nodes on other "
         "hosts (bytes that stay in this host's memory cannot be corrupted in transit)."},
        {"nodes.shared_memory",     T::choice,  "",       "auto",          any(),
         core::option_names<AutoSwitch>(),
         "Send large arrays (particle states) through shared memory instead of the socket. "
         "auto: for nodes on the coordinator's host."},
        {"nodes.curve.secret_key",  T::string,  "",       "\"\"",          any(),                {},
         "nodes.launch external: the coordinator's CURVE secret key file (coordinator "
         "--make-keys NAME writes NAME.key and NAME.pub); its nodes connect with --curve-key and "
         "--server-key NAME.pub, and every connection is authenticated and encrypted. Required "
         "for a tcp endpoint that is not loopback; a path relative to the scene file."},
        {"nodes.curve.authorized_keys", T::string, "",    "\"\"",          any(),                {},
         "The public keys of the nodes that may join: a file (one key a line) or a directory "
         "(its *.pub files); required with nodes.curve.secret_key."},
    };
    // clang-format on
}

std::vector<SectionSpec> make_sections() {
    // A node's part may live in a file of its own: dem (the DEM node's Setup), gas (the CFD
    // node's) and walls (both nodes', and often a long list). The others are the coordinator's
    // (the run, the schedule, the output, the processes) and stay in the scene file.
    return {
        {"scene", false, "The run as a whole."},
        {"dem", false,
         "The particles (DEM): time step, gravity, threads, the contact law and the initial "
         "particle set.",
         true},
        {"walls", true,
         "The walls the particles collide with: a list, one item per wall. Optional: without "
         "it, no walls.",
         true},
        {"bodies", true,
         "Rigid bodies made of several walls (the shoe: its back and front walls) that move as "
         "one: a list, one item per body, each with the motion of all its walls. Optional.",
         false},
        {"gas", true,
         "The gas (CFD) on a regular grid. Optional: without it, vacuum (no cfd-node).", true},
        {"coupling", false,
         "How often and in which order the particles and the gas exchange, and which of the "
         "gas-particle interactions run."},
        {"output", false, "What is written to the results file, and how often."},
        {"nodes", false, "How the coordinator starts and watches the node processes."},
    };
}

// gas.boundaries.<face>.speed_knots, one list per face (paths in static storage).
std::vector<ListSpec> knot_lists() {
    static const std::vector<std::string> paths = [] {
        std::vector<std::string> p;
        for (const char* face : kGasFaces)
            p.push_back(std::string("gas.boundaries.") + face + ".speed_knots");
        return p;
    }();
    std::vector<ListSpec> lists;
    for (const std::string& path : paths)
        lists.push_back(
            {path,
             "Inlet only: the inlet's speed in time (a fluidization ramp), knots {time, speed}, "
             "linear between knots, held before the first and after the last; it replaces "
             "speed (leave that out). The gas takes the speed of each coupling interval's "
             "midpoint, so the volume that enters over an interval is the knots' integral "
             "(exact unless a knot falls inside the interval: keep knots on multiples of "
             "coupling.interval x dem.dt). Empty (the default): the constant speed. Needs a gas "
             "node that implements the model inlet_ramp; no effect on cost."});
    return lists;
}

std::vector<ListSpec> make_lists() {
    std::vector<ListSpec> lists = make_fixed_lists();
    const std::vector<ListSpec> knots = knot_lists();
    lists.insert(lists.end() - 1, knots.begin(), knots.end());  // before output.probes
    return lists;
}

std::vector<ListSpec> make_fixed_lists() {
    return {
        {"walls",
         "The walls: each a primitive solid (plane, box, cylinder, sphere), possibly inverted "
         "into a container, possibly moving. Contacts with them use dem.contact.particle_wall."},
        {"walls[].parts",
         "The parts of a csg wall (walls[].shape: csg), combined by walls[].op: each a "
         "primitive with its dimensions, possibly inverted; the wall's inverted, gas, motion and "
         "body apply to the composed solid. At least one part, two for a difference."},
        {"walls[].motion",
         "The wall's prescribed translation: velocity knots {time, velocity}, linear between "
         "knots, held before the first and after the last; the wall is where it is written at "
         "t = 0. Empty (the default): static."},
        {"bodies",
         "The bodies: each a name, which its walls name in walls[].body, and one motion for "
         "all of them, so that overriding it (--set bodies[0].motion[1].velocity=...) moves "
         "the body as one. A wall of a body may not have a motion of its own. Each wall stays "
         "a contact partner of its own (one contact per wall, as without the body)."},
        {"bodies[].motion",
         "The body's prescribed translation, as walls[].motion: velocity knots {time, velocity}, "
         "linear between knots, held before the first and after the last; its walls are where "
         "they are written at t = 0. Empty (the default): static."},
        {"output.probes",
         "Time series sampled every output.probe_interval ticks from the particle state."},
    };
}

}  // namespace

const Schema& scene_schema() {
    static const Schema schema(make_keys(), make_sections(), make_lists(),
                               {"scene:, dem:, ...", "walls[0].radius"});
    return schema;
}

std::string_view example_scene_yaml() {
    return R"(# Glass beads falling in air onto the floor of a closed box.
scene:
  name: settling_box
  duration: 0.1             # s: 100000 ticks
dem:
  dt: auto                  # s: t_c/50 = 1.6e-6 s, rounded down to 1e-6 s
  gravity: [0, 0, -9.81]    # m/s^2
  contact:                  # t_c = 8.0e-5 s for two beads (m_eff = m/2)
    particle_particle: {stiffness: 1000, restitution: 0.9, friction: 0.3}
    particle_wall: {stiffness: 1000, restitution: 0.8, friction: 0.4}
  particles:
    count: 1000
    radius: 0.5e-3          # m
    density: 2500           # kg/m^3
    region:
      min: [0.001, 0.001, 0.01] # m
      max: [0.019, 0.019, 0.03]
    seed: 7
walls:                      # a list: one "- " item per wall
  - name: box               # the particles live inside it
    shape: box
    centre: [0.01, 0.01, 0.02]
    half_extents: [0.01, 0.01, 0.02]
    inverted: true
  - name: piston            # a disc pressing down from 0.05 s on
    shape: cylinder
    centre: [0.01, 0.01, 0.035]
    axis: [0, 0, 1]
    radius: 0.008
    half_length: 0.001
    motion:
      - {time: 0.05, velocity: [0, 0, 0]}
      - {time: 0.06, velocity: [0, 0, -0.1]}
gas:
  dt: 5.0e-5                # s: 1 CFD step per coupling interval
  grid:
    cells: [10, 10, 20]
    min: [0, 0, 0]
    max: [0.02, 0.02, 0.04]
coupling:
  interval: 50              # ticks: exchange every 5e-5 s
output:
  particle_interval: 10000  # ticks: a frame every 0.01 s
  field_interval: 10000
  probe_interval: 1000      # ticks: a sample every 0.001 s
  probes:
    - {name: floor_layer, kind: count_in_box, min: [0, 0, 0], max: [0.02, 0.02, 0.002]}
    - {name: bead_0, kind: particle, id: 0}
)";
}

}  // namespace granair::config
