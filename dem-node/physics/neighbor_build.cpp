// The neighbour build and the skin test (DemModel::rebuild_neighbors, needs_rebuild): when the
// lists must be rebuilt, and the build itself, phase by phase: the cell grid and the slot order
// (cell_grid.cpp), the particles permuted into it (particles.cpp), the histories out of their
// per-range streams (contact_histories.cpp), the pair search and the carry-over of the pairs'
// histories (pair_search.cpp), the wall candidates (wall_candidates.cpp), the thread ranges and
// their heads (thread_ranges.cpp), the histories back into their streams. Writes the particles'
// slot order, the lists, the ranges and the counters of a build; marks the drag kick and the
// sweep bound stale.
#include <cmath>

#include "common/core/check.hpp"
#include "dem-node/physics/model_state.hpp"

namespace granair::dem {

namespace detail {

double max_wall_shift(const std::vector<Wall>& walls, const NeighborLists& lists,
                      double wall_time) {
    double shift = 0;
    for (std::size_t w = 0; w < walls.size(); ++w)
        shift = std::max(
            shift, (walls[w].motion.displacement(wall_time) - lists.wall_shift_at_build[w]).norm());
    return shift;
}

}  // namespace detail

void DemModel::rebuild_neighbors(double wall_time) {
    Impl& m = *impl_;
    detail::NeighborLists& lists = m.lists;
    detail::RebuildScratch& scratch = m.rebuild;
    m.sweep.reach = -1;  // the lists change
    const auto n = particles_.count();
    // A new team (TeamChoice) takes over at this build, which draws the ranges anew anyway. The
    // build itself runs on the smaller of the two teams: a probe of more threads on a core that
    // another process holds would otherwise stall at each of the build's parallel passes.
    const int next_team = m.team.team();
    const bool new_team = next_team != threads_;
    threads_ = std::min(threads_, next_team);

    // (In parallel: on several threads the serial parts of a build would hold the speed-up of
    // the whole step back.)
    // Periodic axes: the centres back into the box (periodic.hpp); those inside stay bit for bit.
    const PeriodicBox& periodic = params_.periodic;
    if (periodic.any()) {
        double* __restrict x = particles_.position.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::int32_t i = 0; i < 3 * n; ++i)
            x[i] = periodic.wrap(x[i], i % 3);
    }
    const detail::BoundingBox box = detail::bounding_box(particles_.position, threads_);
    if (box.non_finite > 0) throw_non_finite(detail::first_non_finite_position(particles_));
    detail::CellGrid grid(box, 2.0 * particles_.radius.maxCoeff() + lists.skin, n);
    // Periodic: sweep along the axis of most cells that is not periodic, if any (a pair across
    // the faces of the sweep axis would join the first slots to the last).
    if (periodic.any()) {
        int sweep = -1;
        for (int a = 0; a < 3; ++a)
            if (!periodic.periodic(a) && (sweep < 0 || grid.dims[a] > grid.dims[sweep])) sweep = a;
        if (sweep >= 0) grid.sweep_along(sweep);
    }
    detail::sort_by_cell(grid, particles_.position, threads_, scratch.cells);
    const std::vector<std::int32_t>& order = scratch.cells.order;  // new slot -> old slot
    m.fluid.drag_kick.h = -1;                                      // its arrays are by slot
    detail::permute(particles_, order, params_.gravity, threads_, lists.position_at_build,
                    scratch.new_slot, scratch.permute);

    // The histories of the pairs in contact back into the list's per-pair array (the old
    // list's ranges), for the search to carry over.
    detail::expand_histories(m.histories, m.ranges.first, lists.pairs, threads_);
    if (new_team) resize_team(next_team);

    // The old lists and histories move to the scratch (swap: both keep their storage).
    detail::PairList& pairs = lists.pairs;
    detail::WallList& walls = lists.walls;
    pairs.row_start.swap(scratch.old_pairs.row_start);
    pairs.neighbor.swap(scratch.old_pairs.neighbor);
    pairs.history.swap(scratch.old_pairs.history);
    pairs.touching.swap(scratch.old_pairs.touching);
    walls.row_start.swap(scratch.old_walls.row_start);
    walls.candidate.swap(scratch.old_walls.candidate);
    walls.history.swap(scratch.old_walls.history);

    // Thread t of the searches takes the slots [first[t], first[t + 1]).
    scratch.of_thread.resize(static_cast<std::size_t>(threads_));
    const std::vector<std::int32_t> first = detail::even_split(n, threads_);

    const detail::PairSearch search =
        periodic.any() ? detail::search_pairs_periodic(particles_, lists.skin, periodic, first,
                                                       scratch.of_thread, pairs, threads_)
                       : detail::search_pairs(grid, scratch.cells, particles_, lists.skin, first,
                                              scratch.of_thread, pairs, threads_);
    core::check(search.team == threads_, "the DEM neighbour search got ", search.team,
                " OpenMP threads where the model was set up with ", threads_,
                " (the team shrank after the start: OMP_DYNAMIC?)");
    detail::carry_pair_histories(scratch.old_pairs, scratch.new_slot, pairs, threads_);
    detail::find_wall_candidates(m.wall_sdf, particles_, lists.skin, wall_time, scratch.old_walls,
                                 order, first, scratch.of_thread, walls, threads_);

    lists.travel = 0;
    lists.wall_shift_at_build.clear();
    for (const Wall& wall : walls_)
        lists.wall_shift_at_build.push_back(wall.motion.displacement(wall_time));

    m.ranges.balance(pairs, walls, n, params_.balance_by_speed, threads_);
    m.ranges.find_heads(pairs, threads_);
    detail::compress_histories(pairs, m.ranges.first, m.histories, threads_);
    threads_ = next_team;
    ++counters_.neighbor_builds;
    counters_.pairs = pairs.row_start[n];
    counters_.distance_checks = search.checks;
}

void DemModel::resize_team(int threads) {
    Impl& m = *impl_;
    const int ranges = threads > 1 ? detail::kRangesPerThread * threads : 1;
    m.ranges = detail::ThreadRanges(ranges);
    m.histories.assign(static_cast<std::size_t>(ranges), {});
    m.force_pass = detail::ForcePass(ranges, threads);
}

DemModel::TeamStats DemModel::team_stats() const {
    const detail::TeamChoice::Stats& s = impl_->team.stats();
    return {s.probes, s.switches, s.one, s.all};
}

bool DemModel::needs_rebuild(double wall_time) {
    detail::NeighborLists& lists = impl_->lists;
    const double walls = detail::max_wall_shift(walls_, lists, wall_time);
    // A pair closes by at most twice the largest particle shift, a particle and a wall by the
    // particle's shift plus the wall's: both stay below the skin while this holds. `travel` (the
    // sum of dt times the top speed of each step) bounds the shift without reading the positions
    // at the build; only when the bound reaches the skin are the true shifts measured (a
    // particle that rattles in place runs up the travel but not its shift).
    if (2.0 * lists.travel + walls < lists.skin) return false;
    const auto n = particles_.count();
    const double* __restrict x = particles_.position.data();
    const double* __restrict x0 = lists.position_at_build.data();
    double shift2 = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : shift2)
    for (std::int32_t i = 0; i < 3 * n; i += 3) {
        const double d0 = x[i] - x0[i], d1 = x[i + 1] - x0[i + 1], d2 = x[i + 2] - x0[i + 2];
        shift2 = std::max(shift2, d0 * d0 + d1 * d1 + d2 * d2);
    }
    lists.travel = std::sqrt(shift2);
    return 2.0 * lists.travel + walls >= lists.skin;
}

}  // namespace granair::dem
