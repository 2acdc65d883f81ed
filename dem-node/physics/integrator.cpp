// The integrator: velocity Verlet (see dem_model.hpp) as kick pass (DemModel::kick, with
// the fluid forces and the exact drag kick) and as run() drives it: the closing and opening
// half kicks of consecutive steps joined into one kick of dt, the kick fused into the force
// pass where no fluid force acts, and several steps per sweep where steps_for_one_sweep()
// allows. Writes the particles' motion, the clock, the travel since the last build and the
// step counters; calls the neighbour build and the force pass.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "common/core/check.hpp"
#include "dem-node/physics/kick.hpp"
#include "dem-node/physics/model_state.hpp"

namespace granair::dem {

namespace {
using Clock = std::chrono::steady_clock;
}  // namespace

DemModel::Drift DemModel::kick(double h, double drift) {
    detail::Particles& p = particles_;
    detail::FluidForces& fluid = impl_->fluid;
    detail::ThreadRanges& ranges = impl_->ranges;
    const detail::KickArrays arrays{p.position.data(), p.velocity.data(), p.force.data(),
                                    p.torque.data(),   p.mass.data(),     params_.gravity};
    double* __restrict v = p.velocity.data();
    double* __restrict w = p.angular_velocity.data();
    const double* __restrict f = p.force.data();
    const double* __restrict t = p.torque.data();
    const double* __restrict inv_m = p.inv_mass.data();
    const double* __restrict inv_i = p.inv_inertia.data();
    detail::KickResult r;
    if (fluid.drag && fluid.grad_p.empty() && h == params_.dt) {
        // The same update as below with the per-slot factors built once (build_drag_kick).
        if (fluid.drag_kick.h != h) fluid.build_drag_kick(p, h);
        const double* __restrict decay = fluid.drag_kick.decay.data();
        const double* __restrict gain = fluid.drag_kick.gain.data();
        const double* __restrict target = fluid.drag_kick.target.data();
        r = detail::kick_all(
            ranges.first, ranges.owner, ranges.busy, threads_, drift, arrays, [=](std::int32_t i) {
                const double hi = h * inv_i[i];
                for (int a = 0; a < 3; ++a) {
                    v[3 * i + a] =
                        decay[i] * v[3 * i + a] + target[3 * i + a] + gain[i] * f[3 * i + a];
                    w[3 * i + a] += hi * t[3 * i + a];
                }
            });
    } else if (fluid.drag) {
        // m dv/dt = F + beta (u - v) with F, beta and u held over the kick: the exact solution,
        // v(h) = E v + (1 - E) u + phi h F / m with a = h beta / m, E = exp(-a) and
        // phi = (1 - E) / a. Stable for any m / beta (a particle whose relaxation time is below
        // the step goes straight to its terminal velocity u + F / beta), exact for slow drag.
        r = detail::kick_all(
            ranges.first, ranges.owner, ranges.busy, threads_, drift, arrays, [&](std::int32_t i) {
                const auto id = static_cast<Eigen::Index>(p.id[i]);
                const double a = fluid.drag->beta[id] * inv_m[i] * h;
                const double decay = std::exp(-a);
                const double phi = a > 1e-12 ? -std::expm1(-a) / a : 1.0 - 0.5 * a;
                p.velocity.col(i) = decay * p.velocity.col(i) +
                                    (1.0 - decay) * fluid.drag->gas_velocity.col(id) +
                                    (phi * h * inv_m[i]) * (p.force.col(i) + fluid.at(p, i));
                p.angular_velocity.col(i) += h * inv_i[i] * p.torque.col(i);
            });
    } else if (fluid.any()) {
        r = detail::kick_all(
            ranges.first, ranges.owner, ranges.busy, threads_, drift, arrays, [&](std::int32_t i) {
                p.velocity.col(i) += h * inv_m[i] * (p.force.col(i) + fluid.at(p, i));
                p.angular_velocity.col(i) += h * inv_i[i] * p.torque.col(i);
            });
    } else {
        if (p.equal()) {  // equal spheres: one mass, one moment of inertia
            const double hm = h * inv_m[0], hi = h * inv_i[0];
            r = detail::kick_all(ranges.first, ranges.owner, ranges.busy, threads_, drift, arrays,
                                 [=](std::int32_t i) { detail::kick_free(i, v, w, f, t, hm, hi); });
        } else {
            r = detail::kick_all(ranges.first, ranges.owner, ranges.busy, threads_, drift, arrays,
                                 [=](std::int32_t i) {
                                     detail::kick_free(i, v, w, f, t, h * inv_m[i], h * inv_i[i]);
                                 });
        }
    }
    return {r.max_speed2, r.non_finite};
}

void DemModel::run(std::int64_t count, bool move_clock, const std::function<void()>& after_each) {
    if (count <= 0) return;
    Impl& m = *impl_;
    const double dt = params_.dt;
    // The settle (no clock) sees the walls at rest: at their t = 0 place, with no velocity.
    m.settling = !move_clock;
    if (m.first_forces) {
        compute_forces(move_clock ? time_ : 0.0, true);
        m.first_forces = false;
    }
    // With no fluid forces the kicks of dt between the steps run inside the force pass
    // (DemParameters::fuse_kick): `fused` says the last pass did this step's kick.
    const bool can_fuse = params_.fuse_kick && !m.fluid.any();
    // Several steps per sweep (steps_for_one_sweep): one range, fused kicks, walls that are
    // static shapes (moved, if at all, by their prescribed motion).
    // (One range: a team of one thread, which TeamChoice may change between steps.)
    const auto sweepable = [&] {
        return can_fuse && params_.steps_per_sweep > 1 && m.histories.size() == 1 &&
               m.wall_shapes_static;
    };
    bool fused = false;
    Drift fused_drift{0, 0};
    m.run_max_speed2 = 0;
    // Each step's wall time goes to the team choice; a new team is taken up at the next step's
    // rebuild (whose time is not the team's: it is counted for neither).
    Clock::time_point started = Clock::now();
    const auto timed = [&](std::int64_t steps) {
        const Clock::time_point now = Clock::now();
        m.team.record(steps, std::chrono::duration<double>(now - started).count());
        started = now;
    };
    for (std::int64_t s = 0; s < count; ++s) {
        const double wall_next = move_clock ? time_ + dt : 0.0;
        // The first step's half kick; after it, the previous step's closing half kick and this
        // step's opening one are one kick of dt (velocity Verlet written as leapfrog: the same
        // numbers, one pass over the particles fewer), fused with the drift.
        const Drift d = fused ? fused_drift : kick(s == 0 ? 0.5 * dt : dt, dt);
        m.run_max_speed2 = std::max(m.run_max_speed2, d.max_speed2);
        if (move_clock) time_ += dt;
        // No particle moved further from its place at the last build than the travel.
        m.lists.travel += dt * std::sqrt(d.max_speed2);
        // A non-finite velocity forces a rebuild, which names the particle (its position is
        // non-finite too by now, or will be after the next drift).
        if (m.team.team() != threads_) {
            const Clock::time_point before = Clock::now();
            rebuild_neighbors(wall_next);
            const Clock::time_point after = Clock::now();
            m.team.switched(std::chrono::duration<double>(after - before).count());
            started += after - before;
        } else if (d.non_finite > 0 || needs_rebuild(wall_next)) {
            rebuild_neighbors(wall_next);
        }
        // Steps left after this one's pass: the run's last pass leaves its forces for the
        // closing half kick, so it is a pass of its own.
        int group = 1;
        // The walls' time at the steps of a sweep: the clock's, advanced as the steps would.
        std::array<double, kMaxStepsPerSweep> wall_times{};
        if (sweepable() && d.non_finite == 0 && count - s > 2) {
            const auto most =
                static_cast<int>(std::min<std::int64_t>(params_.steps_per_sweep, count - s - 1));
            wall_times[0] = wall_next;
            for (int k = 1; k < most; ++k)
                wall_times[k] = move_clock ? wall_times[k - 1] + dt : 0.0;
            group = steps_for_one_sweep(std::sqrt(d.max_speed2), most, wall_times.data());
        }
        if (group > 1) {
            std::array<Drift, kMaxStepsPerSweep> drifts{};
            fused_drift =
                compute_forces(wall_next, false, true, group, wall_times.data(), drifts.data());
            finish_sweep(group, drifts.data(), move_clock, after_each);
            s += group - 1;
            fused = true;  // s + 1 < count
            timed(group);
            continue;
        }
        fused = can_fuse && s + 1 < count;
        fused_drift = compute_forces(wall_next, false, fused);
        ++counters_.steps;
        if (after_each) after_each();
        timed(1);
    }
    kick(0.5 * dt, 0.0);  // the closing half kick: velocities at the whole step again
}

// Steps s + 1 .. s + group - 1 of run(): their drifts came from the sweeps before. The state
// is the last step's, so the clock and the travel follow it first.
void DemModel::finish_sweep(int group, const Drift* drifts, bool move_clock,
                            const std::function<void()>& after_each) {
    Impl& m = *impl_;
    const double dt = params_.dt;
    // A step whose kick left a speed non-finite: one step per sweep would name the
    // particle at the next step's build, after `done` steps. The sweeps after it ran on
    // (and may have left other particles non-finite), so the particle named is the one
    // that step's sweep recorded, the clock and counters those of the `done` steps.
    int done = group;
    for (int k = 1; k < group; ++k) {
        const Drift& before = drifts[k - 1];
        // The bound held.
        const double bound = m.sweep.speed_bound[static_cast<std::size_t>(k - 1)];
        core::check(before.non_finite > 0 || std::sqrt(before.max_speed2) <= bound,
                    "internal error: a particle reached ", std::sqrt(before.max_speed2),
                    " m/s in a sweep of ", group,
                    " steps, above the bound of steps_for_one_sweep(), ", bound,
                    " m/s (set steps_per_sweep = 1 and report this)");
        m.run_max_speed2 = std::max(m.run_max_speed2, before.max_speed2);
        if (move_clock) time_ += dt;
        m.lists.travel += dt * std::sqrt(before.max_speed2);
        if (before.non_finite > 0) {
            done = k;
            break;
        }
    }
    const std::int64_t steps_before = counters_.steps;
    counters_.steps += done;
    counters_.grouped_steps += done;
    if (done < group) {  // the counters of the last step done
        const detail::PairSweep& sweep = m.force_pass.sweeps[static_cast<std::size_t>(done - 1)];
        counters_.contacts = sweep.contacts;
        counters_.wall_contacts = sweep.wall_contacts;
    }
    if (after_each) {
        // after_each sees each step's counters; they are the last step's again after it,
        // also if it throws (a cancelled run).
        const DemCounters last = counters_;
        struct Restore {
            DemCounters& counters;
            const DemCounters& last;
            ~Restore() { counters = last; }
        } restore{counters_, last};
        for (int k = 0; k < done; ++k) {
            const detail::PairSweep& sweep = m.force_pass.sweeps[static_cast<std::size_t>(k)];
            counters_.contacts = sweep.contacts;
            counters_.wall_contacts = sweep.wall_contacts;
            counters_.steps = steps_before + k + 1;
            after_each();
        }
    }
    if (done < group) {
        const std::int32_t slot =
            m.force_pass.sweeps[static_cast<std::size_t>(done - 1)].first_non_finite;
        // Every kick of a sweep is followed by note_non_finite(), so it is recorded.
        GRANAIR_ASSERT(slot >= 0);
        throw_non_finite(slot >= 0 ? slot : detail::first_non_finite_position(particles_));
    }
}

void DemModel::step() {
    run(1, true, {});
}

void DemModel::steps(std::int64_t count, const std::function<void()>& after_each) {
    run(count, true, after_each);
}

double DemModel::settle(double duration, double speed_tolerance,
                        const std::function<void(double spent)>& progress) {
    core::check_input(duration >= 0, "settle time must be >= 0, got ", duration, " s");
    const auto total = static_cast<std::int64_t>(std::floor(duration / params_.dt));
    const double tol2 = speed_tolerance * speed_tolerance;
    std::int64_t s = 0;
    while (s < total) {
        const std::int64_t chunk = std::min<std::int64_t>(100, total - s);
        run(chunk, false, {});
        s += chunk;
        if (progress) progress(static_cast<double>(s) * params_.dt);
        // Slow at every step of the run, not only now: a bouncing particle passes its apex.
        if (tol2 > 0 && std::max(impl_->run_max_speed2,
                                 particles_.velocity.colwise().squaredNorm().maxCoeff()) < tol2)
            break;
    }
    // The walls stayed at rest at their t = 0 place, where time() = 0 finds them: the forces
    // hold (the first step's half kick takes them, with the walls' velocity from the next).
    return static_cast<double>(s) * params_.dt;
}

}  // namespace granair::dem
