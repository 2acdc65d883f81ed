#include "dem-node/physics/neighbor_list.hpp"

#include <algorithm>
#include <cmath>

#include "common/core/check.hpp"

namespace granair::dem {

NeighborList::NeighborList(double skin) : skin_(skin) {
    core::check(skin > 0 && std::isfinite(skin), "the neighbour-list skin must be positive, got ",
                skin, " m");
}

void NeighborList::build(const Eigen::Matrix3Xd& x, const Eigen::VectorXd& radius) {
    const auto n = static_cast<std::int64_t>(x.cols());
    core::check(radius.size() == n, "neighbour list: ", n, " positions but ", radius.size(),
                " radii");
    core::check(n < (std::int64_t{1} << 31), "neighbour list: too many particles (", n, ")");
    pairs_.clear();
    checks_ = 0;
    ++builds_;
    x_at_build_ = x;
    if (n == 0) return;
    core::check(x.allFinite(), "neighbour list: a particle position is not finite");

    const double r_max = radius.maxCoeff();
    const double cell = 2 * r_max + skin_;  // a pair within reach is in the same/adjacent cell
    const core::Vec3 lo = x.rowwise().minCoeff(), hi = x.rowwise().maxCoeff();
    std::int64_t dims[3];
    for (int a = 0; a < 3; ++a)
        dims[a] = std::max<std::int64_t>(1, static_cast<std::int64_t>((hi[a] - lo[a]) / cell) + 1);
    // Bound the number of cells by the number of particles (sparse clouds): coarser cells only
    // cost more distance checks, never a missed pair.
    double scale = 1;
    while (static_cast<double>(dims[0]) * static_cast<double>(dims[1]) *
               static_cast<double>(dims[2]) >
           4.0 * static_cast<double>(n) + 64) {
        scale *= 2;
        for (int a = 0; a < 3; ++a)
            dims[a] = std::max<std::int64_t>(
                1, static_cast<std::int64_t>((hi[a] - lo[a]) / (cell * scale)) + 1);
    }
    const double edge = cell * scale;
    const std::int64_t cells = dims[0] * dims[1] * dims[2];
    auto cell_of = [&](std::int64_t p, std::int64_t idx[3]) {
        for (int a = 0; a < 3; ++a)
            idx[a] = std::min<std::int64_t>(dims[a] - 1,
                                            static_cast<std::int64_t>((x(a, p) - lo[a]) / edge));
        return idx[0] + dims[0] * (idx[1] + dims[1] * idx[2]);
    };
    // Counting sort of the particles by cell (stable: deterministic order).
    cell_start_.assign(static_cast<std::size_t>(cells + 1), 0);
    std::vector<std::int64_t> cell_id(static_cast<std::size_t>(n));
    for (std::int64_t p = 0; p < n; ++p) {
        std::int64_t idx[3];
        cell_id[static_cast<std::size_t>(p)] = cell_of(p, idx);
        ++cell_start_[static_cast<std::size_t>(cell_id[static_cast<std::size_t>(p)] + 1)];
    }
    for (std::int64_t c = 0; c < cells; ++c)
        cell_start_[static_cast<std::size_t>(c + 1)] += cell_start_[static_cast<std::size_t>(c)];
    cell_items_.resize(static_cast<std::size_t>(n));
    {
        std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
        for (std::int64_t p = 0; p < n; ++p)
            cell_items_[static_cast<std::size_t>(
                fill[static_cast<std::size_t>(cell_id[static_cast<std::size_t>(p)])]++)] =
                static_cast<std::int32_t>(p);
    }
    // Each particle against the particles of its own cell with a larger index and of the 13
    // "forward" neighbour cells: every pair of adjacent cells is visited once.
    static constexpr int kForward[13][3] = {
        {1, 0, 0},  {-1, 1, 0}, {0, 1, 0}, {1, 1, 0},  {-1, -1, 1}, {0, -1, 1}, {1, -1, 1},
        {-1, 0, 1}, {0, 0, 1},  {1, 0, 1}, {-1, 1, 1}, {0, 1, 1},   {1, 1, 1}};
    auto test = [&](std::int32_t i, std::int32_t j) {
        ++checks_;
        const double reach = radius[i] + radius[j] + skin_;
        if ((x.col(i) - x.col(j)).squaredNorm() < reach * reach)
            pairs_.emplace_back(std::min(i, j), std::max(i, j));
    };
    for (std::int64_t cz = 0; cz < dims[2]; ++cz)
        for (std::int64_t cy = 0; cy < dims[1]; ++cy)
            for (std::int64_t cx = 0; cx < dims[0]; ++cx) {
                const std::int64_t c = cx + dims[0] * (cy + dims[1] * cz);
                const auto b = cell_start_[static_cast<std::size_t>(c)];
                const auto e = cell_start_[static_cast<std::size_t>(c + 1)];
                for (auto a = b; a < e; ++a) {
                    const std::int32_t i = cell_items_[static_cast<std::size_t>(a)];
                    for (auto q = a + 1; q < e; ++q)
                        test(i, cell_items_[static_cast<std::size_t>(q)]);
                    for (const auto& d : kForward) {
                        const std::int64_t nx = cx + d[0], ny = cy + d[1], nz = cz + d[2];
                        if (nx < 0 || ny < 0 || nz < 0 || nx >= dims[0] || ny >= dims[1] ||
                            nz >= dims[2])
                            continue;
                        const std::int64_t o = nx + dims[0] * (ny + dims[1] * nz);
                        for (auto q = cell_start_[static_cast<std::size_t>(o)];
                             q < cell_start_[static_cast<std::size_t>(o + 1)]; ++q)
                            test(i, cell_items_[static_cast<std::size_t>(q)]);
                    }
                }
            }
}

bool NeighborList::needs_rebuild(const Eigen::Matrix3Xd& x) const {
    if (builds_ == 0 || x.cols() != x_at_build_.cols()) return true;
    const double limit = 0.25 * skin_ * skin_;  // (skin/2)^2
    return ((x - x_at_build_).colwise().squaredNorm().array() > limit).any();
}

}  // namespace granair::dem
