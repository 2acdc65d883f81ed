// The walls' knot velocity as liggghts-node hands it to fix move/mesh (deck.hpp,
// velocity_expression), evaluated by LIGGGHTS' own variable parser, against granair's Motion
// (common/geometry/motion.hpp) at the middle of each step: over a step within one linear piece
// that is the step's mean velocity, so the mesh moves by the exact integral.
#include <gtest/gtest.h>
#include <liggghts/library.h>

#include <cstdlib>
#include <initializer_list>
#include <string>

#include "common/geometry/motion.hpp"
#include "liggghts-node/deck.hpp"

namespace granair::lig {
namespace {

// Concatenation by append (GCC 12 warns, falsely, on literal + std::string under -O3).
std::string cat(std::initializer_list<std::string> parts) {
    std::string out;
    for (const std::string& p : parts)
        out += p;
    return out;
}

double evaluate(void* lmp, const std::string& name) {
    void* p = lammps_extract_variable(lmp, const_cast<char*>(name.c_str()), nullptr);
    EXPECT_NE(p, nullptr) << name;
    if (!p) return 0;
    const double v = *static_cast<double*>(p);
    std::free(p);
    return v;
}

TEST(LiggghtsMotion, KnotVelocityExpressionIsGranairsVelocityAtEachMidStep) {
    v1::Wall w;
    w.set_name("shoe");
    // Before the first knot, a ramp, a negative plateau, after the last knot.
    const double knots[][4] = {
        {0.002, 0.0, 0.0, 0.0}, {0.02, 0.15, -0.05, 0.0}, {0.03, -0.2, 0.0, 1e-3}};
    std::vector<geometry::VelocityKnot> gk;
    for (const auto& k : knots) {
        auto* m = w.add_motion();
        m->set_time_s(k[0]);
        m->mutable_velocity()->set_x(k[1]);
        m->mutable_velocity()->set_y(k[2]);
        m->mutable_velocity()->set_z(k[3]);
        gk.push_back({k[0], core::Vec3(k[1], k[2], k[3])});
    }
    const geometry::Motion motion = geometry::Motion::piecewise_linear(gk);
    const double dt = 1e-4;
    const std::int64_t step0 = 37;  // LIGGGHTS' step at granair's tick 0 (after a settle)

    const char* args[] = {"liggghts", "-echo", "none", "-screen", "none", "-log", "none"};
    void* lmp = nullptr;
    lammps_open_no_mpi(7, const_cast<char**>(args), &lmp);
    ASSERT_NE(lmp, nullptr);
    for (const char* c :
         {"units si", "atom_style sphere", "region box block 0 1 0 1 0 1", "create_box 1 box"})
        lammps_command(lmp, c);
    lammps_command(lmp, cat({"timestep ", num(dt)}).c_str());
    for (int c = 0; c < 3; ++c)
        lammps_command(lmp, cat({"variable v", std::to_string(c), " equal ",
                                 velocity_expression(w, c, step0, dt)})
                                .c_str());
    double worst = 0;
    for (std::int64_t tick = 1; tick <= 400; ++tick) {
        // fix move/mesh reads the velocity in the step from tick - 1 to tick, at LIGGGHTS'
        // step step0 + tick (the counter moves before initial_integrate).
        lammps_command(lmp, cat({"reset_timestep ", std::to_string(step0 + tick)}).c_str());
        const double t_mid = (static_cast<double>(tick) - 0.5) * dt;
        const core::Vec3 expected = motion.velocity(t_mid);
        for (int c = 0; c < 3; ++c)
            worst = std::max(worst,
                             std::abs(evaluate(lmp, cat({"v", std::to_string(c)})) - expected[c]));
    }
    lammps_close(lmp);
    // 1e-15 m/s: the same arithmetic up to the order of operations (velocities ~0.2 m/s).
    EXPECT_LT(worst, 1e-15);
}

}  // namespace
}  // namespace granair::lig
