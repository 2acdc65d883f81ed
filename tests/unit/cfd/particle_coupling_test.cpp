// ParticleCoupling (cfd-node/physics/particle_coupling.hpp): the per-cell void fraction and
// exchange fields and the per-particle drag terms, against hand-written formulas and Newton's
// third law.
#include "cfd-node/physics/particle_coupling.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "common/core/check.hpp"
#include "common/geometry/primitives.hpp"

namespace granair::cfd {
namespace {

using core::Vec3;
constexpr double kPi = std::numbers::pi;
constexpr double kRho = 1.2, kMu = 1.8e-5;  // air

GridShape grid(std::int64_t nx, std::int64_t ny, std::int64_t nz, double h) {
    GridShape g;
    g.cells[0] = nx;
    g.cells[1] = ny;
    g.cells[2] = nz;
    g.spacing = Vec3::Constant(h);
    return g;
}

CouplingSettings settings(VoidFractionModel model) {
    CouplingSettings s;
    s.void_fraction_model = model;
    s.void_fraction_floor = 0.05;
    s.gas_density = kRho;
    s.gas_viscosity = kMu;
    return s;
}

// n particles of radius 0.2-0.4 mm at random places of a 6 x 5 x 4 grid of 1 mm cells (one of
// them outside it), random velocities; and a random gas velocity field.
struct Case {
    GridShape g = grid(6, 5, 4, 1e-3);
    ParticleSample p;
    std::vector<double> u;
};

Case random_case(int n, unsigned seed) {
    Case c;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0, 1), speed(-0.5, 0.5);
    c.p.position.resize(3, n);
    c.p.velocity.resize(3, n);
    c.p.radius.resize(n);
    for (int q = 0; q < n; ++q) {
        for (int a = 0; a < 3; ++a) {
            c.p.position(a, q) = unit(rng) * static_cast<double>(c.g.cells[a]) * 1e-3;
            c.p.velocity(a, q) = speed(rng);
        }
        c.p.radius[q] = 0.2e-3 + 0.2e-3 * unit(rng);
    }
    c.p.position.col(0) = Vec3(-1e-3, 2e-3, 2e-3);  // outside the grid
    c.u.resize(static_cast<std::size_t>(3 * c.g.count()));
    for (double& x : c.u)
        x = speed(rng);
    return c;
}

GasSolverOptions air() {
    GasSolverOptions o;
    o.density = kRho;
    o.viscosity = kMu;
    return o;
}

// Wen-Yu (1966) with Schiller-Naumann (1933), written out (eq. 8-10) for eps > 0.8, Re < 1000:
// gamma = beta V_s / (1 - eps) = 3 pi mu d (1 + 0.15 Re^0.687) eps^-2.65, Re = eps rho |slip| d/mu.
double wen_yu_gamma(double eps, double slip, double d) {
    const double re = eps * kRho * slip * d / kMu;
    return 3 * kPi * kMu * d * (1 + 0.15 * std::pow(re, 0.687)) * std::pow(eps, -2.65);
}

TEST(ParticleCoupling, DragOnParticlesEqualsMomentumLostByGas) {
    for (VoidFractionModel model : {VoidFractionModel::centre, VoidFractionModel::kernel}) {
        const Case c = random_case(40, 7);
        ParticleCoupling coupling(c.g, settings(model));
        coupling.map_particles(c.p, c.u);
        EXPECT_EQ(coupling.particles_outside(), 1);
        // The particles' drag, with u interpolated from the same gas field.
        GasSolver gas(c.g, air());
        ParticleFluidTerms t = coupling.particle_terms(gas);  // u = 0 in a fresh solver
        ASSERT_EQ(t.gas_velocity.cols(), 40);
        EXPECT_EQ(t.gas_velocity.norm(), 0.0);
        // With the random field instead (particle_terms interpolates GasSolver::velocity();
        // here the same interpolation of c.u, through the weights the coupling built).
        const ParticleCellWeights w = cell_weights(c.g, model, c.p.position, c.p.radius);
        t.gas_velocity = interpolate(w, c.u, 3, 0.0);
        Vec3 on_particles = Vec3::Zero();
        double scale = 0;
        for (Eigen::Index q = 0; q < 40; ++q) {
            const Vec3 f = t.drag_coefficient[q] * (t.gas_velocity.col(q) - c.p.velocity.col(q));
            on_particles += f;
            scale += f.norm();
        }
        Vec3 lost_by_gas = Vec3::Zero();
        const double vc = c.g.cell_volume();
        for (std::size_t cell = 0; cell < static_cast<std::size_t>(c.g.count()); ++cell)
            for (std::size_t a = 0; a < 3; ++a)
                lost_by_gas[static_cast<Eigen::Index>(a)] +=
                    coupling.exchange_beta()[cell] * vc *
                    (c.u[3 * cell + a] - coupling.exchange_velocity()[3 * cell + a]);
        // Round-off of sums of ~100 terms of size `scale`/40: 1e-13 of the total magnitude.
        EXPECT_LE((on_particles - lost_by_gas).norm(), 1e-13 * scale);
        EXPECT_GT(scale, 0);
        EXPECT_EQ(t.drag_coefficient[0], 0.0);  // the one outside: no gas force
    }
}

TEST(ParticleCoupling, VoidFractionConservesParticleVolume) {
    const Case c = random_case(40, 3);
    ParticleCoupling coupling(c.g, settings(VoidFractionModel::kernel));
    coupling.map_particles(c.p, c.u);
    double solid = 0, inside = 0;
    for (double e : coupling.void_fraction())
        solid += (1 - e) * c.g.cell_volume();
    for (Eigen::Index q = 1; q < 40; ++q)  // particle 0 is outside the grid
        inside += 4.0 / 3.0 * kPi * std::pow(c.p.radius[q], 3);
    // No cell reaches the floor here (40 particles of <= 0.27 mm^3 in 120 mm^3), so the volume
    // is exact to round-off.
    EXPECT_NEAR(solid / inside, 1.0, 1e-12);
}

// One particle in a cell half covered by a wall: eps is the gas fraction of the uncovered half.
TEST(ParticleCoupling, VoidFractionCountsOnlyTheCellPartOutsideWalls) {
    const GridShape g = grid(1, 1, 1, 1e-3);
    ParticleCoupling coupling(g, settings(VoidFractionModel::centre));
    const std::vector<ImmersedWall> walls = {
        ImmersedWall(geometry::plane(Vec3(0, 0, 0.5e-3), Vec3::UnitZ()))};
    const std::vector<double> alpha = cell_solid_fraction(g, walls, 0.0);
    ASSERT_EQ(alpha.size(), 1u);
    EXPECT_NEAR(alpha[0], 0.5, 1e-15);  // the plane through the centre
    coupling.set_solid_fraction(alpha);
    ParticleSample p;
    const double r = std::cbrt(0.1e-9 * 3 / (4 * kPi));  // V_p = 0.1 mm^3: 0.2 of the half cell
    p.position = Eigen::Matrix3Xd::Constant(3, 1, 0.5e-3);
    p.position(2, 0) = 0.75e-3;
    p.velocity = Eigen::Matrix3Xd::Zero(3, 1);
    p.radius = Eigen::VectorXd::Constant(1, r);
    coupling.map_particles(p, std::vector<double>(3, 0.0));
    EXPECT_NEAR(coupling.void_fraction()[0], 0.8, 1e-12);
}

// gamma against eq. 8-10 written out, in a cell of eps > 0.8 and a known slip.
TEST(ParticleCoupling, DragCoefficientIsTheDragLawAtTheParticlesCell) {
    const GridShape g = grid(2, 1, 1, 2e-3);
    ParticleCoupling coupling(g, settings(VoidFractionModel::centre));
    ParticleSample p;
    p.position.resize(3, 2);
    p.position.col(0) = Vec3(1e-3, 1e-3, 1e-3);  // cell 0
    p.position.col(1) = Vec3(3e-3, 1e-3, 1e-3);  // cell 1
    p.velocity.resize(3, 2);
    p.velocity.col(0) = Vec3(0, 0, -0.3);
    p.velocity.col(1) = Vec3(0.1, 0, 0);
    p.radius = Eigen::VectorXd::Constant(2, 0.25e-3);
    std::vector<double> u = {0.2, 0, 0, 0.1, 0, 0.4};  // cell 0, cell 1
    coupling.map_particles(p, u);
    const double eps = 1 - 4.0 / 3.0 * kPi * std::pow(0.25e-3, 3) / 8e-9;  // one per cell
    EXPECT_NEAR(coupling.void_fraction()[0], eps, 1e-15);
    const double g0 = wen_yu_gamma(eps, std::hypot(0.2, 0.3), 0.5e-3);
    const double g1 = wen_yu_gamma(eps, 0.4, 0.5e-3);
    // 1e-12: the library and the formula above differ only in the order of operations.
    EXPECT_NEAR(coupling.drag_coefficient()[0] / g0, 1.0, 1e-12);
    EXPECT_NEAR(coupling.drag_coefficient()[1] / g1, 1.0, 1e-12);
    // Exchange: each cell holds one particle, so beta_c = gamma / V_c and v_s = its velocity.
    EXPECT_NEAR(coupling.exchange_beta()[1] * 8e-9 / g1, 1.0, 1e-12);
    EXPECT_NEAR(coupling.exchange_velocity()[3], 0.1, 1e-15);
}

// One-way (CouplingSettings::one_way): the gas sees no particles, eps = 1 and no exchange in
// every cell, and each particle's gamma is the drag law's at eps = 1, Schiller-Naumann (eq. 8-10
// written out at eps = 1: Wen-Yu's eps^-2.65 is 1). Two-way, the same particles fill their cells.
TEST(ParticleCoupling, OneWayTheGasSeesNoParticlesAndEachHasTheDragOfAnIsolatedSphere) {
    const Case c = random_case(40, 11);
    CouplingSettings s = settings(VoidFractionModel::kernel);
    s.one_way = true;
    s.solids_velocity = false;
    ParticleCoupling one(c.g, s), two(c.g, settings(VoidFractionModel::kernel));
    one.map_particles(c.p, c.u);
    two.map_particles(c.p, c.u);
    EXPECT_EQ(one.particles_outside(), 1);
    for (std::size_t cell = 0; cell < one.void_fraction().size(); ++cell) {
        EXPECT_EQ(one.void_fraction()[cell], 1.0);
        EXPECT_EQ(one.exchange_beta()[cell], 0.0);
    }
    EXPECT_LT(*std::min_element(two.void_fraction().begin(), two.void_fraction().end()), 1.0);
    const ParticleCellWeights w =
        cell_weights(c.g, VoidFractionModel::kernel, c.p.position, c.p.radius);
    const Eigen::MatrixXd u_p = interpolate(w, c.u, 3, 0.0);
    EXPECT_EQ(one.drag_coefficient()[0], 0.0);  // outside the grid: no gas force
    for (Eigen::Index q = 1; q < 40; ++q) {
        const double sn =
            wen_yu_gamma(1.0, (u_p.col(q) - c.p.velocity.col(q)).norm(), 2 * c.p.radius[q]);
        // 1e-12: the formula above and the library differ in the order of operations, and the
        // library's eps = 1 - 2^-53 changes gamma by 3e-16.
        EXPECT_NEAR(one.drag_coefficient()[q] / sn, 1.0, 1e-12) << q;
    }
}

// Without the drag no gamma is computed (0) and nothing is exchanged; particle_terms leaves out
// u_p (0) and, without the pressure gradient, grad p_p (0), while the other term stays.
TEST(ParticleCoupling, ATermSwitchedOffIsNeitherComputedNorSent) {
    const Case c = random_case(40, 5);
    GasSolverOptions o = air();
    o.gravity = Vec3(0, 0, -9.81);
    GasSolver gas(c.g, o);  // hydrostatic: grad p = rho g in every cell
    CouplingSettings no_drag = settings(VoidFractionModel::centre);
    no_drag.drag = false;
    ParticleCoupling a(c.g, no_drag);
    a.map_particles(c.p, c.u);
    EXPECT_EQ(a.drag_coefficient().cwiseAbs().maxCoeff(), 0.0);
    for (double b : a.exchange_beta())
        EXPECT_EQ(b, 0.0);
    const ParticleFluidTerms ta = a.particle_terms(gas);
    EXPECT_EQ(ta.gas_velocity.cwiseAbs().maxCoeff(), 0.0);
    // 1e-9 of rho g: the fresh solver's pressure is hydrostatic to round-off of its sums.
    EXPECT_NEAR(ta.pressure_gradient(2, 1), -kRho * 9.81, 1e-9 * kRho * 9.81);

    CouplingSettings no_grad = settings(VoidFractionModel::centre);
    no_grad.pressure_gradient = false;
    ParticleCoupling b(c.g, no_grad);
    b.map_particles(c.p, c.u);
    const ParticleFluidTerms tb = b.particle_terms(gas);
    EXPECT_EQ(tb.pressure_gradient.cwiseAbs().maxCoeff(), 0.0);
    EXPECT_GT(tb.drag_coefficient.maxCoeff(), 0.0);
}

// A parcel of coarse-graining ratio l (radius l r): its gamma is l^3 that of one particle of
// diameter 2 r (that diameter in Re and the law, eq. 8-10 written out), and its volume, all of
// it, fills its cell (docs/coarse-graining.md).
TEST(ParticleCoupling, AParcelsDragIsLCubedTimesAParticlesAtTheParcelsVoidFraction) {
    const GridShape g = grid(1, 1, 1, 4e-3);
    for (double l : {2.0, 3.0}) {
        CouplingSettings s = settings(VoidFractionModel::centre);
        s.coarse_grain = l;
        ParticleCoupling coupling(g, s);
        ParticleSample p;
        p.position = Eigen::Matrix3Xd::Constant(3, 1, 2e-3);
        p.velocity = Eigen::Matrix3Xd::Zero(3, 1);
        p.velocity(2, 0) = -0.3;
        const double r = 0.1e-3;  // the particle's; the parcel's is l r
        p.radius = Eigen::VectorXd::Constant(1, l * r);
        coupling.map_particles(p, std::vector<double>(3, 0.0));
        const double eps = 1 - 4.0 / 3.0 * kPi * std::pow(l * r, 3) / 64e-9;
        EXPECT_NEAR(coupling.void_fraction()[0], eps, 1e-15);
        ASSERT_GT(eps, 0.8);  // Wen-Yu's branch of gidaspow
        const double expected = l * l * l * wen_yu_gamma(eps, 0.3, 2 * r);
        // 1e-12: the library and the formula above differ only in the order of operations.
        EXPECT_NEAR(coupling.drag_coefficient()[0] / expected, 1.0, 1e-12) << "l = " << l;
        // Not the drag of one sphere of the parcel's size (l^2 times less in Stokes flow).
        EXPECT_GT(coupling.drag_coefficient()[0], 2 * wen_yu_gamma(eps, 0.3, 2 * l * r));
    }
    CouplingSettings bad;
    bad.coarse_grain = 0.5;
    EXPECT_THROW(ParticleCoupling(g, bad), core::Error);
}

TEST(ParticleCoupling, SolidFractionOfAPlaneOnAFaceIsWholeCells) {
    const GridShape g = grid(1, 1, 4, 1e-3);
    // Solid below z = 2 mm: the two lower cells covered, the upper two free.
    const std::vector<double> alpha = cell_solid_fraction(
        g, {ImmersedWall(geometry::plane(Vec3(0, 0, 2e-3), Vec3::UnitZ()))}, 0.0);
    EXPECT_DOUBLE_EQ(alpha[0], 1.0);
    EXPECT_DOUBLE_EQ(alpha[1], 1.0);
    EXPECT_DOUBLE_EQ(alpha[2], 0.0);
    EXPECT_DOUBLE_EQ(alpha[3], 0.0);
}

TEST(ParticleCoupling, RefusesBadSettingsAndSizes) {
    const GridShape g = grid(2, 2, 2, 1e-3);
    CouplingSettings s;
    s.void_fraction_floor = 0;
    EXPECT_THROW(ParticleCoupling(g, s), core::Error);
    ParticleCoupling c(g, CouplingSettings{});
    EXPECT_THROW(c.set_solid_fraction(std::vector<double>(3, 0.0)), core::Error);
    ParticleSample p;
    p.position = Eigen::Matrix3Xd::Zero(3, 2);
    p.velocity = Eigen::Matrix3Xd::Zero(3, 1);
    p.radius = Eigen::VectorXd::Constant(2, 1e-4);
    EXPECT_THROW(c.map_particles(p, std::vector<double>(24, 0.0)), core::Error);
    EXPECT_THROW(c.particle_terms(GasSolver(g, GasSolverOptions{})), core::Error);
}

}  // namespace
}  // namespace granair::cfd
