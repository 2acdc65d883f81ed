#pragma once
// The scene as the nodes get it, and what it asks of them. Pure functions of a config::Scene:
// no I/O, no state.
//  - setup_for: the v1::Setup of a node of one role: the Schedule (the same for every node),
//    the DemScene or CfdScene (particles, contact, walls, gas, boundaries, the coupling grid).
//  - minor_requirements, required_capabilities, missing_capability: what a node of one role
//    must speak and be able to do to take part in the scene; the handshake refuses a Hello
//    that falls short, naming the first thing it lacks.
#include <cstdint>
#include <string>
#include <vector>

#include "common/config/scene.hpp"
#include "common/core/grid.hpp"
#include "granair/v1/scene.pb.h"
#include "granair/v1/session.pb.h"

namespace granair::coordinator {

// The clock of the run: dem.dt, coupling.interval, cfd_steps_per_interval, end_tick, order.
v1::Schedule schedule_proto(const config::Scene& scene);

// The gas grid: gas.grid's cells, origin at its box's min corner, its spacing.
// Requires scene.gas.
core::GridShape gas_grid(const config::Scene& scene);

// One wall as the protocol writes it (every field of the scene's wall, whatever its shape).
v1::Wall wall_proto(const config::WallScene& wall);

// The Setup of a node of `role` (ROLE_DEM, or ROLE_CFD for a scene with gas). The DEM gets
// every wall, the CFD the walls immersed in the gas (WallScene.gas).
v1::Setup setup_for(const config::Scene& scene, v1::Role role);

// A protocol minor version a node of some role must speak for this scene, and why (the
// feature of the scene it carries; the reason the handshake gives when refusing).
struct MinorRequirement {
    std::uint32_t minor = 0;
    std::string why;
};
// In the order the handshake checks them; a node below any is refused with the first.
std::vector<MinorRequirement> minor_requirements(const config::Scene& scene, v1::Role role);

// The per-particle arrays of the gas node's ParticleFluidForces (exchange.proto) for this scene:
// those of dem.fluid_force, less the terms coupling.forces switches off.
std::vector<const char*> fluid_terms(const config::Scene& scene);

// What this scene needs a node of `role` to provide and consume (the arrays it exchanges,
// exchange.proto) and implement (models, common/messaging/names.hpp), in the order checked.
v1::Capabilities required_capabilities(const config::Scene& scene, v1::Role role);

// The first entry of `required` that `offered` lacks: "it does not provide 'id'", "it does not
// consume 'force'", "it does not implement the model 'drag_di_felice'"; "" when none.
std::string missing_capability(const v1::Capabilities& required, const v1::Capabilities& offered);

}  // namespace granair::coordinator
