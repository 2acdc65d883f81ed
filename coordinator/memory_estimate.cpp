// The memory estimate of a scene against the machine's (memory_estimate.hpp).
#include "coordinator/memory_estimate.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "common/core/check.hpp"

namespace granair::coordinator {
namespace {

std::string mib(double bytes) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.0f MiB", bytes / (1024.0 * 1024.0));
    return buf;
}

}  // namespace

double estimate_memory_bytes(const config::Scene& scene) {
    const double particles = static_cast<double>(scene.dem.particles.count);
    const double cells = scene.gas ? static_cast<double>(scene.gas->grid.cells[0]) *
                                         static_cast<double>(scene.gas->grid.cells[1]) *
                                         static_cast<double>(scene.gas->grid.cells[2])
                                   : 0.0;
    return kBytesBase + particles * (scene.gas ? kBytesPerGasParticle : kBytesPerParticle) +
           cells * kBytesPerCell;
}

std::optional<double> available_memory_bytes() {
    std::ifstream meminfo("/proc/meminfo");
    std::string line;
    while (std::getline(meminfo, line)) {
        std::istringstream in(line);
        std::string key;
        double kib = 0;
        if (in >> key >> kib && key == "MemAvailable:") return kib * 1024.0;
    }
    return std::nullopt;
}

void check_memory(const config::Scene& scene, std::optional<double> available) {
    if (!available || scene.nodes.launch == config::Launch::external) return;
    const double need = estimate_memory_bytes(scene);
    if (need <= *available) return;
    std::ostringstream what;
    what << scene.source << ": the run needs about " << mib(need) << " of memory ("
         << scene.dem.particles.count << " particles x "
         << (scene.gas ? kBytesPerGasParticle : kBytesPerParticle) << " B";
    if (scene.gas)
        what << " + " << scene.gas->grid.cells[0] << " x " << scene.gas->grid.cells[1] << " x "
             << scene.gas->grid.cells[2] << " gas cells x " << kBytesPerCell << " B";
    what << " + " << mib(kBytesBase) << "), but this machine has " << mib(*available)
         << " available (MemAvailable); reduce dem.particles.count"
         << (scene.gas ? " or gas.grid.cells" : "");
    throw core::InputError(what.str());
}

}  // namespace granair::coordinator
