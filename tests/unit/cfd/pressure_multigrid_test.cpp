// PressureMultigrid (cfd-node/physics/pressure_multigrid.hpp) as the preconditioner of Eigen's
// CG, on 7-point variable-coefficient Poisson matrices built here independently of the gas
// solver, with the features of the gas solver's matrix: Dirichlet parts on the diagonal, a
// pinned cell, periodic axes, rows decoupled to the identity; then the gas solver with both
// preconditioners.
#include "cfd-node/physics/pressure_multigrid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <random>
#include <vector>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>

#include "cfd-node/physics/gas_solver.hpp"
#include "common/geometry/primitives.hpp"

namespace granair::cfd {
namespace {

using Matrix = PressureMultigrid::Matrix;
using Vector = PressureMultigrid::Vector;
using MgCg = Eigen::ConjugateGradient<Matrix, Eigen::Lower | Eigen::Upper, PressureMultigrid>;
using IcCg = Eigen::ConjugateGradient<Matrix, Eigen::Lower | Eigen::Upper,
                                      Eigen::IncompleteCholesky<double>>;

struct Problem {
    std::array<std::int64_t, 3> cells{8, 8, 8};
    std::array<bool, 3> periodic{false, false, false};
    bool dirichlet = true;  // on the x- face; otherwise cell 0 is pinned (diagonal doubled)
    // Face coefficients log-uniform in [10^-spread, 10^spread] (the gas solver's eps_f^2/A
    // varies by about 1.5 decades between a bed and the freeboard).
    double spread = 1;
    // Cells x < decoupled_x (and y < decoupled_y) lose all their links: the rows of cells
    // whose faces are all fixed (identity, p = 0).
    std::int64_t decoupled_x = 0, decoupled_y = 0;
    // Cells x < closed_x (and y < closed_y) keep their links to each other but lose those to
    // the rest and the Dirichlet part: a closed region, not pinned (singular; the gas solver's
    // fluid pocket enclosed by immersed walls without an outlet).
    std::int64_t closed_x = 0, closed_y = 0;
    unsigned seed = 1;
};

std::int64_t count(const Problem& p) {
    return p.cells[0] * p.cells[1] * p.cells[2];
}

// Row c = sum over faces k_f (x_c - x_nb) (+ 2 k_f x_c on the x- face when Dirichlet), the
// gas solver's form; periodic axes wrap around (two distinct faces when the axis has 2 cells,
// none when it has 1).
Matrix poisson(const Problem& p) {
    std::mt19937_64 rng(p.seed);
    std::uniform_real_distribution<double> u(-p.spread, p.spread);
    const std::int64_t n0 = p.cells[0], n1 = p.cells[1], n2 = p.cells[2], n = count(p);
    auto index = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
        return i + n0 * (j + n1 * k);
    };
    auto decoupled = [&](std::int64_t i, std::int64_t j) {
        return i < p.decoupled_x && j < p.decoupled_y;
    };
    auto closed = [&](std::int64_t i, std::int64_t j) { return i < p.closed_x && j < p.closed_y; };
    std::vector<Eigen::Triplet<double>> t;
    std::vector<double> diag(static_cast<std::size_t>(n), 0.0);
    for (std::int64_t k = 0; k < n2; ++k)
        for (std::int64_t j = 0; j < n1; ++j)
            for (std::int64_t i = 0; i < n0; ++i) {
                const std::int64_t c = index(i, j, k);
                const std::int64_t idx[3] = {i, j, k};
                for (int a = 0; a < 3; ++a) {
                    std::int64_t nb[3] = {i, j, k};
                    nb[a] += 1;
                    if (nb[a] == p.cells[a]) {
                        if (!p.periodic[a] || p.cells[a] == 1) continue;
                        nb[a] = 0;
                    }
                    const double kf = std::pow(10.0, u(rng));
                    if (decoupled(i, j) || decoupled(nb[0], nb[1])) continue;
                    if (closed(i, j) != closed(nb[0], nb[1])) continue;
                    const std::int64_t d = index(nb[0], nb[1], nb[2]);
                    diag[static_cast<std::size_t>(c)] += kf;
                    diag[static_cast<std::size_t>(d)] += kf;
                    t.emplace_back(c, d, -kf);
                    t.emplace_back(d, c, -kf);
                }
                if (p.dirichlet && idx[0] == 0 && !decoupled(i, j) && !closed(i, j))
                    diag[static_cast<std::size_t>(c)] += 2 * std::pow(10.0, u(rng));
            }
    bool pinned = p.dirichlet;
    for (std::int64_t c = 0; c < n; ++c) {
        double& d = diag[static_cast<std::size_t>(c)];
        if (d == 0) {
            d = 1;
        } else if (!pinned) {
            d *= 2;
            pinned = true;
        }
        t.emplace_back(c, c, d);
    }
    Matrix m(n, n);
    m.setFromTriplets(t.begin(), t.end());
    return m;
}

Vector random_vector(Eigen::Index n, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    Vector v(n);
    for (Eigen::Index i = 0; i < n; ++i)
        v[i] = u(rng);
    return v;
}

struct Solved {
    Vector x;
    int iterations = 0;
    double residual = 0;  // ||b - A x|| / ||b||, recomputed here
};

Solved solve_mg(const Matrix& a, const Vector& b, const std::array<std::int64_t, 3>& cells,
                Eigen::Index coarsest = PressureMultigrid::kCoarsestCells) {
    MgCg cg;
    cg.setTolerance(1e-10);
    cg.setMaxIterations(1000);
    cg.preconditioner().set_grid(cells);
    cg.preconditioner().set_coarsest_size(coarsest);
    cg.compute(a);
    EXPECT_EQ(cg.info(), Eigen::Success);
    Solved s;
    s.x = cg.solve(b);
    EXPECT_EQ(cg.info(), Eigen::Success);
    s.iterations = static_cast<int>(cg.iterations());
    s.residual = (b - a * s.x).norm() / b.norm();
    return s;
}

// PCG to ||r||/||b|| <= 1e-10 against a sparse LDL^T solve of the same system. The error
// bound: ||x - x*|| / ||x*|| <= cond(A) * 1e-10, and cond of these matrices (n <= 20 cells
// per axis, two decades of coefficients) is below ~1e4, so 1e-6; the measured errors are
// around 1e-10 (CG's error falls with the residual, better than the bound).
void expect_matches_direct(const Problem& p, Eigen::Index coarsest, int min_levels) {
    const Matrix a = poisson(p);
    const Vector b = random_vector(a.rows(), p.seed + 100);
    Eigen::SimplicialLDLT<Matrix> direct(a);
    ASSERT_EQ(direct.info(), Eigen::Success);
    const Vector exact = direct.solve(b);

    PressureMultigrid mg;
    mg.set_grid(p.cells);
    mg.set_coarsest_size(coarsest);
    mg.compute(a);
    ASSERT_EQ(mg.info(), Eigen::Success);
    EXPECT_GE(static_cast<int>(mg.level_sizes().size()), min_levels);

    const Solved s = solve_mg(a, b, p.cells, coarsest);
    const double error = (s.x - exact).norm() / exact.norm();
    std::cout << p.cells[0] << "x" << p.cells[1] << "x" << p.cells[2] << ": "
              << mg.level_sizes().size() << " levels, " << s.iterations << " iterations, residual "
              << s.residual << ", error vs LDL^T " << error << "\n";
    EXPECT_LE(s.residual, 1e-10);
    EXPECT_LE(error, 1e-6);
}

TEST(PressureMultigrid, VariableCoefficientsMatchDirectSolve) {
    Problem p;
    p.cells = {20, 18, 16};
    // Small coarsest level: four levels (20x18x16, 10x9x8, 5x4x4, 2x2x2).
    expect_matches_direct(p, 10, 4);
}

TEST(PressureMultigrid, PinnedSingularMatrixMatchesDirectSolve) {
    Problem p;
    p.cells = {16, 12, 10};
    p.dirichlet = false;  // pure Neumann: singular but for the pinned cell 0
    p.seed = 2;
    expect_matches_direct(p, 10, 4);
}

TEST(PressureMultigrid, PeriodicAxesMatchDirectSolve) {
    Problem p;
    p.cells = {16, 2, 15};  // y periodic with 2 cells: two distinct faces between the pair
    p.periodic = {true, true, false};
    p.seed = 3;
    expect_matches_direct(p, 10, 3);
    // All axes periodic and pinned (the gas solver's fully periodic box).
    p.cells = {12, 12, 12};
    p.periodic = {true, true, true};
    p.dirichlet = false;
    p.seed = 4;
    expect_matches_direct(p, 10, 3);
}

TEST(PressureMultigrid, OddSizesAndSingleCellAxes) {
    Problem p;
    p.cells = {17, 5, 1};  // aggregates of 3 at the odd ends; z never coarsened
    p.seed = 5;
    expect_matches_direct(p, 2, 3);
    p.cells = {1, 1, 23};
    p.seed = 6;
    expect_matches_direct(p, 2, 3);
    p.cells = {9, 7, 3};
    p.periodic = {false, false, true};  // odd periodic axis
    p.seed = 7;
    expect_matches_direct(p, 2, 3);
}

TEST(PressureMultigrid, DecoupledRowsStayAtTheirRightSide) {
    // A 6x5 column of cells with no links (identity rows), covering whole aggregates and
    // splitting others: the cycle must leave them to the smoother.
    Problem p;
    p.cells = {15, 14, 12};
    p.decoupled_x = 6;
    p.decoupled_y = 5;
    p.seed = 8;
    expect_matches_direct(p, 10, 3);
}

TEST(PressureMultigrid, ClosedUnpinnedRegionConverges) {
    // An 8x8 column of cells closed off and not pinned: A is singular, and CG converges for a
    // compatible right side (zero sum over the region). The region becomes one coarse cell with
    // a vanishing diagonal (coarsest 4: 2x2x1), or a singular block of the coarsest level
    // (coarsest 100: 4x4x2); both must keep the preconditioner positive definite.
    Problem p;
    p.cells = {16, 16, 8};
    p.closed_x = p.closed_y = 8;
    p.seed = 13;
    const Matrix a = poisson(p);
    Vector b = random_vector(a.rows(), 14);
    double sum = 0;
    int members = 0;
    for (std::int64_t c = 0; c < count(p); ++c)
        if (c % 16 < 8 && (c / 16) % 16 < 8) {
            sum += b[c];
            ++members;
        }
    for (std::int64_t c = 0; c < count(p); ++c)
        if (c % 16 < 8 && (c / 16) % 16 < 8) b[c] -= sum / members;
    for (const Eigen::Index coarsest : {4, 100}) {
        const Solved s = solve_mg(a, b, p.cells, coarsest);
        std::cout << "closed region, coarsest " << coarsest << ": " << s.iterations
                  << " iterations, residual " << s.residual << "\n";
        EXPECT_LE(s.residual, 1e-10);
    }
}

TEST(PressureMultigrid, IsSymmetricPositiveDefinite) {
    // CG needs M^-1 symmetric positive definite: y.(M^-1 x) = x.(M^-1 y) to round-off (1e-13
    // relative to |x||M^-1 y|: the two sides are sums of ~1e5 products in different order).
    for (const bool periodic : {false, true}) {
        Problem p;
        p.cells = {40, 36, 30};
        p.periodic = {periodic, false, false};
        p.seed = 9;
        const Matrix a = poisson(p);
        PressureMultigrid mg;
        mg.set_grid(p.cells);
        mg.compute(a);
        ASSERT_EQ(mg.info(), Eigen::Success);
        ASSERT_GE(mg.level_sizes().size(), 3u);
        for (unsigned trial = 0; trial < 3; ++trial) {
            const Vector x = random_vector(a.rows(), 20 + 2 * trial);
            const Vector y = random_vector(a.rows(), 21 + 2 * trial);
            const Vector mx = mg.solve(x), my = mg.solve(y);
            const double scale = x.norm() * my.norm();
            EXPECT_NEAR(y.dot(mx), x.dot(my), 1e-13 * scale);
            EXPECT_GT(x.dot(mx), 0);
        }
    }
}

TEST(PressureMultigrid, IterationsGrowSlowlyWithTheGrid) {
    // The same coefficient distribution at 16^3 and 64^3 (3 and 4 levels). Measured: 26 and
    // 28 iterations (26 at 32^3); IC-CG on the same matrices 121, 261 and 560 (x2.2 per
    // doubling of n), and without its coarse-correction scaling the multigrid gives 24 and 40.
    // Bound 1.5x: passes the 1.08x measured with margin for other seeds and fails the
    // unscaled cycle's 1.67x.
    int iterations[2];
    for (int s = 0; s < 2; ++s) {
        Problem p;
        const std::int64_t n = s == 0 ? 16 : 64;
        p.cells = {n, n, n};
        p.seed = 10;
        const Matrix a = poisson(p);
        const Vector b = random_vector(a.rows(), 11);
        const Solved r = solve_mg(a, b, p.cells);
        EXPECT_LE(r.residual, 1e-10);
        iterations[s] = r.iterations;
        std::cout << n << "^3: " << r.iterations << " iterations\n";
    }
    EXPECT_LE(iterations[1], 1.5 * iterations[0]);
}

TEST(PressureMultigrid, GridNotSetIsAnErrorAndTheIdentity) {
    Problem p;
    const Matrix a = poisson(p);
    PressureMultigrid mg;
    mg.compute(a);
    EXPECT_EQ(mg.info(), Eigen::InvalidInput);
    const Vector x = random_vector(a.rows(), 1);
    const Vector y = mg.solve(x);
    EXPECT_EQ((y - x).norm(), 0.0);
    mg.set_grid({8, 8, 7});  // 448 cells, not 512
    mg.compute(a);
    EXPECT_EQ(mg.info(), Eigen::InvalidInput);
    mg.set_grid(p.cells);
    mg.compute(a);
    EXPECT_EQ(mg.info(), Eigen::Success);
}

// The gas solver with either preconditioner: same pressure to the solve tolerance, a bed-like
// void fraction, an immersed sphere (covered faces: identity rows and missing links) and a
// periodic axis.
TEST(PressureMultigrid, GasSolverPreconditionersAgree) {
    GridShape grid;
    grid.cells[0] = 24;
    grid.cells[1] = 20;
    grid.cells[2] = 28;
    grid.spacing = Vec3::Constant(1e-3);
    std::vector<double> pressure[2];
    int iterations[2];
    for (int which = 0; which < 2; ++which) {
        GasSolverOptions o;
        o.pressure_preconditioner = which == 0 ? PressurePreconditioner::incomplete_cholesky
                                               : PressurePreconditioner::multigrid;
        o.boundaries[0] = o.boundaries[1] = BoundaryCondition::periodic();
        o.boundaries[4] = BoundaryCondition::inlet(0.2);
        o.boundaries[5] = BoundaryCondition::outlet(0.0);
        GasSolver gas(grid, o);
        gas.set_immersed_walls(
            {ImmersedWall(geometry::sphere(Vec3(12e-3, 10e-3, 14e-3), 5e-3), Vec3(0, 0, 0))});
        std::mt19937_64 rng(12);
        std::uniform_real_distribution<double> u(0.4, 0.9);
        const auto nc = static_cast<std::size_t>(grid.count());
        std::vector<double> eps(nc), beta(nc);
        for (int step = 0; step < 3; ++step) {
            for (std::size_t c = 0; c < nc; ++c) {
                eps[c] = c < nc / 2 ? u(rng) : 1.0;
                beta[c] = c < nc / 2 ? 2e3 * (1 - eps[c]) / eps[c] : 0.0;
            }
            if (step == 0) gas.reset_void_fraction(eps);
            gas.set_void_fraction(eps);
            gas.set_exchange(beta, std::vector<double>(3 * nc, 0.0));
            gas.advance(gas.max_dt());
            EXPECT_LE(gas.last_solve().relative_residual, o.pressure_tolerance);
        }
        pressure[which] = gas.pressure();
        iterations[which] = gas.last_solve().iterations;
    }
    double diff = 0, size = 0;
    for (std::size_t c = 0; c < pressure[0].size(); ++c) {
        diff = std::max(diff, std::abs(pressure[0][c] - pressure[1][c]));
        size = std::max(size, std::abs(pressure[0][c]));
    }
    std::cout << "IC " << iterations[0] << " iterations, multigrid " << iterations[1]
              << ", max |dp| " << diff << " Pa of " << size << " Pa\n";
    EXPECT_LE(diff, 1e-6 * size);
    EXPECT_LT(iterations[1], iterations[0]);
}

// GasSolverOptions::pressure_tolerance (gas.pressure_tolerance, CfdScene.pressure_tolerance) is
// what the solve stops at: on the same bed-like problem as above (multigrid), a loose 1e-4
// leaves a relative residual above the tight 1e-10's and at most its own 1e-4, and takes fewer
// CG iterations. The reference is the solver's own definition, ||M p - b|| / ||b|| <= tol
// (Eigen's ConjugateGradient stops at the first iterate that meets it).
TEST(PressureMultigrid, ALooserToleranceStopsEarlierWithinItself) {
    GridShape grid;
    grid.cells[0] = 16;
    grid.cells[1] = 12;
    grid.cells[2] = 20;
    grid.spacing = Vec3::Constant(1e-3);
    const double tolerances[2] = {1e-10, 1e-4};
    double residual[2];
    int iterations[2];
    for (int which = 0; which < 2; ++which) {
        GasSolverOptions o;
        o.pressure_tolerance = tolerances[which];
        o.boundaries[4] = BoundaryCondition::inlet(0.2);
        o.boundaries[5] = BoundaryCondition::outlet(0.0);
        GasSolver gas(grid, o);
        std::mt19937_64 rng(5);
        std::uniform_real_distribution<double> u(0.4, 0.9);
        const auto nc = static_cast<std::size_t>(grid.count());
        std::vector<double> eps(nc), beta(nc);
        for (std::size_t c = 0; c < nc; ++c) {
            eps[c] = c < nc / 2 ? u(rng) : 1.0;
            beta[c] = c < nc / 2 ? 2e3 * (1 - eps[c]) / eps[c] : 0.0;
        }
        gas.reset_void_fraction(eps);
        gas.set_exchange(beta, std::vector<double>(3 * nc, 0.0));
        gas.advance(gas.max_dt());
        residual[which] = gas.last_solve().relative_residual;
        iterations[which] = gas.last_solve().iterations;
        EXPECT_LE(residual[which], tolerances[which]);
    }
    std::cout << "1e-10: " << iterations[0] << " iterations, residual " << residual[0]
              << "; 1e-4: " << iterations[1] << " iterations, residual " << residual[1] << "\n";
    EXPECT_GT(residual[1], residual[0]);
    EXPECT_LT(iterations[1], iterations[0]);
}

}  // namespace
}  // namespace granair::cfd
