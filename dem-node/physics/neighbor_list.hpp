#pragma once
// Verlet neighbour list built from a cell list, O(N) per build (issue 3, point 5).
//
// Contract: build(x, r) bins the particles into cubic cells of edge >= 2 r_max + skin and
// collects every pair (i < j) whose centre distance is below r_i + r_j + skin. As long as no
// particle has moved more than skin/2 since the build (needs_rebuild() tells), every pair
// that is in contact (distance < r_i + r_j) is in the list, so contacts can be found by
// looping over pairs() only. Pair order is deterministic (by cell, then by index), which keeps
// reductions over pairs reproducible. Contact history is keyed by particle ids elsewhere, so it
// survives rebuilds; the list itself keeps no history.
//
// Cost: O(N + number of pairs) per build for a bounded number density; memory O(N + pairs).
#include <cstdint>
#include <utility>
#include <vector>

#include "common/core/types.hpp"

namespace granair::dem {

class NeighborList {
  public:
    explicit NeighborList(double skin);  // m; > 0

    // x: 3 x N positions (m), radius: N radii (m).
    void build(const Eigen::Matrix3Xd& x, const Eigen::VectorXd& radius);
    // True if some particle moved more than skin/2 since the last build (or none was built).
    bool needs_rebuild(const Eigen::Matrix3Xd& x) const;

    const std::vector<std::pair<std::int32_t, std::int32_t>>& pairs() const { return pairs_; }
    double skin() const { return skin_; }
    // Distance evaluations of the last build (for checking the O(N) cost).
    std::int64_t distance_checks() const { return checks_; }
    std::int64_t builds() const { return builds_; }

  private:
    double skin_;
    std::vector<std::pair<std::int32_t, std::int32_t>> pairs_;
    Eigen::Matrix3Xd x_at_build_;
    std::vector<std::int32_t> cell_start_, cell_items_;
    std::int64_t checks_ = 0, builds_ = 0;
};

}  // namespace granair::dem
