#pragma once
// The names both sides of the wire use: the bulk arrays of exchange.proto (each one's dtype,
// components and unit are listed there) and the models a node declares in
// Capabilities.models (session.proto). Nodes list from here what they provide, consume and
// implement; the coordinator checks each Hello against the same names and reads the arrays
// by them.
#include <string>

#include "common/core/model_options.hpp"

namespace granair::messaging {

namespace arrays {
// ParticleState (and ParticleFluidForces' "id").
inline constexpr const char* id = "id";
inline constexpr const char* position = "position";
inline constexpr const char* velocity = "velocity";
inline constexpr const char* angular_velocity = "angular_velocity";
inline constexpr const char* radius = "radius";
inline constexpr const char* force = "force";  // also ParticleFluidForces, fixed
// ParticleFluidForces, per_substep.
inline constexpr const char* drag_coefficient = "drag_coefficient";
inline constexpr const char* gas_velocity = "gas_velocity";  // also GridFields
inline constexpr const char* pressure_gradient = "pressure_gradient";
// GridFields.
inline constexpr const char* void_fraction = "void_fraction";
inline constexpr const char* pressure = "pressure";
inline constexpr const char* solid_fraction = "solid_fraction";
}  // namespace arrays

namespace models {
// Walls that move (by their prescribed motion); a DEM node's and a gas node's.
inline constexpr const char* moving_walls = "moving_walls";
// A gas node's walls, immersed as signed distance functions.
inline constexpr const char* immersed_walls_sdf = "immersed_walls_sdf";
// A gas node's (since 1.7): its void fraction keeps the particle volume on the particles' side
// of CfdScene.particle_walls (the scene's `gas: false` walls); a scene with such walls and gas
// refuses a gas node without it.
inline constexpr const char* void_fraction_walls = "void_fraction_walls";
// Any node's (since 1.5): SAVE_STATE / RESTORE_STATE, a run checkpointed and resumed bit for bit.
inline constexpr const char* checkpoint = "checkpoint";
// A DEM node's (since 1.6): it runs the LIGGGHTS input deck of Setup.node_config (scene keys
// dem.liggghts.*); a scene that names one refuses a DEM node without it.
inline constexpr const char* liggghts_input = "liggghts_input";
// A DEM node's (since 1.7): it starts the particles at ParticleSet.velocity / velocities at
// tick 0 (scene keys dem.particles.velocity, the positions file's vx,vy,vz columns).
inline constexpr const char* initial_velocity = "initial_velocity";
// Any node's that gets walls (since 1.7): it builds a Wall of shape CSG from its parts
// (csg_op, parts; common/geometry/csg.hpp); a scene with a csg wall refuses a node without it.
inline constexpr const char* csg_walls = "csg_walls";
// A gas node's (since 1.7): an inlet's speed follows GasBoundary.speed_knots in time.
inline constexpr const char* inlet_ramp = "inlet_ramp";
// A DEM node's (since 1.7): the contact dashpots at the step's own velocity (DemScene.dashpot
// IMPLICIT, scene key dem.contact.dashpot: implicit); a scene that sets it refuses a DEM node
// without it.
inline constexpr const char* dashpot_implicit = "dashpot_implicit";
// A DEM node's and a gas node's (since 1.7): dem.coarse_grain, parcels of l^3 particles
// (DemScene.coarse_grain, CfdScene.coarse_grain); a scene with l > 1 refuses a node without it.
inline constexpr const char* coarse_grain = "coarse_grain";
// A DEM node's and a gas node's (since 1.8): periodic particle boundaries (dem.periodic;
// DemScene.periodic_x/y/z: wrap, minimum-image contacts; CfdScene.particle_periodic_x/y/z: the
// void fraction and drag wrap round those faces); a scene with any refuses a node without it.
inline constexpr const char* periodic_particles = "periodic_particles";
// A gas node's (since 1.9): CfdScene.one_way, the gas sees no particles (scene key
// coupling.feedback: one_way); such a scene refuses a gas node without it.
inline constexpr const char* one_way_coupling = "one_way_coupling";
// A DEM node's and a gas node's (since 1.9): DemScene/CfdScene drag_off and
// pressure_gradient_off, ParticleFluidForces without the arrays of a term switched off (scene
// keys coupling.forces.*); a scene that switches one off refuses a node without it.
inline constexpr const char* fluid_force_terms = "fluid_force_terms";
// A DEM node's: gravity, the linear spring-dashpot contact with tangential history (eq. 2-6),
// walls as signed distance functions, the -V grad p force, drag recomputed every substep or a
// fixed fluid force (dem.fluid_force), the void fraction by cell centre.
inline constexpr const char* gravity = "gravity";
inline constexpr const char* contact_hooke_history = "contact_hooke_history";
inline constexpr const char* walls_sdf = "walls_sdf";
inline constexpr const char* pressure_gradient_force = "pressure_gradient_force";
inline constexpr const char* drag_per_substep = "drag_per_substep";
inline constexpr const char* fluid_force_fixed = "fluid_force_fixed";
inline constexpr const char* void_fraction_cell_centre = "void_fraction_cell_centre";

// The model name of a scene's option: "drag_" + gas.drag, "void_fraction_" +
// gas.void_fraction.model, "continuity_" + gas.continuity.
inline std::string name(core::DragLaw o) {
    return "drag_" + std::string(core::option_name(o));
}
inline std::string name(core::VoidFractionModel o) {
    return "void_fraction_" + std::string(core::option_name(o));
}
inline std::string name(core::ContinuityForm o) {
    return "continuity_" + std::string(core::option_name(o));
}
}  // namespace models

}  // namespace granair::messaging
