#include "dem-node/physics/dem_model.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/core/check.hpp"
#include "common/core/contact_time.hpp"

namespace granair::dem {

namespace {

constexpr double kSolidSphereInertia = 0.4;  // I = 2/5 m r^2
// Overlap tolerated at the start (relative to the smaller radius): round-off of hand-placed
// particles that touch exactly, far below any real overlap.
constexpr double kInitialOverlapTolerance = 1e-9;

bool is_at_rest(const geometry::Motion& motion) {
    return std::all_of(motion.knots().begin(), motion.knots().end(),
                       [](const geometry::VelocityKnot& k) { return k.velocity.isZero(0.0); });
}

// Interleaves the low 21 bits of x, y and z: x0 y0 z0 x1 y1 z1 ... (the Morton code).
std::uint64_t spread_bits(std::uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
}
std::uint64_t morton3(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
    return spread_bits(x) | spread_bits(y) << 1 | spread_bits(z) << 2;
}

// A contact force on j that a thread could not write itself (j belongs to another thread).
struct Deferred {
    std::int32_t slot;
    Vec3 force;
    Vec3 torque;
};

}  // namespace

double shortest_contact_duration(const ContactSettings& contacts, double min_mass) {
    GRANAIR_ASSERT(min_mass > 0);
    const ContactParams& pp = contacts.particle_particle;
    const ContactParams& pw = contacts.particle_wall;
    return std::min(core::contact_duration(pp.k_n, 0.5 * min_mass, pp.e),
                    core::contact_duration(pw.k_n, min_mass, pw.e));
}

// Scratch kept between rebuilds: nothing is allocated once the sizes settle (a fresh page costs
// ~10 us to fault in on a VM, which at 1e6 particles would dominate a rebuild).
struct DemModel::Impl {
    std::vector<std::vector<Deferred>> deferred;  // per thread, reused
    std::vector<std::int32_t> thread_first;       // slot ranges of the pair loop, threads + 1
    std::vector<std::int64_t> cell_of;
    std::vector<std::uint64_t> key;
    std::vector<std::int32_t> order, order_tmp;
    std::vector<std::uint64_t> ids;
    Eigen::Matrix3Xd scratch3;
    Eigen::VectorXd scratch1;
    // The previous list and histories while the new ones are built.
    std::vector<std::int32_t> old_row_start, old_neighbor, old_wall_row_start, old_wall_candidate;
    std::vector<TangentialHistory> old_history, old_wall_history;
    std::vector<std::vector<std::int32_t>> rows_of_thread, count_of_thread;
    std::vector<std::vector<std::int32_t>> walls_of_thread;
    std::vector<std::vector<TangentialHistory>> wall_history_of_thread;
    std::vector<std::int64_t> work;  // prefix sums of the pair loop's work per row
};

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
    core::check_input(particles.radius.minCoeff() > 0, "particle radii must be positive");

    id_.resize(static_cast<std::size_t>(n));
    slot_of_id_.resize(static_cast<std::size_t>(n));
    for (std::int64_t p = 0; p < n; ++p) {
        id_[static_cast<std::size_t>(p)] = static_cast<std::uint64_t>(p);
        slot_of_id_[static_cast<std::size_t>(p)] = p;
    }
    position_ = std::move(particles.position);
    radius_ = std::move(particles.radius);
    velocity_ = Eigen::Matrix3Xd::Zero(3, n);
    angular_velocity_ = Eigen::Matrix3Xd::Zero(3, n);
    force_ = Eigen::Matrix3Xd::Zero(3, n);
    torque_ = Eigen::Matrix3Xd::Zero(3, n);
    volume_ = (4.0 / 3.0 * std::numbers::pi) * radius_.array().cube().matrix();
    mass_ = volume_ * params.density;
    inv_mass_ = mass_.cwiseInverse();
    inv_inertia_ =
        (kSolidSphereInertia * mass_.array() * radius_.array().square()).inverse().matrix();

    const double min_mass = mass_.minCoeff();
    const double t_c = shortest_contact_duration(params.contacts, min_mass);
    core::check_input(params.dt <= t_c / kMaxStepFraction, "the DEM step ", params.dt,
                      " s exceeds t_c/", kMaxStepFraction, " = ", t_c / kMaxStepFraction,
                      " s, the limit for the lightest particle (m = ", min_mass,
                      " kg; contact duration t_c = ", t_c, " s)");

    // Equal spheres share one sqrt(m_eff) (the pair loop's only per-contact square root besides
    // the distance).
    if (radius_.maxCoeff() == radius_.minCoeff()) mono_sqrt_m_eff_ = std::sqrt(0.5 * mass_[0]);
    skin_ = params.skin > 0 ? params.skin : 0.2 * radius_.maxCoeff();
    threads_ = params.threads > 0 ? params.threads : omp_get_max_threads();
    impl_ = std::make_unique<Impl>();
    impl_->deferred.resize(static_cast<std::size_t>(threads_));

    for (const Wall& w : walls_)
        wall_sdf_.push_back(is_at_rest(w.motion) ? w.shape : geometry::moving(w.shape, w.motion));

    rebuild_neighbors(0.0);

    // Nothing may overlap at the start: the springs would release energy that no one put in.
    for (std::int32_t i = 0; i < n; ++i) {
        for (std::int32_t k = row_start_[i]; k < row_start_[i + 1]; ++k) {
            const std::int32_t j = neighbor_[k];
            const double gap =
                (position_.col(i) - position_.col(j)).norm() - radius_[i] - radius_[j];
            core::check_input(gap >= -kInitialOverlapTolerance * std::min(radius_[i], radius_[j]),
                              "particles ", id_[i], " and ", id_[j], " overlap by ", -gap,
                              " m at the start");
        }
        for (std::int32_t k = wall_row_start_[i]; k < wall_row_start_[i + 1]; ++k) {
            const std::int32_t w = wall_candidate_[k];
            const double gap = wall_sdf_[w].distance(position_.col(i), 0.0) - radius_[i];
            core::check_input(gap >= -kInitialOverlapTolerance * radius_[i], "particle ", id_[i],
                              " overlaps wall '", walls_[w].name, "' by ", -gap,
                              " m at the start (centre at ", position_(0, i), ", ", position_(1, i),
                              ", ", position_(2, i), ")");
        }
    }
}

DemModel::~DemModel() = default;
DemModel::DemModel(DemModel&&) noexcept = default;

void DemModel::set_velocity(std::int64_t id, const Vec3& v) {
    velocity_.col(slot_of(id)) = v;
}

void DemModel::set_angular_velocity(std::int64_t id, const Vec3& w) {
    angular_velocity_.col(slot_of(id)) = w;
}

// ---- Neighbour list ------------------------------------------------------------------------

void DemModel::rebuild_neighbors(double wall_time) {
    const auto n = static_cast<std::int32_t>(size());
    const double r_max = radius_.maxCoeff();
    double cell = 2.0 * r_max + skin_;

    // Grid over the particles' bounding box; coordinates outside it are clamped into the border
    // cells, which keeps "near in space" => "in the same or an adjacent cell".
    const Vec3 lo = position_.rowwise().minCoeff();
    const Vec3 hi = position_.rowwise().maxCoeff();
    if (!lo.allFinite() || !hi.allFinite()) {
        Eigen::Index bad = 0;
        (!position_.array().isFinite()).colwise().any().maxCoeff(&bad);
        throw core::Error("particle " + std::to_string(id_[static_cast<std::size_t>(bad)]) +
                          " has a non-finite position at t = " + std::to_string(time_) +
                          " s: the DEM step is unstable (reduce dem.dt or the fluid forces)");
    }
    const Vec3 extent = (hi - lo).cwiseMax(cell);
    // At most ~4 cells per particle, so a few strays far away cannot blow up memory.
    const double budget = 4.0 * n + 64.0;
    const double cells_wanted =
        (extent.x() / cell + 1) * (extent.y() / cell + 1) * (extent.z() / cell + 1);
    if (cells_wanted > budget) cell *= std::cbrt(cells_wanted / budget);
    // Morton codes hold 21 bits per axis.
    cell = std::max(cell, extent.maxCoeff() / static_cast<double>((1 << 21) - 2));
    std::int64_t dims[3];
    for (int a = 0; a < 3; ++a)
        dims[a] = static_cast<std::int64_t>(extent[a] / cell) + 1;
    const std::int64_t cell_count = dims[0] * dims[1] * dims[2];
    const double inv_cell = 1.0 / cell;
    auto cell_coord = [&](double x, int a) {
        auto c = static_cast<std::int64_t>((x - lo[a]) * inv_cell);
        return std::clamp<std::int64_t>(c, 0, dims[a] - 1);
    };

    // The new slot order: particles sorted by the Morton (Z-order) code of their cell, so that
    // the particles of a cell are contiguous and nearby cells are near in memory at every scale.
    // (Row-major cell order would put the cells above a particle a whole layer away: at 1e6
    // particles, megabytes, out of cache.) LSD radix sort, 11 bits per pass: O(N).
    Impl& w = *impl_;
    int bits = 1;
    while ((std::int64_t{1} << bits) < std::max({dims[0], dims[1], dims[2]}))
        ++bits;
    w.cell_of.resize(static_cast<std::size_t>(n));
    w.key.resize(static_cast<std::size_t>(n));
    w.order.resize(static_cast<std::size_t>(n));
    w.order_tmp.resize(static_cast<std::size_t>(n));
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int32_t s = 0; s < n; ++s) {
        const std::int64_t cx = cell_coord(position_(0, s), 0), cy = cell_coord(position_(1, s), 1),
                           cz = cell_coord(position_(2, s), 2);
        w.cell_of[s] = cx + dims[0] * (cy + dims[1] * cz);
        w.key[s] = morton3(static_cast<std::uint64_t>(cx), static_cast<std::uint64_t>(cy),
                           static_cast<std::uint64_t>(cz));
        w.order[s] = s;
    }
    constexpr int kDigit = 11;
    for (int shift = 0; shift < 3 * bits; shift += kDigit) {
        std::array<std::int32_t, (1 << kDigit) + 1> count{};
        for (std::int32_t s = 0; s < n; ++s)
            ++count[((w.key[w.order[s]] >> shift) & ((1 << kDigit) - 1)) + 1];
        for (std::size_t d = 1; d < count.size(); ++d)
            count[d] += count[d - 1];
        for (std::int32_t s = 0; s < n; ++s) {
            const std::int32_t o = w.order[s];
            w.order_tmp[count[(w.key[o] >> shift) & ((1 << kDigit) - 1)]++] = o;
        }
        w.order.swap(w.order_tmp);
    }
    std::vector<std::int32_t>& order = w.order;  // new slot -> old slot
    // Each cell's slots [cell_begin, cell_end).
    cell_begin_.assign(static_cast<std::size_t>(cell_count), 0);
    cell_end_.assign(static_cast<std::size_t>(cell_count), 0);
    for (std::int32_t s = 0; s < n;) {
        const std::int64_t c = w.cell_of[order[s]];
        std::int32_t e = s + 1;
        while (e < n && w.cell_of[order[e]] == c)
            ++e;
        cell_begin_[c] = s;
        cell_end_[c] = e;
        s = e;
    }

    // Permute every per-slot array (into the scratch, which then holds the old storage).
    auto permute3 = [&](Eigen::Matrix3Xd& m) {
        w.scratch3.resize(3, n);
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::int32_t s = 0; s < n; ++s)
            w.scratch3.col(s) = m.col(order[s]);
        m.swap(w.scratch3);
    };
    auto permute1 = [&](Eigen::VectorXd& v) {
        w.scratch1.resize(n);
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::int32_t s = 0; s < n; ++s)
            w.scratch1[s] = v[order[s]];
        v.swap(w.scratch1);
    };
    permute3(position_);
    permute3(velocity_);
    permute3(angular_velocity_);
    permute3(force_);
    permute3(torque_);
    permute1(radius_);
    permute1(mass_);
    permute1(inv_mass_);
    permute1(inv_inertia_);
    permute1(volume_);
    w.ids.resize(static_cast<std::size_t>(n));
    for (std::int32_t s = 0; s < n; ++s) {
        w.ids[s] = id_[order[s]];
        slot_of_id_[w.ids[s]] = s;
    }
    id_.swap(w.ids);

    // The pairs: row s lists the slots j > s within r_s + r_j + skin. The old list and
    // histories move to the scratch (swap: both keep their storage).
    row_start_.swap(w.old_row_start);
    neighbor_.swap(w.old_neighbor);
    pair_history_.swap(w.old_history);
    wall_row_start_.swap(w.old_wall_row_start);
    wall_candidate_.swap(w.old_wall_candidate);
    wall_history_.swap(w.old_wall_history);
    const std::vector<std::int32_t>& old_row_start = w.old_row_start;
    const std::vector<std::int32_t>& old_neighbor = w.old_neighbor;
    const std::vector<TangentialHistory>& old_history = w.old_history;
    const std::vector<std::int32_t>& old_wall_row_start = w.old_wall_row_start;
    const std::vector<std::int32_t>& old_wall_candidate = w.old_wall_candidate;
    const std::vector<TangentialHistory>& old_wall_history = w.old_wall_history;
    const bool have_old = !old_row_start.empty();

    std::vector<std::vector<std::int32_t>>& rows_of_thread = w.rows_of_thread;
    std::vector<std::vector<std::int32_t>>& count_of_thread = w.count_of_thread;
    rows_of_thread.resize(static_cast<std::size_t>(threads_));
    count_of_thread.resize(static_cast<std::size_t>(threads_));
    std::vector<std::int32_t> first(static_cast<std::size_t>(threads_ + 1));
    for (int t = 0; t <= threads_; ++t)
        first[t] = static_cast<std::int32_t>(static_cast<std::int64_t>(n) * t / threads_);

    auto cell_xyz = [&](std::int32_t s, std::int64_t xyz[3]) {
        for (int a = 0; a < 3; ++a)
            xyz[a] = cell_coord(position_(a, s), a);
    };
    std::int64_t checks = 0;
#pragma omp parallel num_threads(threads_) reduction(+ : checks)
    {
        const int t = omp_get_thread_num();
        std::vector<std::int32_t>& list = rows_of_thread[t];
        std::vector<std::int32_t>& counts = count_of_thread[t];
        list.clear();
        counts.assign(static_cast<std::size_t>(first[t + 1] - first[t]), 0);
        for (std::int32_t i = first[t]; i < first[t + 1]; ++i) {
            std::int64_t c[3];
            cell_xyz(i, c);
            const Vec3 xi = position_.col(i);
            const double reach = radius_[i] + skin_;
            const auto before = list.size();
            for (std::int64_t dz = -1; dz <= 1; ++dz) {
                const std::int64_t z = c[2] + dz;
                if (z < 0 || z >= dims[2]) continue;
                for (std::int64_t dy = -1; dy <= 1; ++dy) {
                    const std::int64_t y = c[1] + dy;
                    if (y < 0 || y >= dims[1]) continue;
                    for (std::int64_t dx = -1; dx <= 1; ++dx) {
                        const std::int64_t x = c[0] + dx;
                        if (x < 0 || x >= dims[0]) continue;
                        const std::int64_t cell_index = x + dims[0] * (y + dims[1] * z);
                        const std::int32_t end = cell_end_[cell_index];
                        for (std::int32_t j = std::max(cell_begin_[cell_index], i + 1); j < end;
                             ++j) {
                            ++checks;
                            const double cut = reach + radius_[j];
                            if ((position_.col(j) - xi).squaredNorm() < cut * cut)
                                list.push_back(j);
                        }
                    }
                }
            }
            counts[i - first[t]] = static_cast<std::int32_t>(list.size() - before);
            // Within a row, keep ascending j (the stencil visits cells out of slot order).
            std::sort(list.begin() + static_cast<std::ptrdiff_t>(before), list.end());
        }
    }
    row_start_.assign(static_cast<std::size_t>(n + 1), 0);
    for (int t = 0; t < threads_; ++t)
        for (std::int32_t i = first[t]; i < first[t + 1]; ++i)
            row_start_[i + 1] = row_start_[i] + count_of_thread[t][i - first[t]];
    neighbor_.resize(static_cast<std::size_t>(row_start_[n]));
    for (int t = 0; t < threads_; ++t)
        std::copy(rows_of_thread[t].begin(), rows_of_thread[t].end(),
                  neighbor_.begin() + row_start_[first[t]]);

    // Tangential histories survive the rebuild: a pair (a, b) with a < b in old slots sat in old
    // row a.
    pair_history_.assign(neighbor_.size(), TangentialHistory{});
    pair_touching_.assign(neighbor_.size(), 0);
    if (have_old) {
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::int32_t i = 0; i < n; ++i) {
            for (std::int32_t k = row_start_[i]; k < row_start_[i + 1]; ++k) {
                std::int32_t a = order[i], b = order[neighbor_[k]];
                if (a > b) std::swap(a, b);
                for (std::int32_t q = old_row_start[a]; q < old_row_start[a + 1]; ++q) {
                    if (old_neighbor[q] == b) {
                        pair_history_[k] = old_history[q];
                        pair_touching_[k] = !old_history[q].displacement.isZero(0.0);
                        break;
                    }
                }
            }
        }
    }

    // Wall candidates: walls within r + skin of the centre (phi is 1-Lipschitz, so no contact
    // is missed while particle and wall together moved less than the skin).
    const auto walls = static_cast<std::int32_t>(wall_sdf_.size());
    wall_row_start_.assign(static_cast<std::size_t>(n + 1), 0);
    wall_candidate_.clear();
    wall_history_.clear();
    if (walls > 0) {
        w.walls_of_thread.resize(static_cast<std::size_t>(threads_));
        w.wall_history_of_thread.resize(static_cast<std::size_t>(threads_));
#pragma omp parallel num_threads(threads_)
        {
            const int t = omp_get_thread_num();
            auto& list = w.walls_of_thread[t];
            auto& histories = w.wall_history_of_thread[t];
            list.clear();
            histories.clear();
            for (std::int32_t i = first[t]; i < first[t + 1]; ++i) {
                for (std::int32_t k = 0; k < walls; ++k) {
                    if (!(wall_sdf_[k].distance(position_.col(i), wall_time) < radius_[i] + skin_))
                        continue;
                    list.push_back(k);
                    TangentialHistory h;
                    if (have_old) {
                        const std::int32_t o = order[i];
                        for (std::int32_t q = old_wall_row_start[o]; q < old_wall_row_start[o + 1];
                             ++q)
                            if (old_wall_candidate[q] == k) h = old_wall_history[q];
                    }
                    histories.push_back(h);
                }
                wall_row_start_[i + 1] = static_cast<std::int32_t>(list.size());  // within t
            }
        }
        // Thread-local row ends -> global CSR offsets.
        std::int32_t offset = 0;
        for (int t = 0; t < threads_; ++t) {
            for (std::int32_t i = first[t]; i < first[t + 1]; ++i)
                wall_row_start_[i + 1] += offset;
            offset += static_cast<std::int32_t>(w.walls_of_thread[t].size());
            wall_candidate_.insert(wall_candidate_.end(), w.walls_of_thread[t].begin(),
                                   w.walls_of_thread[t].end());
            wall_history_.insert(wall_history_.end(), w.wall_history_of_thread[t].begin(),
                                 w.wall_history_of_thread[t].end());
        }
    }

    position_at_build_ = position_;
    wall_shift_at_build_.clear();
    for (const Wall& wall : walls_)
        wall_shift_at_build_.push_back(wall.motion.displacement(wall_time));

    // Balance the pair loop by work: a pair in contact costs several times a distance check
    // (its contact law), and contacts change little between builds.
    constexpr std::int64_t kContactWeight = 8;
    impl_->thread_first.assign(static_cast<std::size_t>(threads_ + 1), n);
    impl_->thread_first[0] = 0;
    const std::int64_t total = row_start_[n];
    if (threads_ > 1) {
        std::vector<std::int64_t>& work = impl_->work;
        work.assign(static_cast<std::size_t>(n + 1), 0);
        for (std::int32_t i = 0; i < n; ++i) {
            std::int64_t row = 1 + (row_start_[i + 1] - row_start_[i]) +
                               kContactWeight * (wall_row_start_[i + 1] - wall_row_start_[i]);
            for (std::int32_t k = row_start_[i]; k < row_start_[i + 1]; ++k)
                row += kContactWeight * pair_touching_[k];
            work[i + 1] = work[i] + row;
        }
        std::int32_t s = 0;
        for (int t = 1; t < threads_; ++t) {
            const std::int64_t target = work[n] * t / threads_;
            while (s < n && work[s] < target)
                ++s;
            impl_->thread_first[t] = s;
        }
    }
    ++counters_.neighbor_builds;
    counters_.pairs = total;
    counters_.distance_checks = checks;
}

bool DemModel::needs_rebuild(double max_particle_shift2, double wall_time) const {
    double wall_shift = 0;
    for (std::size_t w = 0; w < walls_.size(); ++w)
        wall_shift =
            std::max(wall_shift,
                     (walls_[w].motion.displacement(wall_time) - wall_shift_at_build_[w]).norm());
    // A pair closes by at most twice the largest particle shift, a particle and a wall by the
    // particle's shift plus the wall's: both stay below the skin while this holds.
    return 2.0 * std::sqrt(max_particle_shift2) + wall_shift >= skin_;
}

// ---- Forces --------------------------------------------------------------------------------

void DemModel::compute_forces(double wall_time, bool init) {
    const auto n = static_cast<std::int32_t>(size());
    const double dt = params_.dt;
    const ContactParams& pp = params_.contacts.particle_particle;
    const ContactParams& pw = params_.contacts.particle_wall;
    const Vec3 g = params_.gravity;
    std::int64_t contacts = 0, wall_contacts = 0;

#pragma omp parallel num_threads(threads_) reduction(+ : contacts, wall_contacts)
    {
        const int t = omp_get_thread_num();
        // Gravity (here, or already by the kick pass that used the last forces); the fluid
        // forces are added in kick() (they change between steps).
        if (init) {
#pragma omp for schedule(static)
            for (std::int32_t i = 0; i < n; ++i) {
                force_.col(i) = mass_[i] * g;
                torque_.col(i).setZero();
            }
        }
        // (implicit barrier: every force is initialised before the pair loop writes into it)

        // Particle-particle contacts, eq. (3)-(6). Thread t owns slots [lo, hi); a force on
        // j >= hi belongs to a later thread and is deferred.
        const std::int32_t lo = impl_->thread_first[t], hi = impl_->thread_first[t + 1];
        std::vector<Deferred>& later = impl_->deferred[t];
        later.clear();
        for (std::int32_t i = lo; i < hi; ++i) {
            const Vec3 xi = position_.col(i);
            const double ri = radius_[i];
            Vec3 fi = Vec3::Zero(), ti = Vec3::Zero();
            for (std::int32_t k = row_start_[i]; k < row_start_[i + 1]; ++k) {
                const std::int32_t j = neighbor_[k];
                const Vec3 d = xi - position_.col(j);
                const double rsum = ri + radius_[j];
                const double dist2 = d.squaredNorm();
                if (dist2 >= rsum * rsum) {
                    // Apart: the history restarts (read only if the pair touched last step).
                    if (pair_touching_[k]) {
                        pair_history_[k].displacement.setZero();
                        pair_touching_[k] = 0;
                    }
                    continue;
                }
                ++contacts;
                pair_touching_[k] = 1;
                TangentialHistory& history = pair_history_[k];
                // compute_contact() for two spheres, with the arms -r_i n and +r_j n folded in:
                // v_c = (v_i - v_j) - (r_i w_i + r_j w_j) x n, torques -r n x F_t on both.
                const double rj = radius_[j];
                const double dist = std::sqrt(dist2);
                const Vec3 normal = d * (1.0 / dist);
                const double overlap = rsum - dist;
                const Vec3 v_c =
                    (velocity_.col(i) - velocity_.col(j)) -
                    (ri * angular_velocity_.col(i) + rj * angular_velocity_.col(j)).cross(normal);
                const double v_n = v_c.dot(normal);
                const Vec3 v_t = v_c - v_n * normal;
                const double sqrt_m = mono_sqrt_m_eff_ > 0
                                          ? mono_sqrt_m_eff_
                                          : std::sqrt(1.0 / (inv_mass_[i] + inv_mass_[j]));
                const double f_n = normal_force(pp, pp.damping_n * sqrt_m, overlap, v_n);
                const Vec3 f_t =
                    tangential_force(pp, pp.damping_t * sqrt_m, f_n, normal, v_t, dt, history)
                        .force;
                const Vec3 f = f_n * normal + f_t;
                const Vec3 n_x_ft = normal.cross(f_t);
                fi += f;
                ti -= ri * n_x_ft;
                if (j < hi) {
                    force_.col(j) -= f;
                    torque_.col(j) -= rj * n_x_ft;
                } else {
                    later.push_back({j, -f, -rj * n_x_ft});
                }
            }
            force_.col(i) += fi;
            torque_.col(i) += ti;
        }

        // Particle-wall contacts: each of the thread's particles against its candidate walls.
        for (std::int32_t i = lo; i < hi; ++i) {
            for (std::int32_t k = wall_row_start_[i]; k < wall_row_start_[i + 1]; ++k) {
                const std::int32_t w = wall_candidate_[k];
                const Vec3 xi = position_.col(i);
                const double ri = radius_[i];
                // Cheap test first: only a touching particle needs the normal and velocity.
                const double phi = wall_sdf_[w].distance(xi, wall_time);
                if (phi >= ri) {
                    if (!wall_history_[k].displacement.isZero(0.0))
                        wall_history_[k].displacement.setZero();
                    continue;
                }
                ++wall_contacts;
                const geometry::SdfSample sample = wall_sdf_[w].sample(xi, wall_time);
                const ContactGeometry geo =
                    sphere_wall_geometry(ri, sample.distance, sample.gradient);
                const RelativeMotion motion = RelativeMotion::against_wall(
                    velocity_.col(i), angular_velocity_.col(i), sample.velocity);
                const ContactForce c =
                    compute_contact(pw, geo, motion, mass_[i], dt, wall_history_[k]);
                force_.col(i) += c.force_i;
                torque_.col(i) += c.torque_i;
            }
        }
#pragma omp barrier
        // Every thread is done with its own slots: add the forces deferred to their owners.
#pragma omp single
        {
            for (const auto& list : impl_->deferred)
                for (const Deferred& d : list) {
                    force_.col(d.slot) += d.force;
                    torque_.col(d.slot) += d.torque;
                }
        }
    }
    counters_.contacts = contacts;
    counters_.wall_contacts = wall_contacts;
}

Vec3 DemModel::fluid_force(std::int32_t slot) const {
    Vec3 f = Vec3::Zero();
    if (!grad_p_.empty()) {
        const std::int64_t c = gas_grid_.locate(position_.col(slot));
        if (c >= 0)
            f -= volume_[slot] * Vec3(grad_p_[3 * c], grad_p_[3 * c + 1], grad_p_[3 * c + 2]);
    }
    const auto id = static_cast<Eigen::Index>(id_[static_cast<std::size_t>(slot)]);
    if (fixed_force_.cols() > 0) f += fixed_force_.col(id);
    if (drag_) f -= volume_[slot] * drag_->pressure_gradient.col(id);  // eq. (1)
    return f;
}

namespace {
// The per-particle arrays a kick pass touches.
struct KickArrays {
    Eigen::Matrix3Xd& x;
    const Eigen::Matrix3Xd& v;
    const Eigen::Matrix3Xd& x_at_build;
    Eigen::Matrix3Xd& force;
    Eigen::Matrix3Xd& torque;
    const Eigen::VectorXd& mass;
    Vec3 gravity;
};
struct KickResult {
    double shift2 = 0;
    std::int64_t non_finite = 0;
};
// Runs kick_one(i) for every slot; with drift > 0 then x += drift v and the forces, now used,
// restart from gravity for the next evaluation (one pass over the particles instead of three).
// Returns the largest squared shift since the last neighbour build and the number of
// non-finite shifts.
template <class KickOne>
KickResult kick_all(std::int32_t n, int threads, double drift, KickArrays a,
                    const KickOne& kick_one) {
    double shift2 = 0;
    std::int64_t non_finite = 0;
    if (drift > 0) {
#pragma omp parallel for num_threads(threads) schedule(static) reduction(max : shift2) \
    reduction(+ : non_finite)
        for (std::int32_t i = 0; i < n; ++i) {
            kick_one(i);
            a.force.col(i) = a.mass[i] * a.gravity;
            a.torque.col(i).setZero();
            a.x.col(i) += drift * a.v.col(i);
            const double d2 = (a.x.col(i) - a.x_at_build.col(i)).squaredNorm();
            shift2 = std::max(shift2, d2);
            non_finite += !std::isfinite(d2);
        }
    } else {
#pragma omp parallel for num_threads(threads) schedule(static)
        for (std::int32_t i = 0; i < n; ++i)
            kick_one(i);
    }
    return {shift2, non_finite};
}
}  // namespace

DemModel::Drift DemModel::kick(double h, double drift) {
    const auto n = static_cast<std::int32_t>(size());
    const bool fluid = !grad_p_.empty() || fixed_force_.cols() > 0 || drag_;
    const KickArrays arrays{position_, velocity_, position_at_build_, force_,
                            torque_,   mass_,     params_.gravity};
    KickResult r;
    if (drag_) {
        // m dv/dt = F + beta (u - v) with F, beta and u held over the kick: the exact solution,
        // v(h) = E v + (1 - E) u + phi h F / m with a = h beta / m, E = exp(-a) and
        // phi = (1 - E) / a. Stable for any m / beta (a particle whose relaxation time is below
        // the step goes straight to its terminal velocity u + F / beta), exact for slow drag.
        r = kick_all(n, threads_, drift, arrays, [&](std::int32_t i) {
            const auto id = static_cast<Eigen::Index>(id_[i]);
            const double a = drag_->beta[id] * inv_mass_[i] * h;
            const double decay = std::exp(-a);
            const double phi = a > 1e-12 ? -std::expm1(-a) / a : 1.0 - 0.5 * a;
            velocity_.col(i) = decay * velocity_.col(i) +
                               (1.0 - decay) * drag_->gas_velocity.col(id) +
                               (phi * h * inv_mass_[i]) * (force_.col(i) + fluid_force(i));
            angular_velocity_.col(i) += h * inv_inertia_[i] * torque_.col(i);
        });
    } else if (fluid) {
        r = kick_all(n, threads_, drift, arrays, [&](std::int32_t i) {
            velocity_.col(i) += h * inv_mass_[i] * (force_.col(i) + fluid_force(i));
            angular_velocity_.col(i) += h * inv_inertia_[i] * torque_.col(i);
        });
    } else {
        if (mono_sqrt_m_eff_ > 0) {  // equal spheres: one mass, one moment of inertia
            const double hm = h * inv_mass_[0], hi = h * inv_inertia_[0];
            r = kick_all(n, threads_, drift, arrays, [&](std::int32_t i) {
                velocity_.col(i) += hm * force_.col(i);
                angular_velocity_.col(i) += hi * torque_.col(i);
            });
        } else {
            r = kick_all(n, threads_, drift, arrays, [&](std::int32_t i) {
                velocity_.col(i) += h * inv_mass_[i] * force_.col(i);
                angular_velocity_.col(i) += h * inv_inertia_[i] * torque_.col(i);
            });
        }
    }
    return {r.shift2, r.non_finite};
}

void DemModel::run(std::int64_t count, bool move_clock, const std::function<void()>& after_each) {
    if (count <= 0) return;
    const double dt = params_.dt;
    if (first_forces_) {
        compute_forces(move_clock ? time_ : 0.0, true);
        first_forces_ = false;
    }
    for (std::int64_t s = 0; s < count; ++s) {
        const double wall_next = move_clock ? time_ + dt : 0.0;
        // The first step's half kick; after it, the previous step's closing half kick and this
        // step's opening one are one kick of dt (velocity Verlet written as leapfrog: the same
        // numbers, one pass over the particles fewer), fused with the drift.
        const Drift d = kick(s == 0 ? 0.5 * dt : dt, dt);
        if (move_clock) time_ += dt;
        // A non-finite position forces a rebuild, which names the particle.
        if (d.non_finite > 0 || needs_rebuild(d.shift2, wall_next)) rebuild_neighbors(wall_next);
        compute_forces(wall_next, false);
        ++counters_.steps;
        if (after_each) after_each();
    }
    kick(0.5 * dt, 0.0);  // the closing half kick: velocities at the whole step again
}

void DemModel::step() {
    run(1, true, {});
}

void DemModel::steps(std::int64_t count, const std::function<void()>& after_each) {
    run(count, true, after_each);
}

double DemModel::settle(double duration, double speed_tolerance) {
    core::check_input(duration >= 0, "settle time must be >= 0, got ", duration, " s");
    const auto total = static_cast<std::int64_t>(std::floor(duration / params_.dt));
    const double tol2 = speed_tolerance * speed_tolerance;
    std::int64_t s = 0;
    while (s < total) {
        const std::int64_t chunk = std::min<std::int64_t>(100, total - s);
        run(chunk, false, {});
        s += chunk;
        if (tol2 > 0 && velocity_.colwise().squaredNorm().maxCoeff() < tol2) break;
    }
    // The walls stayed at their t = 0 place, where time() = 0 finds them: the forces hold.
    return static_cast<double>(s) * params_.dt;
}

// ---- Fluid coupling ------------------------------------------------------------------------

void DemModel::set_fluid_drag(FluidDrag drag) {
    const auto n = size();
    core::check(params_.fluid_force == FluidForceMode::per_substep,
                "drag coefficients arrived but the scene's fluid force is 'fixed'");
    core::check(drag.beta.size() == n && drag.gas_velocity.cols() == n &&
                    drag.pressure_gradient.cols() == n,
                "fluid drag for ", drag.beta.size(), " particles, the DEM has ", n);
    core::check((drag.beta.array() >= 0).all(), "a drag coefficient is negative");
    drag_ = std::move(drag);
}

void DemModel::set_fixed_fluid_force(Eigen::Matrix3Xd force_by_id) {
    core::check(params_.fluid_force == FluidForceMode::fixed,
                "fixed fluid forces arrived but the scene's fluid force is 'per_substep'");
    core::check(force_by_id.cols() == size(), "fixed fluid forces for ", force_by_id.cols(),
                " particles, the DEM has ", size());
    fixed_force_ = std::move(force_by_id);
}

void DemModel::set_pressure_gradient(const GridShape& grid, std::vector<double> grad_p) {
    core::check(grad_p.empty() || static_cast<std::int64_t>(grad_p.size()) == 3 * grid.count(),
                "pressure gradient has ", grad_p.size(), " values for ", grid.count(), " cells");
    gas_grid_ = grid;
    grad_p_ = std::move(grad_p);
}

std::vector<double> DemModel::void_fraction(const GridShape& grid) const {
    std::vector<double> solid(static_cast<std::size_t>(grid.count()), 0.0);
    for (std::int64_t p = 0; p < size(); ++p) {
        const std::int64_t c = grid.locate(position_.col(p));
        if (c >= 0) solid[static_cast<std::size_t>(c)] += volume_[p];
    }
    const double cell_volume = grid.cell_volume();
    for (double& s : solid)
        s = std::max(0.0, 1.0 - s / cell_volume);
    return solid;
}

// ---- Views and energies --------------------------------------------------------------------

ParticlesById DemModel::by_id() const {
    const auto n = size();
    ParticlesById out;
    out.position.resize(3, n);
    out.velocity.resize(3, n);
    out.angular_velocity.resize(3, n);
    out.force.resize(3, n);
    out.radius.resize(n);
    for (std::int64_t s = 0; s < n; ++s) {
        const auto k = static_cast<Eigen::Index>(id_[static_cast<std::size_t>(s)]);
        out.position.col(k) = position_.col(s);
        out.velocity.col(k) = velocity_.col(s);
        out.angular_velocity.col(k) = angular_velocity_.col(s);
        Vec3 f = force_.col(s) + fluid_force(static_cast<std::int32_t>(s));
        if (drag_) f += drag_->beta[k] * (drag_->gas_velocity.col(k) - velocity_.col(s));
        out.force.col(k) = f;
        out.radius[k] = radius_[s];
    }
    return out;
}

double DemModel::kinetic_energy() const {
    double e = 0;
    for (std::int64_t s = 0; s < size(); ++s)
        e += 0.5 * mass_[s] * velocity_.col(s).squaredNorm() +
             0.5 / inv_inertia_[s] * angular_velocity_.col(s).squaredNorm();
    return e;
}

double DemModel::potential_energy() const {
    double e = 0;
    for (std::int64_t s = 0; s < size(); ++s)
        e -= mass_[s] * params_.gravity.dot(position_.col(s));
    return e;
}

double DemModel::elastic_energy() const {
    const ContactParams& pp = params_.contacts.particle_particle;
    const ContactParams& pw = params_.contacts.particle_wall;
    double e = 0;
    const auto n = static_cast<std::int32_t>(size());
    for (std::int32_t i = 0; i < n; ++i) {
        for (std::int32_t k = row_start_[i]; k < row_start_[i + 1]; ++k) {
            const std::int32_t j = neighbor_[k];
            const double overlap =
                radius_[i] + radius_[j] - (position_.col(i) - position_.col(j)).norm();
            if (overlap > 0)
                e += 0.5 * pp.k_n * overlap * overlap +
                     0.5 * pp.k_t * pair_history_[k].displacement.squaredNorm();
        }
        for (std::int32_t k = wall_row_start_[i]; k < wall_row_start_[i + 1]; ++k) {
            const double overlap =
                radius_[i] - wall_sdf_[wall_candidate_[k]].distance(position_.col(i), time_);
            if (overlap > 0)
                e += 0.5 * pw.k_n * overlap * overlap +
                     0.5 * pw.k_t * wall_history_[k].displacement.squaredNorm();
        }
    }
    return e;
}

}  // namespace granair::dem
