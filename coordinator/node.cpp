// The node lifecycle's transitions and a node's messages (node.hpp).
#include "coordinator/node.hpp"

#include "common/core/check.hpp"
#include "coordinator/fault.hpp"

namespace granair::coordinator {

const char* to_string(NodeState state) {
    switch (state) {
        case NodeState::joined:
            return "joined";
        case NodeState::setting_up:
            return "setting up";
        case NodeState::ready:
            return "ready";
        case NodeState::advancing:
            return "advancing";
        case NodeState::shutting_down:
            return "shutting down";
        case NodeState::gone:
            return "gone";
    }
    return "?";
}

bool transition_allowed(NodeState from, NodeState to) {
    using S = NodeState;
    if (to == S::gone) return true;
    if (from == S::gone) return false;
    if (to == S::shutting_down) return true;
    switch (from) {
        case S::joined:
            return to == S::setting_up;
        case S::setting_up:
            return to == S::ready;
        case S::ready:
            return to == S::advancing;
        case S::advancing:
            return to == S::ready;
        case S::shutting_down:
            return false;
        case S::gone:
            return false;
    }
    return false;
}

const char* role_label(v1::Role role) {
    return role == v1::ROLE_DEM ? "dem" : "cfd";
}

void Node::set_state(NodeState to) {
    if (!transition_allowed(state_, to))
        throw InternalError(core::detail::concat(label(), " cannot go from ", to_string(state_),
                                                 " to ", to_string(to)));
    state_ = to;
}

void Node::start_advance(std::int64_t target, std::int64_t substeps) {
    set_state(NodeState::advancing);
    target_ = target;
    substeps_ = substeps;
    last_progress = Clock::now();
    idle_in_advance.reset();
    particle_state.reset();
    fields.reset();
    fluid_forces.reset();
}

void Node::finish_advance() {
    set_state(NodeState::ready);
    tick = target_;
}

std::string Node::label() const {
    std::string s = "node '" + name + "'";
    if (pid > 0) s += " (pid " + std::to_string(pid) + ")";
    return s;
}

std::string Node::doing() const {
    switch (state_) {
        case NodeState::joined:
            return "waiting for its Setup";
        case NodeState::ready:
            return "waiting";
        case NodeState::advancing:
            return "advancing to tick " + std::to_string(target_);
        default:
            return to_string(state_);
    }
}

void fail(Node& n, const std::string& message) {
    n.set_state(NodeState::gone);
    throw RunError(message);
}

void unexpected(Node& n, const messaging::Message& m, const std::string& expected) {
    fail(n,
         core::detail::concat(n.label(), " sent an unexpected ", messaging::type_name(m.type()),
                              " at tick ", m.tick(), " while the coordinator expected ", expected));
}

}  // namespace granair::coordinator
