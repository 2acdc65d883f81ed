// The speed-against-accuracy knobs of the DEM as the scene loader applies them (the
// section "Speed against accuracy: the knobs" of docs/scene.md): dem.steps_per_contact, the N of
// dem.dt: auto = t_c/N rounded down to 1, 2 or 5 x 10^k s, and dem.contact.stiffness_scale s,
// a factor on k_n and k_t of both pairings applied before the time-step rule. The references
// are independent of the loader's code: t_c in the closed form sqrt(m_eff / k) sqrt(pi^2 +
// ln^2 e) (the same quantity as eq. 4-5's pi / (omega0 sqrt(1 - zeta^2)), since 1 - zeta^2 =
// pi^2 / (pi^2 + ln^2 e)) and the rounding by a search over the decimal candidates.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include "common/config/scene_loader.hpp"
#include "common/core/check.hpp"
#include "common/core/time_step.hpp"

namespace granair::config {
namespace {

using ::testing::HasSubstr;

// Spheres of r = 0.5 mm, rho = 2500 kg/m^3; k_t given for the particle-particle pairing only.
// With these numbers the particle-wall contact is the shorter (t_pw = 8.14e-4 s against
// t_pp = 8.23e-4 s), so t_c is t_pw.
const std::string kScene = R"(scene:
  duration: 0.01
dem:
  dt: 1.0e-5
  contact:
    particle_particle: {stiffness: 10, restitution: 0.5, friction: 0.3, tangential_stiffness: 3}
    particle_wall: {stiffness: 20, restitution: 0.6, friction: 0.4}
  particles:
    count: 1000
    radius: 5.0e-4
    density: 2500
    region: {min: [0, 0, 0], max: [0.02, 0.02, 0.02]}
)";

constexpr double kRadius = 5e-4, kDensity = 2500;

double mass() {
    return 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius * kDensity;
}

// The closed form of the linear spring-dashpot's contact duration (see the header comment).
double closed_form_duration(double k, double m_eff, double e) {
    const double ln_e = std::log(e);
    return std::sqrt(m_eff / k) * std::sqrt(std::numbers::pi * std::numbers::pi + ln_e * ln_e);
}

// t_c of the scene above with both stiffnesses times `scale`: the shorter of the two pairings.
double scene_contact_duration(double scale) {
    return std::min(closed_form_duration(10 * scale, mass() / 2, 0.5),
                    closed_form_duration(20 * scale, mass(), 0.6));
}

// The 1, 2 and 5 x 10^k from 1e-15 to 500, each the double of its decimal text.
std::vector<double> candidates() {
    std::vector<double> out;
    for (int k = -15; k <= 2; ++k)
        for (int d : {1, 2, 5}) {
            const std::string text = std::to_string(d) + "e" + std::to_string(k);
            out.push_back(std::strtod(text.c_str(), nullptr));
        }
    return out;
}

// The largest candidate at most x, by search.
double largest_125_at_most(double x) {
    double best = 0;
    for (double c : candidates())
        if (c <= x) best = std::max(best, c);
    return best;
}

// Whether x lies within a relative 1e-6 of a candidate: there the loader's rounding (which
// allows 1e-12 of slack for log10 and pow) and the search above could part ways by rounding
// alone, so the test's numbers are chosen to stay clear of that.
bool near_a_candidate(double x) {
    for (double c : candidates())
        if (std::abs(c - x) <= 1e-6 * x) return true;
    return false;
}

std::string error_of(const std::vector<std::string>& overrides) {
    try {
        load_scene_text(kScene, "scene.yaml", overrides);
    } catch (const core::InputError& e) {
        return e.what();
    }
    ADD_FAILURE() << "the scene loaded, but an InputError was expected";
    return "";
}

TEST(StepsPerContact, AutoIsTcOverNRoundedDown) {
    const double t_c = scene_contact_duration(1);
    // 20: the limit itself; 50: the default; 137: no round number, so no divisor is special.
    for (int n : {20, 37, 50, 100, 137, 1000}) {
        SCOPED_TRACE("N = " + std::to_string(n));
        ASSERT_FALSE(near_a_candidate(t_c / n));
        const Scene scene = load_scene_text(
            kScene, "scene.yaml", {"dem.dt=auto", "dem.steps_per_contact=" + std::to_string(n)});
        EXPECT_TRUE(scene.dem.dt_auto);
        EXPECT_EQ(scene.dem.steps_per_contact, n);
        // Exact: both sides are the double of the same decimal text ("1e-5").
        EXPECT_EQ(scene.dem.dt, largest_125_at_most(t_c / n));
        // Rounded down, so never above the refusal limit t_c/20 (which the loader does not
        // check on an auto step).
        EXPECT_LE(scene.dem.dt, t_c / 20);
    }
}

TEST(StepsPerContact, TheDefaultIsFiftyAndAutoUnchanged) {
    const Scene plain = load_scene_text(kScene, "scene.yaml", {"dem.dt=auto"});
    const Scene fifty =
        load_scene_text(kScene, "scene.yaml", {"dem.dt=auto", "dem.steps_per_contact=50"});
    EXPECT_EQ(plain.dem.steps_per_contact, 50);
    EXPECT_EQ(plain.dem.dt, fifty.dem.dt);
    // The rule before the key, core::auto_time_step(t_c) with its one argument, gives the
    // same double: t_c/50 = 1.63e-5 s -> 1e-5 s.
    EXPECT_EQ(plain.dem.dt, core::auto_time_step(scene_contact_duration(1)));
    EXPECT_EQ(plain.dem.dt, 1e-5);
}

TEST(StepsPerContact, BelowTheLimitOrWithANumberIsRefusedNamingTheKey) {
    const std::string few = error_of({"dem.dt=auto", "dem.steps_per_contact=19"});
    EXPECT_THAT(few, HasSubstr("dem.steps_per_contact"));
    EXPECT_THAT(few, HasSubstr("[20, "));  // the range names the limit
    EXPECT_THAT(error_of({"dem.dt=auto", "dem.steps_per_contact=50.5"}),
                HasSubstr("dem.steps_per_contact"));
    // With a number for dem.dt the key would do nothing: refused rather than ignored.
    const std::string fixed = error_of({"dem.steps_per_contact=100"});
    EXPECT_THAT(fixed, HasSubstr("dem.steps_per_contact"));
    EXPECT_THAT(fixed, HasSubstr("only with dem.dt: auto"));
}

TEST(StepsPerContact, AutoMessagesNameN) {
    // 0.0101 s is not a whole number of 5e-6 s (t_c/100 = 8.1e-6 -> 5e-6): the schedule's
    // message says which rule chose the step.
    const std::string text =
        error_of({"dem.dt=auto", "dem.steps_per_contact=100", "scene.duration=0.01000001"});
    EXPECT_THAT(text, HasSubstr("auto: t_c/100 rounded down"));
}

TEST(StiffnessScale, ScalesBothStiffnessesOfBothPairings) {
    // 0.25 is a power of two: the products are exact. 0.3 is not: one rounding, within 4 ulps
    // (EXPECT_DOUBLE_EQ).
    for (double s : {0.25, 0.3, 1.0}) {
        SCOPED_TRACE("s = " + std::to_string(s));
        const Scene scene = load_scene_text(kScene, "scene.yaml",
                                            {"dem.contact.stiffness_scale=" + std::to_string(s)});
        const ContactScene& c = scene.dem.contact;
        EXPECT_EQ(c.stiffness_scale, s);
        EXPECT_DOUBLE_EQ(c.particle_particle.stiffness, 10 * s);
        EXPECT_DOUBLE_EQ(c.particle_particle.tangential_stiffness, 3 * s);
        EXPECT_DOUBLE_EQ(c.particle_wall.stiffness, 20 * s);
        // 0 stays 0 (2/7 of the scaled k_n, which the DEM takes): scaled as k_n is.
        EXPECT_EQ(c.particle_wall.tangential_stiffness, 0);
        // Restitution and friction are the material's.
        EXPECT_EQ(c.particle_particle.restitution, 0.5);
        EXPECT_EQ(c.particle_wall.friction, 0.4);
    }
    // With coarse graining the factors multiply: k x s x l (docs/coarse-graining.md: k x l).
    const Scene both = load_scene_text(kScene, "scene.yaml",
                                       {"dem.contact.stiffness_scale=0.25", "dem.coarse_grain=2"});
    EXPECT_EQ(both.dem.contact.particle_particle.stiffness, 10 * 0.25 * 2);
    EXPECT_EQ(both.dem.contact.particle_wall.stiffness, 20 * 0.25 * 2);
}

TEST(StiffnessScale, TheTimeStepRuleFollowsTheSoftenedStiffness) {
    // t_c grows by s^-1/2: at s = 0.25 it is twice as long, and so is the limit t_c/20.
    EXPECT_NEAR(scene_contact_duration(0.25), 2 * scene_contact_duration(1),
                1e-12 * scene_contact_duration(1));  // sqrt(4) = 2 up to rounding
    // dem.dt: auto follows: t_c/50 at s = 0.01 is 10 x 1.63e-5 = 1.63e-4 s -> 1e-4 s.
    for (double s : {0.01, 0.25, 0.5}) {
        SCOPED_TRACE("s = " + std::to_string(s));
        const double t_c = scene_contact_duration(s);
        ASSERT_FALSE(near_a_candidate(t_c / 50));
        const Scene scene =
            load_scene_text(kScene, "scene.yaml",
                            {"dem.dt=auto", "dem.contact.stiffness_scale=" + std::to_string(s)});
        EXPECT_EQ(scene.dem.dt, largest_125_at_most(t_c / 50));
    }
    // A number: 5e-5 s is above t_c/20 = 4.07e-5 s of the stiffness as written, and below
    // the 8.14e-5 s of s = 0.25.
    EXPECT_THAT(error_of({"dem.dt=5e-5"}), HasSubstr("exceeds t_c/20"));
    EXPECT_NO_THROW(
        load_scene_text(kScene, "scene.yaml", {"dem.dt=5e-5", "dem.contact.stiffness_scale=0.25"}));
    // Above the softened limit the message says the stiffness was scaled.
    const std::string text = error_of({"dem.dt=1e-4", "dem.contact.stiffness_scale=0.25"});
    EXPECT_THAT(text, HasSubstr("exceeds t_c/20"));
    EXPECT_THAT(text, HasSubstr("dem.contact.stiffness_scale 0.25"));
}

TEST(StiffnessScale, OutsideZeroToOneIsRefusedNamingTheKey) {
    for (const char* bad : {"0", "-0.5", "1.5", "abc"}) {
        SCOPED_TRACE(bad);
        const std::string text = error_of({std::string("dem.contact.stiffness_scale=") + bad});
        EXPECT_THAT(text, HasSubstr("dem.contact.stiffness_scale"));
    }
    EXPECT_THAT(error_of({"dem.contact.stiffness_scale=1.5"}), HasSubstr("(0, 1]"));
}

}  // namespace
}  // namespace granair::config
