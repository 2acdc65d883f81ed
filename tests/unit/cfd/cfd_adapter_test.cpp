// The CFD node's reading of CfdScene.pressure_tolerance (since protocol 1.9, scene key
// gas.pressure_tolerance): the value reaches the gas solver's options as sent; 0 (a coordinator
// before 1.9 sends none) keeps the solver's default 1e-10, GasSolverOptions' own; a value
// outside (0, 1) is an InputError naming the field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cfd-node/cfd_adapter.hpp"
#include "common/core/check.hpp"

namespace granair::cfd {
namespace {

// The smallest CfdScene the node sets up: a closed 4^3 box of air, the model options named (a
// node refuses them unspecified).
v1::Setup small_setup() {
    v1::Setup setup;
    setup.mutable_schedule()->set_dem_dt_s(1e-5);
    v1::CfdScene* c = setup.mutable_cfd();
    c->set_density(1.2);
    c->set_viscosity(1.8e-5);
    c->mutable_gravity()->set_z(-9.81);
    v1::GridSpec* g = c->mutable_grid();
    for (int a = 0; a < 3; ++a)
        g->add_cells(4);
    g->mutable_spacing()->set_x(1e-3);
    g->mutable_spacing()->set_y(1e-3);
    g->mutable_spacing()->set_z(1e-3);
    c->set_max_dt_s(1e-5);
    c->set_drag_law(v1::GIDASPOW);
    c->set_void_fraction_model(v1::KERNEL);
    c->set_immersed_forcing(v1::SHARP);
    c->set_continuity(v1::VOID_FRACTION_RATE);
    return setup;
}

double tolerance_after_setup(const v1::Setup& setup) {
    CfdSolver node;
    node::Progress progress;
    node.setup(setup, progress);
    return node.gas()->options().pressure_tolerance;
}

TEST(CfdAdapter, ThePressureToleranceReachesTheGasSolver) {
    v1::Setup setup = small_setup();
    EXPECT_EQ(tolerance_after_setup(setup), GasSolverOptions{}.pressure_tolerance);  // unset
    EXPECT_EQ(GasSolverOptions{}.pressure_tolerance, 1e-10);
    setup.mutable_cfd()->set_pressure_tolerance(1e-6);
    EXPECT_EQ(tolerance_after_setup(setup), 1e-6);
}

TEST(CfdAdapter, APressureToleranceOutsideZeroToOneIsRefused) {
    for (double bad : {-1e-6, 1.0, 2.0, std::numeric_limits<double>::quiet_NaN()}) {
        v1::Setup setup = small_setup();
        setup.mutable_cfd()->set_pressure_tolerance(bad);
        try {
            tolerance_after_setup(setup);
            ADD_FAILURE() << "pressure_tolerance " << bad << " was taken";
        } catch (const core::InputError& e) {
            EXPECT_THAT(e.what(), ::testing::HasSubstr("pressure_tolerance"));
        }
    }
}

}  // namespace
}  // namespace granair::cfd
