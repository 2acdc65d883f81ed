// DemModel's construction: the input checks, the particles' constants, the threads, the walls
// and the first neighbour build with the check of the starting overlaps; also the initial
// velocities. The model's other parts are in the files that model_state.hpp names.
#include "dem-node/physics/dem_model.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include "common/core/check.hpp"
#include "common/core/time_step.hpp"
#include "dem-node/physics/model_state.hpp"

namespace granair::dem {

namespace {

// A shape held at its place at t = 0 and at rest: phi(x, t) = phi_shape(x, 0) and no velocity,
// for the settle of a shape that moves of itself (one built with moving(), whose velocity a
// static shape lacks by the Sdf contract).
class HeldAtRest final : public geometry::SdfNode {
  public:
    explicit HeldAtRest(geometry::Sdf shape) : shape_(std::move(shape)) {}
    double distance(const Vec3& x, double) const override { return shape_.distance(x, 0.0); }
    geometry::SdfSample sample(const Vec3& x, double) const override {
        geometry::SdfSample s = shape_.sample(x, 0.0);
        s.velocity.setZero();
        return s;
    }

  private:
    geometry::Sdf shape_;
};

bool is_at_rest(const geometry::Motion& motion) {
    return std::all_of(motion.knots().begin(), motion.knots().end(),
                       [](const geometry::VelocityKnot& k) { return k.velocity.isZero(0.0); });
}

// The team OpenMP gives for `threads`. The passes split their work into that many parts, one
// per thread of the team, so the team must be that large: OpenMP gives fewer under
// OMP_THREAD_LIMIT or inside another parallel region (nesting is off by default).
int team_for(int threads) {
    int team = 1;
#pragma omp parallel num_threads(threads)
    {
#pragma omp single
        team = omp_get_num_threads();
    }
    return team;
}

// Nothing may overlap at the start beyond start_overlap: the springs would release energy that
// no one put in (a settled packing's overlaps hold its weight). Throws core::InputError naming
// the first pair or particle and wall that do.
void check_start_overlap(const detail::Particles& p, const detail::NeighborLists& lists,
                         const std::vector<Wall>& walls, const std::vector<geometry::Sdf>& sdf,
                         const PeriodicBox& periodic, double start_overlap) {
    const detail::PairList& pairs = lists.pairs;
    const detail::WallList& candidates = lists.walls;
    for (std::int32_t i = 0; i < p.count(); ++i) {
        for (std::int32_t k = pairs.row_start[i]; k < pairs.row_start[i + 1]; ++k) {
            const std::int32_t j = pairs.neighbor[k];
            const double gap = periodic.separation(p.position.col(i), p.position.col(j)).norm() -
                               p.radius[i] - p.radius[j];
            core::check_input(gap >= -start_overlap * std::min(p.radius[i], p.radius[j]),
                              "particles ", p.id[i], " and ", p.id[j], " overlap by ", -gap,
                              " m at the start (allowed: ", start_overlap,
                              " of the smaller radius)");
        }
        for (std::int32_t k = candidates.row_start[i]; k < candidates.row_start[i + 1]; ++k) {
            const std::int32_t w = candidates.candidate[k];
            const double gap = sdf[w].distance(p.position.col(i), 0.0) - p.radius[i];
            core::check_input(gap >= -start_overlap * p.radius[i], "particle ", p.id[i],
                              " overlaps wall '", walls[w].name, "' by ", -gap,
                              " m at the start (centre at ", p.position(0, i), ", ",
                              p.position(1, i), ", ", p.position(2, i), ")");
        }
    }
}

}  // namespace

DemModel::DemModel(const DemParameters& params, FilledParticles particles, std::vector<Wall> walls)
    : params_(params), walls_(std::move(walls)) {
    const auto n = static_cast<std::int64_t>(particles.radius.size());
    core::check_input(n > 0, "the DEM needs at least one particle");
    core::check_input(n < std::numeric_limits<std::int32_t>::max(),
                      "at most 2^31 - 1 particles, got ", n);
    core::check_input(particles.position.cols() == n, "particle positions (",
                      particles.position.cols(), ") and radii (", n, ") differ in count");
    core::check_input(params.dt > 0, "the DEM time step must be positive, got ", params.dt, " s");
    core::check_input(params.density > 0, "particle density must be positive, got ", params.density,
                      " kg/m^3");
    core::check_input(params.skin >= 0, "neighbour skin must be >= 0, got ", params.skin, " m");
    core::check_input(params.steps_per_sweep >= 1 && params.steps_per_sweep <= kMaxStepsPerSweep,
                      "steps per sweep must be 1 to ", kMaxStepsPerSweep, ", got ",
                      params.steps_per_sweep);
    core::check_input(particles.radius.minCoeff() > 0, "particle radii must be positive");

    particles_ = detail::make_particles(std::move(particles), params.density);
    const double min_mass = particles_.min_mass;
    // The time-step rule the scene loader applies too (common/core/time_step.hpp).
    const ContactParams& pp = params.contacts.particle_particle;
    const ContactParams& pw = params.contacts.particle_wall;
    const double t_c = core::shortest_contact_duration({pp.k_n, pp.e}, {pw.k_n, pw.e}, min_mass);
    core::check_input(core::within_time_step_limit(params.dt, t_c), "the DEM step ", params.dt,
                      " s exceeds t_c/", core::kDtLimitDivisor, " = ", core::max_time_step(t_c),
                      " s, the limit for the lightest particle (m = ", min_mass,
                      " kg; contact duration t_c = ", t_c, " s)");

    threads_ = team_for(params.threads > 0 ? params.threads : omp_get_max_threads());
    max_threads_ = threads_;
    // Adaptive, the team the choice starts on (team_choice.hpp).
    threads_ = detail::TeamChoice(max_threads_, params.adaptive_threads).team();
    // kRangesPerThread ranges per thread (thread_ranges.hpp).
    const int ranges = threads_ > 1 ? detail::kRangesPerThread * threads_ : 1;
    impl_ = std::make_unique<Impl>(ranges, threads_, max_threads_, params.adaptive_threads,
                                   params.team_switch_every);
    impl_->lists.skin = params.skin > 0 ? params.skin : 0.2 * particles_.radius.maxCoeff();
    // A pair has one nearest image, and a centre that strays past a face by less than the skin
    // still finds it (PeriodicBox::image), while the period exceeds twice the pair cut-off.
    const double cutoff = 2.0 * particles_.radius.maxCoeff() + impl_->lists.skin;
    for (int a = 0; a < 3; ++a)
        core::check_input(
            params.periodic.length[a] >= 0 &&
                (!params.periodic.periodic(a) || params.periodic.length[a] > 2 * cutoff),
            "the period along axis ", a, " (", params.periodic.length[a],
            " m) must exceed twice the pair cut-off 2 r_max + skin = ", cutoff, " m");
    impl_->fluid.periodic = params.periodic;
    for (const Wall& w : walls_) {
        impl_->wall_sdf.push_back(is_at_rest(w.motion) ? w.shape
                                                       : geometry::moving(w.shape, w.motion));
        impl_->wall_sdf_at_rest.push_back(
            w.shape.is_static() ? w.shape
                                : geometry::Sdf(std::make_shared<const HeldAtRest>(w.shape)));
        impl_->wall_shapes_static = impl_->wall_shapes_static && w.shape.is_static();
    }

    rebuild_neighbors(0.0);
    check_start_overlap(particles_, impl_->lists, walls_, impl_->wall_sdf, params.periodic,
                        params.start_overlap);
}

DemModel::~DemModel() = default;
DemModel::DemModel(DemModel&&) noexcept = default;

void DemModel::set_velocity(std::int64_t id, const Vec3& v) {
    particles_.velocity.col(slot_of(id)) = v;
}

void DemModel::set_angular_velocity(std::int64_t id, const Vec3& w) {
    particles_.angular_velocity.col(slot_of(id)) = w;
}

}  // namespace granair::dem
