// The void fraction from the packing limit to 1 in a moving scene, through the
// gas side's own void fraction (cfd-node/physics/void_fraction.hpp) and drag: a block of 864
// spheres (d = 1 mm) in face-centred cubic order at a solid fraction of 0.64 (eps = 0.36, the
// random close packing) expands homogeneously about its centre, 2.6 times in every direction
// (the solid fraction to 0.64 / 2.6^3 = 0.036), inside a grid 24 mm wide. Pass, at each of 200
// frames, for both void-fraction models:
//  - every eps finite and in [floor, 1]; every drag coefficient of eq. (7) finite and positive;
//  - the particle volume conserved: sum over cells of (1 - eps) V_cell = N V_s (no cell hits
//    the floor: 1e-12 relative, round-off of up to 1728 sums of ~30 terms);
//  - the kernel model's eps continuous in time: a cell's solid fraction changes by at most
//    sum over the particles of (V_s / V_cell) (|dx| + |dy| + |dz|) / h between frames, the bound
//    of the header (|dW_a/dc_a| <= 1/h_a, and each per-axis weight is <= 1);
//  - at the start the packed block's inner cells hold eps within 0.36 +- 0.02 (the kernel averages
//    a lattice of period 1.48 mm over a support of 4 mm, 2.7 periods: some aliasing; measured
//    within 5e-3) and at the end every cell above 0.9.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "cfd-node/physics/drag.hpp"
#include "cfd-node/physics/void_fraction.hpp"
#include "common/core/grid.hpp"

namespace granair::cfd {
namespace {

using core::GridShape;
using core::Vec3;

constexpr double kPi = std::numbers::pi;
constexpr double kD = 1e-3, kR = 0.5e-3;
constexpr double kFloor = 0.1;  // gas.void_fraction.floor's default

TEST(VoidFractionStability, FromThePackingLimitToOneInAnExpandingBlock) {
    // FCC: 4 spheres per cube of side a, solid fraction 4 (pi d^3 / 6) / a^3 = 0.64.
    const double a = std::cbrt(4 * kPi / 6 / 0.64) * kD;
    std::vector<Vec3> base;
    const Vec3 basis[4] = {Vec3(0, 0, 0), Vec3(0.5, 0.5, 0), Vec3(0.5, 0, 0.5), Vec3(0, 0.5, 0.5)};
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j)
            for (int k = 0; k < 6; ++k)
                for (const Vec3& b : basis)
                    base.push_back(a * (Vec3(i, j, k) + b + Vec3(0.25, 0.25, 0.25)));
    const Vec3 block_centre = Vec3::Constant(3 * a);
    const auto n = static_cast<Eigen::Index>(base.size());
    const double v_s = kPi * kD * kD * kD / 6;
    const Eigen::VectorXd radii = Eigen::VectorXd::Constant(n, kR);

    for (VoidFractionModel model : {VoidFractionModel::kernel, VoidFractionModel::centre}) {
        // Each model on cells it is valid for (docs/scene.md, gas.void_fraction.model): kernel
        // for dx >= d (2 mm), centre for dx >= 3 d (4 mm: 2 mm cells would hold up to 14
        // centres, eps 0.08, below the floor). The grid is 24 mm wide, centred on the block.
        const bool kernel = model == VoidFractionModel::kernel;
        const double dx = kernel ? 2e-3 : 4e-3;
        const std::int64_t cells = kernel ? 12 : 6;
        GridShape grid;
        for (int ax = 0; ax < 3; ++ax)
            grid.cells[ax] = cells;
        grid.spacing = Vec3::Constant(dx);
        grid.origin = Vec3::Constant(-12e-3);
        const double v_cell = grid.cell_volume();
        const double h = std::max(kD, dx);  // the kernel's half-width, max(d, dx)
        std::vector<double> last;
        Eigen::Matrix3Xd last_x;
        for (int frame = 0; frame <= 200; ++frame) {
            const double s = 1 + 1.6 * frame / 200.0;
            Eigen::Matrix3Xd x(3, n);
            for (Eigen::Index p = 0; p < n; ++p)
                x.col(p) = (base[static_cast<std::size_t>(p)] - block_centre) * s;
            const std::vector<double> eps = void_fraction(grid, model, x, radii, kFloor);
            ASSERT_EQ(eps.size(), static_cast<std::size_t>(grid.count()));
            double solid = 0;
            for (double e : eps) {
                ASSERT_TRUE(std::isfinite(e) && e >= kFloor && e <= 1) << "frame " << frame;
                ASSERT_GT(e, kFloor) << "a cell at the floor, frame " << frame;
                solid += (1 - e) * v_cell;
                for (DragLaw law :
                     {DragLaw::gidaspow, DragLaw::di_felice, DragLaw::gidaspow_blended}) {
                    if (e >= 1) continue;  // gamma needs eps < 1 (a cell without particles)
                    DragInput in;
                    in.eps = e;
                    in.slip = 0.5;
                    const double gamma = particle_drag_coefficient(law, in);
                    ASSERT_TRUE(std::isfinite(gamma) && gamma > 0) << "eps " << e;
                }
            }
            EXPECT_NEAR(solid, static_cast<double>(n) * v_s, 1e-12 * static_cast<double>(n) * v_s)
                << "frame " << frame;
            if (kernel && frame > 0) {
                double moved = 0;  // sum over particles of |dx| + |dy| + |dz|
                for (Eigen::Index p = 0; p < n; ++p)
                    moved += (x.col(p) - last_x.col(p)).cwiseAbs().sum();
                const double bound = v_s / v_cell * moved / h;
                for (std::size_t c = 0; c < eps.size(); ++c)
                    ASSERT_LE(std::abs(eps[c] - last[c]), bound * (1 + 1e-9) + 1e-15)
                        << "cell " << c << " frame " << frame;
            }
            if (frame == 0 && kernel) {
                // The 2 x 2 x 2 cells at the grid's centre (cells 5 and 6 along each axis).
                for (int i = 5; i <= 6; ++i)
                    for (int j = 5; j <= 6; ++j)
                        for (int k = 5; k <= 6; ++k)
                            EXPECT_NEAR(eps[static_cast<std::size_t>(i + 12 * (j + 12 * k))], 0.36,
                                        0.02);
            }
            if (frame == 200) {
                for (double e : eps)
                    EXPECT_GT(e, 0.9) << core::option_name(model);
            }
            last = eps;
            last_x = x;
        }
    }
}

}  // namespace
}  // namespace granair::cfd
