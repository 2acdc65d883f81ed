// config::Scene -> v1::Setup, and the protocol versions and capabilities a scene needs
// (scene_to_setup.hpp).
#include "coordinator/scene_to_setup.hpp"

#include <algorithm>
#include <optional>

#include "common/messaging/grid_spec.hpp"
#include "common/messaging/model_options_proto.hpp"
#include "common/messaging/names.hpp"
#include "coordinator/fault.hpp"

namespace granair::coordinator {
namespace {

namespace arrays = messaging::arrays;
using messaging::to_proto;

v1::FluidForceMode fluid_force_proto(config::FluidForce f) {
    return f == config::FluidForce::fixed ? v1::FIXED : v1::PER_SUBSTEP;
}

void pairing_to_proto(const config::ContactPairing& c, v1::ContactPairing* out) {
    out->set_stiffness(c.stiffness);
    out->set_restitution(c.restitution);
    out->set_friction(c.friction);
    out->set_tangential_stiffness(c.tangential_stiffness);
}

v1::GasBoundary::Type boundary_type_proto(config::GasBoundaryType t) {
    switch (t) {
        case config::GasBoundaryType::wall:
            return v1::GasBoundary::WALL;
        case config::GasBoundaryType::inlet:
            return v1::GasBoundary::INLET;
        case config::GasBoundaryType::outlet:
            return v1::GasBoundary::OUTLET;
        case config::GasBoundaryType::periodic:
            return v1::GasBoundary::PERIODIC;
    }
    return v1::GasBoundary::TYPE_UNSPECIFIED;
}

// Whether a wall the node of `role` gets is a csg (the CFD gets the gas: true walls).
bool has_csg_wall(const config::Scene& scene, v1::Role role) {
    return std::any_of(scene.dem.walls.begin(), scene.dem.walls.end(), [&](const auto& w) {
        return w.shape == config::WallShape::csg && (role == v1::ROLE_DEM || w.gas);
    });
}

// dem.periodic's axis a as a PeriodicAxis (DemScene.periodic_x/y/z, CfdScene
// .particle_periodic_x/y/z), nullopt where the axis is not periodic (the field stays unset).
std::optional<v1::PeriodicAxis> periodic_axis(const config::DemScene& dem, std::size_t a) {
    if (!dem.periodic[a].on) return std::nullopt;
    v1::PeriodicAxis out;
    out.set_lo(dem.periodic[a].lo);
    out.set_hi(dem.periodic[a].hi);
    return out;
}

void dem_scene(const config::Scene& scene, v1::DemScene* d) {
    const config::DemScene& dem = scene.dem;
    *d->mutable_gravity() = to_proto(dem.gravity);
    const auto& p = dem.particles;
    auto* ps = d->mutable_particles();
    ps->set_count(static_cast<std::uint64_t>(p.count));
    ps->set_radius(p.radius);
    ps->set_density(p.density);
    *ps->mutable_region()->mutable_min() = to_proto(p.region.min);
    *ps->mutable_region()->mutable_max() = to_proto(p.region.max);
    ps->set_seed(p.seed);
    ps->set_radius_max(p.radius_max);
    ps->set_settle_time_s(p.settle_time);
    ps->mutable_positions()->Reserve(static_cast<int>(3 * p.positions.size()));
    for (const core::Vec3& x : p.positions)
        for (int a = 0; a < 3; ++a)
            ps->add_positions(x[a]);
    for (double r : p.radii)
        ps->add_radii(r);
    *ps->mutable_velocity() = to_proto(p.velocity);
    ps->mutable_velocities()->Reserve(static_cast<int>(3 * p.velocities.size()));
    for (const core::Vec3& v : p.velocities)
        for (int a = 0; a < 3; ++a)
            ps->add_velocities(v[a]);
    if (scene.gas) *d->mutable_coupling_grid() = to_proto(gas_grid(scene));
    pairing_to_proto(dem.contact.particle_particle, d->mutable_particle_particle());
    pairing_to_proto(dem.contact.particle_wall, d->mutable_particle_wall());
    for (const config::WallScene& w : dem.walls)
        *d->add_walls() = wall_proto(w);
    d->set_threads(static_cast<std::uint32_t>(dem.threads));
    d->set_neighbor_skin(dem.neighbor_skin);
    d->set_fluid_force(fluid_force_proto(dem.fluid_force));
    d->set_load_balance(dem.load_balance == config::LoadBalance::work ? v1::BY_WORK : v1::BY_SPEED);
    // A run balanced by work is reproducible bit for bit: its team does not change either.
    d->set_fixed_threads(dem.thread_team == config::ThreadTeam::fixed ||
                         dem.load_balance == config::LoadBalance::work);
    d->set_dashpot(dem.contact.dashpot == config::Dashpot::implicit ? v1::IMPLICIT : v1::HALF_STEP);
    if (p.coarse_grain > 1) d->set_coarse_grain(p.coarse_grain);  // unset (0): none
    if (auto x = periodic_axis(dem, 0)) *d->mutable_periodic_x() = *x;
    if (auto y = periodic_axis(dem, 1)) *d->mutable_periodic_y() = *y;
    if (auto z = periodic_axis(dem, 2)) *d->mutable_periodic_z() = *z;
    // Since 1.9; left unset while on, so that a scene with every term reads as before.
    if (!scene.coupling.drag) d->set_drag_off(true);
    if (!scene.coupling.pressure_gradient) d->set_pressure_gradient_off(true);
}

void cfd_scene(const config::Scene& scene, v1::CfdScene* c) {
    const config::GasScene& gas = *scene.gas;
    c->set_density(gas.density);
    c->set_viscosity(gas.viscosity);
    *c->mutable_gravity() = to_proto(scene.dem.gravity);
    *c->mutable_grid() = to_proto(gas_grid(scene));
    c->set_max_dt_s(gas.dt);
    c->set_drag_law(to_proto(gas.drag_law));
    c->set_void_fraction_model(to_proto(gas.void_fraction_model));
    c->set_void_fraction_floor(gas.void_fraction_floor);
    c->set_pressure_tolerance(gas.pressure_tolerance);
    c->set_immersed_forcing(to_proto(gas.immersed_forcing));
    c->set_continuity(to_proto(gas.continuity));
    c->set_fluid_force(fluid_force_proto(scene.dem.fluid_force));
    if (scene.dem.particles.coarse_grain > 1) c->set_coarse_grain(scene.dem.particles.coarse_grain);
    if (auto x = periodic_axis(scene.dem, 0)) *c->mutable_particle_periodic_x() = *x;
    if (auto y = periodic_axis(scene.dem, 1)) *c->mutable_particle_periodic_y() = *y;
    if (auto z = periodic_axis(scene.dem, 2)) *c->mutable_particle_periodic_z() = *z;
    if (scene.coupling.feedback == config::Feedback::one_way) c->set_one_way(true);
    if (!scene.coupling.drag) c->set_drag_off(true);
    if (!scene.coupling.pressure_gradient) c->set_pressure_gradient_off(true);
    for (const config::GasBoundary& b : gas.boundaries) {
        auto* out = c->add_boundaries();
        out->set_type(boundary_type_proto(b.type));
        out->set_speed(b.speed_knots.empty() ? b.speed : b.speed_knots.front().speed);
        out->set_profile(to_proto(b.profile));
        out->set_pressure(b.pressure);
        for (const config::SpeedKnot& k : b.speed_knots) {
            v1::SpeedKnot* knot = out->add_speed_knots();
            knot->set_time_s(k.time);
            knot->set_speed(k.speed);
        }
    }
    for (const config::WallScene& w : scene.dem.walls)
        *(w.gas ? c->add_walls() : c->add_particle_walls()) = wall_proto(w);
}

// Whether the scene switches a fluid force term off (coupling.forces.*; model
// fluid_force_terms).
bool terms_switched_off(const config::Scene& scene) {
    return scene.gas && (!scene.coupling.drag || !scene.coupling.pressure_gradient);
}

}  // namespace

std::vector<const char*> fluid_terms(const config::Scene& scene) {
    if (scene.dem.fluid_force == config::FluidForce::fixed) return {arrays::force};
    std::vector<const char*> terms;
    if (scene.coupling.drag)
        terms.insert(terms.end(), {arrays::drag_coefficient, arrays::gas_velocity});
    if (scene.coupling.pressure_gradient) terms.push_back(arrays::pressure_gradient);
    return terms;
}

namespace {

void require_gas(const config::Scene& scene, const char* what) {
    if (!scene.gas) throw InternalError(std::string(what) + " of a CFD node for a vacuum scene");
}

}  // namespace

v1::Schedule schedule_proto(const config::Scene& scene) {
    v1::Schedule s;
    s.set_dem_dt_s(scene.dem.dt);
    s.set_coupling_interval(scene.coupling.interval);
    s.set_cfd_steps_per_interval(scene.cfd_steps_per_interval);
    s.set_end_tick(scene.end_tick);
    s.set_order(scene.coupling.order == config::CouplingOrder::serial ? v1::SERIAL : v1::PARALLEL);
    return s;
}

core::GridShape gas_grid(const config::Scene& scene) {
    require_gas(scene, "the gas grid");
    core::GridShape g;
    const auto& grid = scene.gas->grid;
    for (int a = 0; a < 3; ++a)
        g.cells[a] = grid.cells[a];
    g.origin = grid.box.min;
    g.spacing = grid.spacing();
    return g;
}

v1::Wall wall_proto(const config::WallScene& w) {
    v1::Wall wall;
    wall.set_name(w.name);
    switch (w.shape) {
        case config::WallShape::plane:
            wall.set_shape(v1::Wall::PLANE);
            break;
        case config::WallShape::box:
            wall.set_shape(v1::Wall::BOX);
            break;
        case config::WallShape::cylinder:
            wall.set_shape(v1::Wall::CYLINDER);
            break;
        case config::WallShape::sphere:
            wall.set_shape(v1::Wall::SPHERE);
            break;
        case config::WallShape::csg:
            wall.set_shape(v1::Wall::CSG);
            wall.set_csg_op(w.op == config::CsgOp::union_of       ? v1::Wall::UNION
                            : w.op == config::CsgOp::intersection ? v1::Wall::INTERSECTION
                                                                  : v1::Wall::DIFFERENCE);
            for (const config::WallScene& part : w.parts)
                *wall.add_parts() = wall_proto(part);
            break;
    }
    *wall.mutable_point() = to_proto(w.point);
    *wall.mutable_normal() = to_proto(w.normal);
    *wall.mutable_centre() = to_proto(w.centre);
    *wall.mutable_half_extents() = to_proto(w.half_extents);
    *wall.mutable_axis() = to_proto(w.axis);
    wall.set_radius(w.radius);
    wall.set_half_length(w.half_length);
    wall.set_inverted(w.inverted);
    for (const config::VelocityKnot& k : w.motion) {
        auto* knot = wall.add_motion();
        knot->set_time_s(k.time);
        *knot->mutable_velocity() = to_proto(k.velocity);
    }
    return wall;
}

v1::Setup setup_for(const config::Scene& scene, v1::Role role) {
    v1::Setup s;
    *s.mutable_schedule() = schedule_proto(scene);
    s.set_gas_coupled(scene.gas.has_value());
    if (role == v1::ROLE_DEM) {
        dem_scene(scene, s.mutable_dem());
        if (!scene.dem.liggghts.empty()) {
            v1::NodeConfig* c = s.mutable_node_config();
            c->set_input(scene.dem.liggghts.input);
            for (const config::NodeFile& f : scene.dem.liggghts.files) {
                v1::NodeFile* nf = c->add_files();
                nf->set_name(f.name);
                nf->set_content(f.content);
            }
        }
    } else {
        require_gas(scene, "the Setup");
        cfd_scene(scene, s.mutable_cfd());
    }
    return s;
}

std::vector<MinorRequirement> minor_requirements(const config::Scene& scene, v1::Role role) {
    std::vector<MinorRequirement> r;
    // 1.7 added DemScene/CfdScene.coarse_grain: an older node would run the parcels with the
    // forces of particles of their size.
    if (scene.dem.particles.coarse_grain > 1)
        r.push_back({7, "this scene's dem.coarse_grain needs a " +
                            std::string(role == v1::ROLE_CFD ? "gas" : "DEM") +
                            " node of 1.7 or later"});
    // 1.8 added DemScene.periodic_x/y/z and CfdScene.particle_periodic_x/y/z: an older node
    // would keep the particles in an open box and its kernel off the far faces.
    if (scene.dem.any_periodic())
        r.push_back({8, "this scene's dem.periodic needs a " +
                            std::string(role == v1::ROLE_CFD ? "gas" : "DEM") +
                            " node of 1.8 or later"});
    // 1.5 added SAVE_STATE / RESTORE_STATE.
    if (scene.output.checkpoint_interval > 0)
        r.push_back({5, std::string("this scene's output.checkpoint_interval needs ") +
                            (role == v1::ROLE_CFD ? "a gas" : "a DEM") + " node of 1.5 or later"});
    // 1.7 added Wall.CSG: an older node would refuse the shape at its Setup.
    if (has_csg_wall(scene, role))
        r.push_back({7, std::string("this scene's csg walls need ") +
                            (role == v1::ROLE_CFD ? "a gas" : "a DEM") + " node of 1.7 or later"});
    // 1.9 added DemScene/CfdScene drag_off and pressure_gradient_off: an older node would
    // compute the term anyway (and a DEM would refuse fluid forces without its arrays).
    if (terms_switched_off(scene))
        r.push_back({9, std::string("this scene's coupling.forces (a term switched off) needs ") +
                            (role == v1::ROLE_CFD ? "a gas" : "a DEM") + " node of 1.9 or later"});
    if (role == v1::ROLE_CFD) {
        // 1.9 added CfdScene.one_way: an older gas node would feel the particles.
        if (scene.coupling.feedback == config::Feedback::one_way)
            r.push_back(
                {9, "this scene's coupling.feedback: one_way needs a gas node of 1.9 or later"});
        // 1.1 added the CFD's ParticleFluidForces (Advance.send_fluid_forces): a 1.0 gas node
        // would ignore the request and the run would stop at its first interval.
        r.push_back({1, "a gas node must speak 1.1 or later (it sends ParticleFluidForces)"});
        // 1.4 carries the gas model options as enums: a 1.3 gas node would read none of them
        // and run its defaults whatever the scene names.
        r.push_back({4,
                     "a gas node must speak 1.4 or later (it reads the gas model options, "
                     "gas.drag and the like, as the protocol's enums)"});
        // 1.7 added GasBoundary.speed_knots: an older node would hold the first knot's speed.
        const auto& faces = scene.gas->boundaries;
        if (std::any_of(faces.begin(), faces.end(),
                        [](const config::GasBoundary& b) { return !b.speed_knots.empty(); }))
            r.push_back({7, "this scene's inlet speed_knots need a gas node of 1.7 or later"});
    } else if (role == v1::ROLE_DEM) {
        // 1.2 added ParticleSet.positions: a 1.1 DEM node would start from its lattice instead.
        if (!scene.dem.particles.positions.empty())
            r.push_back({2,
                         "this scene's dem.particles.positions_file needs a DEM node of 1.2 "
                         "or later"});
        // 1.5 added ParticleSet.radii: a 1.4 DEM node would draw the radii again, and a
        // polydisperse packing would start overlapping.
        if (!scene.dem.particles.radii.empty())
            r.push_back({5,
                         "this scene's positions file gives the radii, which needs a DEM node "
                         "of 1.5 or later"});
        // 1.3 added DemScene.load_balance: a 1.2 DEM node would balance by speed, and a run
        // the scene asks to be reproducible would not be.
        if (scene.dem.load_balance == config::LoadBalance::work)
            r.push_back(
                {3, "this scene's dem.load_balance: work needs a DEM node of 1.3 or later"});
        // 1.6 added Setup.node_config: an older node would run without the deck.
        if (!scene.dem.liggghts.empty())
            r.push_back({6, "this scene's dem.liggghts.input needs a DEM node of 1.6 or later"});
        // 1.7 added ParticleSet.velocity(ies): an older node would start the particles at rest.
        if (scene.dem.particles.has_initial_velocity())
            r.push_back({7,
                         "this scene's initial particle velocities (dem.particles.velocity or "
                         "the positions file's vx,vy,vz) need a DEM node of 1.7 or later"});
    }
    return r;
}

v1::Capabilities required_capabilities(const config::Scene& scene, v1::Role role) {
    v1::Capabilities c;
    const auto add = [](auto* list, const auto& names) {
        for (const char* n : names)
            *list->Add() = n;
    };
    // A node that cannot save and restore its state is refused when the scene checkpoints.
    if (scene.output.checkpoint_interval > 0) c.add_models(messaging::models::checkpoint);
    if (has_csg_wall(scene, role)) c.add_models(messaging::models::csg_walls);
    // Parcels: a node that does not know them would treat them as particles of their size.
    if (scene.dem.particles.coarse_grain > 1) c.add_models(messaging::models::coarse_grain);
    // A node that ignored the periods would keep the particles (or their volume) off the faces.
    if (scene.dem.any_periodic()) c.add_models(messaging::models::periodic_particles);
    // A node that ignored a term switched off would compute it, or refuse the forces without it.
    if (terms_switched_off(scene)) c.add_models(messaging::models::fluid_force_terms);
    if (role == v1::ROLE_DEM) {
        if (!scene.dem.liggghts.empty()) c.add_models(messaging::models::liggghts_input);
        if (scene.dem.particles.has_initial_velocity())
            c.add_models(messaging::models::initial_velocity);
        // (A node that names the model reads DemScene.dashpot: no minor requirement of its own.)
        if (scene.dem.contact.dashpot == config::Dashpot::implicit)
            c.add_models(messaging::models::dashpot_implicit);
        add(c.mutable_provides(),
            std::vector<const char*>{arrays::id, arrays::position, arrays::velocity,
                                     arrays::angular_velocity, arrays::radius});
        if (scene.gas) add(c.mutable_consumes(), fluid_terms(scene));
        return c;
    }
    require_gas(scene, "the capabilities");
    add(c.mutable_provides(), fluid_terms(scene));
    add(c.mutable_provides(),
        std::vector<const char*>{arrays::gas_velocity, arrays::pressure, arrays::void_fraction});
    add(c.mutable_consumes(),
        std::vector<const char*>{arrays::id, arrays::position, arrays::velocity, arrays::radius});
    namespace models = messaging::models;
    // The drag law runs only where the drag does.
    if (scene.coupling.drag) c.add_models(models::name(scene.gas->drag_law));
    if (scene.coupling.feedback == config::Feedback::one_way)
        c.add_models(models::one_way_coupling);
    c.add_models(models::name(scene.gas->void_fraction_model));
    const auto& faces = scene.gas->boundaries;
    if (std::any_of(faces.begin(), faces.end(),
                    [](const config::GasBoundary& b) { return !b.speed_knots.empty(); }))
        c.add_models(models::inlet_ramp);
    // The default continuity form is every gas node's; another must be named.
    if (scene.gas->continuity != config::GasScene{}.continuity)
        c.add_models(models::name(scene.gas->continuity));
    // A gas node that ignored CfdScene.particle_walls would put particle volume across them.
    if (std::any_of(scene.dem.walls.begin(), scene.dem.walls.end(),
                    [](const config::WallScene& w) { return !w.gas; }))
        c.add_models(models::void_fraction_walls);
    return c;
}

std::string missing_capability(const v1::Capabilities& required, const v1::Capabilities& offered) {
    const auto has = [](const auto& list, const std::string& name) {
        return std::find(list.begin(), list.end(), name) != list.end();
    };
    for (const auto& p : required.provides())
        if (!has(offered.provides(), p)) return "it does not provide '" + p + "'";
    for (const auto& c : required.consumes())
        if (!has(offered.consumes(), c)) return "it does not consume '" + c + "'";
    for (const auto& m : required.models())
        if (!has(offered.models(), m))
            return "it does not implement the model '" + m + "'" +
                   (m == messaging::models::dashpot_implicit
                        ? " (dem.contact.dashpot: implicit; dem.contact.dashpot: half_step runs "
                          "on every DEM node)"
                    : m == messaging::models::periodic_particles ? " (dem.periodic)"
                    : m == messaging::models::one_way_coupling   ? " (coupling.feedback: one_way)"
                    : m == messaging::models::fluid_force_terms
                        ? " (coupling.forces: a fluid force term switched off)"
                        : "");
    return "";
}

}  // namespace granair::coordinator
