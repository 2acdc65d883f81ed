#include "cfd-node/cfd_adapter.hpp"

#include <algorithm>
#include <array>
#include <string>

#include "cfd-node/physics/drag.hpp"
#include "common/core/byte_stream.hpp"
#include "common/geometry/motion.hpp"
#include "common/messaging/grid_spec.hpp"
#include "common/messaging/model_options_proto.hpp"
#include "common/messaging/names.hpp"
#include "common/node/scene_walls.hpp"
#include "granair/v1/exchange.pb.h"

namespace granair::cfd {

using messaging::from_proto;
using messaging::to_proto;

namespace {

// Face `face` (0..5) of the scene's gas domain; periodic: which axes are periodic.
BoundaryCondition boundary(const v1::GasBoundary& b, const GridShape& grid, int face,
                           const std::array<bool, 3>& periodic) {
    switch (b.type()) {
        case v1::GasBoundary::INLET: {
            // With speed knots (since 1.7): the profile of a unit speed times the knots' speed.
            const bool ramp = b.speed_knots_size() > 0;
            const double speed = ramp ? 1.0 : b.speed();
            BoundaryCondition bc =
                from_proto(b.profile()) == core::InletProfile::parabolic
                    ? BoundaryCondition::parabolic_inlet(grid, face, speed, periodic)
                    : BoundaryCondition::inlet(speed);
            if (ramp) {
                std::vector<geometry::VelocityKnot> knots;
                for (const auto& k : b.speed_knots())
                    knots.push_back({k.time_s(), Vec3(k.speed(), 0, 0)});
                try {
                    const geometry::Motion speed_in_time =
                        geometry::Motion::piecewise_linear(std::move(knots));
                    bc.ramp = [speed_in_time](double t) { return speed_in_time.velocity(t).x(); };
                } catch (const core::Error& e) {
                    throw core::InputError(std::string("inlet speed_knots: ") + e.what());
                }
            }
            return bc;
        }
        case v1::GasBoundary::OUTLET:
            return BoundaryCondition::outlet(b.pressure());
        case v1::GasBoundary::PERIODIC:
            return BoundaryCondition::periodic();
        default:
            return BoundaryCondition::wall(from_proto(b.velocity()));
    }
}

}  // namespace

v1::Capabilities CfdSolver::capabilities() const {
    v1::Capabilities c;
    namespace arrays = messaging::arrays;
    namespace models = messaging::models;
    for (const char* a :
         {arrays::drag_coefficient, arrays::gas_velocity, arrays::pressure_gradient, arrays::force,
          arrays::pressure, arrays::void_fraction, arrays::solid_fraction})
        c.add_provides(a);
    for (const char* a : {arrays::id, arrays::position, arrays::velocity, arrays::radius})
        c.add_consumes(a);
    // Every drag law and void fraction model; the continuity form of the particles' flux (the
    // other, the default, every gas node has).
    for (const auto& o : core::OptionNames<DragLaw>::all)
        c.add_models(models::name(o.value));
    for (const auto& o : core::OptionNames<VoidFractionModel>::all)
        c.add_models(models::name(o.value));
    c.add_models(models::immersed_walls_sdf);
    c.add_models(models::void_fraction_walls);
    c.add_models(models::moving_walls);
    c.add_models(models::name(ContinuityForm::solids_flux));
    c.add_models(models::checkpoint);
    c.add_models(models::csg_walls);   // walls built by node::wall_from_proto
    c.add_models(models::inlet_ramp);  // GasBoundary.speed_knots
    c.add_models(models::coarse_grain);
    c.add_models(models::periodic_particles);  // CfdScene.particle_periodic_x/y/z
    c.add_models(models::one_way_coupling);    // CfdScene.one_way
    c.add_models(models::fluid_force_terms);   // CfdScene.drag_off, pressure_gradient_off
    return c;
}

v1::Ready CfdSolver::setup(const v1::Setup& setup, node::Progress& /*progress: quick*/) {
    core::check(setup.has_cfd(), "the CFD node got a setup without a CFD part");
    const auto& c = setup.cfd();
    const GridShape grid = from_proto(c.grid());
    GasSolverOptions o;
    o.density = c.density();
    o.viscosity = c.viscosity();
    o.gravity = from_proto(c.gravity());
    o.immersed_forcing = from_proto(c.immersed_forcing());
    o.continuity = from_proto(c.continuity());
    // 0: a coordinator before 1.9, which sends none; the solver's default (1e-10) stays.
    core::check_input(
        c.pressure_tolerance() == 0 || (c.pressure_tolerance() > 0 && c.pressure_tolerance() < 1),
        "the CFD scene's pressure_tolerance must be in (0, 1) (or 0: 1e-10), got ",
        c.pressure_tolerance());
    if (c.pressure_tolerance() > 0) o.pressure_tolerance = c.pressure_tolerance();
    if (c.boundaries_size() > 0) {
        core::check_input(c.boundaries_size() == 6, "the gas needs 6 boundaries (",
                          "x-, x+, y-, y+, z-, z+), got ", c.boundaries_size());
        std::array<bool, 3> periodic{};
        for (int axis = 0; axis < 3; ++axis)
            periodic[static_cast<std::size_t>(axis)] =
                c.boundaries(2 * axis).type() == v1::GasBoundary::PERIODIC;
        for (int f = 0; f < 6; ++f)
            o.boundaries[static_cast<std::size_t>(f)] =
                boundary(c.boundaries(f), grid, f, periodic);
    }
    gas_ = std::make_unique<GasSolver>(grid, o);
    for (const v1::Wall& w : c.walls()) {
        const node::SceneWall sw = node::wall_from_proto(w);
        walls_.emplace_back(geometry::moving(sw.shape, sw.motion));
    }
    if (!walls_.empty()) gas_->set_immersed_walls(walls_);
    for (const v1::Wall& w : c.particle_walls()) {
        const node::SceneWall sw = node::wall_from_proto(w);
        particle_walls_.push_back(geometry::moving(sw.shape, sw.motion));
    }

    CouplingSettings s;
    s.drag_law = from_proto(c.drag_law());
    s.void_fraction_model = from_proto(c.void_fraction_model());
    if (c.void_fraction_floor() > 0) s.void_fraction_floor = c.void_fraction_floor();
    s.gas_density = c.density();
    s.gas_viscosity = c.viscosity();
    s.solids_velocity = o.continuity == ContinuityForm::solids_flux;
    // 0: a coordinator before 1.7, which sends no parcels.
    core::check_input(c.coarse_grain() == 0 || c.coarse_grain() >= 1,
                      "the CFD scene's coarse_grain must be at least 1 (or 0: none), got ",
                      c.coarse_grain());
    if (c.coarse_grain() > 0) s.coarse_grain = c.coarse_grain();
    // The particles' periodic axes (since 1.8): periodic gas axes with the grid's extent as the
    // period, where the kernel wraps (void_fraction.hpp).
    const v1::PeriodicAxis* particle_periodic[3] = {
        &c.particle_periodic_x(), &c.particle_periodic_y(), &c.particle_periodic_z()};
    const bool periodic_set[3] = {c.has_particle_periodic_x(), c.has_particle_periodic_y(),
                                  c.has_particle_periodic_z()};
    for (int a = 0; a < 3; ++a) {
        if (!periodic_set[a]) continue;
        const double lo = grid.origin[a],
                     hi = grid.origin[a] + grid.spacing[a] * static_cast<double>(grid.cells[a]);
        const double tolerance = 1e-9 * (hi - lo);
        core::check_input(
            c.boundaries_size() == 6 && c.boundaries(2 * a).type() == v1::GasBoundary::PERIODIC,
            "the particles are periodic along axis ", a,
            " but the gas is not: its faces there must be periodic");
        core::check_input(std::abs(particle_periodic[a]->lo() - lo) <= tolerance &&
                              std::abs(particle_periodic[a]->hi() - hi) <= tolerance,
                          "the particles' period along axis ", a, " [", particle_periodic[a]->lo(),
                          ", ", particle_periodic[a]->hi(), "] is not the gas grid's extent [", lo,
                          ", ", hi, "]");
        s.periodic[static_cast<std::size_t>(a)] = true;
    }
    s.one_way = c.one_way();
    s.drag = !c.drag_off();
    s.pressure_gradient = !c.pressure_gradient_off();
    core::check_input(s.drag || s.pressure_gradient,
                      "the CFD scene switches off both the drag and the pressure-gradient force");
    if (s.one_way) s.solids_velocity = false;  // the gas sees no particle volume flux
    drag_ = s.drag;
    pressure_gradient_ = s.pressure_gradient;
    coupling_ = std::make_unique<ParticleCoupling>(grid, s);
    fixed_force_ = c.fluid_force() == v1::FIXED;
    dem_dt_ = setup.schedule().dem_dt_s();

    v1::Ready ready;
    ready.set_tick(tick_);
    ready.set_cell_count(static_cast<std::uint64_t>(grid.count()));
    return ready;
}

void CfdSolver::accept(const messaging::Message& m) {
    core::check(m.type() == v1::PARTICLE_STATE, "the CFD node does not use ",
                messaging::type_name(m.type()), " (it takes the DEM's PARTICLE_STATE)");
    const auto ps = m.parse<v1::ParticleState>();
    const auto n = static_cast<std::int64_t>(ps.count());
    const auto id = m.array(messaging::arrays::id, v1::UINT64, 1, n).as_u64();
    const auto x = m.array(messaging::arrays::position, v1::FLOAT64, 3, n).as_f64();
    const auto v = m.array(messaging::arrays::velocity, v1::FLOAT64, 3, n).as_f64();
    const auto r = m.array(messaging::arrays::radius, v1::FLOAT64, 1, n).as_f64();
    ids_.assign(id.begin(), id.end());
    particles_.position = Eigen::Map<const Eigen::Matrix3Xd>(x.data(), 3, n);
    particles_.velocity = Eigen::Map<const Eigen::Matrix3Xd>(v.data(), 3, n);
    particles_.radius = Eigen::Map<const Eigen::VectorXd>(r.data(), n);
    particles_time_ = ps.time_s();
    have_particles_ = true;
}

// The particles onto the grid, with the immersed walls and the particle-only walls where they are
// at the particles' time.
void CfdSolver::map_particles() {
    core::check(have_particles_, "the CFD node was asked to advance before it got the particles");
    if (!particle_walls_.empty()) coupling_->set_particle_walls(particle_walls_, particles_time_);
    if (!walls_.empty())
        coupling_->set_solid_fraction(cell_solid_fraction(gas_->grid(), walls_, particles_time_));
    coupling_->map_particles(particles_, gas_->velocity());
}

void CfdSolver::advance(const v1::Advance& request, node::Progress& progress) {
    const std::int64_t ticks = request.target_tick() - tick_;
    map_particles();
    gas_->set_exchange(coupling_->exchange_beta(), coupling_->exchange_velocity());
    if (!coupling_->solids_velocity().empty())
        gas_->set_solids_velocity(coupling_->solids_velocity());
    if (ticks == 0) {
        // The initial state: eps of the first particles, no d(eps)/dt.
        gas_->reset_void_fraction(coupling_->void_fraction());
        return;
    }
    // request.substeps() steps of at most gas.dt; eps moves linearly from the last interval's
    // to the new one over them, and each may take CFL substeps of its own (GasSolver::advance).
    const std::int64_t chunks = std::max<std::int64_t>(1, request.substeps());
    const double dt = static_cast<double>(ticks) * dem_dt_ / static_cast<double>(chunks);
    const std::vector<double> eps0 = gas_->void_fraction();
    const std::vector<double>& eps1 = coupling_->void_fraction();
    std::vector<double> eps(eps0.size());
    for (std::int64_t s = 1; s <= chunks; ++s) {
        const double w = static_cast<double>(s) / static_cast<double>(chunks);
        for (std::size_t c = 0; c < eps.size(); ++c)
            eps[c] = eps0[c] + w * (eps1[c] - eps0[c]);
        gas_->set_void_fraction(eps);
        steps_ += gas_->advance(dt);
        progress.step();
    }
    tick_ = request.target_tick();
}

void CfdSolver::outputs(const v1::Advance& request, node::Outbox& out) {
    const double time = static_cast<double>(tick_) * dem_dt_;
    if (request.send_fluid_forces()) {
        const ParticleFluidTerms t = coupling_->particle_terms(*gas_);
        auto forces = std::make_unique<v1::ParticleFluidForces>();
        forces->set_tick(tick_);
        forces->set_count(ids_.size());
        const std::size_t n = ids_.size();
        std::vector<messaging::Array> arrays;
        arrays.push_back(
            messaging::Array::copy_u64(messaging::arrays::id, ids_.data(), n, out.pool));
        if (fixed_force_) {
            const Eigen::Matrix3Xd f = t.force(particles_.velocity, particles_.radius);
            arrays.push_back(
                messaging::Array::copy_f64(messaging::arrays::force, f.data(), n, 3, out.pool));
        } else {
            if (drag_) {
                arrays.push_back(messaging::Array::copy_f64(messaging::arrays::drag_coefficient,
                                                            t.drag_coefficient.data(), n, 1,
                                                            out.pool));
                arrays.push_back(messaging::Array::copy_f64(messaging::arrays::gas_velocity,
                                                            t.gas_velocity.data(), n, 3, out.pool));
            }
            if (pressure_gradient_)
                arrays.push_back(messaging::Array::copy_f64(messaging::arrays::pressure_gradient,
                                                            t.pressure_gradient.data(), n, 3,
                                                            out.pool));
        }
        out.messages.push_back({v1::PARTICLE_FLUID_FORCES, std::move(forces), std::move(arrays)});
    }
    if (request.send_fields()) {
        auto fields = std::make_unique<v1::GridFields>();
        fields->set_tick(tick_);
        fields->set_time_s(time);
        *fields->mutable_grid() = to_proto(gas_->grid());
        const auto n = static_cast<std::size_t>(gas_->grid().count());
        std::vector<messaging::Array> arrays;
        arrays.push_back(messaging::Array::copy_f64(messaging::arrays::gas_velocity,
                                                    gas_->velocity().data(), n, 3, out.pool));
        arrays.push_back(messaging::Array::copy_f64(messaging::arrays::pressure_gradient,
                                                    gas_->pressure_gradient().data(), n, 3,
                                                    out.pool));
        arrays.push_back(messaging::Array::copy_f64(messaging::arrays::pressure,
                                                    gas_->pressure().data(), n, 1, out.pool));
        arrays.push_back(messaging::Array::copy_f64(messaging::arrays::void_fraction,
                                                    gas_->void_fraction().data(), n, 1, out.pool));
        if (!walls_.empty())
            arrays.push_back(messaging::Array::copy_f64(messaging::arrays::solid_fraction,
                                                        coupling_->solid_fraction().data(), n, 1,
                                                        out.pool));
        out.messages.push_back({v1::GRID_FIELDS, std::move(fields), std::move(arrays)});
    }
}

// The adapter's clock, step count and the particles it last got, then the gas solver's fields
// (GasSolver::save_state). The coupling's per-cell fields are not saved: each advance maps the
// particles anew.
std::string CfdSolver::state_format() const {
    return "granair-cfd-node-1";
}

template <class IO>
void CfdSolver::state_io(IO& io) {
    io(steps_);
    io(ids_);
    io.matrix(particles_.position);
    io.matrix(particles_.velocity);
    io.matrix(particles_.radius);
    io(particles_time_);
    io(have_particles_);
}

std::string CfdSolver::save_state() const {
    core::ByteWriter w;
    w.put_string(state_format());
    w.put(tick_);
    // state_io walks mutable references for both directions; saving reads them only.
    const_cast<CfdSolver&>(*this).state_io(w);
    w.put_string(gas_->save_state());
    return w.take();
}

void CfdSolver::restore_state(const std::string& state, std::int64_t tick) {
    core::ByteReader r(state, "the cfd-node state");
    const std::string format = r.get_string();
    core::check_input(format == state_format(), "the cfd-node state is of format '",
                      format.substr(0, 40), "', this cfd-node reads '", state_format(), "'");
    const auto saved_tick = r.get<std::int64_t>();
    core::check_input(saved_tick == tick, "the cfd-node state is of tick ", saved_tick,
                      ", the restore says tick ", tick);
    state_io(r);
    gas_->restore_state(r.get_string());
    r.expect_end();
    tick_ = saved_tick;
}

}  // namespace granair::cfd
