// DemModel::save_state / restore_state: everything a step reads that the model carries from one
// step to the next, as one byte string (a checkpoint's DEM part). A model restored into one
// built from the same setup then runs on bit for bit as the model that saved it: the particles
// in their slot order with every per-slot array, the neighbour lists as they stand (their pair
// order decides the order of the force sums) with the build's reference positions and the
// travel since, the tangential histories as the pair loop meets them, the thread ranges and
// their balance, the sweep bound's measures and the last pass, the fluid forces held for the
// interval, the clock and the counters. What is rebuilt from the setup is not saved: the
// parameters, the walls (their place follows from the clock), the force pass's scratch.
#include "common/core/byte_stream.hpp"
#include "dem-node/physics/model_state.hpp"

namespace granair::dem {
namespace {

constexpr char kMagic[] = "granair-dem-state-1";

template <class IO>
void pairs_io(IO& io, detail::PairList& l) {
    io(l.row_start);
    io(l.neighbor);
    io(l.pair_row);
    io(l.touching);
    io(l.history);
}

template <class IO>
void walls_io(IO& io, detail::WallList& l) {
    io(l.row_start);
    io(l.candidate);
    io(l.slot);
    io(l.history);
}

}  // namespace

template <class IO>
void DemModel::state_io(IO& io) {
    double& time = time_;
    DemCounters& counters = counters_;
    detail::Particles& p = particles_;
    Impl& m = *impl_;
    io.tag("CLOK");
    io(time);
    io(counters);
    io.tag("PART");
    io(p.id);
    io(p.slot_of_id);
    for (Eigen::Matrix3Xd* a : {&p.position, &p.velocity, &p.angular_velocity, &p.force, &p.torque})
        io.matrix(*a);
    for (Eigen::VectorXd* a : {&p.radius, &p.mass, &p.inv_mass, &p.inv_inertia, &p.volume})
        io.matrix(*a);
    io(p.min_mass);
    io(p.max_mass);
    io(p.mono_sqrt_m_eff);
    io.tag("LIST");
    pairs_io(io, m.lists.pairs);
    walls_io(io, m.lists.walls);
    io(m.lists.skin);
    io.matrix(m.lists.position_at_build);
    io(m.lists.wall_shift_at_build);
    io(m.lists.travel);
    io.tag("RANG");
    io(m.ranges.first);
    io(m.ranges.fused_from);
    io(m.ranges.owner);
    io(m.ranges.busy);
    io(m.ranges.work);
    io(m.ranges.share);
    io(m.ranges.row_work);
    io(m.ranges.part);
    io(m.ranges.reach);
    io.tag("HIST");
    for (detail::RangeHistories& h : m.histories) {
        io(h.live);
        io(h.next);
    }
    io.tag("FLUI");
    detail::FluidForces& f = m.fluid;
    bool has_drag = f.drag.has_value();
    io(has_drag);
    if (has_drag) {
        if (!f.drag) f.drag.emplace();
        io.matrix(f.drag->beta);
        io.matrix(f.drag->gas_velocity);
        io.matrix(f.drag->pressure_gradient);
    } else {
        f.drag.reset();
    }
    io(f.drag_kick.h);
    io(f.drag_kick.decay);
    io(f.drag_kick.gain);
    io(f.drag_kick.target);
    io.matrix(f.fixed_force);
    for (std::int64_t& c : f.gas_grid.cells)
        io(c);
    for (int a = 0; a < 3; ++a) {
        io(f.gas_grid.origin[a]);
        io(f.gas_grid.spacing[a]);
    }
    io(f.grad_p);
    io.tag("SWEE");
    io(m.sweep.reach);
    io(m.sweep.max_degree);
    io(m.sweep.max_walls);
    io(m.sweep.speed_bound);
    io(m.last_pass.pair_overlap);
    io(m.last_pass.wall_overlap);
    io(m.last_pass.wall_time);
    io(m.first_forces);
    io(m.run_max_speed2);
    io.tag("END.");
}

std::string DemModel::save_state() const {
    core::ByteWriter io;
    io.put_string(kMagic);
    io.put<std::int64_t>(size());
    io.put<std::int32_t>(static_cast<std::int32_t>(walls_.size()));
    io.put<std::int32_t>(static_cast<std::int32_t>(impl_->histories.size()));
    io.put<std::int32_t>(threads_);
    // state_io walks mutable references for both directions; saving reads them only.
    const_cast<DemModel&>(*this).state_io(io);
    return io.take();
}

void DemModel::restore_state(const std::string& bytes) {
    core::ByteReader io(bytes, "the DEM state");
    const std::string magic = io.get_string();
    core::check_input(magic == kMagic, "the DEM state is of format '", magic.substr(0, 40),
                      "', this dem-node reads '", kMagic, "'");
    const auto n = io.get<std::int64_t>();
    const auto walls = io.get<std::int32_t>();
    const auto ranges = io.get<std::int32_t>();
    const auto threads = io.get<std::int32_t>();
    core::check_input(n == size(), "the DEM state holds ", n, " particles, this setup ", size());
    core::check_input(walls == static_cast<std::int32_t>(walls_.size()), "the DEM state holds ",
                      walls, " walls, this setup ", walls_.size());
    // A model that chooses its team (adaptive_threads) may have saved on either of its teams.
    if (params_.adaptive_threads && threads != threads_ &&
        (threads == 1 || threads == max_threads_) &&
        ranges == (threads > 1 ? detail::kRangesPerThread * threads : 1)) {
        resize_team(threads);
        threads_ = threads;
    }
    core::check_input(
        ranges == static_cast<std::int32_t>(impl_->histories.size()) && threads == threads_,
        "the DEM state was saved on ", threads, " threads (", ranges,
        " ranges), this dem-node runs ", threads_, " (", impl_->histories.size(),
        "): a run is reproduced bit for bit only on as many threads");
    state_io(io);
    io.expect_end();
}

}  // namespace granair::dem
