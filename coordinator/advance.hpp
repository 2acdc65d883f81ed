#pragma once
// One batch of the coupling schedule on the wire, and the checks of every reply to it.
//
// advance(): for each step of the batch, in order, forwards its input (if any) and sends its
// Advance; then collects replies until every node of the batch has answered Advanced. Each
// reply is checked, and any that fails ends the run naming the node (which is marked gone):
//   - only a node of the batch may send, and only ParticleState (a DEM), GridFields,
//     ParticleFluidForces (a CFD) or Advanced;
//   - the data's tick and Advanced.tick_reached are the target tick;
//   - ParticleState: id (uint64), position, velocity, angular_velocity (float64 x 3) and
//     radius (float64) for its count, and force (float64 x 3) when present;
//   - ParticleFluidForces: for the DEM's particle count (from its Ready); id, and force
//     (dem.fluid_force: fixed) or drag_coefficient, gas_velocity, pressure_gradient;
//   - Advanced comes after the data the Advance asked for.
// On return each node of the batch is ready at the target tick and holds what it sent
// (Node::particle_state, fields, fluid_forces).
#include <cstdint>
#include <vector>

#include "common/config/scene.hpp"
#include "common/messaging/message.hpp"
#include "coordinator/node.hpp"
#include "coordinator/node_links.hpp"
#include "coordinator/schedule.hpp"

namespace granair::coordinator {

// One request of a batch, bound to its node and its input.
struct Step {
    Node* node = nullptr;
    const Request* request = nullptr;
    const messaging::Message* input = nullptr;  // forwarded before the Advance, or null
};

// What the replies are checked against, beyond the requests.
struct ReplyRules {
    std::uint64_t particle_count = 0;  // the DEM's, from its Ready
    // The arrays of the gas node's ParticleFluidForces besides "id" (fluid_terms(), of
    // dem.fluid_force and coupling.forces).
    std::vector<const char*> fluid_terms;
};

// Every step's target_tick must be the same (the batch's).
void advance(NodeLinks& links, const std::vector<Step>& batch, const ReplyRules& rules);

}  // namespace granair::coordinator
