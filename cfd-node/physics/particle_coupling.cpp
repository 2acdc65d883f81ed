#include "cfd-node/physics/particle_coupling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/core/check.hpp"

namespace granair::cfd {

namespace {

double sphere_volume(double r) {
    return 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

// Each particle's weights times the open fraction (1 - alpha_c) of their cells, renormalised to
// sum 1 (header, step 1); a particle whose cells are all covered keeps its weights.
void exclude_walls(ParticleCellWeights& w, const std::vector<double>& alpha) {
    for (std::int64_t p = 0; p < w.particle_count(); ++p) {
        const auto begin = static_cast<std::size_t>(w.offset[static_cast<std::size_t>(p)]);
        const auto end = static_cast<std::size_t>(w.offset[static_cast<std::size_t>(p) + 1]);
        double sum = 0;
        for (std::size_t e = begin; e < end; ++e)
            sum += w.weight[e] * (1 - alpha[static_cast<std::size_t>(w.cell[e])]);
        if (sum <= 0) continue;
        for (std::size_t e = begin; e < end; ++e)
            w.weight[e] *= (1 - alpha[static_cast<std::size_t>(w.cell[e])]) / sum;
    }
}

}  // namespace

Eigen::Matrix3Xd ParticleFluidTerms::force(const Eigen::Matrix3Xd& velocity,
                                           const Eigen::VectorXd& radius) const {
    Eigen::Matrix3Xd f(3, velocity.cols());
    for (Eigen::Index p = 0; p < velocity.cols(); ++p)
        f.col(p) = drag_coefficient[p] * (gas_velocity.col(p) - velocity.col(p)) -
                   sphere_volume(radius[p]) * pressure_gradient.col(p);
    return f;
}

ParticleCoupling::ParticleCoupling(const GridShape& grid, const CouplingSettings& settings)
    : grid_(grid), settings_(settings) {
    core::check(settings.void_fraction_floor > 0 && settings.void_fraction_floor < 1,
                "coupling: the void fraction floor must be in (0, 1), got ",
                settings.void_fraction_floor);
    core::check(settings.gas_density > 0 && settings.gas_viscosity > 0,
                "coupling: the gas density and viscosity must be positive");
    core::check(settings.coarse_grain >= 1 && std::isfinite(settings.coarse_grain),
                "coupling: the coarse-graining ratio must be at least 1, got ",
                settings.coarse_grain);
    const auto n = static_cast<std::size_t>(grid.count());
    eps_.assign(n, 1.0);
    beta_.assign(n, 0.0);
    v_s_.assign(3 * n, 0.0);
}

void ParticleCoupling::set_solid_fraction(std::vector<double> alpha) {
    core::check(alpha.empty() || alpha.size() == static_cast<std::size_t>(grid_.count()),
                "coupling: ", alpha.size(), " solid fractions for ", grid_.count(), " cells");
    alpha_ = std::move(alpha);
}

void ParticleCoupling::set_particle_walls(std::vector<geometry::Sdf> walls, double t) {
    particle_walls_ = std::move(walls);
    particle_walls_time_ = t;
    particle_walls_solid_.clear();
    if (particle_walls_.empty()) return;
    std::vector<ImmersedWall> as_walls;
    as_walls.reserve(particle_walls_.size());
    for (const geometry::Sdf& w : particle_walls_)
        as_walls.emplace_back(w);
    particle_walls_solid_ = cell_solid_fraction(grid_, as_walls, t);
}

void ParticleCoupling::map_particles(const ParticleSample& p,
                                     const std::vector<double>& gas_velocity) {
    const Eigen::Index n = p.radius.size();
    core::check(p.position.cols() == n && p.velocity.cols() == n,
                "coupling: positions, velocities and radii of different particle counts");
    const auto cells = static_cast<std::size_t>(grid_.count());
    core::check(gas_velocity.size() == 3 * cells, "coupling: gas velocity of ", gas_velocity.size(),
                " values for ", cells, " cells");
    weights_ = cell_weights(grid_, settings_.void_fraction_model, p.position, p.radius,
                            settings_.periodic);
    if (!particle_walls_.empty() && settings_.void_fraction_model == VoidFractionModel::kernel)
        confine_to_walls(weights_, grid_, p.position, p.radius, particle_walls_,
                         particle_walls_time_, particle_walls_solid_, settings_.periodic);
    if (!alpha_.empty()) exclude_walls(weights_, alpha_);

    if (settings_.one_way) {
        // The gas sees no particles (CouplingSettings::one_way): nothing is deposited.
        std::fill(eps_.begin(), eps_.end(), 1.0);
        std::fill(beta_.begin(), beta_.end(), 0.0);
        std::fill(v_s_.begin(), v_s_.end(), 0.0);
        vsolid_.clear();
        particle_drag(p, gas_velocity);
        return;
    }
    // eps per cell (header, step 1).
    Eigen::RowVectorXd volume(n);
    for (Eigen::Index q = 0; q < n; ++q)
        volume[q] = sphere_volume(p.radius[q]);
    const std::vector<double> solid = deposit(weights_, volume);
    // The particles' volume-weighted velocity per cell (the solids flux form of the continuity).
    vsolid_.clear();
    if (settings_.solids_velocity) {
        Eigen::Matrix3Xd vv(3, n);
        for (Eigen::Index q = 0; q < n; ++q)
            vv.col(q) = volume[q] * p.velocity.col(q);
        vsolid_ = deposit(weights_, vv);
        for (std::size_t c = 0; c < cells; ++c)
            for (std::size_t a = 0; a < 3; ++a)
                vsolid_[3 * c + a] = solid[c] > 0 ? vsolid_[3 * c + a] / solid[c] : 0.0;
    }
    const double vc = grid_.cell_volume();
    for (std::size_t c = 0; c < cells; ++c) {
        const double open = alpha_.empty() ? 1.0 : 1.0 - alpha_[c];
        eps_[c] =
            open > 0 ? std::max(settings_.void_fraction_floor, 1 - solid[c] / (vc * open)) : 1.0;
    }
    // Cells the walls cover in part or whole: eps is the open part's, blended by volume with
    // that of the open neighbours (header, step 1).
    if (!alpha_.empty()) {
        const std::int64_t n0 = grid_.cells[0], n1 = grid_.cells[1], n2 = grid_.cells[2];
        const std::vector<double> open_eps = eps_;
        for (std::int64_t k = 0; k < n2; ++k)
            for (std::int64_t j = 0; j < n1; ++j)
                for (std::int64_t i = 0; i < n0; ++i) {
                    const auto c = static_cast<std::size_t>(i + n0 * (j + n1 * k));
                    if (alpha_[c] <= 0) continue;
                    double sum = 0, weight = 0;
                    double v_sum[3] = {0, 0, 0}, v_weight = 0;
                    const std::int64_t at[3] = {i, j, k}, size[3] = {n0, n1, n2};
                    for (int a = 0; a < 3; ++a)
                        for (int s : {-1, 1}) {
                            std::int64_t q[3] = {at[0], at[1], at[2]};
                            q[a] += s;
                            if (q[a] < 0 || q[a] >= size[a]) continue;
                            const auto nb =
                                static_cast<std::size_t>(q[0] + n0 * (q[1] + n1 * q[2]));
                            const double w = 1 - alpha_[nb];
                            sum += w * open_eps[nb];
                            weight += w;
                            if (vsolid_.empty()) continue;
                            const double wv = solid[nb] > 0 ? w * solid[nb] : 0.0;
                            for (std::size_t b = 0; b < 3; ++b)
                                v_sum[b] += wv * vsolid_[3 * nb + b];
                            v_weight += wv;
                        }
                    if (weight > 0)
                        eps_[c] = (1 - alpha_[c]) * open_eps[c] + alpha_[c] * sum / weight;
                    // A covered cell holds no particles: its solids move as those beside it.
                    if (alpha_[c] >= 1 && v_weight > 0)
                        for (std::size_t b = 0; b < 3; ++b)
                            vsolid_[3 * c + b] = v_sum[b] / v_weight;
                }
    }

    particle_drag(p, gas_velocity);
    if (!settings_.drag) {  // no drag: no momentum exchange either
        std::fill(beta_.begin(), beta_.end(), 0.0);
        std::fill(v_s_.begin(), v_s_.end(), 0.0);
        return;
    }

    // Exchange fields, in one pass: beta_c V_c = sum w gamma, beta_c v_s,c V_c = sum w gamma v.
    Eigen::Matrix4Xd exchange(4, n);
    for (Eigen::Index q = 0; q < n; ++q) {
        exchange(0, q) = gamma_[q];
        exchange.block<3, 1>(1, q) = gamma_[q] * p.velocity.col(q);
    }
    const std::vector<double> sums = deposit(weights_, exchange);
    for (std::size_t c = 0; c < cells; ++c) {
        const double gamma_sum = sums[4 * c];
        beta_[c] = gamma_sum / vc;
        for (std::size_t a = 0; a < 3; ++a)
            v_s_[3 * c + a] = gamma_sum > 0 ? sums[4 * c + 1 + a] / gamma_sum : 0.0;
    }
}

// gamma per particle (header, step 1), from the slip against the gas velocity at the particle
// and the eps of its cell (1 one-way); zero without the drag. Counts the particles outside.
void ParticleCoupling::particle_drag(const ParticleSample& p,
                                     const std::vector<double>& gas_velocity) {
    const Eigen::Index n = p.radius.size();
    gamma_.setZero(n);
    outside_ = 0;
    for (Eigen::Index q = 0; q < n; ++q)
        if (grid_.locate(p.position.col(q)) < 0) ++outside_;
    if (!settings_.drag) return;
    const Eigen::MatrixXd u_p = interpolate(weights_, gas_velocity, 3, 0.0);
    // eps = 1 exactly (a lone particle in a huge cell, or a cell of a covered region) is the
    // limit gamma of an isolated sphere; the drag law's gamma needs eps < 1 (it is written for
    // eq. 7's beta / (1 - eps)), and 1 - 2^-53 changes it by ~1e-16 relative.
    const double eps_max = std::nextafter(1.0, 0.0);
    // A parcel (coarse_grain l) is l^3 particles of diameter 2 r / l: l^3 the drag of one.
    const double l = settings_.coarse_grain, parcel = l * l * l;
    for (Eigen::Index q = 0; q < n; ++q) {
        const std::int64_t cell = grid_.locate(p.position.col(q));
        if (cell < 0) continue;
        gamma_[q] =
            parcel * particle_drag_coefficient(
                         settings_.drag_law,
                         DragInput{.eps = std::min(eps_[static_cast<std::size_t>(cell)], eps_max),
                                   .slip = (u_p.col(q) - p.velocity.col(q)).norm(),
                                   .d = 2 * p.radius[q] / l,
                                   .rho_f = settings_.gas_density,
                                   .mu_f = settings_.gas_viscosity});
    }
}

ParticleFluidTerms ParticleCoupling::particle_terms(const GasSolver& gas) const {
    core::check(!weights_.offset.empty(), "coupling: particle_terms before map_particles");
    // u and grad p in one pass over the weights (6 values per cell).
    const std::vector<double> u = gas.velocity(), grad_p = gas.pressure_gradient();
    std::vector<double> both(2 * u.size());
    for (std::size_t c = 0; c < u.size() / 3; ++c)
        for (std::size_t a = 0; a < 3; ++a) {
            both[6 * c + a] = u[3 * c + a];
            both[6 * c + 3 + a] = grad_p[3 * c + a];
        }
    const Eigen::MatrixXd at_particles = interpolate(weights_, both, 6, 0.0);
    ParticleFluidTerms t;
    const Eigen::Index n = gamma_.size();
    t.drag_coefficient = gamma_;
    t.gas_velocity =
        settings_.drag ? Eigen::Matrix3Xd(at_particles.topRows<3>()) : Eigen::Matrix3Xd::Zero(3, n);
    t.pressure_gradient = settings_.pressure_gradient
                              ? Eigen::Matrix3Xd(at_particles.bottomRows<3>())
                              : Eigen::Matrix3Xd::Zero(3, n);
    return t;
}

std::vector<double> cell_solid_fraction(const GridShape& grid,
                                        const std::vector<ImmersedWall>& walls, double t) {
    std::vector<double> alpha(static_cast<std::size_t>(grid.count()), 0.0);
    if (walls.empty()) return alpha;
    const Vec3& h = grid.spacing;
    for (std::int64_t k = 0; k < grid.cells[2]; ++k)
        for (std::int64_t j = 0; j < grid.cells[1]; ++j)
            for (std::int64_t i = 0; i < grid.cells[0]; ++i) {
                const Vec3 x = grid.centre(i, j, k);
                double phi = std::numeric_limits<double>::infinity();
                Vec3 normal = Vec3::UnitX();
                for (const ImmersedWall& w : walls) {
                    const geometry::SdfSample s = w.sdf.sample(x, t);
                    if (s.distance < phi) {
                        phi = s.distance;
                        normal = s.gradient;
                    }
                }
                const double hn = normal.cwiseAbs().dot(h);
                alpha[static_cast<std::size_t>(i + grid.cells[0] * (j + grid.cells[1] * k))] =
                    std::clamp(0.5 - phi / hn, 0.0, 1.0);
            }
    return alpha;
}

}  // namespace granair::cfd
