// Initial particle filling: non-overlap and containment (checked pair by pair), seeded
// reproducibility, the size distribution, and the capacity check.
#include <gtest/gtest.h>

#include <cmath>

#include "common/core/check.hpp"
#include "dem-node/physics/particle_filling.hpp"

namespace granair::dem {
namespace {

FillSpec spec(std::int64_t count, SizeDistribution sizes, std::uint64_t seed = 1) {
    FillSpec s;
    s.min = core::Vec3(0, 0, 0);
    s.max = core::Vec3(0.02, 0.02, 0.04);
    s.count = count;
    s.sizes = sizes;
    s.seed = seed;
    return s;
}

SizeDistribution mono(double r) {
    return {SizeDistribution::Kind::mono, r, 0, 0};
}
SizeDistribution uniform(double lo, double hi) {
    return {SizeDistribution::Kind::uniform, 0, lo, hi};
}

void expect_no_overlap_inside(const FillSpec& s, const FilledParticles& p) {
    ASSERT_EQ(p.position.cols(), s.count);
    for (std::int64_t i = 0; i < s.count; ++i)
        for (int a = 0; a < 3; ++a) {
            ASSERT_GE(p.position(a, i) - p.radius[i], s.min[a]) << "particle " << i;
            ASSERT_LE(p.position(a, i) + p.radius[i], s.max[a]) << "particle " << i;
        }
    // Brute force over all pairs: independent of any neighbour search.
    for (std::int64_t i = 0; i < s.count; ++i)
        for (std::int64_t j = i + 1; j < s.count; ++j)
            ASSERT_GE((p.position.col(i) - p.position.col(j)).norm(), p.radius[i] + p.radius[j])
                << i << "-" << j;
}

TEST(ParticleFilling, MonodisperseParticlesDoNotOverlapAndStayInside) {
    const auto s = spec(5000, mono(0.4e-3));
    expect_no_overlap_inside(s, fill(s));
}

TEST(ParticleFilling, PolydisperseParticlesDoNotOverlapAndStayInside) {
    const auto s = spec(5000, uniform(0.2e-3, 0.45e-3));
    expect_no_overlap_inside(s, fill(s));
}

TEST(ParticleFilling, SameSeedSameParticlesOtherSeedOthers) {
    const auto a = fill(spec(1000, uniform(0.2e-3, 0.45e-3), 7));
    const auto b = fill(spec(1000, uniform(0.2e-3, 0.45e-3), 7));
    const auto c = fill(spec(1000, uniform(0.2e-3, 0.45e-3), 8));
    EXPECT_EQ(a.position, b.position);
    EXPECT_EQ(a.radius, b.radius);
    EXPECT_NE(a.position, c.position);
}

TEST(ParticleFilling, RadiiFollowTheUniformDistribution) {
    const double lo = 0.2e-3, hi = 0.45e-3;
    const std::int64_t n = 20000;
    FillSpec s = spec(n, uniform(lo, hi));
    s.max = core::Vec3(0.05, 0.05, 0.05);
    const auto p = fill(s);
    EXPECT_GE(p.radius.minCoeff(), lo);
    EXPECT_LE(p.radius.maxCoeff(), hi);
    // The sample mean of n uniform draws has standard deviation (hi - lo) / sqrt(12 n);
    // 4 of those bound a false failure at ~6e-5.
    EXPECT_NEAR(p.radius.mean(), 0.5 * (lo + hi), 4 * (hi - lo) / std::sqrt(12.0 * n));
}

TEST(ParticleFilling, CapacityIsTheLatticeSiteCountAndMoreIsRefused) {
    FillSpec s = spec(1, mono(1e-3));
    s.max = core::Vec3(0.01, 0.01, 0.01);
    // Spacing 2 x 1 mm x 1.05 = 2.1 mm: floor(10 / 2.1) = 4 sites per axis.
    EXPECT_EQ(fill_capacity(s), 64);
    s.count = 65;
    try {
        fill(s);
        FAIL() << "65 particles fitted in 64 sites";
    } catch (const core::Error& e) {
        EXPECT_NE(std::string(e.what()).find("holds at most 64 particles"), std::string::npos)
            << e.what();
    }
    s.count = 64;
    expect_no_overlap_inside(s, fill(s));
}

TEST(ParticleFilling, FillsFromTheBottomSoThePowderSettlesDown) {
    const auto p = fill(spec(2000, mono(0.4e-3)));
    const double low = p.position.row(2).head(1000).mean();
    const double high = p.position.row(2).tail(1000).mean();
    EXPECT_LT(low, high);
}

TEST(ParticleFilling, BadSpecsAreNamed) {
    EXPECT_THROW(fill(spec(10, uniform(0.5e-3, 0.2e-3))), core::Error);
    EXPECT_THROW(fill(spec(10, mono(-1))), core::Error);
    FillSpec flat = spec(10, mono(1e-4));
    flat.max.z() = flat.min.z();
    EXPECT_THROW(fill(flat), core::Error);
}

// place(): the given centres are kept, the radii are the distribution's.
TEST(ParticlePlacing, KeepsTheCentres) {
    const FilledParticles lattice = fill(spec(500, mono(1e-3)));
    const FilledParticles placed = place(lattice.position, mono(1e-3), 7);
    EXPECT_EQ((placed.position - lattice.position).norm(), 0.0);
    EXPECT_TRUE((placed.radius.array() == 1e-3).all());
}

TEST(ParticlePlacing, PolydisperseRadiiComeFromTheSeed) {
    // Centres of a lattice for radius 1 mm: no radius up to 1 mm overlaps there.
    const FilledParticles lattice = fill(spec(300, mono(1e-3)));
    const FilledParticles a = place(lattice.position, uniform(0.5e-3, 1e-3), 5);
    const FilledParticles b = place(lattice.position, uniform(0.5e-3, 1e-3), 5);
    const FilledParticles c = place(lattice.position, uniform(0.5e-3, 1e-3), 6);
    EXPECT_EQ((a.radius - b.radius).norm(), 0.0);
    EXPECT_GT((a.radius - c.radius).norm(), 0.0);
    EXPECT_GE(a.radius.minCoeff(), 0.5e-3);
    EXPECT_LE(a.radius.maxCoeff(), 1e-3);
}

}  // namespace
}  // namespace granair::dem
