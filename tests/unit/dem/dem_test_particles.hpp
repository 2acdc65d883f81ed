#pragma once
// The spheres the DEM unit tests place by hand (dem_model_test.cpp, periodic_test.cpp): one
// radius and density, at the positions a test names.
#include <cstddef>
#include <vector>

#include "dem-node/physics/particles.hpp"

namespace granair::dem::unit_test {

inline constexpr double kRadius = 0.5e-3;
inline constexpr double kDensity = 2500;

inline FilledParticles particles(const std::vector<Vec3>& x, double r = kRadius) {
    FilledParticles f;
    f.position.resize(3, static_cast<Eigen::Index>(x.size()));
    for (std::size_t i = 0; i < x.size(); ++i)
        f.position.col(static_cast<Eigen::Index>(i)) = x[i];
    f.radius = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(x.size()), r);
    return f;
}

}  // namespace granair::dem::unit_test
