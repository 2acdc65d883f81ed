// The node's own config (Setup.node_config: a LIGGGHTS deck and the files it reads) through
// LiggghtsSolver in process, on one MPI rank: the deck runs after granair's commands and may
// replace them (here: gravity), its files are written into the private directory and read from
// there, and bad configs are refused with their name. The reference is free fall,
// z_n = z_0 + g (n dt)^2 / 2, exact under velocity Verlet.
#include <gtest/gtest.h>
#include <mpi.h>

#include <filesystem>
#include <memory>

#include "common/core/check.hpp"
#include "liggghts-node/engine.hpp"
#include "liggghts-node/liggghts_solver.hpp"

namespace granair::lig {
namespace {

class MpiEnvironment : public ::testing::Environment {
  public:
    void SetUp() override {
        int initialised = 0;
        MPI_Initialized(&initialised);
        if (!initialised) MPI_Init(nullptr, nullptr);
    }
    void TearDown() override { MPI_Finalize(); }
};
const auto* const kMpi = ::testing::AddGlobalTestEnvironment(new MpiEnvironment);

v1::Vec3* set(v1::Vec3* v, double x, double y, double z) {
    v->set_x(x);
    v->set_y(y);
    v->set_z(z);
    return v;
}

constexpr double kDt = 1e-5;

// Four particles on a lattice in vacuum, gravity -9.81 z, no walls.
v1::Setup free_fall_setup() {
    v1::Setup s;
    s.mutable_schedule()->set_dem_dt_s(kDt);
    s.mutable_schedule()->set_end_tick(100);
    s.mutable_schedule()->set_coupling_interval(10);
    auto* d = s.mutable_dem();
    set(d->mutable_gravity(), 0, 0, -9.81);
    auto* p = d->mutable_particles();
    p->set_count(4);
    p->set_radius(5e-5);
    p->set_density(2500);
    p->set_seed(2);
    set(p->mutable_region()->mutable_min(), 0, 0, 0);
    set(p->mutable_region()->mutable_max(), 2.2e-4, 2.2e-4, 1.1e-4);
    for (auto* c : {d->mutable_particle_particle(), d->mutable_particle_wall()}) {
        c->set_stiffness(0.05);
        c->set_restitution(0.9);
        c->set_friction(0.5);
    }
    return s;
}

// Runs the setup and `ticks` ticks; returns z of particle 0 at tick 0 and at the end.
std::pair<double, double> fall(const v1::Setup& setup, std::int64_t ticks) {
    Engine engine(MPI_COMM_WORLD);
    LiggghtsSolver solver(engine);
    node::Progress progress;
    const v1::Ready ready = solver.setup(setup, progress);
    EXPECT_EQ(ready.particle_count(), 4u);
    auto z_of_0 = [&] {
        v1::Advance none;
        none.set_target_tick(solver.tick());
        none.set_send_particle_state(true);
        node::Outbox out;
        solver.outputs(none, out);
        EXPECT_EQ(out.messages.size(), 1u);
        for (const auto& a : out.messages.at(0).arrays)
            if (a.name() == "position") return a.as_f64()[2];
        ADD_FAILURE() << "no position array";
        return 0.0;
    };
    const double z0 = z_of_0();
    v1::Advance adv;
    adv.set_target_tick(ticks);
    adv.set_substeps(ticks);
    progress.begin(ticks);
    solver.advance(adv, progress);
    EXPECT_EQ(solver.tick(), ticks);
    const double z1 = z_of_0();
    const std::string dir = engine.dir();
    EXPECT_TRUE(std::filesystem::exists(dir + "/log.liggghts"));
    engine.close();
    EXPECT_FALSE(std::filesystem::exists(dir)) << "the private directory outlived the run";
    return {z0, z1};
}

TEST(LiggghtsDeck, DeckRunsAfterGranairsCommandsAndReadsItsOwnFiles) {
    const double t = 100 * kDt;
    // Without a deck: granair's gravity.
    const auto [z0, z1] = fall(free_fall_setup(), 100);
    // 1e-13 m: round-off of 100 steps at z ~ 1e-4 m.
    EXPECT_NEAR(z1 - z0, -9.81 * t * t / 2, 1e-13);
    // A deck that replaces gravity, including a second file of its own for the new value.
    v1::Setup s = free_fall_setup();
    auto* config = s.mutable_node_config();
    config->set_input("in.deck");
    auto* deck = config->add_files();
    deck->set_name("in.deck");
    deck->set_content("unfix granair_gravity\ninclude gravity.inc\n");
    auto* inc = config->add_files();
    inc->set_name("gravity.inc");
    inc->set_content("fix strong all gravity 20 vector 0 0 -1\n");
    const auto [y0, y1] = fall(s, 100);
    EXPECT_NEAR(y1 - y0, -20 * t * t / 2, 1e-13);
}

TEST(LiggghtsDeck, BadConfigsAreRefusedByName) {
    auto refused = [](const v1::Setup& s, const std::string& expected) {
        Engine engine(MPI_COMM_WORLD);
        LiggghtsSolver solver(engine);
        node::Progress progress;
        try {
            solver.setup(s, progress);
            ADD_FAILURE() << "accepted; expected an error naming " << expected;
        } catch (const core::InputError& e) {
            EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
        }
        engine.close();
    };
    v1::Setup s = free_fall_setup();
    s.mutable_node_config()->set_input("in.deck");  // no such file shipped
    refused(s, "'in.deck'");
    s = free_fall_setup();
    auto* f = s.mutable_node_config()->add_files();
    f->set_name("../escape.stl");
    refused(s, "'../escape.stl'");
    f->set_name("granair_particles.data");  // would overwrite the node's own
    refused(s, "granair_particles.data");
    s = free_fall_setup();
    s.set_restore(true);
    refused(s, "no checkpoints");
}

}  // namespace
}  // namespace granair::lig
