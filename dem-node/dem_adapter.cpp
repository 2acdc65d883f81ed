#include "dem-node/dem_adapter.hpp"

#include "common/messaging/grid_spec.hpp"
#include "granair/v1/exchange.pb.h"

namespace granair::dem {
using messaging::from_proto;
using messaging::to_proto;

v1::Capabilities DemSolver::capabilities() const {
    v1::Capabilities c;
    for (const char* a :
         {"id", "position", "velocity", "angular_velocity", "radius", "void_fraction"})
        c.add_provides(a);
    c.add_consumes("pressure_gradient");
    c.add_models("gravity");
    c.add_models("pressure_gradient_force");
    c.add_models("void_fraction_cell_centre");
    return c;
}

v1::Ready DemSolver::setup(const v1::Setup& setup) {
    core::check(setup.has_dem(), "the DEM node got a setup without a DEM part");
    const auto& d = setup.dem();
    ParticleSpec spec;
    spec.count = static_cast<std::int64_t>(d.particles().count());
    spec.radius = d.particles().radius();
    spec.density = d.particles().density();
    spec.region.min = from_proto(d.particles().region().min());
    spec.region.max = from_proto(d.particles().region().max());
    spec.seed = d.particles().seed();
    dt_ = setup.schedule().dem_dt_s();
    model_ = std::make_unique<DemModel>(spec, from_proto(d.gravity()), dt_);
    if (setup.gas_coupled()) coupling_grid_ = from_proto(d.coupling_grid());
    v1::Ready ready;
    ready.set_tick(tick_);
    ready.set_particle_count(static_cast<std::uint64_t>(model_->size()));
    return ready;
}

void DemSolver::accept(const messaging::Message& m) {
    core::check(m.type() == v1::GRID_FIELDS, "the DEM node does not use ",
                messaging::type_name(m.type()));
    const auto fields = m.parse<v1::GridFields>();
    const GridShape grid = from_proto(fields.grid());
    const auto& gp = m.array("pressure_gradient", v1::FLOAT64, 3, grid.count()).as_f64();
    model_->set_pressure_gradient(grid, std::vector<double>(gp.begin(), gp.end()));
}

void DemSolver::advance(const v1::Advance& request, node::Progress& progress) {
    const std::int64_t n = request.target_tick() - tick_;
    core::check(request.substeps() == n, "a DEM advance takes one substep per tick: ", n,
                " ticks in ", request.substeps(), " substeps");
    for (std::int64_t s = 0; s < n; ++s) {
        model_->step();
        ++tick_;
        ++steps_;
        progress.step();
    }
}

void DemSolver::outputs(const v1::Advance& request, node::Outbox& out) {
    const double time = static_cast<double>(tick_) * dt_;
    if (request.send_particle_state()) {
        auto state = std::make_unique<v1::ParticleState>();
        state->set_tick(tick_);
        state->set_time_s(time);
        state->set_count(static_cast<std::uint64_t>(model_->size()));
        const auto n = static_cast<std::size_t>(model_->size());
        std::vector<messaging::Array> arrays;
        arrays.push_back(messaging::Array::copy_u64("id", model_->id().data(), n, out.pool));
        arrays.push_back(
            messaging::Array::copy_f64("position", model_->position().data(), n, 3, out.pool));
        arrays.push_back(
            messaging::Array::copy_f64("velocity", model_->velocity().data(), n, 3, out.pool));
        arrays.push_back(messaging::Array::copy_f64(
            "angular_velocity", model_->angular_velocity().data(), n, 3, out.pool));
        arrays.push_back(
            messaging::Array::copy_f64("radius", model_->radius().data(), n, 1, out.pool));
        out.messages.push_back({v1::PARTICLE_STATE, std::move(state), std::move(arrays)});
    }
    if (request.send_fields() && coupling_grid_) {
        auto fields = std::make_unique<v1::GridFields>();
        fields->set_tick(tick_);
        fields->set_time_s(time);
        *fields->mutable_grid() = to_proto(*coupling_grid_);
        std::vector<messaging::Array> arrays;
        arrays.push_back(
            messaging::Array::f64("void_fraction", model_->void_fraction(*coupling_grid_), 1));
        out.messages.push_back({v1::GRID_FIELDS, std::move(fields), std::move(arrays)});
    }
}

}  // namespace granair::dem
