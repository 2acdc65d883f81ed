// What a scene says about particles and walls, from the scene file to each
// node's Setup and the capabilities the coordinator asks of it:
//  - bodies: the shipped die-filling scenes give the shoe's walls one motion, the same Setup as
//    two walls with equal motions; overriding the body's motion moves both walls; a motion of a
//    body's wall, an unknown body, a body without walls are refused naming the keys;
//  - initial velocities, csg walls and inlet speed knots reach the Setup, need protocol 1.7 and
//    their model, and their bad forms are refused naming file, line and key;
//  - dem.periodic reaches both Setups, needs protocol 1.8 and the model periodic_particles;
//  - coupling.feedback and coupling.forces reach the Setups they concern, ask for protocol 1.9
//    and their models only when switched away from the default, change the fluid-force arrays
//    the coordinator expects, are refused without gas or with both forces off, and summary.json's
//    models list follows them.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>

#include "common/config/fidelity.hpp"
#include "common/config/scene_loader.hpp"
#include "common/config/scene_schema.hpp"
#include "common/core/check.hpp"
#include "common/messaging/names.hpp"
#include "coordinator/scene_to_setup.hpp"
#include "coordinator/summary.hpp"
#include "tests/support/test_support.hpp"

namespace granair::coordinator {
namespace {

using ::testing::HasSubstr;

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
    std::size_t at = 0;
    while ((at = text.find(from, at)) != std::string::npos) {
        text.replace(at, from.size(), to);
        at += to.size();
    }
    return text;
}

// The message of the InputError that loading `text` throws ("" when it loads).
std::string load_error(const std::string& text, const std::vector<std::string>& sets = {}) {
    try {
        config::load_scene_text(text, "scene.yaml", sets);
    } catch (const core::InputError& e) {
        return e.what();
    }
    return "";
}

bool has_model(const v1::Capabilities& c, const std::string& model) {
    return std::find(c.models().begin(), c.models().end(), model) != c.models().end();
}

const config::WallScene& wall(const config::Scene& s, const std::string& name) {
    for (const auto& w : s.dem.walls)
        if (w.name == name) return w;
    throw std::runtime_error("no wall " + name);
}

// ---- bodies --------------------------------------------------------------------------------

const std::string kShoeMotion =
    "[{time: 0, velocity: [0, 0, 0]}, {time: 0.02, velocity: [0.15, 0, 0]}]";

TEST(Bodies, TheShippedSlabShoeIsTwoWallsWithOneMotionAsBefore) {
    // The scene as it was written before bodies: each shoe wall with the motion, no bodies.
    const std::string path = testing::source("configs/die_filling_slab.yaml");
    std::string text = read_text(path);
    const std::size_t bodies = text.find("\n# The shoe moves as one");
    ASSERT_NE(bodies, std::string::npos);
    const std::size_t gas = text.find("\ngas:", bodies);
    ASSERT_NE(gas, std::string::npos);
    text.erase(bodies, gas - bodies);
    text = replaced(text, "    body: shoe\n", "    motion: " + kShoeMotion + "\n");
    ASSERT_EQ(text.find("body:"), std::string::npos);
    const config::Scene before = config::load_scene_text(text, path);
    const config::Scene now = config::load_scene(path);
    for (const v1::Role role : {v1::ROLE_DEM, v1::ROLE_CFD})
        EXPECT_EQ(setup_for(before, role).SerializeAsString(),
                  setup_for(now, role).SerializeAsString())
            << v1::Role_Name(role);
}

TEST(Bodies, OverridingTheBodysMotionMovesEveryWallOfIt) {
    for (const char* scene :
         {"configs/die_filling.yaml", "configs/die_filling_vacuum.yaml",
          "configs/die_filling_slab.yaml", "configs/die_filling_split/scene.yaml"}) {
        const config::Scene s = config::load_scene(
            testing::source(scene),
            {"bodies[0].motion=[{time: 0, velocity: [0, 0, 0]}, {time: 0.01, velocity: [0.3, 0, "
             "0]}]"});
        const bool box = std::string(scene).find("slab") == std::string::npos &&
                         std::string(scene).find("split") == std::string::npos;
        std::vector<std::string> shoe = {"shoe_back", "shoe_front"};
        if (box) shoe.insert(shoe.end(), {"shoe_near", "shoe_far"});  // the 3-D shoe's sides
        for (const std::string& name : shoe) {
            const auto& m = wall(s, name).motion;
            ASSERT_EQ(m.size(), 2u) << scene << " " << name;
            EXPECT_EQ(m[1].time, 0.01) << scene << " " << name;
            EXPECT_EQ(m[1].velocity, core::Vec3(0.3, 0, 0)) << scene << " " << name;
        }
        // The other walls stay static.
        EXPECT_TRUE(wall(s, "die_floor").motion.empty()) << scene;
    }
}

TEST(Bodies, AMotionOfABodysWallIsRefusedNamingBothKeys) {
    const std::string error = [&] {
        try {
            config::load_scene(testing::source("configs/die_filling.yaml"),
                               {"walls[6].motion=" + kShoeMotion});
        } catch (const core::InputError& e) {
            return std::string(e.what());
        }
        return std::string();
    }();
    EXPECT_THAT(error, HasSubstr("walls[6].motion"));
    EXPECT_THAT(error, HasSubstr("body 'shoe' (walls[6].body)"));
    EXPECT_THAT(error, HasSubstr("bodies[0].motion"));
}

const std::string kBase = R"(scene: {name: t, duration: 0.001}
dem:
  dt: 1.0e-4
  contact:
    particle_particle: {stiffness: 10, restitution: 0.5, friction: 0.3}
    particle_wall: {stiffness: 10, restitution: 0.5, friction: 0.3}
  particles:
    count: 2
    radius: 1.0e-3
    density: 2500
    region: {min: [0, 0, 0], max: [0.01, 0.01, 0.01]}
)";

TEST(Bodies, AnUnknownBodyAndABodyWithoutWallsAreRefused) {
    EXPECT_THAT(load_error(kBase + "walls:\n  - {name: a, shape: sphere, centre: [0, 0, 0], "
                                   "radius: 1, body: lid}\n"
                                   "bodies:\n  - {name: shoe}\n"),
                HasSubstr("scene.yaml:13: walls[0].body: 'lid' is not a body of bodies (they are "
                          "'shoe')"));
    EXPECT_THAT(load_error(kBase + "walls:\n  - {name: a, shape: sphere, centre: [0, 0, 0], "
                                   "radius: 1}\n"
                                   "bodies:\n  - {name: shoe}\n"),
                HasSubstr("bodies[0].name: body 'shoe' has no walls"));
}

// ---- initial velocities --------------------------------------------------------------------

TEST(InitialVelocity, ReachesTheSetupAndAsksForTheModelAndProtocolOnePointSeven) {
    const config::Scene still = config::load_scene_text(kBase, "scene.yaml");
    EXPECT_FALSE(
        has_model(required_capabilities(still, v1::ROLE_DEM), messaging::models::initial_velocity));
    const config::Scene moving =
        config::load_scene_text(kBase, "scene.yaml", {"dem.particles.velocity=[1, 2, 3]"});
    const v1::Setup s = setup_for(moving, v1::ROLE_DEM);
    EXPECT_EQ(s.dem().particles().velocity().x(), 1);
    EXPECT_EQ(s.dem().particles().velocity().z(), 3);
    EXPECT_TRUE(has_model(required_capabilities(moving, v1::ROLE_DEM),
                          messaging::models::initial_velocity));
    bool seven = false;
    for (const auto& r : minor_requirements(moving, v1::ROLE_DEM))
        seven = seven || r.minor == 7;
    EXPECT_TRUE(seven);
}

TEST(InitialVelocity, ThePositionsFilesColumnsAndTheKeyTogetherAreRefused) {
    testing::TempDir dir;
    testing::write_file(dir / "p.csv",
                        "x,y,z,vx,vy,vz\n0.002,0.002,0.002,1,0,0\n0.006,0.006,0.006,0,0,1\n");
    const std::string scene =
        testing::write_scene(dir, kBase + "    positions_file: p.csv\n    velocity: [1, 0, 0]\n");
    try {
        config::load_scene(scene);
        FAIL() << "loaded";
    } catch (const core::InputError& e) {
        EXPECT_THAT(e.what(), HasSubstr("dem.particles.velocity: the positions file 'p.csv' gives "
                                        "each particle its velocity"));
    }
    const std::string ok = testing::write_scene(dir, kBase + "    positions_file: p.csv\n");
    const config::Scene s = config::load_scene(ok);
    ASSERT_EQ(s.dem.particles.velocities.size(), 2u);
    EXPECT_EQ(s.dem.particles.velocities[1], core::Vec3(0, 0, 1));
    EXPECT_EQ(setup_for(s, v1::ROLE_DEM).dem().particles().velocities_size(), 6);
}

// ---- csg walls -----------------------------------------------------------------------------

const std::string kOrifice = R"(walls:
  - name: orifice
    shape: csg
    op: difference
    parts:
      - {shape: box, centre: [0, 0, 0], half_extents: [1, 1, 0.1]}
      - {shape: cylinder, centre: [0, 0, 0], axis: [0, 0, 1], radius: 0.2, half_length: 1}
)";

TEST(CsgWalls, ReachTheSetupWithTheirPartsAndAskForTheModel) {
    const config::Scene s = config::load_scene_text(kBase + kOrifice, "scene.yaml");
    const v1::Wall w = setup_for(s, v1::ROLE_DEM).dem().walls(0);
    EXPECT_EQ(w.shape(), v1::Wall::CSG);
    EXPECT_EQ(w.csg_op(), v1::Wall::DIFFERENCE);
    ASSERT_EQ(w.parts_size(), 2);
    EXPECT_EQ(w.parts(0).shape(), v1::Wall::BOX);
    EXPECT_EQ(w.parts(1).shape(), v1::Wall::CYLINDER);
    EXPECT_EQ(w.parts(1).radius(), 0.2);
    EXPECT_TRUE(has_model(required_capabilities(s, v1::ROLE_DEM), messaging::models::csg_walls));
    EXPECT_FALSE(
        has_model(required_capabilities(config::load_scene_text(kBase, "scene.yaml"), v1::ROLE_DEM),
                  messaging::models::csg_walls));
}

TEST(CsgWalls, BadFormsAreRefusedNamingTheKey) {
    // A difference of one part; parts on a box; a csg part; a part's key its shape lacks.
    EXPECT_THAT(load_error(kBase + replaced(kOrifice,
                                            "      - {shape: cylinder, centre: [0, 0, 0], "
                                            "axis: [0, 0, 1], radius: 0.2, "
                                            "half_length: 1}\n",
                                            "")),
                HasSubstr("walls[0].parts: a csg wall of op difference needs at least 2 parts, "
                          "got 1"));
    EXPECT_THAT(load_error(kBase + "walls:\n  - {name: b, shape: box, centre: [0, 0, 0], "
                                   "half_extents: [1, 1, 1], parts: [{shape: sphere, centre: [0, "
                                   "0, 0], radius: 1}]}\n"),
                HasSubstr("walls[0].parts: only a csg wall has parts; this wall is a box"));
    EXPECT_THAT(load_error(kBase + replaced(kOrifice, "shape: box", "shape: csg")),
                HasSubstr("walls[0].parts[0].shape"));
    EXPECT_THAT(load_error(kBase + replaced(kOrifice, "half_extents: [1, 1, 0.1]",
                                            "half_extents: [1, 1, 0.1], radius: 1")),
                HasSubstr("walls[0].parts[0].radius"));
    EXPECT_THAT(load_error(kBase + replaced(kOrifice, "    op: difference\n", "")),
                HasSubstr("walls[0].op"));
}

// ---- inlet speed knots ---------------------------------------------------------------------

const std::string kGas = R"(gas:
  dt: 1.0e-4
  grid: {cells: [2, 2, 2], min: [0, 0, 0], max: [0.01, 0.01, 0.01]}
  boundaries:
    z_max: {type: outlet}
    z_min:
      type: inlet
      speed_knots: [{time: 0, speed: 0.1}, {time: 0.5, speed: 0.3}]
)";

TEST(InletRamp, KnotsReachTheSetupAndAskForTheModel) {
    const config::Scene s = config::load_scene_text(kBase + kGas, "scene.yaml");
    const v1::GasBoundary b = setup_for(s, v1::ROLE_CFD).cfd().boundaries(4);
    ASSERT_EQ(b.speed_knots_size(), 2);
    EXPECT_EQ(b.speed_knots(1).time_s(), 0.5);
    EXPECT_EQ(b.speed_knots(1).speed(), 0.3);
    EXPECT_EQ(b.speed(), 0.1);  // the first knot's, for a reader of speed alone
    EXPECT_TRUE(has_model(required_capabilities(s, v1::ROLE_CFD), messaging::models::inlet_ramp));
}

TEST(InletRamp, BadFormsAreRefusedNamingTheKey) {
    EXPECT_THAT(load_error(kBase + replaced(kGas, "      type: inlet\n",
                                            "      type: inlet\n      speed: 0.2\n")),
                HasSubstr("gas.boundaries.z_min.speed: give the inlet's speed either as speed or "
                          "as gas.boundaries.z_min.speed_knots, not both"));
    EXPECT_THAT(load_error(kBase + replaced(kGas, "type: inlet", "type: wall")),
                HasSubstr("gas.boundaries.z_min.speed_knots: applies only to an inlet; this face "
                          "is wall"));
    EXPECT_THAT(load_error(kBase + replaced(kGas, "time: 0.5", "time: 0")),
                HasSubstr("gas.boundaries.z_min.speed_knots[1].time: 0 s is not after"));
}

// ---- periodic particle boundaries ---------------------------------------------------------

// dem.periodic reaches both Setups on the axes it names only (the others unset), and asks both
// nodes for protocol 1.8 and the model periodic_particles; a scene without it asks for neither.
TEST(PeriodicScene, ReachesBothSetupsAndAsksForTheModelAndProtocol) {
    const std::string gas =
        "gas:\n  dt: 1.0e-4\n  grid: {cells: [4, 4, 4], min: [0, 0, 0], "
        "max: [0.01, 0.01, 0.01]}\n  boundaries: {x_min: {type: periodic}, "
        "x_max: {type: periodic}}\n";
    const config::Scene s =
        config::load_scene_text(kBase + "  periodic: {x: [0, 0.01]}\n" + gas, "scene.yaml");
    const v1::DemScene d = setup_for(s, v1::ROLE_DEM).dem();
    ASSERT_TRUE(d.has_periodic_x());
    EXPECT_EQ(d.periodic_x().lo(), 0);
    EXPECT_EQ(d.periodic_x().hi(), 0.01);
    EXPECT_FALSE(d.has_periodic_y());
    EXPECT_FALSE(d.has_periodic_z());
    const v1::CfdScene c = setup_for(s, v1::ROLE_CFD).cfd();
    ASSERT_TRUE(c.has_particle_periodic_x());
    EXPECT_EQ(c.particle_periodic_x().hi(), 0.01);
    EXPECT_FALSE(c.has_particle_periodic_y() || c.has_particle_periodic_z());
    for (const v1::Role role : {v1::ROLE_DEM, v1::ROLE_CFD}) {
        EXPECT_TRUE(
            has_model(required_capabilities(s, role), messaging::models::periodic_particles));
        bool needs_8 = false;
        for (const MinorRequirement& m : minor_requirements(s, role))
            needs_8 = needs_8 || (m.minor == 8 && m.why.find("dem.periodic") != std::string::npos);
        EXPECT_TRUE(needs_8);
    }
    const config::Scene plain = config::load_scene_text(kBase + gas, "scene.yaml");
    EXPECT_FALSE(setup_for(plain, v1::ROLE_DEM).dem().has_periodic_x());
    EXPECT_FALSE(setup_for(plain, v1::ROLE_CFD).cfd().has_particle_periodic_x());
    EXPECT_FALSE(has_model(required_capabilities(plain, v1::ROLE_DEM),
                           messaging::models::periodic_particles));
}

// Bad forms, at the key's line: not two numbers; a particle region past the period.
TEST(PeriodicScene, BadFormsAreRefusedNamingTheKey) {
    EXPECT_THAT(load_error(kBase + "  periodic: {z: [0, 1, 2]}\n"),
                HasSubstr("scene.yaml:12: dem.periodic.z: expected a list of 2 numbers [lo, hi]"));
    EXPECT_THAT(load_error(kBase + "  periodic: {y: [0.001, 0.009]}\n"),
                HasSubstr("dem.periodic.y: dem.particles.region's y extent [0, 0.01] must lie "
                          "inside the period [0.001, 0.009]"));
}

// ---- the models a scene leaves out (coupling.feedback, coupling.forces) --------------------

const std::string kStillGas =
    "gas:\n  dt: 1.0e-4\n  grid: {cells: [4, 4, 4], min: [0, 0, 0], max: [0.01, 0.01, 0.01]}\n";

bool needs_minor(const config::Scene& s, v1::Role role, std::uint32_t minor,
                 const std::string& key) {
    for (const MinorRequirement& m : minor_requirements(s, role))
        if (m.minor == minor && m.why.find(key) != std::string::npos) return true;
    return false;
}

std::vector<std::string> names(const std::vector<const char*>& list) {
    return {list.begin(), list.end()};
}

// Defaults: two-way with both forces; nothing new in either Setup (proto3 defaults), no 1.9, no
// new model, the three per_substep arrays.
TEST(ModelSwitches, TheDefaultsAskNothingNew) {
    const config::Scene s = config::load_scene_text(kBase + kStillGas, "scene.yaml");
    EXPECT_FALSE(setup_for(s, v1::ROLE_CFD).cfd().one_way());
    EXPECT_FALSE(setup_for(s, v1::ROLE_CFD).cfd().drag_off());
    EXPECT_FALSE(setup_for(s, v1::ROLE_DEM).dem().pressure_gradient_off());
    for (const v1::Role role : {v1::ROLE_DEM, v1::ROLE_CFD}) {
        for (const MinorRequirement& m : minor_requirements(s, role))
            EXPECT_LT(m.minor, 9u) << m.why;
        EXPECT_FALSE(
            has_model(required_capabilities(s, role), messaging::models::one_way_coupling));
        EXPECT_FALSE(
            has_model(required_capabilities(s, role), messaging::models::fluid_force_terms));
    }
    EXPECT_THAT(names(fluid_terms(s)),
                ::testing::ElementsAre("drag_coefficient", "gas_velocity", "pressure_gradient"));
}

// One-way concerns the gas node alone: its Setup, 1.9 and one_way_coupling; the DEM's Setup
// and requirements are those of two-way, and so are the arrays.
TEST(ModelSwitches, OneWayReachesTheGasNodeOnly) {
    const config::Scene s = config::load_scene_text(
        kBase + kStillGas + "coupling: {feedback: one_way}\n", "scene.yaml");
    EXPECT_TRUE(setup_for(s, v1::ROLE_CFD).cfd().one_way());
    EXPECT_TRUE(needs_minor(s, v1::ROLE_CFD, 9, "coupling.feedback: one_way"));
    EXPECT_TRUE(
        has_model(required_capabilities(s, v1::ROLE_CFD), messaging::models::one_way_coupling));
    EXPECT_FALSE(needs_minor(s, v1::ROLE_DEM, 9, "coupling"));
    EXPECT_FALSE(
        has_model(required_capabilities(s, v1::ROLE_DEM), messaging::models::one_way_coupling));
    EXPECT_EQ(fluid_terms(s).size(), 3u);
}

// A force off reaches both Setups, needs 1.9 and fluid_force_terms of both nodes, and leaves its
// arrays out of what the DEM consumes and the CFD provides; without the drag the drag law is no
// longer asked of the gas node.
TEST(ModelSwitches, AForceOffReachesBothSetupsAndDropsItsArrays) {
    const config::Scene no_drag = config::load_scene_text(
        kBase + kStillGas + "coupling: {forces: {drag: false}}\n", "scene.yaml");
    EXPECT_TRUE(setup_for(no_drag, v1::ROLE_DEM).dem().drag_off());
    EXPECT_TRUE(setup_for(no_drag, v1::ROLE_CFD).cfd().drag_off());
    EXPECT_FALSE(setup_for(no_drag, v1::ROLE_CFD).cfd().pressure_gradient_off());
    EXPECT_THAT(names(fluid_terms(no_drag)), ::testing::ElementsAre("pressure_gradient"));
    for (const v1::Role role : {v1::ROLE_DEM, v1::ROLE_CFD}) {
        EXPECT_TRUE(needs_minor(no_drag, role, 9, "coupling.forces"));
        EXPECT_TRUE(
            has_model(required_capabilities(no_drag, role), messaging::models::fluid_force_terms));
    }
    EXPECT_FALSE(has_model(required_capabilities(no_drag, v1::ROLE_CFD), "drag_gidaspow"));
    const v1::Capabilities dem = required_capabilities(no_drag, v1::ROLE_DEM);
    EXPECT_THAT(std::vector<std::string>(dem.consumes().begin(), dem.consumes().end()),
                ::testing::ElementsAre("pressure_gradient"));

    const config::Scene no_grad = config::load_scene_text(
        kBase + kStillGas + "coupling: {forces: {pressure_gradient: false}}\n", "scene.yaml");
    EXPECT_TRUE(setup_for(no_grad, v1::ROLE_DEM).dem().pressure_gradient_off());
    EXPECT_TRUE(setup_for(no_grad, v1::ROLE_CFD).cfd().pressure_gradient_off());
    EXPECT_THAT(names(fluid_terms(no_grad)),
                ::testing::ElementsAre("drag_coefficient", "gas_velocity"));
    EXPECT_TRUE(has_model(required_capabilities(no_grad, v1::ROLE_CFD), "drag_gidaspow"));
    // A fixed force is one array whatever runs (the terms are summed into it).
    const config::Scene fixed = config::load_scene_text(
        kBase + "  fluid_force: fixed\n" + kStillGas + "coupling: {forces: {drag: false}}\n",
        "scene.yaml");
    EXPECT_THAT(names(fluid_terms(fixed)), ::testing::ElementsAre("force"));
}

// Contradictions, at the key's line: both forces off; a switch without a gas section.
TEST(ModelSwitches, ContradictionsAreRefusedNamingTheKey) {
    EXPECT_THAT(load_error(kBase + kStillGas +
                           "coupling:\n  forces:\n    drag: false\n    pressure_gradient: false\n"),
                HasSubstr("scene.yaml:17: coupling.forces.drag: false with "
                          "coupling.forces.pressure_gradient also false"));
    EXPECT_THAT(
        load_error(kBase + kStillGas + "coupling: {feedback: one_way}\n",
                   {"coupling.forces.drag=false", "coupling.forces.pressure_gradient=false"}),
        HasSubstr("and, with coupling.feedback: one_way, they none on the gas"));
    EXPECT_THAT(load_error(kBase + "coupling:\n  feedback: one_way\n"),
                HasSubstr("scene.yaml:13: coupling.feedback: switches a gas-particle interaction "
                          "off, but this scene has no gas section"));
    EXPECT_THAT(
        load_error(kBase + "coupling:\n  forces: {pressure_gradient: false}\n"),
        HasSubstr("coupling.forces.pressure_gradient: switches a gas-particle interaction"));
    EXPECT_THAT(load_error(kBase + kStillGas + "coupling: {feedback: three_way}\n"),
                HasSubstr("coupling.feedback"));
    // The defaults written out are no switch: a vacuum scene may name them.
    EXPECT_EQ(load_error(kBase + "coupling: {feedback: two_way, forces: {drag: true}}\n"), "");
}

// summary.json's models: what the scene resolves to, in models_of's order.
TEST(ModelSwitches, SummaryModelsFollowTheScene) {
    using Models = std::vector<std::pair<std::string, std::string>>;
    EXPECT_EQ(
        models_of(config::load_scene_text(kBase, "scene.yaml")),
        (Models{{"contact", "contact_hooke_history"}, {"dashpot", "half_step"}, {"gas", "off"}}));
    const config::Scene s = config::load_scene_text(
        kBase + kStillGas +
            "walls:\n  - {name: floor, shape: plane, point: [0, 0, 0], normal: [0, 0, 1]}\n"
            "  - {name: mesh, shape: plane, point: [0, 0, 0.005], normal: [0, 0, 1], gas: false}\n",
        "scene.yaml",
        {"dem.contact.dashpot=implicit", "dem.fluid_force=fixed", "gas.drag=di_felice",
         "gas.void_fraction.model=centre", "coupling.forces.pressure_gradient=false"});
    EXPECT_EQ(models_of(s), (Models{{"contact", "contact_hooke_history"},
                                    {"dashpot", "implicit"},
                                    {"gas", "on"},
                                    {"feedback", "two_way"},
                                    {"drag", "di_felice"},
                                    {"pressure_gradient", "off"},
                                    {"fluid_force", "fixed"},
                                    {"void_fraction", "centre"},
                                    {"continuity", "void_fraction"},
                                    {"immersed_walls", "1"},
                                    {"immersed_forcing", "sharp"},
                                    {"particle_walls", "1"}}));
}

// summary.json's knobs: each resolved value of the scene, and dt over the contact duration
// written out from eq. (4)-(5) (t_c = pi / (omega0 sqrt(1 - zeta^2)), the particle pairing's
// m_eff = m / 2 being the shorter), to round-off (1e-12: a few operations on doubles).
TEST(Knobs, SummaryKnobsAreTheResolvedScene) {
    const nlohmann::json vacuum =
        nlohmann::json::parse(knobs_of(config::load_scene_text(kBase, "scene.yaml")));
    const double m = 4.0 / 3.0 * std::numbers::pi * 1e-9 * 2500;
    const double zeta = -std::log(0.5) / std::sqrt(std::numbers::pi * std::numbers::pi +
                                                   std::log(0.5) * std::log(0.5));
    const double t_c = std::numbers::pi / (std::sqrt(10 / (m / 2)) * std::sqrt(1 - zeta * zeta));
    EXPECT_EQ(vacuum["dem.dt"].get<double>(), 1e-4);
    EXPECT_NEAR(vacuum["dem.dt_over_contact_duration"].get<double>(), 1e-4 / t_c, 1e-12);
    EXPECT_FALSE(vacuum.contains("dem.steps_per_contact"));  // a number, not auto
    EXPECT_EQ(vacuum["dem.contact.stiffness_scale"].get<double>(), 1);
    EXPECT_EQ(vacuum["dem.threads"].get<int>(), 1);
    EXPECT_EQ(vacuum["dem.thread_team"], "adaptive");
    EXPECT_EQ(vacuum["coupling.interval"].get<int>(), 1);
    EXPECT_FALSE(vacuum.contains("gas.drag"));  // no gas: no gas knob
    const nlohmann::json gas = nlohmann::json::parse(knobs_of(config::load_scene_text(
        kBase + kStillGas, "scene.yaml",
        {"dem.dt=auto", "dem.steps_per_contact=100", "dem.threads=2", "dem.load_balance=work",
         "coupling.interval=5", "scene.duration=0.001", "gas.drag=di_felice",
         "gas.pressure_tolerance=1e-6"})));
    EXPECT_EQ(gas["dem.steps_per_contact"].get<double>(), 100);
    // auto: t_c/100 rounded down to 1, 2 or 5 x 10^k: 2e-5 s, t_c being 2.33e-3 s.
    EXPECT_EQ(gas["dem.dt"].get<double>(), 2e-5);
    EXPECT_EQ(gas["dem.thread_team"], "fixed");  // balanced by work: a fixed team
    EXPECT_EQ(gas["coupling.interval"].get<int>(), 5);
    EXPECT_EQ(gas["gas.drag"], "di_felice");
    EXPECT_EQ(gas["gas.pressure_tolerance"].get<double>(), 1e-6);
    EXPECT_EQ(gas["gas.grid.cells"], nlohmann::json({4, 4, 4}));
    // 0.01 m / 4 cells over d = 2 mm.
    EXPECT_NEAR(gas["gas.cell_over_diameter"].get<double>(), 1.25, 1e-12);
}

// ---- scene.fidelity --------------------------------------------------------------------------

// kBase with gas and dem.dt: auto (t_c = 2.33e-3 s: t_c/20, /50, /200 round down to 1e-4, 2e-5,
// 1e-5 s), 10 ticks a coupling interval (a whole number of gas steps at each).
config::Scene preset_scene(const std::vector<std::string>& sets, const std::string& extra = "") {
    std::vector<std::string> all{"dem.dt=auto", "coupling.interval=10"};
    all.insert(all.end(), sets.begin(), sets.end());
    return config::load_scene_text(kBase + kStillGas + extra, "scene.yaml", all);
}

// `design` is the schema's defaults (the independent reference: each key's default in the
// schema table), so a scene without scene.fidelity runs as before.
TEST(Fidelity, DesignIsTheSchemasDefaultsAndTheDefault) {
    for (const config::FidelityKnob& k : config::fidelity_knobs()) {
        const config::KeySpec* spec = config::scene_schema().find_key(k.key);
        ASSERT_NE(spec, nullptr) << k.key;
        ASSERT_TRUE(spec->default_yaml.has_value()) << k.key;
        EXPECT_EQ(*spec->default_yaml, k.design) << k.key;
    }
    const nlohmann::json plain = nlohmann::json::parse(knobs_of(preset_scene({})));
    const nlohmann::json design =
        nlohmann::json::parse(knobs_of(preset_scene({"scene.fidelity=design"})));
    EXPECT_EQ(plain, design);
    EXPECT_EQ(plain["scene.fidelity"], "design");
    EXPECT_EQ(plain["dem.steps_per_contact"].get<double>(), 50);
}

// Each preset sets every knob it names that the scene leaves out, as if the scene wrote it:
// the run equals the one with those keys written out.
TEST(Fidelity, APresetSetsEachKnobItNamesAsIfWritten) {
    for (const std::string word : {"quick", "reference"}) {
        std::vector<std::string> written;
        for (const config::FidelityKnob& k : config::fidelity_knobs())
            written.push_back(std::string(k.key) + "=" +
                              std::string(word == "quick" ? k.quick : k.reference));
        nlohmann::json by_preset =
            nlohmann::json::parse(knobs_of(preset_scene({"scene.fidelity=" + word})));
        nlohmann::json by_keys = nlohmann::json::parse(knobs_of(preset_scene(written)));
        EXPECT_EQ(by_preset["scene.fidelity"], word);
        by_preset.erase("scene.fidelity");
        by_keys.erase("scene.fidelity");
        EXPECT_EQ(by_preset, by_keys) << word;
    }
    const config::Scene quick = preset_scene({"scene.fidelity=quick"});
    EXPECT_EQ(quick.dem.steps_per_contact, 20);
    EXPECT_EQ(quick.dem.dt, 1e-4);  // t_c/20 = 1.17e-4 s rounded down
    EXPECT_EQ(quick.gas->pressure_tolerance, 1e-6);
    EXPECT_EQ(quick.coupling.order, config::CouplingOrder::parallel);
    const config::Scene reference = preset_scene({"scene.fidelity=reference"});
    EXPECT_EQ(reference.dem.steps_per_contact, 200);
    EXPECT_EQ(reference.dem.dt, 1e-5);  // t_c/200 = 1.17e-5 s rounded down
    EXPECT_EQ(reference.gas->pressure_tolerance, 1e-12);
    EXPECT_EQ(reference.coupling.order, config::CouplingOrder::serial);
}

// A key the scene writes, or a --set, wins over the preset; the preset keeps the others. A
// numeric dem.dt is the scene's own step: the preset's dem.steps_per_contact does not apply and
// is not refused (a written one is).
TEST(Fidelity, WrittenKeysAndSetsOverrideThePreset) {
    const config::Scene s = preset_scene({"scene.fidelity=quick", "coupling.order=serial"},
                                         "  pressure_tolerance: 1.0e-8\n");
    EXPECT_EQ(s.gas->pressure_tolerance, 1e-8);
    EXPECT_EQ(s.coupling.order, config::CouplingOrder::serial);
    EXPECT_EQ(s.dem.steps_per_contact, 20);
    const config::Scene numeric = config::load_scene_text(
        kBase + kStillGas, "scene.yaml", {"scene.fidelity=quick", "scene.duration=0.001"});
    EXPECT_EQ(numeric.dem.dt, 1e-4);
    EXPECT_EQ(numeric.gas->pressure_tolerance, 1e-6);
    EXPECT_THAT(load_error(kBase + kStillGas, {"scene.fidelity=quick", "dem.steps_per_contact=20"}),
                HasSubstr("dem.steps_per_contact"));
}

TEST(Fidelity, AnUnknownWordIsRefusedNamingTheKeyAndTheWords) {
    const std::string e = load_error(kBase, {"scene.fidelity=fast"});
    EXPECT_THAT(e, HasSubstr("scene.fidelity"));
    EXPECT_THAT(e, HasSubstr("quick"));
    EXPECT_THAT(e, HasSubstr("reference"));
}

}  // namespace
}  // namespace granair::coordinator
