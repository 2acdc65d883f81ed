// A batch of Advances and the checks of their replies (advance.hpp).
#include "coordinator/advance.hpp"

#include <algorithm>
#include <map>
#include <string_view>

#include "common/core/check.hpp"
#include "common/messaging/names.hpp"
#include "coordinator/array_checks.hpp"
#include "coordinator/fault.hpp"
#include "granair/v1/exchange.pb.h"

namespace granair::coordinator {
namespace {

namespace arrays = messaging::arrays;
using core::detail::concat;
using messaging::Message;

// Data sent during an Advance is of its target tick.
void check_tick(Node& n, const char* what, std::int64_t tick, std::int64_t target) {
    if (tick != target)
        fail(n, concat(n.label(), " sent ", what, " of tick ", tick, " while advancing to tick ",
                       target));
}

void check_particle_state(Node& n, const Message& m, std::int64_t target,
                          const std::string& expected, bool kinematics_only) {
    if (n.role != v1::ROLE_DEM) unexpected(n, m, expected);
    const auto ps = m.parse<v1::ParticleState>();
    check_tick(n, "particles", ps.tick(), target);
    // Check the arrays now, so a bad one is this node's error.
    const auto count = static_cast<std::int64_t>(ps.count());
    m.array(arrays::id, v1::UINT64, 1, count);
    for (const char* a : {arrays::position, arrays::velocity})
        m.array(a, v1::FLOAT64, 3, count);
    m.array(arrays::radius, v1::FLOAT64, 1, count);
    // Optional (older nodes do not send it), but checked when present.
    if (m.find(arrays::force)) m.array(arrays::force, v1::FLOAT64, 3, count);
    // Left out of a kinematics_only state (since 1.9), else required.
    if (!kinematics_only || m.find(arrays::angular_velocity))
        m.array(arrays::angular_velocity, v1::FLOAT64, 3, count);
}

// A ParticleState as `to` gets it: "id" and the arrays it consumes (Node::consumes), so that a
// gas node is not sent the angular velocities and forces only the coordinator records. Other
// messages, and every message to a node that declared no consumes, go as they came.
Message for_node(const Node& to, const Message& m) {
    if (m.type() != v1::PARTICLE_STATE || to.consumes.empty()) return m;
    Message out = m;
    std::erase_if(out.arrays, [&](const messaging::Array& a) {
        return a.name() != arrays::id &&
               std::find(to.consumes.begin(), to.consumes.end(), a.name()) == to.consumes.end();
    });
    return out;
}

void check_fields(Node& n, const Message& m, std::int64_t target) {
    check_tick(n, "fields", m.parse<v1::GridFields>().tick(), target);
}

// The arrays' values (array_checks.hpp), once their shapes are known to be right.
void check_values(Node& n, const Message& m, const char* what, std::int64_t target) {
    if (auto bad = bad_array_value(m))
        fail(n,
             concat(n.label(), " sent ", what, " of tick ", target, " with a bad value: ", *bad));
}

void check_fluid_forces(Node& n, const Message& m, std::int64_t target, const std::string& expected,
                        const ReplyRules& rules) {
    if (n.role != v1::ROLE_CFD) unexpected(n, m, expected);
    const auto ff = m.parse<v1::ParticleFluidForces>();
    check_tick(n, "fluid forces", ff.tick(), target);
    // Checked here, so that a bad one is this node's error, not the DEM's.
    const auto count = static_cast<std::int64_t>(ff.count());
    if (ff.count() != rules.particle_count)
        fail(n, concat(n.label(), " sent fluid forces for ", ff.count(), " particles; the DEM has ",
                       rules.particle_count));
    m.array(arrays::id, v1::UINT64, 1, count);
    for (const char* a : rules.fluid_terms)
        m.array(a, v1::FLOAT64, a == std::string_view(arrays::drag_coefficient) ? 1 : 3, count);
}

// Advanced: the target reached, after everything asked for. The node is then ready.
void on_advanced(Node& n, const Message& m, const Request& r) {
    const auto done = m.parse<v1::Advanced>();
    if (done.tick_reached() != r.target_tick)
        fail(n, concat(n.label(), " replied tick ", done.tick_reached(), " to 'advance to tick ",
                       r.target_tick, "' (from tick ", n.tick, ")"));
    if (r.send_particle_state && !n.particle_state)
        fail(n, n.label() + " answered ADVANCED without the particle state it was asked for");
    if (r.send_fields && !n.fields)
        fail(n, n.label() + " answered ADVANCED without the fields it was asked for");
    if (r.send_fluid_forces && !n.fluid_forces)
        fail(n, n.label() + " answered ADVANCED without the fluid forces it was asked for");
    n.finish_advance();
    n.compute_s += done.compute_s();
    n.steps += done.substeps_done();
}

}  // namespace

void advance(NodeLinks& links, const std::vector<Step>& batch, const ReplyRules& rules) {
    if (batch.empty()) return;
    const std::int64_t target = batch.front().request->target_tick;
    std::map<Node*, const Request*> waiting;  // the nodes yet to answer, and what each was asked
    for (const Step& s : batch) {
        const Request& r = *s.request;
        if (r.target_tick != target) throw InternalError("a batch of Advances to several ticks");
        Node& n = *s.node;
        if (s.input) links.forward(n, for_node(n, *s.input));
        v1::Advance a;
        a.set_target_tick(r.target_tick);
        a.set_substeps(r.substeps);
        a.set_send_particle_state(r.send_particle_state);
        a.set_send_fields(r.send_fields);
        a.set_send_fluid_forces(r.send_fluid_forces);
        a.set_kinematics_only(r.kinematics_only);
        n.start_advance(r.target_tick, r.substeps);
        links.send(n, v1::ADVANCE, a);
        waiting[&n] = &r;
    }
    const std::string expected = "data or ADVANCED for tick " + std::to_string(target);
    while (!waiting.empty()) {
        auto ev = links.next_event(std::nullopt);
        if (ev.kind != Event::Kind::message) continue;
        Node& n = *ev.node;
        const Message& m = ev.message;
        if (!waiting.count(&n)) unexpected(n, m, "nothing from this node");
        // A payload or array that does not parse is this node's protocol error.
        try {
            switch (m.type()) {
                case v1::PARTICLE_STATE:
                    check_particle_state(n, m, target, expected, waiting.at(&n)->kinematics_only);
                    check_values(n, m, "its ParticleState", target);
                    n.particle_state = m;
                    break;
                case v1::GRID_FIELDS:
                    check_fields(n, m, target);
                    check_values(n, m, "its GridFields", target);
                    n.fields = m;
                    break;
                case v1::PARTICLE_FLUID_FORCES:
                    check_fluid_forces(n, m, target, expected, rules);
                    check_values(n, m, "its ParticleFluidForces", target);
                    n.fluid_forces = m;
                    break;
                case v1::ADVANCED:
                    on_advanced(n, m, *waiting.at(&n));
                    waiting.erase(&n);
                    break;
                default:
                    unexpected(n, m, expected);
            }
        } catch (const messaging::ProtocolError& e) {
            fail(n, e.what());
        }
    }
}

}  // namespace granair::coordinator
