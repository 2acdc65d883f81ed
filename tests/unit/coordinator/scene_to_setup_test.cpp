// The scene as the nodes get it (coordinator/scene_to_setup.hpp): every field of a scene
// written by hand with a distinct value, found again in its proto field; a wall of each shape;
// the gas model options as the protocol's enums; what each role must speak and be able to do.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "common/config/scene_loader.hpp"
#include "common/core/check.hpp"
#include "coordinator/fault.hpp"
#include "coordinator/scene_to_setup.hpp"

namespace granair::coordinator {
namespace {

using config::Vec3;

void expect_vec(const v1::Vec3& p, const Vec3& v, const std::string& what) {
    EXPECT_EQ(p.x(), v.x()) << what;
    EXPECT_EQ(p.y(), v.y()) << what;
    EXPECT_EQ(p.z(), v.z()) << what;
}

config::WallScene plane_wall() {
    config::WallScene w;
    w.name = "floor";
    w.shape = config::WallShape::plane;
    w.point = {0.1, 0.2, 0.3};
    w.normal = {0, 0.6, 0.8};
    return w;
}

// A scene with a distinct value in every field the Setups carry.
config::Scene full_scene() {
    config::Scene s;
    s.name = "every field";
    s.duration = 0.012;
    s.dem.dt = 2e-6;
    s.dem.gravity = {0.5, -1.5, -9.0};
    s.dem.threads = 3;
    s.dem.neighbor_skin = 1.25e-5;
    s.dem.fluid_force = config::FluidForce::fixed;
    s.dem.load_balance = config::LoadBalance::work;
    s.dem.contact.particle_particle = {1100, 0.7, 0.3, 400};
    s.dem.contact.particle_wall = {2200, 0.6, 0.4, 0};
    auto& p = s.dem.particles;
    p.count = 2;
    p.radius = 1e-4;
    p.radius_max = 1.5e-4;
    p.density = 2650;
    p.region = {{0.001, 0.002, 0.003}, {0.004, 0.005, 0.006}};
    p.positions = {{0.0011, 0.0021, 0.0031}, {0.0039, 0.0049, 0.0059}};
    p.seed = 77;
    p.settle_time = 0.003;
    s.dem.walls.push_back(plane_wall());
    config::WallScene dry = plane_wall();
    dry.name = "dry";
    dry.gas = false;  // the DEM's only
    s.dem.walls.push_back(dry);
    config::GasScene gas;
    gas.density = 1.1;
    gas.viscosity = 1.9e-5;
    gas.grid.cells[0] = 4;
    gas.grid.cells[1] = 2;
    gas.grid.cells[2] = 5;
    gas.grid.box = {{-1, 0, 2}, {3, 1, 7}};
    gas.dt = 5e-6;
    gas.drag_law = core::DragLaw::di_felice;
    gas.void_fraction_model = core::VoidFractionModel::centre;
    gas.void_fraction_floor = 0.15;
    gas.pressure_tolerance = 3e-7;
    gas.immersed_forcing = core::ImmersedForcing::blended;
    gas.continuity = core::ContinuityForm::solids_flux;
    gas.boundaries[0] = {
        config::GasBoundaryType::inlet, 0.25, core::InletProfile::parabolic, 0, {}};
    gas.boundaries[1] = {
        config::GasBoundaryType::outlet, 0, core::InletProfile::uniform, 101.5, {}};
    gas.boundaries[2] = {config::GasBoundaryType::periodic, 0, core::InletProfile::uniform, 0, {}};
    gas.boundaries[3] = {config::GasBoundaryType::periodic, 0, core::InletProfile::uniform, 0, {}};
    s.gas = gas;
    s.coupling.interval = 10;
    s.coupling.order = config::CouplingOrder::parallel;
    s.end_tick = 6000;
    s.cfd_steps_per_interval = 4;
    return s;
}

TEST(SceneToSetup, ScheduleCarriesTheClockAndTheOrder) {
    config::Scene s = full_scene();
    const v1::Schedule p = schedule_proto(s);
    EXPECT_EQ(p.dem_dt_s(), 2e-6);
    EXPECT_EQ(p.coupling_interval(), 10);
    EXPECT_EQ(p.cfd_steps_per_interval(), 4);
    EXPECT_EQ(p.end_tick(), 6000);
    EXPECT_EQ(p.order(), v1::PARALLEL);
    s.coupling.order = config::CouplingOrder::serial;
    EXPECT_EQ(schedule_proto(s).order(), v1::SERIAL);
}

TEST(SceneToSetup, GasGridStartsAtTheBoxMinWithCellsDividingTheBox) {
    const core::GridShape g = gas_grid(full_scene());
    EXPECT_EQ(g.cells[0], 4);
    EXPECT_EQ(g.cells[1], 2);
    EXPECT_EQ(g.cells[2], 5);
    EXPECT_EQ(g.origin, Vec3(-1, 0, 2));
    // (3 - -1) / 4, (1 - 0) / 2, (7 - 2) / 5: exact in binary.
    EXPECT_EQ(g.spacing, Vec3(1, 0.5, 1));
}

TEST(SceneToSetup, EveryDemSceneFieldLandsInItsProtoField) {
    const v1::Setup setup = setup_for(full_scene(), v1::ROLE_DEM);
    ASSERT_TRUE(setup.has_dem());
    EXPECT_TRUE(setup.gas_coupled());
    EXPECT_EQ(setup.schedule().end_tick(), 6000);
    const v1::DemScene& d = setup.dem();
    expect_vec(d.gravity(), {0.5, -1.5, -9.0}, "gravity");
    const auto& ps = d.particles();
    EXPECT_EQ(ps.count(), 2u);
    EXPECT_EQ(ps.radius(), 1e-4);
    EXPECT_EQ(ps.radius_max(), 1.5e-4);
    EXPECT_EQ(ps.density(), 2650);
    expect_vec(ps.region().min(), {0.001, 0.002, 0.003}, "region.min");
    expect_vec(ps.region().max(), {0.004, 0.005, 0.006}, "region.max");
    EXPECT_EQ(ps.seed(), 77u);
    EXPECT_EQ(ps.settle_time_s(), 0.003);
    // xyz per particle, in the scene's order.
    const std::vector<double> positions(ps.positions().begin(), ps.positions().end());
    EXPECT_EQ(positions, (std::vector<double>{0.0011, 0.0021, 0.0031, 0.0039, 0.0049, 0.0059}));
    // The coupling grid is the gas grid.
    ASSERT_EQ(d.coupling_grid().cells_size(), 3);
    EXPECT_EQ(d.coupling_grid().cells(0), 4u);
    EXPECT_EQ(d.coupling_grid().cells(1), 2u);
    EXPECT_EQ(d.coupling_grid().cells(2), 5u);
    expect_vec(d.coupling_grid().origin(), {-1, 0, 2}, "grid origin");
    expect_vec(d.coupling_grid().spacing(), {1, 0.5, 1}, "grid spacing");
    EXPECT_EQ(d.particle_particle().stiffness(), 1100);
    EXPECT_EQ(d.particle_particle().restitution(), 0.7);
    EXPECT_EQ(d.particle_particle().friction(), 0.3);
    EXPECT_EQ(d.particle_particle().tangential_stiffness(), 400);
    EXPECT_EQ(d.particle_wall().stiffness(), 2200);
    EXPECT_EQ(d.particle_wall().restitution(), 0.6);
    EXPECT_EQ(d.particle_wall().friction(), 0.4);
    EXPECT_EQ(d.particle_wall().tangential_stiffness(), 0);
    // Every wall, the gas's and the DEM's own.
    ASSERT_EQ(d.walls_size(), 2);
    EXPECT_EQ(d.walls(0).name(), "floor");
    EXPECT_EQ(d.walls(1).name(), "dry");
    EXPECT_EQ(d.threads(), 3u);
    EXPECT_EQ(d.neighbor_skin(), 1.25e-5);
    EXPECT_EQ(d.fluid_force(), v1::FIXED);
    EXPECT_EQ(d.load_balance(), v1::BY_WORK);
}

// dem.thread_team: a team that may change (adaptive, the default) unless the scene fixes it, or
// balances by work (a run reproducible bit for bit may not change its ranges by timing).
TEST(SceneToSetup, TheDemTeamIsFixedByThreadTeamFixedOrBalanceByWork) {
    config::Scene s = full_scene();
    s.dem.load_balance = config::LoadBalance::speed;
    EXPECT_FALSE(setup_for(s, v1::ROLE_DEM).dem().fixed_threads());
    s.dem.thread_team = config::ThreadTeam::fixed;
    EXPECT_TRUE(setup_for(s, v1::ROLE_DEM).dem().fixed_threads());
    s.dem.thread_team = config::ThreadTeam::adaptive;
    s.dem.load_balance = config::LoadBalance::work;
    EXPECT_TRUE(setup_for(s, v1::ROLE_DEM).dem().fixed_threads());
}

TEST(SceneToSetup, DemDefaultsAreSentAsThemselves) {
    config::Scene s = full_scene();
    s.dem.fluid_force = config::FluidForce::per_substep;
    s.dem.load_balance = config::LoadBalance::speed;
    s.dem.particles.positions.clear();
    const v1::DemScene d = setup_for(s, v1::ROLE_DEM).dem();
    EXPECT_EQ(d.fluid_force(), v1::PER_SUBSTEP);
    EXPECT_EQ(d.load_balance(), v1::BY_SPEED);
    EXPECT_EQ(d.particles().positions_size(), 0);  // the node fills its lattice
}

TEST(SceneToSetup, AVacuumDemSetupHasNoCouplingGridAndIsNotGasCoupled) {
    config::Scene s = full_scene();
    s.gas.reset();
    const v1::Setup setup = setup_for(s, v1::ROLE_DEM);
    EXPECT_FALSE(setup.gas_coupled());
    EXPECT_FALSE(setup.dem().has_coupling_grid());
    EXPECT_THROW(setup_for(s, v1::ROLE_CFD), InternalError);
    EXPECT_THROW(gas_grid(s), InternalError);
}

TEST(SceneToSetup, EveryCfdSceneFieldLandsInItsProtoField) {
    const v1::Setup setup = setup_for(full_scene(), v1::ROLE_CFD);
    ASSERT_TRUE(setup.has_cfd());
    EXPECT_TRUE(setup.gas_coupled());
    EXPECT_EQ(setup.schedule().cfd_steps_per_interval(), 4);
    const v1::CfdScene& c = setup.cfd();
    EXPECT_EQ(c.density(), 1.1);
    EXPECT_EQ(c.viscosity(), 1.9e-5);
    expect_vec(c.gravity(), {0.5, -1.5, -9.0}, "gravity (the DEM's)");
    ASSERT_EQ(c.grid().cells_size(), 3);
    EXPECT_EQ(c.grid().cells(2), 5u);
    expect_vec(c.grid().origin(), {-1, 0, 2}, "grid origin");
    EXPECT_EQ(c.max_dt_s(), 5e-6);
    EXPECT_EQ(c.void_fraction_floor(), 0.15);
    EXPECT_EQ(c.pressure_tolerance(), 3e-7);
    EXPECT_EQ(c.fluid_force(), v1::FIXED);
    ASSERT_EQ(c.boundaries_size(), 6);  // x-, x+, y-, y+, z-, z+
    EXPECT_EQ(c.boundaries(0).type(), v1::GasBoundary::INLET);
    EXPECT_EQ(c.boundaries(0).speed(), 0.25);
    EXPECT_EQ(c.boundaries(0).profile(), v1::GasBoundary::PARABOLIC);
    EXPECT_EQ(c.boundaries(1).type(), v1::GasBoundary::OUTLET);
    EXPECT_EQ(c.boundaries(1).pressure(), 101.5);
    EXPECT_EQ(c.boundaries(1).profile(), v1::GasBoundary::UNIFORM);
    EXPECT_EQ(c.boundaries(2).type(), v1::GasBoundary::PERIODIC);
    EXPECT_EQ(c.boundaries(3).type(), v1::GasBoundary::PERIODIC);
    EXPECT_EQ(c.boundaries(4).type(), v1::GasBoundary::WALL);
    EXPECT_EQ(c.boundaries(5).type(), v1::GasBoundary::WALL);
    // The walls immersed in the gas, and apart the walls only the particles see.
    ASSERT_EQ(c.walls_size(), 1);
    EXPECT_EQ(c.walls(0).name(), "floor");
    ASSERT_EQ(c.particle_walls_size(), 1);
    EXPECT_EQ(c.particle_walls(0).name(), "dry");
}

// gas.pressure_tolerance from a scene file to the CfdScene: the default is the gas solver's own
// 1e-10 (GasSolverOptions), so a scene that does not name the key runs as before it existed;
// a value written reaches the node unchanged; 0 and 1 (no solve at all) are refused, naming the
// key.
TEST(SceneToSetup, ThePressureToleranceReachesTheCfdSceneFromTheFile) {
    const std::string scene = R"(scene: {duration: 0.001}
dem:
  dt: 1.0e-5
  contact:
    particle_particle: {stiffness: 10, restitution: 0.5, friction: 0.3}
    particle_wall: {stiffness: 10, restitution: 0.5, friction: 0.3}
  particles: {count: 1, radius: 5.0e-4, density: 2500,
              region: {min: [0.004, 0.004, 0.004], max: [0.006, 0.006, 0.006]}}
gas:
  dt: 1.0e-5
  grid: {cells: [5, 5, 5], min: [0, 0, 0], max: [0.01, 0.01, 0.01]}
)";
    const auto tolerance = [&](const std::vector<std::string>& overrides) {
        return setup_for(config::load_scene_text(scene, "scene.yaml", overrides), v1::ROLE_CFD)
            .cfd()
            .pressure_tolerance();
    };
    EXPECT_EQ(tolerance({}), 1e-10);
    EXPECT_EQ(tolerance({"gas.pressure_tolerance=1e-6"}), 1e-6);
    for (const char* bad : {"0", "1", "-1e-6"}) {
        try {
            config::load_scene_text(scene, "scene.yaml",
                                    {std::string("gas.pressure_tolerance=") + bad});
            ADD_FAILURE() << "gas.pressure_tolerance " << bad << " loaded";
        } catch (const core::InputError& e) {
            EXPECT_NE(std::string(e.what()).find("gas.pressure_tolerance"), std::string::npos)
                << e.what();
        }
    }
}

TEST(SceneToSetup, GasModelOptionsTravelAsTheProtocolsEnums) {
    config::Scene s = full_scene();
    v1::CfdScene c = setup_for(s, v1::ROLE_CFD).cfd();
    EXPECT_EQ(c.drag_law(), v1::DI_FELICE);
    EXPECT_EQ(c.void_fraction_model(), v1::CENTRE);
    EXPECT_EQ(c.immersed_forcing(), v1::BLENDED);
    EXPECT_EQ(c.continuity(), v1::SOLIDS_FLUX);
    // The defaults are named too: a node refuses UNSPECIFIED.
    s.gas = config::GasScene{};
    s.gas->grid = full_scene().gas->grid;
    c = setup_for(s, v1::ROLE_CFD).cfd();
    EXPECT_EQ(c.drag_law(), v1::GIDASPOW);
    EXPECT_EQ(c.void_fraction_model(), v1::KERNEL);
    EXPECT_EQ(c.immersed_forcing(), v1::SHARP);
    EXPECT_EQ(c.continuity(), v1::VOID_FRACTION_RATE);
    for (const auto& b : c.boundaries())
        EXPECT_EQ(b.profile(), v1::GasBoundary::UNIFORM);
}

TEST(SceneToSetup, AWallOfEachShape) {
    config::WallScene plane = plane_wall();
    plane.motion = {{0, {0, 0, 0}}, {0.5, {0, 0, -0.1}}};
    const v1::Wall p = wall_proto(plane);
    EXPECT_EQ(p.name(), "floor");
    EXPECT_EQ(p.shape(), v1::Wall::PLANE);
    expect_vec(p.point(), {0.1, 0.2, 0.3}, "point");
    expect_vec(p.normal(), {0, 0.6, 0.8}, "normal");
    EXPECT_FALSE(p.inverted());
    ASSERT_EQ(p.motion_size(), 2);
    EXPECT_EQ(p.motion(0).time_s(), 0);
    EXPECT_EQ(p.motion(1).time_s(), 0.5);
    expect_vec(p.motion(1).velocity(), {0, 0, -0.1}, "knot velocity");

    config::WallScene box;
    box.name = "die";
    box.shape = config::WallShape::box;
    box.centre = {1, 2, 3};
    box.half_extents = {0.1, 0.2, 0.3};
    box.inverted = true;
    const v1::Wall b = wall_proto(box);
    EXPECT_EQ(b.shape(), v1::Wall::BOX);
    expect_vec(b.centre(), {1, 2, 3}, "centre");
    expect_vec(b.half_extents(), {0.1, 0.2, 0.3}, "half_extents");
    EXPECT_TRUE(b.inverted());
    EXPECT_EQ(b.motion_size(), 0);

    config::WallScene cyl;
    cyl.name = "drum";
    cyl.shape = config::WallShape::cylinder;
    cyl.centre = {-1, -2, -3};
    cyl.axis = {1, 0, 0};
    cyl.radius = 0.05;
    cyl.half_length = 0.2;
    const v1::Wall c = wall_proto(cyl);
    EXPECT_EQ(c.shape(), v1::Wall::CYLINDER);
    expect_vec(c.centre(), {-1, -2, -3}, "centre");
    expect_vec(c.axis(), {1, 0, 0}, "axis");
    EXPECT_EQ(c.radius(), 0.05);
    EXPECT_EQ(c.half_length(), 0.2);

    config::WallScene ball;
    ball.name = "ball";
    ball.shape = config::WallShape::sphere;
    ball.centre = {0, 0, 1};
    ball.radius = 0.25;
    const v1::Wall s = wall_proto(ball);
    EXPECT_EQ(s.shape(), v1::Wall::SPHERE);
    expect_vec(s.centre(), {0, 0, 1}, "centre");
    EXPECT_EQ(s.radius(), 0.25);
}

std::vector<std::string> list(const google::protobuf::RepeatedPtrField<std::string>& l) {
    return {l.begin(), l.end()};
}
using Names = std::vector<std::string>;

TEST(RequiredCapabilities, AVacuumDemProvidesTheParticleStateAndConsumesNothing) {
    config::Scene s = full_scene();
    s.gas.reset();
    const v1::Capabilities c = required_capabilities(s, v1::ROLE_DEM);
    EXPECT_EQ(list(c.provides()),
              (Names{"id", "position", "velocity", "angular_velocity", "radius"}));
    EXPECT_TRUE(c.consumes().empty());
    EXPECT_TRUE(c.models().empty());
}

TEST(RequiredCapabilities, ACoupledDemConsumesTheFluidTermsOfItsFluidForceMode) {
    config::Scene s = full_scene();
    s.dem.fluid_force = config::FluidForce::per_substep;
    EXPECT_EQ(list(required_capabilities(s, v1::ROLE_DEM).consumes()),
              (Names{"drag_coefficient", "gas_velocity", "pressure_gradient"}));
    s.dem.fluid_force = config::FluidForce::fixed;
    EXPECT_EQ(list(required_capabilities(s, v1::ROLE_DEM).consumes()), (Names{"force"}));
}

TEST(RequiredCapabilities, AGasNodeProvidesTheFluidTermsAndItsFieldsAndNamesItsModels) {
    config::Scene s = full_scene();
    s.dem.fluid_force = config::FluidForce::per_substep;
    v1::Capabilities c = required_capabilities(s, v1::ROLE_CFD);
    EXPECT_EQ(list(c.provides()), (Names{"drag_coefficient", "gas_velocity", "pressure_gradient",
                                         "gas_velocity", "pressure", "void_fraction"}));
    EXPECT_EQ(list(c.consumes()), (Names{"id", "position", "velocity", "radius"}));
    // full_scene's wall "dry" is the particles' only: void_fraction_walls.
    EXPECT_EQ(list(c.models()), (Names{"drag_di_felice", "void_fraction_centre",
                                       "continuity_solids_flux", "void_fraction_walls"}));
    // The default continuity form is every gas node's: not named.
    s.dem.fluid_force = config::FluidForce::fixed;
    s.gas->drag_law = core::DragLaw::gidaspow;
    s.gas->void_fraction_model = core::VoidFractionModel::kernel;
    s.gas->continuity = core::ContinuityForm::void_fraction_rate;
    c = required_capabilities(s, v1::ROLE_CFD);
    EXPECT_EQ(list(c.provides()), (Names{"force", "gas_velocity", "pressure", "void_fraction"}));
    EXPECT_EQ(list(c.models()),
              (Names{"drag_gidaspow", "void_fraction_kernel", "void_fraction_walls"}));
    // Without walls the gas cannot cross, none is needed.
    s.dem.walls.pop_back();
    EXPECT_EQ(list(required_capabilities(s, v1::ROLE_CFD).models()),
              (Names{"drag_gidaspow", "void_fraction_kernel"}));
}

TEST(MissingCapability, NamesTheFirstLackInTheOrderProvidesConsumesModels) {
    v1::Capabilities required;
    required.add_provides("id");
    required.add_provides("position");
    required.add_consumes("force");
    required.add_models("drag_gidaspow");
    v1::Capabilities offered;
    EXPECT_EQ(missing_capability(required, offered), "it does not provide 'id'");
    offered.add_provides("id");
    EXPECT_EQ(missing_capability(required, offered), "it does not provide 'position'");
    offered.add_provides("position");
    EXPECT_EQ(missing_capability(required, offered), "it does not consume 'force'");
    offered.add_consumes("force");
    EXPECT_EQ(missing_capability(required, offered),
              "it does not implement the model 'drag_gidaspow'");
    offered.add_models("drag_gidaspow");
    EXPECT_EQ(missing_capability(required, offered), "");
    // More than asked for is fine; a name in the wrong list is not.
    offered.add_provides("radius");
    EXPECT_EQ(missing_capability(required, offered), "");
    v1::Capabilities swapped;
    swapped.add_consumes("id");
    swapped.add_consumes("position");
    EXPECT_EQ(missing_capability(required, swapped), "it does not provide 'id'");
}

// dem.contact.dashpot: implicit travels as DemScene.dashpot IMPLICIT and needs the model
// dashpot_implicit, whose absence the refusal names with the key that asks for it and the one
// that runs on every DEM node; half_step (the default) needs no model.
TEST(RequiredCapabilities, AnImplicitDashpotNeedsItsModelAndTheRefusalNamesTheKey) {
    config::Scene s = full_scene();
    s.gas.reset();
    EXPECT_EQ(setup_for(s, v1::ROLE_DEM).dem().dashpot(), v1::HALF_STEP);
    EXPECT_TRUE(required_capabilities(s, v1::ROLE_DEM).models().empty());
    s.dem.contact.dashpot = config::Dashpot::implicit;
    EXPECT_EQ(setup_for(s, v1::ROLE_DEM).dem().dashpot(), v1::IMPLICIT);
    const v1::Capabilities required = required_capabilities(s, v1::ROLE_DEM);
    EXPECT_EQ(list(required.models()), (Names{"dashpot_implicit"}));
    v1::Capabilities offered = required;
    offered.clear_models();
    EXPECT_EQ(missing_capability(required, offered),
              "it does not implement the model 'dashpot_implicit' (dem.contact.dashpot: "
              "implicit; dem.contact.dashpot: half_step runs on every DEM node)");
    offered.add_models("dashpot_implicit");
    EXPECT_EQ(missing_capability(required, offered), "");
}

TEST(MinorRequirements, AGasNodeNeedsOnePointOneThenOnePointFour) {
    const auto r = minor_requirements(full_scene(), v1::ROLE_CFD);
    ASSERT_EQ(r.size(), 2u);
    EXPECT_EQ(r[0].minor, 1u);
    EXPECT_NE(r[0].why.find("ParticleFluidForces"), std::string::npos) << r[0].why;
    EXPECT_EQ(r[1].minor, 4u);
    EXPECT_NE(r[1].why.find("a gas node must speak 1.4 or later"), std::string::npos) << r[1].why;
}

TEST(MinorRequirements, ADemNodeNeedsOnlyWhatTheScenesFeaturesNeed) {
    config::Scene s = full_scene();  // a positions file and load_balance: work
    auto r = minor_requirements(s, v1::ROLE_DEM);
    ASSERT_EQ(r.size(), 2u);
    EXPECT_EQ(r[0].minor, 2u);
    EXPECT_NE(r[0].why.find("dem.particles.positions_file"), std::string::npos) << r[0].why;
    EXPECT_EQ(r[1].minor, 3u);
    EXPECT_NE(r[1].why.find("dem.load_balance: work"), std::string::npos) << r[1].why;
    s.dem.particles.positions.clear();
    s.dem.load_balance = config::LoadBalance::speed;
    EXPECT_TRUE(minor_requirements(s, v1::ROLE_DEM).empty());
}

// dem.coarse_grain (docs/coarse-graining.md): l > 1 travels to both nodes, and each role must then
// implement the model coarse_grain and speak 1.7; with l = 1 nothing is sent and neither is asked.
TEST(CoarseGrainSetup, TheRatioReachesBothNodesAndAboveOneNeedsTheModelAndOnePointSeven) {
    config::Scene s = full_scene();
    // l = 1 leaves the field unset (0: none), so the Setup is the one of a 1.6 coordinator.
    EXPECT_EQ(setup_for(s, v1::ROLE_DEM).dem().coarse_grain(), 0.0);
    EXPECT_EQ(setup_for(s, v1::ROLE_CFD).cfd().coarse_grain(), 0.0);
    const auto has_model = [&](v1::Role role) {
        const auto m = required_capabilities(s, role).models();
        return std::find(m.begin(), m.end(), std::string("coarse_grain")) != m.end();
    };
    const auto needs_seven = [&](v1::Role role) {
        for (const auto& r : minor_requirements(s, role))
            if (r.minor == 7u && r.why.find("dem.coarse_grain") != std::string::npos) return true;
        return false;
    };
    EXPECT_FALSE(has_model(v1::ROLE_DEM));
    EXPECT_FALSE(has_model(v1::ROLE_CFD));
    EXPECT_FALSE(needs_seven(v1::ROLE_DEM));
    EXPECT_FALSE(needs_seven(v1::ROLE_CFD));
    s.dem.particles.coarse_grain = 3;
    EXPECT_EQ(setup_for(s, v1::ROLE_DEM).dem().coarse_grain(), 3.0);
    EXPECT_EQ(setup_for(s, v1::ROLE_CFD).cfd().coarse_grain(), 3.0);
    EXPECT_TRUE(has_model(v1::ROLE_DEM));
    EXPECT_TRUE(has_model(v1::ROLE_CFD));
    EXPECT_TRUE(needs_seven(v1::ROLE_DEM));
    EXPECT_TRUE(needs_seven(v1::ROLE_CFD));
}

}  // namespace
}  // namespace granair::coordinator
