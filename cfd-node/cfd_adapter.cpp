#include "cfd-node/cfd_adapter.hpp"

#include "common/messaging/grid_spec.hpp"
#include "granair/v1/exchange.pb.h"

namespace granair::cfd {

using messaging::from_proto;
using messaging::to_proto;

v1::Capabilities CfdSolver::capabilities() const {
    v1::Capabilities c;
    for (const char* a : {"gas_velocity", "pressure_gradient", "pressure"})
        c.add_provides(a);
    c.add_consumes("void_fraction");
    c.add_models("gas_at_rest");
    return c;
}

v1::Ready CfdSolver::setup(const v1::Setup& setup) {
    core::check(setup.has_cfd(), "the CFD node got a setup without a CFD part");
    const auto& c = setup.cfd();
    GasProperties gas;
    gas.density = c.density();
    gas.viscosity = c.viscosity();
    gas.gravity = from_proto(c.gravity());
    model_ = std::make_unique<GasModel>(from_proto(c.grid()), gas);
    dem_dt_ = setup.schedule().dem_dt_s();
    v1::Ready ready;
    ready.set_tick(tick_);
    ready.set_cell_count(static_cast<std::uint64_t>(model_->grid().count()));
    return ready;
}

void CfdSolver::accept(const messaging::Message& m) {
    core::check(m.type() == v1::GRID_FIELDS, "the CFD node does not use ",
                messaging::type_name(m.type()));
    const auto eps = m.array("void_fraction", v1::FLOAT64, 1, model_->grid().count()).as_f64();
    model_->set_void_fraction(std::vector<double>(eps.begin(), eps.end()));
}

void CfdSolver::advance(const v1::Advance& request, node::Progress& progress) {
    const std::int64_t ticks = request.target_tick() - tick_;
    if (ticks == 0) return;
    const double dt =
        static_cast<double>(ticks) * dem_dt_ / static_cast<double>(request.substeps());
    for (std::int64_t s = 0; s < request.substeps(); ++s) {
        model_->step(dt);
        ++steps_;
        progress.step();
    }
    tick_ = request.target_tick();
}

void CfdSolver::outputs(const v1::Advance& request, node::Outbox& out) {
    if (!request.send_fields()) return;
    auto fields = std::make_unique<v1::GridFields>();
    fields->set_tick(tick_);
    fields->set_time_s(static_cast<double>(tick_) * dem_dt_);
    *fields->mutable_grid() = to_proto(model_->grid());
    std::vector<messaging::Array> arrays;
    const auto n = static_cast<std::size_t>(model_->grid().count());
    arrays.push_back(
        messaging::Array::copy_f64("gas_velocity", model_->velocity().data(), n, 3, out.pool));
    arrays.push_back(messaging::Array::copy_f64(
        "pressure_gradient", model_->pressure_gradient().data(), n, 3, out.pool));
    arrays.push_back(
        messaging::Array::copy_f64("pressure", model_->pressure().data(), n, 1, out.pool));
    out.messages.push_back({v1::GRID_FIELDS, std::move(fields), std::move(arrays)});
}

}  // namespace granair::cfd
