// Void fraction and the deposit / interpolate pair: conservation, the centre model's jumps and
// the kernel model's bounded rate of change, the floor, walls and the input checks.
#include "cfd-node/physics/void_fraction.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "common/core/check.hpp"

namespace granair::cfd {
namespace {

using core::Vec3;

double sphere_volume(double r) {
    return 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

GridShape grid(std::int64_t nx, std::int64_t ny, std::int64_t nz, Vec3 spacing,
               Vec3 origin = Vec3::Zero()) {
    GridShape g;
    g.cells[0] = nx;
    g.cells[1] = ny;
    g.cells[2] = nz;
    g.spacing = spacing;
    g.origin = origin;
    return g;
}

// A deterministic cloud inside the grid, some particles close to its faces (so the kernel's
// renormalisation at the boundary is exercised), radii 0.2-0.5 mm: the kernel half-width is
// d along z (dz = 0.9 mm) for the larger ones, dx elsewhere.
struct Cloud {
    Eigen::Matrix3Xd x;
    Eigen::VectorXd r;
};
Cloud cloud(const GridShape& g, int n, unsigned seed = 7) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1), radius(0.2e-3, 0.5e-3);
    Cloud c{Eigen::Matrix3Xd(3, n), Eigen::VectorXd(n)};
    for (int p = 0; p < n; ++p) {
        for (int a = 0; a < 3; ++a) {
            const double len = g.spacing[a] * static_cast<double>(g.cells[a]);
            c.x(a, p) = g.origin[a] + len * u(rng);
        }
        c.r[p] = radius(rng);
    }
    c.x.col(0) = g.origin + Vec3(1e-9, 1e-9, 1e-9);  // in the corner cell, at the corner
    return c;
}

const GridShape kGrid = grid(8, 6, 5, Vec3(1e-3, 1.2e-3, 0.9e-3), Vec3(0.01, -0.02, 0));

TEST(VoidFraction, SolidVolumeIsConservedForBothModels) {
    const Cloud c = cloud(kGrid, 30);
    double particles = 0;
    for (Eigen::Index p = 0; p < c.r.size(); ++p)
        particles += sphere_volume(c.r[p]);
    for (VoidFractionModel m : {VoidFractionModel::centre, VoidFractionModel::kernel}) {
        const double floor = 1e-6;
        const std::vector<double> eps = void_fraction(kGrid, m, c.x, c.r, floor);
        ASSERT_EQ(eps.size(), static_cast<std::size_t>(kGrid.count()));
        double solid = 0;
        for (double e : eps) {
            ASSERT_GT(e, floor) << "the clamp must not be active in this test";
            ASSERT_LE(e, 1.0);
            solid += (1 - e) * kGrid.cell_volume();
        }
        // 1 - (1 - x) costs 1.1e-16 absolute per cell on x ~ 0.01-0.3 (<= 1e-14 relative), and
        // the renormalised weights sum to 1 within a few ulps: 1e-12 relative is ample.
        EXPECT_NEAR(solid, particles, 1e-12 * particles);
    }
}

TEST(VoidFraction, CentreModelPutsTheWholeVolumeInOneCell) {
    const GridShape g = grid(4, 4, 4, Vec3(1e-3, 1e-3, 1e-3));
    Eigen::Matrix3Xd x(3, 1);
    x.col(0) = Vec3(2.999e-3, 1.001e-3, 0.5e-3);  // cell (2, 1, 0), near two faces
    const Eigen::VectorXd r = Eigen::VectorXd::Constant(1, 0.4e-3);
    const std::vector<double> eps = void_fraction(g, VoidFractionModel::centre, x, r, 0.01);
    const std::int64_t home = 2 + 4 * (1 + 4 * 0);
    for (std::int64_t c = 0; c < g.count(); ++c) {
        if (c == home)
            EXPECT_NEAR(eps[static_cast<std::size_t>(c)], 1 - sphere_volume(0.4e-3) / 1e-9, 1e-15);
        else
            EXPECT_EQ(eps[static_cast<std::size_t>(c)], 1.0);
    }
}

TEST(VoidFraction, FloorAndWallSolidFraction) {
    const GridShape g = grid(3, 1, 1, Vec3(1e-3, 1e-3, 1e-3));
    Eigen::Matrix3Xd x(3, 1);
    x.col(0) = Vec3(0.5e-3, 0.5e-3, 0.5e-3);
    const Eigen::VectorXd r = Eigen::VectorXd::Constant(1, 0.6e-3);  // V_s / V_cell = 0.905
    std::vector<double> wall = {0.0, 0.3, 0.95};
    const std::vector<double> eps = void_fraction(g, VoidFractionModel::centre, x, r, 0.2, &wall);
    EXPECT_EQ(eps[0], 0.2);           // 1 - 0.905 = 0.095 clamped to the floor
    EXPECT_NEAR(eps[1], 0.7, 1e-15);  // walls only
    EXPECT_EQ(eps[2], 0.2);           // 1 - 0.95 = 0.05 clamped
    EXPECT_THROW(void_fraction(g, VoidFractionModel::centre, x, r, 0.0), core::Error);
    EXPECT_THROW(void_fraction(g, VoidFractionModel::centre, x, r, 1.0), core::Error);
    wall.pop_back();
    EXPECT_THROW(void_fraction(g, VoidFractionModel::centre, x, r, 0.2, &wall), core::Error);
    EXPECT_THROW(void_fraction(g, VoidFractionModel::centre, x, Eigen::VectorXd(2), 0.2),
                 core::Error);
}

TEST(VoidFraction, ParticleOutsideTheGridContributesNothing) {
    const GridShape g = grid(3, 3, 3, Vec3(1e-3, 1e-3, 1e-3));
    Eigen::Matrix3Xd x(3, 1);
    x.col(0) = Vec3(-0.1e-3, 1.5e-3, 1.5e-3);  // just outside, its kernel would reach in
    const Eigen::VectorXd r = Eigen::VectorXd::Constant(1, 0.5e-3);
    for (VoidFractionModel m : {VoidFractionModel::centre, VoidFractionModel::kernel}) {
        for (double e : void_fraction(g, m, x, r, 0.1))
            EXPECT_EQ(e, 1.0);
        const ParticleCellWeights w = cell_weights(g, m, x, r);
        const std::vector<double> field(static_cast<std::size_t>(g.count()), 3.0);
        EXPECT_EQ(interpolate(w, field, 1, -7.0)(0, 0), -7.0);
    }
}

// One particle moving along x at constant speed across cell faces; phi(t) is the particle-volume
// fraction of one cell. Kernel model: d(phi)/dt = (V_s/V_cell) v dW_x/dx_p W_y W_z with
// |dW_x/dx_p| = |K(x_lo - x_p) - K(x_hi - x_p)| <= 1/h (K in [0, 1/h]) and W_y, W_z <= 1, so
// |d phi/dt| <= (V_s / V_cell) v / h. A finite difference is a mean of the derivative, so the
// same bound holds for it (plus round-off on phi ~ 0.1: 1e-6 relative margin is generous).
// Centre model: phi jumps from 0 to V_s/V_cell in a single step when the centre enters.
TEST(VoidFraction, KernelModelChangesSmoothlyWhileTheCentreModelJumps) {
    const GridShape g = grid(10, 5, 5, Vec3(1e-3, 1e-3, 1e-3));
    const double v_cell = g.cell_volume();
    const double speed = 0.1;                           // m/s
    const double dt = 1e-5;                             // s: 1 um per step, 1000 steps per cell
    const std::int64_t watched = 5 + 10 * (2 + 5 * 2);  // cell (5, 2, 2), x in [5, 6] mm
    for (double radius : {0.3e-3, 0.6e-3}) {            // h = dx = 1 mm, and h = d = 1.2 mm
        const double h = std::max(2 * radius, 1e-3);
        const double vs = sphere_volume(radius);
        const Eigen::VectorXd r = Eigen::VectorXd::Constant(1, radius);
        const double bound = vs / v_cell * speed / h;
        for (VoidFractionModel m : {VoidFractionModel::kernel, VoidFractionModel::centre}) {
            double max_rate = 0, max_jump = 0, prev = 0;
            // From x = 2.3 mm to 7.7 mm: the kernel stays inside the grid (no renormalisation).
            for (int step = 0; step <= 5400; ++step) {
                Eigen::Matrix3Xd x(3, 1);
                x.col(0) = Vec3(2.3e-3 + speed * dt * step, 2.5e-3, 2.5e-3);
                const double phi =
                    1 - void_fraction(g, m, x, r, 1e-3)[static_cast<std::size_t>(watched)];
                if (step > 0) {
                    max_jump = std::max(max_jump, std::abs(phi - prev));
                    max_rate = std::max(max_rate, std::abs(phi - prev) / dt);
                }
                prev = phi;
            }
            if (m == VoidFractionModel::kernel) {
                EXPECT_LE(max_rate, bound * (1 + 1e-6)) << "radius " << radius;
                // Not vacuous: with W_y = W_z = F(dx/2h) - F(-dx/2h) the peak rate is a known
                // fraction of the bound: max |K(a) - K(a + dx)| W_y W_z h = 1 * 0.75^2 = 0.5625 for
                // h = dx, (dx / h) * 0.6597^2 = 0.363 for h = 1.2 dx.
                const double s = 1e-3 / (2 * h);  // half a cell in units of h
                const double w_yz = (1 - (1 - s) * (1 - s) / 2) - (1 - s) * (1 - s) / 2;
                const double peak = (1e-3 / h) * w_yz * w_yz * bound;
                // 0.5% : the finite difference over 1 um of a piecewise-linear derivative
                // with 1 mm pieces (measured 0.05%).
                EXPECT_NEAR(max_rate, peak, 5e-3 * peak) << "radius " << radius;
            } else {
                EXPECT_NEAR(max_jump, vs / v_cell, 1e-12) << "radius " << radius;
                EXPECT_GT(max_rate, 100 * bound) << "radius " << radius;
            }
        }
    }
}

TEST(VoidFraction, KernelWeightsSumToOneAndReachTwoCells) {
    const Cloud c = cloud(kGrid, 40, 11);
    const ParticleCellWeights w = cell_weights(kGrid, VoidFractionModel::kernel, c.x, c.r);
    ASSERT_EQ(w.particle_count(), 40);
    for (std::int64_t p = 0; p < w.particle_count(); ++p) {
        double sum = 0;
        const auto b = static_cast<std::size_t>(w.offset[static_cast<std::size_t>(p)]);
        const auto e = static_cast<std::size_t>(w.offset[static_cast<std::size_t>(p) + 1]);
        for (std::size_t k = b; k < e; ++k) {
            EXPECT_GT(w.weight[k], 0);
            sum += w.weight[k];
        }
        EXPECT_NEAR(sum, 1.0, 1e-14);  // a product of three renormalised sums: a few ulps
        EXPECT_GE(e - b, 2u);          // support >= 2 cells: never a single cell
    }
}

TEST(VoidFraction, DepositAndInterpolateAreConservativeTransposes) {
    const Cloud c = cloud(kGrid, 50, 5);
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0, 1);
    Eigen::Matrix3Xd force(3, 50);
    for (Eigen::Index p = 0; p < 50; ++p)
        force.col(p) = Vec3(n(rng), n(rng), n(rng));
    std::vector<double> field(3 * static_cast<std::size_t>(kGrid.count()));
    for (double& f : field)
        f = n(rng);
    for (VoidFractionModel m : {VoidFractionModel::centre, VoidFractionModel::kernel}) {
        const ParticleCellWeights w = cell_weights(kGrid, m, c.x, c.r);
        const std::vector<double> cells = deposit(w, force);
        ASSERT_EQ(cells.size(), field.size());
        // Conservation: sums of ~50 O(1) values, 1e-13 absolute is ~100 ulps.
        for (int a = 0; a < 3; ++a) {
            double sum = 0;
            for (std::size_t k = static_cast<std::size_t>(a); k < cells.size(); k += 3)
                sum += cells[k];
            EXPECT_NEAR(sum, force.row(a).sum(), 1e-13);
        }
        // Transpose: <field, deposit(F)> = <interpolate(field), F> (same weights, round-off).
        const Eigen::MatrixXd at_particles = interpolate(w, field, 3, 0.0);
        double lhs = 0;
        for (std::size_t k = 0; k < cells.size(); ++k)
            lhs += field[k] * cells[k];
        const double rhs = (at_particles.array() * force.array()).sum();
        EXPECT_NEAR(lhs, rhs, 1e-12);
        // A constant field interpolates to itself (weights sum to 1).
        const std::vector<double> constant(3 * static_cast<std::size_t>(kGrid.count()), 2.5);
        EXPECT_LT((interpolate(w, constant, 3, 0.0).array() - 2.5).abs().maxCoeff(), 1e-14);
    }
    EXPECT_THROW(
        deposit(cell_weights(kGrid, VoidFractionModel::centre, c.x, c.r), Eigen::Matrix3Xd(3, 2)),
        core::Error);
}

}  // namespace
}  // namespace granair::cfd
