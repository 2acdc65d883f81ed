// slow_output_node: granair's dem-node whose outputs take `--output-delay S` seconds longer
// (a sleep in outputs(), after the advance). It stands for a node whose outputs are slow to
// build (a large ParticleSet on a loaded machine): the heartbeats must go on saying busy until
// its Advanced has been sent, or the coordinator would think the Advanced lost.
// Usage: slow_output_node --output-delay S [dem-node options...]
#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "common/node/node_runtime.hpp"
#include "dem-node/dem_adapter.hpp"

namespace {

class SlowOutputs final : public granair::node::NodeSolver {
  public:
    explicit SlowOutputs(double delay_s) : delay_(delay_s) {}
    granair::v1::Role role() const override { return dem_.role(); }
    granair::v1::Capabilities capabilities() const override { return dem_.capabilities(); }
    granair::v1::Ready setup(const granair::v1::Setup& s,
                             granair::node::Progress& progress) override {
        return dem_.setup(s, progress);
    }
    void accept(const granair::messaging::Message& m) override { dem_.accept(m); }
    void advance(const granair::v1::Advance& a, granair::node::Progress& progress) override {
        dem_.advance(a, progress);
    }
    void outputs(const granair::v1::Advance& a, granair::node::Outbox& out) override {
        std::this_thread::sleep_for(std::chrono::duration<double>(delay_));
        dem_.outputs(a, out);
    }
    std::int64_t tick() const override { return dem_.tick(); }
    std::int64_t steps() const override { return dem_.steps(); }

  private:
    granair::dem::DemSolver dem_;
    double delay_;
};

}  // namespace

int main(int argc, char** argv) {
    double delay_s = 0;
    std::vector<char*> rest = {argv[0]};
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--output-delay") == 0 && i + 1 < argc)
            delay_s = std::stod(argv[++i]);
        else
            rest.push_back(argv[i]);
    }
    return granair::node::node_main(static_cast<int>(rest.size()), rest.data(), "slow_output_node",
                                    "dem",
                                    [delay_s] { return std::make_unique<SlowOutputs>(delay_s); });
}
