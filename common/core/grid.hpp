#pragma once
// A uniform Cartesian grid: cells[0] x cells[1] x cells[2] cells of size `spacing`, the corner
// of cell (0,0,0) at `origin`. Cell (i,j,k) has linear index i + n0*(j + n1*k) (i fastest),
// the layout of every grid field in granair (on the wire and in results.h5).
#include <cstdint>

#include "common/core/types.hpp"

namespace granair::core {

struct GridShape {
    std::int64_t cells[3] = {0, 0, 0};
    Vec3 origin = Vec3::Zero();   // m
    Vec3 spacing = Vec3::Ones();  // m

    std::int64_t count() const { return cells[0] * cells[1] * cells[2]; }
    double cell_volume() const { return spacing.prod(); }
    Vec3 centre(std::int64_t i, std::int64_t j, std::int64_t k) const {
        return origin +
               spacing.cwiseProduct(Vec3(static_cast<double>(i) + 0.5, static_cast<double>(j) + 0.5,
                                         static_cast<double>(k) + 0.5));
    }
    // Linear index of the cell holding x, or -1 outside the grid (or NaN).
    std::int64_t locate(const Vec3& x) const {
        std::int64_t idx[3];
        for (int a = 0; a < 3; ++a) {
            const double f = (x[a] - origin[a]) / spacing[a];
            if (!(f >= 0) || f >= static_cast<double>(cells[a])) return -1;
            idx[a] = static_cast<std::int64_t>(f);
        }
        return idx[0] + cells[0] * (idx[1] + cells[1] * idx[2]);
    }
};

}  // namespace granair::core
