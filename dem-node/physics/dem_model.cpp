#include "dem-node/physics/dem_model.hpp"

#include <cmath>
#include <numbers>

#include "common/core/check.hpp"

namespace granair::dem {
namespace {
constexpr double kSpacingFactor = 2.1;  // lattice spacing in radii: a 5% gap between spheres
// Each particle moves at most this far (per axis) from its site: a quarter of the gap, so two
// neighbours never touch and no particle leaves the region.
constexpr double kJitterFactor = 0.25 * (kSpacingFactor - 2.0);

std::int64_t sites(double length, double radius) {
    const double usable = length - 2 * radius * (1 + kJitterFactor);
    if (usable < 0) return 0;
    return static_cast<std::int64_t>(std::floor(usable / (kSpacingFactor * radius))) + 1;
}
}  // namespace

std::int64_t lattice_capacity(const Lattice& region, double radius) {
    const Vec3 l = region.max - region.min;
    return sites(l.x(), radius) * sites(l.y(), radius) * sites(l.z(), radius);
}

DemModel::DemModel(const ParticleSpec& spec, const Vec3& gravity, double dt)
    : dt_(dt), gravity_(gravity) {
    core::check(spec.count > 0 && spec.radius > 0 && spec.density > 0 && dt > 0,
                "invalid particle set: count ", spec.count, ", radius ", spec.radius,
                " m, density ", spec.density, " kg/m^3, dt ", dt, " s");
    const std::int64_t capacity = lattice_capacity(spec.region, spec.radius);
    core::check(capacity >= spec.count, "the region holds at most ", capacity,
                " particles of radius ", spec.radius, " m, the scene asks for ", spec.count);
    const auto n = spec.count;
    id_.resize(static_cast<std::size_t>(n));
    position_.resize(3, n);
    velocity_ = Eigen::Matrix3Xd::Zero(3, n);
    angular_velocity_ = Eigen::Matrix3Xd::Zero(3, n);
    radius_ = Eigen::VectorXd::Constant(n, spec.radius);
    const double v = 4.0 / 3.0 * std::numbers::pi * std::pow(spec.radius, 3);
    volume_ = Eigen::VectorXd::Constant(n, v);
    mass_ = volume_ * spec.density;

    const Vec3 l = spec.region.max - spec.region.min;
    const std::int64_t nx = sites(l.x(), spec.radius), ny = sites(l.y(), spec.radius);
    const double s = kSpacingFactor * spec.radius;
    const double jitter = kJitterFactor * spec.radius;
    std::mt19937_64 rng(spec.seed);
    std::uniform_real_distribution<double> u(-jitter, jitter);
    for (std::int64_t p = 0; p < n; ++p) {
        const std::int64_t i = p % nx, j = (p / nx) % ny, k = p / (nx * ny);
        const Vec3 site =
            spec.region.min + Vec3::Constant(spec.radius + jitter) +
            s * Vec3(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        position_.col(p) = site + Vec3(u(rng), u(rng), u(rng));
        id_[static_cast<std::size_t>(p)] = static_cast<std::uint64_t>(p);
    }
}

void DemModel::set_pressure_gradient(const GridShape& grid, std::vector<double> grad_p) {
    core::check(grad_p.empty() || static_cast<std::int64_t>(grad_p.size()) == 3 * grid.count(),
                "pressure gradient has ", grad_p.size(), " values for ", grid.count(), " cells");
    gas_grid_ = grid;
    grad_p_ = std::move(grad_p);
}

void DemModel::step() {
    const auto n = size();
    for (std::int64_t p = 0; p < n; ++p) {
        Vec3 a = gravity_;
        if (!grad_p_.empty()) {
            const std::int64_t c = gas_grid_.locate(position_.col(p));
            if (c >= 0) {
                const Vec3 g(grad_p_[3 * c], grad_p_[3 * c + 1], grad_p_[3 * c + 2]);
                a -= volume_[p] / mass_[p] * g;  // eq. (1): -V_s grad p
            }
        }
        velocity_.col(p) += a * dt_;
        position_.col(p) += velocity_.col(p) * dt_;
    }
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

}  // namespace granair::dem
