// The neighbour list against brute force (every pair checked), its O(N) cost, and the skin
// invariant that makes it safe to reuse between rebuilds.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "common/core/check.hpp"
#include "dem-node/physics/neighbor_list.hpp"

namespace granair::dem {
namespace {

struct Cloud {
    Eigen::Matrix3Xd x;
    Eigen::VectorXd r;
};

// n polydisperse spheres (radius 0.5..1.5 mm) at random in a cube holding them at a solid
// fraction of about 0.3 (overlaps allowed: the list does not care).
Cloud random_cloud(std::int64_t n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> ur(0.5e-3, 1.5e-3);
    Cloud c{Eigen::Matrix3Xd(3, n), Eigen::VectorXd(n)};
    double volume = 0;
    for (std::int64_t i = 0; i < n; ++i) {
        c.r[i] = ur(rng);
        volume += 4.0 / 3.0 * 3.14159265358979 * c.r[i] * c.r[i] * c.r[i];
    }
    const double edge = std::cbrt(volume / 0.3);
    std::uniform_real_distribution<double> ux(0, edge);
    for (std::int64_t i = 0; i < n; ++i)
        c.x.col(i) = core::Vec3(ux(rng), ux(rng), ux(rng));
    return c;
}

std::set<std::pair<std::int32_t, std::int32_t>> brute_force(const Cloud& c, double skin) {
    std::set<std::pair<std::int32_t, std::int32_t>> out;
    for (std::int32_t i = 0; i < c.x.cols(); ++i)
        for (std::int32_t j = i + 1; j < c.x.cols(); ++j)
            if ((c.x.col(i) - c.x.col(j)).norm() < c.r[i] + c.r[j] + skin) out.insert({i, j});
    return out;
}

TEST(NeighborList, FindsExactlyThePairsBruteForceFinds) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
        const Cloud c = random_cloud(2000, seed);
        NeighborList list(0.2e-3);
        list.build(c.x, c.r);
        const std::set<std::pair<std::int32_t, std::int32_t>> got(list.pairs().begin(),
                                                                  list.pairs().end());
        EXPECT_EQ(got.size(), list.pairs().size()) << "a pair was listed twice";
        EXPECT_EQ(got, brute_force(c, 0.2e-3)) << "seed " << seed;
    }
}

TEST(NeighborList, CostPerParticleStaysFlatFrom1e3To6e4Particles) {
    // At a fixed number density, distance checks per particle must not grow with N (O(N)).
    std::vector<double> per_particle;
    for (std::int64_t n : {1000, 8000, 64000}) {
        const Cloud c = random_cloud(n, 7);
        NeighborList list(0.2e-3);
        list.build(c.x, c.r);
        per_particle.push_back(static_cast<double>(list.distance_checks()) /
                               static_cast<double>(n));
    }
    // Boundary cells hold fewer neighbours, so small clouds check slightly less per particle;
    // 30 % covers that surface effect, while O(N^2) would grow the ratio 64-fold.
    const auto [lo, hi] = std::minmax_element(per_particle.begin(), per_particle.end());
    EXPECT_LT(*hi / *lo, 1.3) << per_particle[0] << " " << per_particle[1] << " "
                              << per_particle[2];
}

TEST(NeighborList, ContactsStayListedUntilSomeParticleMovesHalfTheSkin) {
    const double skin = 0.2e-3;
    Cloud c = random_cloud(3000, 11);
    NeighborList list(skin);
    list.build(c.x, c.r);
    EXPECT_FALSE(list.needs_rebuild(c.x));
    const Eigen::Matrix3Xd x0 = c.x;
    // Move every particle by just under skin/2 in a random direction.
    std::mt19937_64 rng(5);
    std::normal_distribution<double> g(0, 1);
    for (std::int64_t i = 0; i < c.x.cols(); ++i) {
        core::Vec3 d(g(rng), g(rng), g(rng));
        c.x.col(i) += 0.499 * skin * d.normalized();
    }
    ASSERT_FALSE(list.needs_rebuild(c.x));
    const std::set<std::pair<std::int32_t, std::int32_t>> listed(list.pairs().begin(),
                                                                 list.pairs().end());
    for (const auto& p : brute_force(c, 0.0))  // pairs in contact now
        EXPECT_TRUE(listed.count(p)) << p.first << "-" << p.second;
    c.x.col(17) = x0.col(17) + core::Vec3(0.51 * skin, 0, 0);  // one particle past skin/2
    EXPECT_TRUE(list.needs_rebuild(c.x));
}

TEST(NeighborList, SparseCloudsUseFewCellsAndMissNothing) {
    // Two clusters 1 km apart: the cell grid is coarsened instead of allocating ~1e18 cells.
    Cloud a = random_cloud(500, 3), b = random_cloud(500, 4);
    Cloud c{Eigen::Matrix3Xd(3, 1000), Eigen::VectorXd(1000)};
    c.x << a.x, (b.x.colwise() + core::Vec3(1000, 0, 0));
    c.r << a.r, b.r;
    NeighborList list(0.1e-3);
    list.build(c.x, c.r);
    const std::set<std::pair<std::int32_t, std::int32_t>> got(list.pairs().begin(),
                                                              list.pairs().end());
    EXPECT_EQ(got, brute_force(c, 0.1e-3));
}

TEST(NeighborList, NonFinitePositionIsAnErrorNotAWrongList) {
    Cloud c = random_cloud(10, 1);
    c.x(1, 3) = std::numeric_limits<double>::quiet_NaN();
    NeighborList list(0.1e-3);
    EXPECT_THROW(list.build(c.x, c.r), core::Error);
    EXPECT_THROW(NeighborList(-1.0), core::Error);
}

}  // namespace
}  // namespace granair::dem
