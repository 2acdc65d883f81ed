// The scenes node-conformance plays (scenes.hpp).
#include "tests/conformance/scenes.hpp"

#include "common/config/scene_loader.hpp"
#include "coordinator/scene_to_setup.hpp"

namespace granair::conformance {
namespace {

// Soft contacts and particles that start far apart (the lattice spacing is several diameters):
// no contact happens in the short runs of the checks, so a particle's motion is gravity's and
// the gas's alone. duration is long enough for every Advance a check sends.
constexpr const char* kDem = R"(
dem:
  dt: 1.0e-5
  gravity: [0, 0, -9.81]
  contact:
    particle_particle: {stiffness: 0.025, restitution: 0.9, friction: 0.3}
    particle_wall: {stiffness: 0.025, restitution: 0.8, friction: 0.4}
  particles:
    count: 27
    radius: 5.0e-5
    density: 2500
    region: {min: [0.001, 0.001, 0.004], max: [0.003, 0.003, 0.006]}
    seed: 1
)";

constexpr const char* kGas = R"(
gas:
  density: 1.2
  viscosity: 1.8e-5
  dt: 5.0e-5
  grid: {cells: [4, 4, 8], min: [0, 0, 0], max: [0.004, 0.004, 0.008]}
)";

constexpr const char* kTail = R"(
coupling: {interval: 10, order: serial}
output: {particle_interval: 10, field_interval: 10}
)";

}  // namespace

v1::Setup scene_setup(SceneKind kind, v1::Role role, const std::vector<std::string>& extra) {
    std::string text = "scene: {name: conformance, duration: 10}\n";
    text += kDem;
    std::vector<std::string> sets;
    switch (kind) {
        case SceneKind::coupled:
            text += kGas;
            break;
        case SceneKind::vacuum:
            sets = {"dem.particles.count=2000", "dem.particles.region.min=[0, 0, 0]",
                    "dem.particles.region.max=[0.02, 0.02, 0.02]"};
            break;
        case SceneKind::slow_gas:
            text += kGas;
            sets = {"gas.grid.cells=[8, 8, 8]", "gas.grid.max=[0.008, 0.008, 0.008]",
                    "coupling.interval=100", "output.particle_interval=100",
                    "output.field_interval=100"};
            break;
        case SceneKind::large:
            text += kGas;
            sets = {"dem.particles.count=12000", "dem.particles.region.max=[0.024, 0.024, 0.024]",
                    "gas.grid.cells=[24, 24, 24]", "gas.grid.max=[0.024, 0.024, 0.024]"};
            break;
    }
    text += kTail;
    sets.insert(sets.end(), extra.begin(), extra.end());
    const auto scene = config::load_scene_text(text, "node-conformance scene", sets);
    return coordinator::setup_for(scene, role);
}

}  // namespace granair::conformance
