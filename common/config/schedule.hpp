#pragma once
// The scene's time rules, in one place: dem.dt against the contact duration (the time-step
// rule of common/core/time_step.hpp, and dem.dt: auto), and the schedule every interval must
// fit. Both run on a built Scene; the Document gives the places for messages.
//
// Each refusal is a core::InputError naming the key and the numbers that do not fit, at the
// key's place, or at the other key's where only that one came from an override
// (Document::place_of_pair).
#include <cstdint>
#include <optional>

#include "common/config/document.hpp"
#include "common/config/scene.hpp"

namespace granair::config {

// Schedule ratios (scene.duration / dem.dt, coupling.interval x dem.dt / gas.dt) must be within
// this relative distance of a whole number: far above floating-point rounding (~1e-16), far
// below one step in any realistic run (1e-9 of 1e8 ticks is 0.1 tick).
inline constexpr double kScheduleTolerance = 1e-9;

// dem.dt against t_c, the shortest contact duration of the lightest particle: the one of
// radius dem.particles.radius, mass m = 4/3 pi r^3 rho, against another one
// (dem.contact.particle_particle) and a wall (dem.contact.particle_wall); core::shortest_contact.
// Reads scene.dem.particles, scene.dem.contact (its stiffness already scaled by
// stiffness_scale and coarse_grain), scene.dem.dt_auto and steps_per_contact. With dt_auto, sets
// scene.dem.dt to core::auto_time_step(t_c, scene.dem.steps_per_contact) (t_c/N, N = 50 by
// default, rounded down to 1, 2 or 5 x 10^k s), at
// most dem.dt's largest value in the schema; else refuses scene.dem.dt (as written) above
// core::max_time_step(t_c) = t_c/20 (core::within_time_step_limit), naming the limit, the
// pairing and its numbers.
void resolve_time_step(const Document& document, Scene& scene);

// The schedule, with the resolved dem.dt, in this order:
//  1. scene.duration / dem.dt is a whole number of ticks (at most 1e15): scene.end_tick;
//  2. end_tick is a multiple of coupling.interval;
//  3. with gas, coupling.interval x dem.dt is a whole number (at least 1) of gas.dt:
//     scene.cfd_steps_per_interval (0 without gas);
//  4. output.particle_interval, .field_interval, .probe_interval and .checkpoint_interval are
//     multiples of coupling.interval.
// Fills end_tick and cfd_steps_per_interval, or refuses with a value that would fit.
void check_schedule(const Document& document, Scene& scene);

// The whole number n >= 1 that `ratio` is within a relative kScheduleTolerance of
// (|ratio - n| <= kScheduleTolerance n), or nullopt (also for ratio < 0.5 or >= 9e15).
std::optional<std::int64_t> whole_multiple(double ratio);

}  // namespace granair::config
