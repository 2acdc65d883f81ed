// LiggghtsSolver (liggghts_solver.hpp): Setup -> LIGGGHTS commands, Advance -> `run` in chunks,
// LIGGGHTS' atoms -> ParticleState.
#include "liggghts-node/liggghts_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>

#include "common/core/check.hpp"
#include "common/core/log.hpp"
#include "common/messaging/grid_spec.hpp"
#include "common/messaging/names.hpp"
#include "common/node/scene_walls.hpp"
#include "dem-node/physics/particle_filling.hpp"
#include "granair/v1/exchange.pb.h"
#include "liggghts-node/deck.hpp"

namespace granair::lig {
using messaging::from_proto;

namespace {

// The start packing, as dem-node makes it (dem_adapter.cpp): the Setup's positions (and radii),
// or granair's own lattice fill of the region with the same seed.
dem::FilledParticles start_packing(const v1::ParticleSet& ps) {
    dem::FillSpec spec;
    spec.min = from_proto(ps.region().min());
    spec.max = from_proto(ps.region().max());
    spec.count = static_cast<std::int64_t>(ps.count());
    spec.sizes = ps.radius_max() > ps.radius()
                     ? dem::SizeDistribution{dem::SizeDistribution::Kind::uniform, 0, ps.radius(),
                                             ps.radius_max()}
                     : dem::SizeDistribution{dem::SizeDistribution::Kind::mono, ps.radius(), 0, 0};
    spec.seed = ps.seed();
    if (ps.positions_size() == 0) return dem::fill(spec);
    core::check(static_cast<std::uint64_t>(ps.positions_size()) == 3 * ps.count(),
                "the setup gives ", ps.positions_size(), " position values for ", ps.count(),
                " particles; it needs 3 per particle");
    const Eigen::Matrix3Xd centres =
        Eigen::Map<const Eigen::Matrix3Xd>(ps.positions().data(), 3, spec.count);
    if (ps.radii_size() == 0) return dem::place(centres, spec.sizes, spec.seed);
    core::check(static_cast<std::uint64_t>(ps.radii_size()) == ps.count(), "the setup gives ",
                ps.radii_size(), " radii for ", ps.count(),
                " particles; it needs one per particle");
    return {centres, Eigen::Map<const Eigen::VectorXd>(ps.radii().data(), spec.count)};
}

void grow(Aabb& box, const Vec3& lo, const Vec3& hi) {
    box.min = box.min.cwiseMin(lo);
    box.max = box.max.cwiseMax(hi);
}

// The simulation box: the particles, the region and every bounded wall along its whole path
// (sampled), with a margin. LIGGGHTS' boundaries are shrink-wrapped with this as the minimum
// (boundary m m m), so that particles leaving it are not lost.
Aabb domain_of(const v1::DemScene& d, const dem::FilledParticles& start, double end_time) {
    const double r_max = start.radius.maxCoeff();
    Aabb box{start.position.rowwise().minCoeff().array() - r_max,
             start.position.rowwise().maxCoeff().array() + r_max};
    grow(box, from_proto(d.particles().region().min()), from_proto(d.particles().region().max()));
    for (const auto& w : d.walls()) {
        Vec3 half;
        switch (w.shape()) {
            case v1::Wall::BOX:
                half = from_proto(w.half_extents());
                break;
            case v1::Wall::CYLINDER:
                half = (from_proto(w.axis()).normalized().cwiseAbs() * w.half_length()).array() +
                       w.radius() * 1.1;  // the polygon reaches a little beyond R
                break;
            case v1::Wall::SPHERE:
                half = Vec3::Constant(w.radius());
                break;
            default:
                continue;  // a plane is cut to the box (deck.hpp)
        }
        const node::SceneWall sw = node::wall_from_proto(w);
        const Vec3 c = from_proto(w.centre());
        for (int k = 0; k <= 200; ++k) {
            const Vec3 s = sw.motion.displacement(end_time * k / 200.0);
            grow(box, c + s - half, c + s + half);
        }
        for (const auto& knot : w.motion()) {
            if (knot.time_s() < 0 || knot.time_s() > end_time) continue;
            const Vec3 s = sw.motion.displacement(knot.time_s());
            grow(box, c + s - half, c + s + half);
        }
    }
    const Vec3 margin = 0.05 * (box.max - box.min) + Vec3::Constant(4 * r_max);
    return {box.min - margin, box.max + margin};
}

// Up to this many particles, and without walls, the neighbour lists are built by all pairs
// (nsq): LIGGGHTS' bins are sized by the contact distance over the whole shrink-wrapped box, so
// a few particles falling through a tall domain would need millions of bins, cleared at every
// rebuild. (Mesh walls need bins: LIGGGHTS refuses nsq with them.)
constexpr std::int64_t kNsqMaxParticles = 1000;

// LIGGGHTS' neighbour bins: half the neighbour cutoff (its default), but no more bins than
// twice the particles in the start box. Bins of the cutoff over a sparse box (the conformance
// suite's 2000 spheres of 50 um in 2 cm) would be 1e8, cleared and scanned at every rebuild.
double bin_size(const Aabb& box, const dem::FilledParticles& p, double skin) {
    const double half_cut = 0.5 * (2 * p.radius.maxCoeff() + skin);
    const Vec3 size = box.max - box.min;
    const double sparse = std::cbrt(size.prod() / (2.0 * static_cast<double>(p.radius.size())));
    return std::max(half_cut, sparse);
}

std::string data_file(const dem::FilledParticles& p, const TypeTable& types, const Aabb& box) {
    std::ostringstream out;
    out << "granair particles for LIGGGHTS (liggghts-node)\n\n"
        << p.radius.size() << " atoms\n"
        << types.wall_type() << " atom types\n"
        << num(box.min.x()) << " " << num(box.max.x()) << " xlo xhi\n"
        << num(box.min.y()) << " " << num(box.max.y()) << " ylo yhi\n"
        << num(box.min.z()) << " " << num(box.max.z()) << " zlo zhi\n\nAtoms\n\n";
    // atom_style sphere: id type diameter density x y z; id k + 1 is granair's id k.
    for (Eigen::Index k = 0; k < p.radius.size(); ++k)
        out << k + 1 << " " << types.type_of(p.radius(k)) << " " << num(2 * p.radius(k)) << " "
            << num(types.density) << " " << num(p.position(0, k)) << " " << num(p.position(1, k))
            << " " << num(p.position(2, k)) << "\n";
    return out.str();
}

// The settings of pair_style gran and wall/gran (deck.hpp: contact_commands).
std::string contact_settings() {
    return "absolute_damping on tangential_damping on limitForce off";
}

}  // namespace

v1::Capabilities LiggghtsSolver::capabilities() const {
    v1::Capabilities c;
    namespace arrays = messaging::arrays;
    namespace models = messaging::models;
    for (const char* a : {arrays::id, arrays::position, arrays::velocity, arrays::angular_velocity,
                          arrays::radius, arrays::force})
        c.add_provides(a);
    for (const char* a :
         {arrays::pressure_gradient, arrays::drag_coefficient, arrays::gas_velocity, arrays::force})
        c.add_consumes(a);
    // No checkpoint: LIGGGHTS' restart files are not granair's state bytes.
    for (const char* m :
         {models::gravity, models::contact_hooke_history, models::moving_walls,
          models::pressure_gradient_force, models::drag_per_substep, models::fluid_force_fixed,
          models::liggghts_input})  // a deck of its own in Setup.node_config
        c.add_models(m);
    return c;
}

v1::Ready LiggghtsSolver::setup(const v1::Setup& setup, node::Progress& progress) {
    core::check(setup.has_dem(), "the DEM node got a setup without a DEM part");
    core::check_input(!setup.restore(),
                      "liggghts-node has no checkpoints: it cannot restore a run (--restart)");
    const auto& d = setup.dem();
    const auto& ps = d.particles();
    dt_ = setup.schedule().dem_dt_s();
    core::check_input(dt_ > 0, "the schedule's DEM step is ", dt_, " s");
    coupled_ = setup.gas_coupled();
    density_ = ps.density();
    fixed_fluid_force_ = d.fluid_force() == v1::FIXED;

    const dem::FilledParticles start = start_packing(ps);
    count_ = start.radius.size();
    core::check_input(count_ > 0, "liggghts-node needs at least one particle");
    const TypeTable types =
        type_table(start.radius.minCoeff(), start.radius.maxCoeff(), ps.density());
    const double end_time = static_cast<double>(setup.schedule().end_tick()) * dt_;
    const Aabb box = domain_of(d, start, end_time);

    // The node's own files first (the deck and what it reads), then granair's, whose names
    // start with "granair_" (a deck's file of such a name is refused).
    std::vector<NodeFileBytes> files;
    const auto& config = setup.node_config();
    bool deck_found = config.input().empty();
    for (const auto& f : config.files()) {
        check_file_name(f.name());
        core::check_input(f.name().rfind("granair_", 0) != 0, "node config file '", f.name(),
                          "': names starting with granair_ are the node's own");
        deck_found = deck_found || f.name() == config.input();
        files.push_back({f.name(), f.content()});
    }
    core::check_input(deck_found, "the node config names the input deck '", config.input(),
                      "' but ships no file of that name");
    files.push_back({"granair_particles.data", data_file(start, types, box)});
    std::vector<std::string> meshes;
    for (int k = 0; k < d.walls_size(); ++k) {
        const std::string id = "granair_wall_" + std::to_string(k);
        files.push_back({id + ".stl", stl_text(wall_triangles(d.walls(k), box), id)});
        meshes.push_back(id);
    }
    volume_.resize(static_cast<std::size_t>(count_));
    for (std::int64_t k = 0; k < count_; ++k)
        volume_[static_cast<std::size_t>(k)] =
            4.0 / 3.0 * std::numbers::pi * std::pow(start.radius(k), 3);
    engine_.open(files);

    const double skin = d.neighbor_skin() > 0 ? d.neighbor_skin() : 0.2 * start.radius.maxCoeff();
    const std::int64_t settle_steps =
        ps.settle_time_s() > 0 ? static_cast<std::int64_t>(std::floor(ps.settle_time_s() / dt_))
                               : 0;
    std::vector<std::string> cmd = {
        "units si",
        "atom_style sphere",
        "atom_modify map array",
        "boundary m m m",
        "newton off",
        "communicate single vel yes",
        "read_data granair_particles.data",
        "neighbor " + num(skin) +
            (count_ <= kNsqMaxParticles && d.walls_size() == 0 ? " nsq" : " bin"),
        "neigh_modify delay 0 binsize " + num(bin_size(box, start, skin))};
    for (std::string& c : contact_commands(types, d.particle_particle(), d.particle_wall()))
        cmd.push_back(std::move(c));
    cmd.push_back("timestep " + num(dt_));
    for (int k = 0; k < d.walls_size(); ++k) {
        const std::string& id = meshes[static_cast<std::size_t>(k)];
        cmd.push_back("fix " + id + " all mesh/surface file " + id + ".stl type " +
                      std::to_string(types.wall_type()));
        const auto& w = d.walls(k);
        if (w.motion_size() == 0) continue;
        // At rest through the settle (step <= settle_steps), then granair's knots.
        for (int c = 0; c < 3; ++c)
            cmd.push_back("variable " + id + "_v" + std::to_string(c) + " equal (step>" +
                          std::to_string(settle_steps) + ")*(" +
                          velocity_expression(w, c, settle_steps, dt_) + ")");
        cmd.push_back("fix " + id + "_move all move/mesh mesh " + id + " linear/variable v_" + id +
                      "_v0 v_" + id + "_v1 v_" + id + "_v2");
    }
    if (!meshes.empty()) {
        // The model's settings after the meshes (wall/gran reads them last).
        std::string line =
            "fix granair_walls all wall/gran model hooke/stiffness tangential "
            "history mesh n_meshes " +
            std::to_string(meshes.size()) + " meshes";
        for (const std::string& m : meshes)
            line += " " + m;
        cmd.push_back(line + " " + contact_settings());
    }
    const Vec3 g = from_proto(d.gravity());
    if (g.norm() > 0)
        cmd.push_back("fix granair_gravity all gravity " + num(g.norm()) + " vector " + num(g.x()) +
                      " " + num(g.y()) + " " + num(g.z()));
    if (coupled_) {
        // LIGGGHTS' CFD coupling with no exchange of its own (couple_every 0: the fluid terms
        // arrive through the protocol and accept() writes them into Ksl, uf and dragforce).
        // Its drag Ksl (uf - v) is evaluated at every step with the velocity at hand, whose
        // steady state is exactly uf + F / Ksl. (Its CrankNicolson option, stable for any
        // Ksl dt / m, settles a fraction Ksl dt / 4m off that: 4e-4 for the settling sphere.)
        cmd.push_back("fix granair_cfd all couple/cfd couple_every 0 mpi");
        cmd.push_back("fix granair_drag all couple/cfd/force/implicit");
    }
    cmd.push_back("fix granair_integrate all nve/sphere");
    cmd.push_back("thermo_style custom step atoms ke");
    cmd.push_back("thermo 0");
    engine_.commands(cmd);
    if (!config.input().empty()) {
        core::log_info("running the node config's deck '", config.input(), "'");
        engine_.file(config.input());
    }

    if (settle_steps > 0) {
        progress.begin(settle_steps);
        run_steps(settle_steps, [&](std::int64_t done) { progress.set(done); });
        core::log_info("settled ", count_, " particles for ", settle_steps * dt_, " s");
    } else {
        // LIGGGHTS sets itself up at the first `run` (and its CFD coupling fix clears the fluid
        // terms then): once here, before any ParticleFluidForces, so that every later run goes
        // on from where the last one stopped (pre no) with the terms accept() wrote.
        engine_.commands({"run 0"});
        fresh_run_ = false;
    }
    const AtomData atoms = engine_.gather();
    core::check_input(atoms.count == count_, "after granair's setup and the deck LIGGGHTS has ",
                      atoms.count, " particles, the scene ", count_,
                      ": liggghts-node cannot add or delete particles");
    v1::Ready ready;
    ready.set_tick(tick_);
    ready.set_particle_count(static_cast<std::uint64_t>(count_));
    return ready;
}

template <class AfterChunk>
void LiggghtsSolver::run_steps(std::int64_t n, AfterChunk&& after_chunk) {
    std::int64_t done = 0;
    while (done < n) {
        const std::int64_t k = std::min(chunk_, n - done);
        const auto t0 = std::chrono::steady_clock::now();
        engine_.commands({"run " + std::to_string(k) + (fresh_run_ ? "" : " pre no post no")});
        fresh_run_ = false;
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        // About 0.1 s per chunk: heartbeats show progress, the `run` overhead stays small.
        if (k == chunk_) {
            if (s < 0.05) chunk_ = std::min<std::int64_t>(chunk_ * 2, 100000);
            if (s > 0.2) chunk_ = std::max<std::int64_t>(chunk_ / 2, 1);
        }
        done += k;
        after_chunk(done);
    }
}

void LiggghtsSolver::accept(const messaging::Message& m) {
    core::check(m.type() == v1::PARTICLE_FLUID_FORCES, "liggghts-node does not use ",
                messaging::type_name(m.type()));
    const auto n = count_;
    const auto& ids = m.array(messaging::arrays::id, v1::UINT64, 1, n).as_u64();
    for (const std::uint64_t id : ids)
        core::check(id < static_cast<std::uint64_t>(n), "fluid forces for particle id ", id,
                    ", the DEM has ids 0..", n - 1);
    FluidTerms t;
    t.ksl.assign(static_cast<std::size_t>(n), 0.0);
    t.uf.assign(3 * static_cast<std::size_t>(n), 0.0);
    t.force.assign(3 * static_cast<std::size_t>(n), 0.0);
    auto rows = [&](const char* name, std::uint32_t comps, auto&& put) {
        const auto& values = m.array(name, v1::FLOAT64, comps, n).as_f64();
        for (std::size_t r = 0; r < ids.size(); ++r)
            for (std::uint32_t c = 0; c < comps; ++c)
                put(static_cast<std::size_t>(ids[r]), c, values[r * comps + c]);
    };
    if (fixed_fluid_force_) {
        rows(messaging::arrays::force, 3,
             [&](std::size_t id, std::uint32_t c, double v) { t.force[3 * id + c] = v; });
    } else {
        rows(messaging::arrays::drag_coefficient, 1,
             [&](std::size_t id, std::uint32_t, double v) { t.ksl[id] = v; });
        rows(messaging::arrays::gas_velocity, 3,
             [&](std::size_t id, std::uint32_t c, double v) { t.uf[3 * id + c] = v; });
        // F = gamma (u - v) - V grad p (docs/writing-a-node.md): the second term is dragforce.
        rows(messaging::arrays::pressure_gradient, 3,
             [&](std::size_t id, std::uint32_t c, double v) {
                 t.force[3 * id + c] = -volume_[id] * v;
             });
    }
    core::check(coupled_, "liggghts-node got fluid forces in a run without gas");
    // The drag is explicit within a step (couple/cfd/force/implicit without Crank-Nicolson):
    // stable while Ksl dt / m < 2 (docs/writing-a-node.md), accurate well below 1.
    double worst = 0;
    std::size_t worst_id = 0;
    for (std::size_t id = 0; id < t.ksl.size(); ++id) {
        const double a = t.ksl[id] * dt_ / (density_ * volume_[id]);
        if (a > worst) {
            worst = a;
            worst_id = id;
        }
    }
    core::check(worst < 2, "particle ", worst_id, "'s drag coefficient ", t.ksl[worst_id],
                " kg/s gives gamma dt / m = ", worst,
                ": liggghts-node's per-step drag is unstable above 2; use a smaller dem.dt");
    if (worst > 0.5 && !warned_stiff_drag_) {
        core::log_warn("particle ", worst_id, "'s drag gives gamma dt / m = ", worst,
                       " (explicit per step; accurate well below 1): consider a smaller dem.dt");
        warned_stiff_drag_ = true;
    }
    engine_.set_fluid(t);
}

void LiggghtsSolver::advance(const v1::Advance& request, node::Progress& progress) {
    const std::int64_t n = request.target_tick() - tick_;
    core::check(request.substeps() == n, "a DEM advance takes one substep per tick: ", n,
                " ticks in ", request.substeps(), " substeps");
    std::int64_t reported = 0;
    run_steps(n, [&](std::int64_t done) {
        for (; reported < done; ++reported) {
            ++tick_;
            ++steps_;
            progress.step();
        }
    });
}

void LiggghtsSolver::outputs(const v1::Advance& request, node::Outbox& out) {
    if (!request.send_particle_state()) return;
    const AtomData a = engine_.gather();
    core::check(a.count == count_, "LIGGGHTS has ", a.count, " particles at tick ", tick_,
                ", it started with ", count_, " (lost or added by the deck?)");
    auto state = std::make_unique<v1::ParticleState>();
    state->set_tick(tick_);
    state->set_time_s(static_cast<double>(tick_) * dt_);
    state->set_count(static_cast<std::uint64_t>(count_));
    const auto n = static_cast<std::size_t>(count_);
    std::vector<std::uint64_t> ids(n);
    for (std::size_t k = 0; k < n; ++k)
        ids[k] = k;  // tag k + 1
    namespace arrays = messaging::arrays;
    using messaging::Array;
    std::vector<Array> arrays_out;
    arrays_out.push_back(Array::copy_u64(arrays::id, ids.data(), n, out.pool));
    arrays_out.push_back(Array::copy_f64(arrays::position, a.position.data(), n, 3, out.pool));
    arrays_out.push_back(Array::copy_f64(arrays::velocity, a.velocity.data(), n, 3, out.pool));
    arrays_out.push_back(Array::copy_f64(arrays::angular_velocity, a.omega.data(), n, 3, out.pool));
    arrays_out.push_back(Array::copy_f64(arrays::radius, a.radius.data(), n, 1, out.pool));
    arrays_out.push_back(Array::copy_f64(arrays::force, a.force.data(), n, 3, out.pool));
    out.messages.push_back({v1::PARTICLE_STATE, std::move(state), std::move(arrays_out)});
}

}  // namespace granair::lig
