// The gas step at its CFL limit, through the gas solver
// (cfd-node/physics/gas_solver.hpp): the sphere in a duct of the validation suite
// (cfd_validation_test.cpp, GasSolverImmersedWalls.SphereInADuctIsStableAndConservative), but
// every step exactly at the solver's limit, advance(max_dt()): |u| dt / h at cfl = 0.5 together
// with the viscous limit, X dt + Y dt = 1 (the header's "Time step"), for 300 steps (the gas
// crosses the 12 mm duct 2.7 times). A coupled scene's gas.dt above that limit is cut into such
// substeps by the solver itself (the coupled cases, coupled_stability_test.cpp, run with gas.dt
// equal to the coupling interval).
// Pass: one substep per advance (the step is the limit, not below it), finite, |u| below 3 U (the
// blockage is ~20 % of the section: the local speed-up is well under that, the validation
// case's bound), the continuity residual within the pressure solve's bound at every step, and
// the flow settled: the kinetic energy of the last 100 steps within 1 % of its mean (an
// instability at the limit would grow without bound, a factor each step).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

#include "cfd-node/physics/gas_solver.hpp"
#include "common/geometry/primitives.hpp"

namespace granair::cfd {
namespace {

TEST(GasStability, SphereInADuctStaysBoundedWithEveryStepAtTheCflLimit) {
    GridShape grid;
    grid.cells[0] = 24;
    grid.cells[1] = 12;
    grid.cells[2] = 12;
    grid.spacing = Vec3::Constant(5e-4);
    GasSolverOptions o;
    o.density = 1.2;
    o.viscosity = 1.8e-5;
    o.gravity = Vec3::Zero();
    const double speed = 0.2;
    o.boundaries[0] = BoundaryCondition::inlet(speed);
    o.boundaries[1] = BoundaryCondition::outlet(0.0);
    GasSolver gas(grid, o);
    const Vec3 centre(4e-3, 3e-3, 3e-3);
    std::vector<ImmersedWall> walls;
    walls.emplace_back(geometry::sphere(centre, 1.25e-3));
    gas.set_immersed_walls(std::move(walls));
    gas.advance(1e-4);  // the inlet's flow started: max_dt() then sees a speed
    std::vector<double> energy;
    double max_u = 0, smallest_dt = 1;
    for (int s = 0; s < 300; ++s) {
        const double dt = gas.max_dt();
        smallest_dt = std::min(smallest_dt, dt);
        ASSERT_EQ(gas.advance(dt), 1) << "step " << s;
        double e = 0;
        for (double v : gas.velocity()) {
            ASSERT_TRUE(std::isfinite(v)) << "step " << s;
            max_u = std::max(max_u, std::abs(v));
            e += v * v;
        }
        ASSERT_LE(max_u, 3 * speed) << "step " << s;
        // The solve's tolerance 1e-10 of ||b||; 2x and 1e-12 s^-1 for the round-off of the
        // divergence itself (the validation case's bound).
        ASSERT_LE(gas.continuity_residual(), 2 * 1e-10 * gas.last_solve().rhs_norm + 1e-12)
            << "step " << s;
        energy.push_back(e);
    }
    double mean = 0;
    for (std::size_t k = 200; k < 300; ++k)
        mean += energy[k] / 100;
    for (std::size_t k = 200; k < 300; ++k)
        EXPECT_NEAR(energy[k] / mean, 1, 0.01) << "step " << k;
    std::cout << "[ cfl ] 300 steps at max_dt (" << smallest_dt << " s at least, " << gas.time()
              << " s in all): max |u| " << max_u / speed << " U\n";
}

}  // namespace
}  // namespace granair::cfd
