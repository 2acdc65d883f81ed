#pragma once
// CfdSolver: the cfd-node's adapter between the protocol and the physics (GasModel).
#include <memory>

#include "cfd-node/physics/gas_model.hpp"
#include "common/node/node_solver.hpp"

namespace granair::cfd {

class CfdSolver final : public node::NodeSolver {
  public:
    v1::Role role() const override { return v1::ROLE_CFD; }
    v1::Capabilities capabilities() const override;
    v1::Ready setup(const v1::Setup& setup) override;
    void accept(const messaging::Message& message) override;
    void advance(const v1::Advance& request, node::Progress& progress) override;
    void outputs(const v1::Advance& request, node::Outbox& out) override;
    std::int64_t tick() const override { return tick_; }
    std::int64_t steps() const override { return steps_; }

  private:
    std::unique_ptr<GasModel> model_;
    double dem_dt_ = 0;
    std::int64_t tick_ = 0;
    std::int64_t steps_ = 0;
};

}  // namespace granair::cfd
