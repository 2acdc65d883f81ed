// DemSolver (dem_adapter.hpp): the protocol's messages turned into calls of the node's DemModel,
// which it owns, and the model's state back into messages.
#include "dem-node/dem_adapter.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "common/core/byte_stream.hpp"
#include "common/core/log.hpp"
#include "common/messaging/grid_spec.hpp"
#include "common/messaging/names.hpp"
#include "common/node/scene_walls.hpp"
#include "granair/v1/exchange.pb.h"

namespace granair::dem {
using messaging::from_proto;
using messaging::to_proto;

namespace {

ContactParams contact_params(const v1::ContactPairing& c, const char* pairing) {
    try {
        return ContactParams(c.stiffness(), c.restitution(), c.friction(),
                             c.tangential_stiffness() > 0
                                 ? std::optional<double>(c.tangential_stiffness())
                                 : std::nullopt);
    } catch (const core::InputError& e) {
        throw core::InputError(std::string(pairing) + " contact: " + e.what());
    }
}

}  // namespace

DemSolver::~DemSolver() {
    if (!model_ || !model_->parameters().adaptive_threads || model_->max_threads() < 2) return;
    const DemModel::TeamStats t = model_->team_stats();
    char line[200];
    std::snprintf(line, sizeof line,
                  "DEM threads (dem.thread_team: adaptive): last on %d of %d; %lld probes, %lld "
                  "switches; %.3g s a step on one thread, %.3g on %d",
                  model_->threads(), model_->max_threads(), static_cast<long long>(t.probes),
                  static_cast<long long>(t.switches), t.seconds_per_step_one,
                  t.seconds_per_step_all, model_->max_threads());
    core::log_info(line);
}

v1::Capabilities DemSolver::capabilities() const {
    v1::Capabilities c;
    namespace arrays = messaging::arrays;
    namespace models = messaging::models;
    for (const char* a : {arrays::id, arrays::position, arrays::velocity, arrays::angular_velocity,
                          arrays::radius, arrays::force, arrays::void_fraction})
        c.add_provides(a);
    for (const char* a :
         {arrays::pressure_gradient, arrays::drag_coefficient, arrays::gas_velocity, arrays::force})
        c.add_consumes(a);
    for (const char* m :
         {models::gravity, models::contact_hooke_history, models::walls_sdf, models::moving_walls,
          models::pressure_gradient_force, models::drag_per_substep, models::fluid_force_fixed,
          models::void_fraction_cell_centre, models::checkpoint, models::initial_velocity,
          models::csg_walls, models::dashpot_implicit, models::coarse_grain,
          models::periodic_particles, models::fluid_force_terms})
        c.add_models(m);
    return c;
}

// The velocities at tick 0 (ParticleSet.velocity, or .velocities per particle): after the
// settle, whose velocities they replace, so that a scene's velocity is the one its run starts
// with. velocity [0, 0, 0] is none given: the particles keep what the settle left. A restore
// keeps the checkpoint's.
void DemSolver::start_velocities(const v1::ParticleSet& ps) {
    const std::int64_t n = model_->size();
    if (ps.velocities_size() > 0) {
        core::check(ps.velocities_size() == 3 * n, "the setup gives ", ps.velocities_size(),
                    " velocity values for ", n, " particles; it needs 3 per particle");
        for (std::int64_t id = 0; id < n; ++id)
            model_->set_velocity(id, Vec3(ps.velocities(static_cast<int>(3 * id)),
                                          ps.velocities(static_cast<int>(3 * id + 1)),
                                          ps.velocities(static_cast<int>(3 * id + 2))));
        return;
    }
    const Vec3 v = from_proto(ps.velocity());
    if (v.isZero(0)) return;  // none given: what the settle left (at rest without one)
    for (std::int64_t id = 0; id < n; ++id)
        model_->set_velocity(id, v);
}

v1::Ready DemSolver::setup(const v1::Setup& setup, node::Progress& progress) {
    core::check(setup.has_dem(), "the DEM node got a setup without a DEM part");
    const auto& d = setup.dem();
    // Coarse graining (since 1.7): the particles and pairings are the parcels' already, so l
    // changes nothing here; a ratio below 1 is no coarse graining but a malformed Setup.
    core::check_input(d.coarse_grain() == 0 || d.coarse_grain() >= 1,
                      "the DEM scene's coarse_grain must be at least 1 (or 0: none), got ",
                      d.coarse_grain());
    const auto& ps = d.particles();
    FillSpec fill_spec;
    fill_spec.min = from_proto(ps.region().min());
    fill_spec.max = from_proto(ps.region().max());
    fill_spec.count = static_cast<std::int64_t>(ps.count());
    fill_spec.sizes =
        ps.radius_max() > ps.radius()
            ? SizeDistribution{SizeDistribution::Kind::uniform, 0, ps.radius(), ps.radius_max()}
            : SizeDistribution{SizeDistribution::Kind::mono, ps.radius(), 0, 0};
    fill_spec.seed = ps.seed();

    DemParameters params;
    dt_ = setup.schedule().dem_dt_s();
    params.dt = dt_;
    params.gravity = from_proto(d.gravity());
    params.density = ps.density();
    params.contacts = {contact_params(d.particle_particle(), "particle-particle"),
                       contact_params(d.particle_wall(), "particle-wall")};
    params.skin = d.neighbor_skin();
    params.threads = static_cast<int>(d.threads());
    params.fluid_force =
        d.fluid_force() == v1::FIXED ? FluidForceMode::fixed : FluidForceMode::per_substep;
    params.balance_by_speed = d.load_balance() != v1::BY_WORK;
    params.adaptive_threads = !d.fixed_threads();
    core::check(v1::DashpotTreatment_IsValid(d.dashpot()),
                "the setup names an unknown dashpot treatment ", static_cast<int>(d.dashpot()));
    if (d.dashpot() == v1::IMPLICIT)
        for (ContactParams* c :
             {&params.contacts.particle_particle, &params.contacts.particle_wall})
            c->dashpot = DashpotTreatment::kImplicit;
    // Periodic axes (since 1.8): an unset axis is not periodic.
    const v1::PeriodicAxis* periodic[3] = {&d.periodic_x(), &d.periodic_y(), &d.periodic_z()};
    const bool set[3] = {d.has_periodic_x(), d.has_periodic_y(), d.has_periodic_z()};
    for (int a = 0; a < 3; ++a) {
        if (!set[a]) continue;
        core::check_input(periodic[a]->hi() > periodic[a]->lo(), "the DEM scene's periodic axis ",
                          a, " has hi ", periodic[a]->hi(), " not above lo ", periodic[a]->lo());
        params.periodic.lo[a] = periodic[a]->lo();
        params.periodic.length[a] = periodic[a]->hi() - periodic[a]->lo();
    }
    std::vector<Wall> walls;
    for (const auto& w : d.walls()) {
        node::SceneWall sw = node::wall_from_proto(w);
        walls.push_back({std::move(sw.name), std::move(sw.shape), std::move(sw.motion)});
    }
    FilledParticles start;
    if (ps.positions_size() > 0) {
        core::check(static_cast<std::uint64_t>(ps.positions_size()) == 3 * ps.count(),
                    "the setup gives ", ps.positions_size(), " position values for ", ps.count(),
                    " particles; it needs 3 per particle");
        const Eigen::Matrix3Xd centres =
            Eigen::Map<const Eigen::Matrix3Xd>(ps.positions().data(), 3, fill_spec.count);
        if (ps.radii_size() > 0) {  // a packing with its radii (since 1.5)
            core::check(static_cast<std::uint64_t>(ps.radii_size()) == ps.count(),
                        "the setup gives ", ps.radii_size(), " radii for ", ps.count(),
                        " particles; it needs one per particle");
            start.position = centres;
            start.radius = Eigen::Map<const Eigen::VectorXd>(ps.radii().data(), fill_spec.count);
        } else {
            start = place(centres, fill_spec.sizes, fill_spec.seed);
        }
        params.start_overlap = kStartOverlap;  // a settled packing restarts with its contacts
    } else {
        start = fill(fill_spec);
    }
    model_ = std::make_unique<DemModel>(params, std::move(start), std::move(walls));
    // A restore replaces the particles with the checkpoint's: no settle (restore_state()).
    if (ps.settle_time_s() > 0 && !setup.restore()) {
        // A settle of many particles takes minutes before tick 0: a line at every tenth of it
        // (the coordinator's plain progress lines do the same for the run).
        const double total = ps.settle_time_s();
        const auto started = std::chrono::steady_clock::now();
        // The heartbeats carry the settle's steps, so that the coordinator holds the setup to
        // nodes.progress_timeout rather than nodes.handshake_timeout.
        const double dt = model_->parameters().dt;
        progress.begin(static_cast<std::int64_t>(std::floor(total / dt)));
        int decile = 0;
        const double spent = model_->settle(total, 0, [&](double done) {
            progress.set(std::llround(done / dt));
            const double frac = done / total;
            // (none at the end: the "settled" line follows)
            if (static_cast<int>(10 * frac) <= decile || frac >= 1) return;
            decile = static_cast<int>(10 * frac);
            const double elapsed =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
            char line[128];
            std::snprintf(line, sizeof line, "settling %.4g/%.4g s  %5.1f%%  ETA %.0f s", done,
                          total, 100 * frac, elapsed * (1 - frac) / frac);
            core::log_info(line);
        });
        const double v_max = model_->velocity().colwise().norm().maxCoeff();
        core::log_info("settled ", model_->size(), " particles for ", spent,
                       " s; largest speed now ", v_max, " m/s");
    }
    if (!setup.restore()) start_velocities(ps);
    if (setup.gas_coupled()) coupling_grid_ = from_proto(d.coupling_grid());
    drag_ = !d.drag_off();
    pressure_gradient_ = !d.pressure_gradient_off();
    core::check_input(drag_ || pressure_gradient_,
                      "the DEM scene switches off both the drag and the pressure-gradient force");
    v1::Ready ready;
    ready.set_tick(tick_);
    ready.set_particle_count(static_cast<std::uint64_t>(model_->size()));
    return ready;
}

void DemSolver::accept(const messaging::Message& m) {
    if (m.type() == v1::GRID_FIELDS) {
        const auto fields = m.parse<v1::GridFields>();
        const GridShape grid = from_proto(fields.grid());
        const auto& gp =
            m.array(messaging::arrays::pressure_gradient, v1::FLOAT64, 3, grid.count()).as_f64();
        model_->set_pressure_gradient(grid, std::vector<double>(gp.begin(), gp.end()));
        return;
    }
    core::check(m.type() == v1::PARTICLE_FLUID_FORCES, "the DEM node does not use ",
                messaging::type_name(m.type()));
    const auto n = model_->size();
    const auto& ids = m.array(messaging::arrays::id, v1::UINT64, 1, n).as_u64();
    auto by_id = [&](const std::string& name, std::uint32_t components) {
        const auto& values = m.array(name, v1::FLOAT64, components, n).as_f64();
        Eigen::MatrixXd out(components, n);
        for (std::int64_t r = 0; r < n; ++r) {
            const std::uint64_t id = ids[static_cast<std::size_t>(r)];
            core::check(id < static_cast<std::uint64_t>(n), "fluid forces for particle id ", id,
                        ", the DEM has ids 0..", n - 1);
            for (std::uint32_t c = 0; c < components; ++c)
                out(c, static_cast<Eigen::Index>(id)) =
                    values[static_cast<std::size_t>(r) * components + c];
        }
        return out;
    };
    if (model_->parameters().fluid_force == FluidForceMode::fixed) {
        model_->set_fixed_fluid_force(by_id(messaging::arrays::force, 3));
    } else {
        // A term switched off is not sent: zero (no drag: beta = 0, the kick then only adds
        // -V grad p; no pressure gradient: grad p = 0).
        FluidDrag drag;
        drag.beta =
            drag_
                ? Eigen::VectorXd(by_id(messaging::arrays::drag_coefficient, 1).row(0).transpose())
                : Eigen::VectorXd::Zero(n);
        drag.gas_velocity = drag_ ? Eigen::Matrix3Xd(by_id(messaging::arrays::gas_velocity, 3))
                                  : Eigen::Matrix3Xd::Zero(3, n);
        drag.pressure_gradient =
            pressure_gradient_ ? Eigen::Matrix3Xd(by_id(messaging::arrays::pressure_gradient, 3))
                               : Eigen::Matrix3Xd::Zero(3, n);
        model_->set_fluid_drag(std::move(drag));
    }
}

void DemSolver::advance(const v1::Advance& request, node::Progress& progress) {
    const std::int64_t n = request.target_tick() - tick_;
    core::check(request.substeps() == n, "a DEM advance takes one substep per tick: ", n,
                " ticks in ", request.substeps(), " substeps");
    model_->steps(n, [&] {
        ++tick_;
        ++steps_;
        progress.step();
    });
}

void DemSolver::outputs(const v1::Advance& request, node::Outbox& out) {
    const double time = static_cast<double>(tick_) * dt_;
    if (request.send_particle_state()) {
        auto state = std::make_unique<v1::ParticleState>();
        state->set_tick(tick_);
        state->set_time_s(time);
        state->set_count(static_cast<std::uint64_t>(model_->size()));
        const auto n = static_cast<std::size_t>(model_->size());
        // In id order, so that row k is particle k in every frame (the model reorders slots).
        const ParticlesById p = model_->by_id();
        std::vector<std::uint64_t> ids(n);
        for (std::size_t k = 0; k < n; ++k)
            ids[k] = k;
        std::vector<messaging::Array> arrays;
        arrays.push_back(
            messaging::Array::copy_u64(messaging::arrays::id, ids.data(), n, out.pool));
        arrays.push_back(messaging::Array::copy_f64(messaging::arrays::position, p.position.data(),
                                                    n, 3, out.pool));
        arrays.push_back(messaging::Array::copy_f64(messaging::arrays::velocity, p.velocity.data(),
                                                    n, 3, out.pool));
        arrays.push_back(
            messaging::Array::copy_f64(messaging::arrays::radius, p.radius.data(), n, 1, out.pool));
        // Since 1.9: left out when no output of this interval reads them.
        if (!request.kinematics_only()) {
            arrays.push_back(messaging::Array::copy_f64(messaging::arrays::angular_velocity,
                                                        p.angular_velocity.data(), n, 3, out.pool));
            arrays.push_back(messaging::Array::copy_f64(messaging::arrays::force, p.force.data(), n,
                                                        3, out.pool));
        }
        out.messages.push_back({v1::PARTICLE_STATE, std::move(state), std::move(arrays)});
    }
    if (request.send_fields() && coupling_grid_) {
        auto fields = std::make_unique<v1::GridFields>();
        fields->set_tick(tick_);
        fields->set_time_s(time);
        *fields->mutable_grid() = to_proto(*coupling_grid_);
        std::vector<messaging::Array> arrays;
        arrays.push_back(messaging::Array::f64(messaging::arrays::void_fraction,
                                               model_->void_fraction(*coupling_grid_), 1));
        out.messages.push_back({v1::GRID_FIELDS, std::move(fields), std::move(arrays)});
    }
}

// The adapter's clock and step count, then the model's own state (DemModel::save_state).
std::string DemSolver::state_format() const {
    return "granair-dem-node-1";
}

std::string DemSolver::save_state() const {
    core::ByteWriter w;
    w.put_string(state_format());
    w.put(tick_);
    w.put(steps_);
    w.put_string(model_->save_state());
    return w.take();
}

void DemSolver::restore_state(const std::string& state, std::int64_t tick) {
    core::ByteReader r(state, "the dem-node state");
    const std::string format = r.get_string();
    core::check_input(format == state_format(), "the dem-node state is of format '",
                      format.substr(0, 40), "', this dem-node reads '", state_format(), "'");
    const auto saved_tick = r.get<std::int64_t>();
    core::check_input(saved_tick == tick, "the dem-node state is of tick ", saved_tick,
                      ", the restore says tick ", tick);
    const auto steps = r.get<std::int64_t>();
    model_->restore_state(r.get_string());
    r.expect_end();
    tick_ = saved_tick;
    steps_ = steps;
}

}  // namespace granair::dem
