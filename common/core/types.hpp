#pragma once
// Basic types shared by every granair module.
#include <Eigen/Core>
#include <cstdint>

namespace granair::core {

using Vec3 = Eigen::Vector3d;  // SI units everywhere (m, m/s, N, ...)

// Simulation time is an integer count of ticks; one tick is one DEM step. The coordinator
// owns the clock; time in seconds is tick * dem_dt.
using Tick = std::int64_t;

}  // namespace granair::core
