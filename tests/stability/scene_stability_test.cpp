// The scene loader at the extremes: what the method cannot handle is refused
// before the run, with a message that names the key, says why and what to change; the values
// just inside the limits load. The loader is the real one (config::load_scene_text), on a
// vacuum scene written here.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "common/config/scene_loader.hpp"
#include "common/core/check.hpp"

namespace granair::config {
namespace {

// 100 particles of r = 1 mm, 2500 kg/m^3 (m = 1.0472e-5 kg), k = 100 N/m both pairings:
// particle-particle (m_eff = m/2) is the shorter contact. t_c = sqrt(pi^2 + ln^2 e) sqrt(m/2 / k)
// (the damped oscillator of eq. 4-5, written out below).
struct Values {
    std::string duration = "0.01", dt = "1.0e-5", e_pp = "0.5", e_pw = "0.5", mu_pp = "0.5",
                count = "100", width = "0.01", cg = "1";
};

std::string scene(const Values& v) {
    std::ostringstream s;
    s << "scene:\n  duration: " << v.duration << "\ndem:\n  dt: " << v.dt << "\n  contact:\n"
      << "    particle_particle: {stiffness: 100, restitution: " << v.e_pp
      << ", friction: " << v.mu_pp << "}\n"
      << "    particle_wall: {stiffness: 100, restitution: " << v.e_pw << ", friction: 0.5}\n"
      << "  particles:\n    count: " << v.count << "\n    radius: 1.0e-3\n    density: 2500\n"
      << "    region:\n      min: [0, 0, 0]\n      max: [0.01, 0.01, " << v.width << "]\n"
      << "  coarse_grain: " << v.cg << "\n";
    return s.str();
}

std::string load_error(const Values& v) {
    try {
        load_scene_text(scene(v), "stability.yaml");
    } catch (const core::InputError& e) {
        return e.what();
    }
    ADD_FAILURE() << "the scene loaded, but an InputError was expected";
    return {};
}

bool has(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

double t_c(double e) {
    const double m = 4.0 / 3.0 * std::numbers::pi * 1e-9 * 2500;
    const double ln_e = std::log(e);
    return std::sqrt(std::numbers::pi * std::numbers::pi + ln_e * ln_e) * std::sqrt(m / 2 / 100);
}

TEST(SceneStability, RestitutionFromOneHundredthToOneLoadsAndZeroIsRefusedSayingWhy) {
    for (const char* e : {"0.01", "1.0e-3", "1"}) {
        Values v;
        v.e_pp = e;
        v.e_pw = e;
        // t_c grows as e -> 0 (ln e grows): at e = 1e-3 it is 2.4 t_c(1); dt = 1e-5 s is far
        // below t_c/20 >= 3.2e-5 s (e = 1) at any e.
        EXPECT_NO_THROW(load_scene_text(scene(v), "stability.yaml")) << "e = " << e;
    }
    for (const bool pairs : {true, false}) {
        Values v;
        std::string& e = pairs ? v.e_pp : v.e_pw;
        e = std::string(1, '0');
        const std::string what = load_error(v);
        const char* key = pairs ? "dem.contact.particle_particle.restitution"
                                : "dem.contact.particle_wall.restitution";
        EXPECT_TRUE(has(what, key)) << what;
        EXPECT_TRUE(has(what, "ln e")) << what;          // why
        EXPECT_TRUE(has(what, "such as 0.01")) << what;  // what to write
    }
}

TEST(SceneStability, FrictionZeroAndAboveOneLoadNegativeIsRefused) {
    for (const char* mu : {"0", "1", "2.5", "100"}) {
        Values v;
        v.mu_pp = mu;
        EXPECT_NO_THROW(load_scene_text(scene(v), "stability.yaml")) << "mu = " << mu;
    }
    Values v;
    v.mu_pp = "-0.1";
    const std::string what = load_error(v);
    EXPECT_TRUE(has(what, "dem.contact.particle_particle.friction")) << what;
    EXPECT_TRUE(has(what, "out of range [0")) << what;
}

TEST(SceneStability, StepJustUnderTheLimitLoadsJustOverIsRefusedWithTheLimit) {
    // The limit t_c/20 (common/core/time_step.hpp, docs/scene.md) at e = 0.5: 3.68079e-5 s.
    // 3.6e-5 s (0.978 of it) loads; 3.72e-5 s (1.011 of it) is refused. Each scene lasts 100
    // steps (scene.duration is a whole number of them).
    const double limit = t_c(0.5) / 20;
    ASSERT_LT(3.6e-5, limit);
    ASSERT_GT(3.72e-5, limit);
    Values under;
    under.dt = "3.6e-5";
    under.duration = "3.6e-3";
    EXPECT_EQ(load_scene_text(scene(under), "stability.yaml").dem.dt, 3.6e-5);
    Values over;
    over.dt = "3.72e-5";
    over.duration = "3.72e-3";
    const std::string what = load_error(over);
    EXPECT_TRUE(has(what, "dem.dt")) << what;
    EXPECT_TRUE(has(what, "exceeds t_c/20")) << what;                   // why
    EXPECT_TRUE(has(what, "use at most 3.68e-5 s or 'auto'")) << what;  // what to write
    EXPECT_TRUE(has(what, "particle_particle")) << what;                // the pairing that sets it
}

TEST(SceneStability, CoarseGrainUpToTheParcelThatFitsTheRegionLoadsBeyondIsRefused) {
    // r = 1 mm; a region 10 mm deep along z holds a parcel of l r up to l = 5 (10 mm across).
    // 100 particles at l = 4.5 make one parcel (100 / 91.1 rounds to 1) of 4.5 mm radius; at
    // l = 5.5 (11 mm across) none fits: refused before the run, naming dem.coarse_grain, the
    // region and the largest l that fits.
    Values fits;
    fits.cg = "4.5";
    fits.dt = "auto";
    const Scene loaded = load_scene_text(scene(fits), "stability.yaml");
    EXPECT_EQ(loaded.dem.particles.count, 1);
    EXPECT_DOUBLE_EQ(loaded.dem.particles.radius, 4.5e-3);
    Values wide = fits;
    wide.cg = "5.5";
    const std::string what = load_error(wide);
    EXPECT_TRUE(has(what, "dem.coarse_grain")) << what;
    EXPECT_TRUE(has(what, "dem.particles.region")) << what;  // why: the region is too narrow
    EXPECT_TRUE(has(what, "at most 5")) << what;             // what to change
    // The schema's own top, 20, is refused by its range.
    Values top = fits;
    top.cg = "21";
    EXPECT_TRUE(has(load_error(top), "dem.coarse_grain")) << load_error(top);
}

// The settling sphere's scene (tests/support/settling_case.hpp: d = 100 um glass in air) with
// dem.fluid_force: fixed and a coupling interval of `ticks` of 1e-4 s (one interval long).
std::string fixed_force_scene(int ticks) {
    std::ostringstream s;
    s << "scene: {duration: " << ticks * 1e-4 << "}\n"
      << "dem:\n  dt: 1.0e-4\n  fluid_force: fixed\n  contact:\n"
      << "    particle_particle: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}\n"
      << "    particle_wall: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}\n"
      << "  particles: {count: 1, radius: 5.0e-5, density: 2500,\n"
      << "              region: {min: [0.0145, 0.0145, 0.275], max: [0.0155, 0.0155, 0.285]}}\n"
      << "gas:\n  density: 1.2\n  viscosity: 1.8e-5\n  dt: 0.01\n"
      << "  grid: {cells: [3, 3, 30], min: [0, 0, 0], max: [0.03, 0.03, 0.3]}\n"
      << "coupling: {interval: " << ticks << "}\n";
    return s.str();
}

TEST(SceneStability, FixedFluidForceBeyondTwiceTheRelaxationTimeIsRefused) {
    // The fixed force is an explicit step of the drag over the interval T: the error grows by
    // |1 - T / tau| per interval, unstable for T > 2 tau. tau <= tau_S / 0.96 for every law
    // (Stokes' drag is the least, but for Di Felice's 0.96 of it as Re -> 0), tau_S =
    // rho_p d^2 / (18 mu) = 2500 x 1e-8 / 3.24e-4 = 77.16 ms: T > 160.8 ms is refused, naming
    // the key, why and what to write. 1600 ticks (160 ms) load, 1700 (170 ms) do not.
    // (The per_substep form, exact in every DEM step, is not bounded: the coupled case at
    // T = tau, coupled_stability_test.cpp.)
    EXPECT_NO_THROW(load_scene_text(fixed_force_scene(1600), "stability.yaml"));
    std::string what;
    try {
        load_scene_text(fixed_force_scene(1700), "stability.yaml");
        ADD_FAILURE() << "1700 ticks were taken";
    } catch (const core::InputError& e) {
        what = e.what();
    }
    EXPECT_TRUE(has(what, "coupling.interval")) << what;
    EXPECT_TRUE(has(what, "dem.fluid_force: fixed")) << what;
    EXPECT_TRUE(has(what, "explicit step")) << what;       // why
    EXPECT_TRUE(has(what, "per_substep")) << what;         // what to write
    EXPECT_TRUE(has(what, "at most 1607 ticks")) << what;  // or this
    EXPECT_TRUE(has(what, "0.161 s")) << what;             // the bound
}

}  // namespace
}  // namespace granair::config
