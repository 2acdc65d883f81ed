// GasSolver::save_state / restore_state: a solver restored into a fresh one built from the same
// grid and options runs on bit for bit as the one that saved it (the reference: the solver that
// never stopped), with particles coupled as the cfd-node couples them (void fraction moving
// over each interval, exchange fields) and an immersed wall moving through the gas; a state of
// another grid or a damaged one is refused.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "cfd-node/physics/gas_solver.hpp"
#include "cfd-node/physics/particle_coupling.hpp"
#include "common/core/check.hpp"
#include "common/geometry/primitives.hpp"

namespace granair::cfd {
namespace {

using core::Vec3;

GridShape grid(std::int64_t nz) {
    GridShape g;
    g.cells[0] = 6;
    g.cells[1] = 5;
    g.cells[2] = nz;
    g.spacing = Vec3::Constant(1e-3);
    return g;
}

GasSolverOptions options() {
    GasSolverOptions o;
    o.boundaries[4] = BoundaryCondition::inlet(0.05);  // up through the bed
    o.boundaries[5] = BoundaryCondition::outlet(0.0);
    return o;
}

struct Bed {
    GasSolver gas{grid(8), options()};
    ParticleCoupling coupling{grid(8), CouplingSettings{}};
    ParticleSample p;
    Bed() {
        gas.set_immersed_walls(
            {ImmersedWall(geometry::sphere(Vec3(3e-3, 2.5e-3, 6e-3), 1e-3), Vec3(0, 0, -0.02))});
        std::mt19937_64 rng(11);
        std::uniform_real_distribution<double> unit(0, 1);
        const int n = 60;
        p.position.resize(3, n);
        p.velocity.resize(3, n);
        p.radius.resize(n);
        for (int q = 0; q < n; ++q) {
            p.position.col(q) = Vec3(6e-3 * unit(rng), 5e-3 * unit(rng), 3e-3 * unit(rng));
            p.velocity.col(q) = Vec3(0, 0, 0.01 * (unit(rng) - 0.5));
            p.radius[q] = 0.2e-3 + 0.1e-3 * unit(rng);
        }
    }
    // One coupling interval of 2 gas steps, as cfd_adapter.cpp runs it.
    void interval() {
        const double dt = 1e-4;
        p.position += dt * p.velocity;
        coupling.map_particles(p, gas.velocity());
        gas.set_exchange(coupling.exchange_beta(), coupling.exchange_velocity());
        const std::vector<double> eps0 = gas.void_fraction();
        const std::vector<double>& eps1 = coupling.void_fraction();
        std::vector<double> eps(eps0.size());
        for (int s = 1; s <= 2; ++s) {
            for (std::size_t c = 0; c < eps.size(); ++c)
                eps[c] = eps0[c] + 0.5 * s * (eps1[c] - eps0[c]);
            gas.set_void_fraction(eps);
            gas.advance(0.5 * dt);
        }
    }
};

TEST(GasState, RestoredSolverRunsOnBitForBit) {
    Bed reference;
    for (int k = 0; k < 5; ++k)
        reference.interval();
    const std::string state = reference.gas.save_state();
    const ParticleSample at_save = reference.p;
    for (int k = 0; k < 5; ++k)
        reference.interval();

    Bed restored;
    restored.gas.restore_state(state);
    restored.p = at_save;  // the particles the cfd-node holds are its own part of the state
    for (int k = 0; k < 5; ++k)
        restored.interval();
    // Exact equality, as bit for bit is the claim.
    EXPECT_EQ(restored.gas.time(), reference.gas.time());
    EXPECT_EQ(restored.gas.pressure(), reference.gas.pressure());
    EXPECT_EQ(restored.gas.void_fraction(), reference.gas.void_fraction());
    for (int a = 0; a < 3; ++a)
        EXPECT_EQ(restored.gas.face_velocity(a), reference.gas.face_velocity(a)) << "axis " << a;
    // Not trivially so: the gas moved after the save.
    Bed fresh;
    EXPECT_NE(fresh.gas.pressure(), reference.gas.pressure());
}

TEST(GasState, AStateOfAnotherGridOrADamagedOneIsRefused) {
    Bed bed;
    bed.interval();
    const std::string state = bed.gas.save_state();
    GasSolver other(grid(9), options());
    try {
        other.restore_state(state);
        ADD_FAILURE() << "restored 6 x 5 x 8 cells into 6 x 5 x 9";
    } catch (const core::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("6 x 5 x 8 cells, this setup's grid 6 x 5 x 9"),
                  std::string::npos)
            << e.what();
    }
    GasSolver same(grid(8), options());
    EXPECT_THROW(same.restore_state(state.substr(0, state.size() - 9)), core::InputError);
}

}  // namespace
}  // namespace granair::cfd
