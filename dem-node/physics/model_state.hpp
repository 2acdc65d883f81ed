#pragma once
// DemModel's internal state besides the particles, the parameters and the clock: one member per
// part of the model, each owned by the file named beside it. DemModel's member functions are the
// only code that holds an Impl; they pass each part the members it needs.
#include <vector>

#include "common/geometry/sdf.hpp"
#include "dem-node/physics/contact_histories.hpp"
#include "dem-node/physics/dem_model.hpp"
#include "dem-node/physics/fluid_forces.hpp"
#include "dem-node/physics/force_pass.hpp"
#include "dem-node/physics/neighbor_list.hpp"
#include "dem-node/physics/sweep_bound.hpp"
#include "dem-node/physics/team_choice.hpp"
#include "dem-node/physics/thread_ranges.hpp"

namespace granair::dem {

struct DemModel::Impl {
    Impl(int range_count, int threads, int most_threads, bool adaptive, std::int64_t switch_every)
        : ranges(range_count),
          histories(static_cast<std::size_t>(range_count)),
          force_pass(range_count, threads),
          team(most_threads, adaptive, switch_every) {}

    // The walls as the contacts see them: moving(shape, motion), or the shape where the wall
    // stays at rest (dem_model.cpp).
    std::vector<geometry::Sdf> wall_sdf;
    // The walls as the settle's contacts see them: at their t = 0 place and at rest (velocity
    // zero), whatever their motion (dem_model.cpp). run() with move_clock = false sets settling.
    std::vector<geometry::Sdf> wall_sdf_at_rest;
    bool settling = false;
    const std::vector<geometry::Sdf>& contact_walls() const {
        return settling ? wall_sdf_at_rest : wall_sdf;
    }
    bool wall_shapes_static = true;  // no wall's shape moves of itself (Sdf::is_static)
    detail::NeighborLists lists;     // neighbor_build.cpp, pair_search.cpp, wall_candidates.cpp
    detail::RebuildScratch rebuild;  // neighbor_build.cpp
    detail::ThreadRanges ranges;     // thread_ranges.cpp
    std::vector<detail::RangeHistories> histories;  // per range: contact_histories.cpp
    detail::ForcePass force_pass;                   // force_pass.cpp
    detail::FluidForces fluid;                      // fluid_forces.cpp
    detail::SweepLimits sweep;                      // sweep_bound.cpp
    detail::LastPass last_pass;                     // written by force_pass.cpp
    detail::TeamChoice team;                        // team_choice.cpp, read by integrator.cpp
    // integrator.cpp: whether the forces are still to be computed for the first time, and the
    // largest squared speed of any step of the last run().
    bool first_forces = true;
    double run_max_speed2 = 0;
};

}  // namespace granair::dem
