#include "cfd-node/physics/void_fraction.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/core/check.hpp"

namespace granair::cfd {
namespace {

void check_grid(const GridShape& grid) {
    for (int a = 0; a < 3; ++a) {
        core::check(grid.cells[a] > 0, "void fraction: the grid needs cells along every axis, got ",
                    grid.cells[a], " along axis ", a);
        core::check(std::isfinite(grid.spacing[a]) && grid.spacing[a] > 0,
                    "void fraction: grid spacing must be positive, got ", grid.spacing[a],
                    " m along axis ", a);
    }
}

// int_{-inf}^{s} of the tent kernel (1 - |s|/h)_+ / h.
double tent_cdf(double s, double h) {
    if (s <= -h) return 0;
    if (s >= h) return 1;
    if (s <= 0) return (s + h) * (s + h) / (2 * h * h);
    return 1 - (h - s) * (h - s) / (2 * h * h);
}

struct AxisWeights {
    std::int64_t first = 0;  // first cell index along the axis
    std::vector<double> w;   // renormalised weights of cells first, first + 1, ...
};

// The tent's cell weights along one axis for centre coordinate x (inside the grid).
AxisWeights axis_weights(const GridShape& grid, int a, double x, double h) {
    const double dx = grid.spacing[a];
    const double o = grid.origin[a];
    const std::int64_t n = grid.cells[a];
    const auto lo =
        std::clamp(static_cast<std::int64_t>(std::floor((x - h - o) / dx)), std::int64_t{0}, n - 1);
    const auto hi =
        std::clamp(static_cast<std::int64_t>(std::floor((x + h - o) / dx)), std::int64_t{0}, n - 1);
    AxisWeights out;
    out.first = lo;
    double sum = 0;
    for (std::int64_t i = lo; i <= hi; ++i) {
        const double x_lo = o + static_cast<double>(i) * dx;
        const double w = tent_cdf(x_lo + dx - x, h) - tent_cdf(x_lo - x, h);
        out.w.push_back(w);
        sum += w;
    }
    // sum > 0: the cell holding x always gets a positive share of the kernel.
    GRANAIR_ASSERT(sum > 0);
    for (double& w : out.w)
        w /= sum;
    return out;
}

}  // namespace

ParticleCellWeights cell_weights(const GridShape& grid, VoidFractionModel model,
                                 const Eigen::Matrix3Xd& centres, const Eigen::VectorXd& radii) {
    check_grid(grid);
    core::check(centres.cols() == radii.size(), "void fraction: ", centres.cols(),
                " particle centres but ", radii.size(), " radii");
    ParticleCellWeights out;
    out.cell_count = grid.count();
    out.offset.reserve(static_cast<std::size_t>(centres.cols()) + 1);
    out.offset.push_back(0);
    for (Eigen::Index p = 0; p < centres.cols(); ++p) {
        const double r = radii[p];
        core::check(std::isfinite(r) && r > 0,
                    "void fraction: particle radii must be positive, got ", r, " m for particle ",
                    p);
        const core::Vec3 x = centres.col(p);
        const std::int64_t home = grid.locate(x);
        if (home >= 0) {
            if (model == VoidFractionModel::centre) {
                out.cell.push_back(home);
                out.weight.push_back(1.0);
            } else {
                AxisWeights w[3];
                for (int a = 0; a < 3; ++a)
                    w[a] = axis_weights(grid, a, x[a], std::max(2 * r, grid.spacing[a]));
                for (std::size_t k = 0; k < w[2].w.size(); ++k)
                    for (std::size_t j = 0; j < w[1].w.size(); ++j)
                        for (std::size_t i = 0; i < w[0].w.size(); ++i) {
                            const std::int64_t ci = w[0].first + static_cast<std::int64_t>(i);
                            const std::int64_t cj = w[1].first + static_cast<std::int64_t>(j);
                            const std::int64_t ck = w[2].first + static_cast<std::int64_t>(k);
                            const double wt = w[0].w[i] * w[1].w[j] * w[2].w[k];
                            if (wt == 0) continue;
                            out.cell.push_back(ci + grid.cells[0] * (cj + grid.cells[1] * ck));
                            out.weight.push_back(wt);
                        }
            }
        }
        out.offset.push_back(static_cast<std::int64_t>(out.cell.size()));
    }
    return out;
}

std::vector<double> deposit(const ParticleCellWeights& weights,
                            const Eigen::Ref<const Eigen::MatrixXd>& values) {
    core::check(values.cols() == weights.particle_count(), "deposit: ", values.cols(),
                " particle values for ", weights.particle_count(), " particles");
    const auto m = static_cast<std::size_t>(values.rows());
    std::vector<double> out(m * static_cast<std::size_t>(weights.cell_count), 0.0);
    for (Eigen::Index p = 0; p < values.cols(); ++p) {
        const auto begin = static_cast<std::size_t>(weights.offset[static_cast<std::size_t>(p)]);
        const auto end = static_cast<std::size_t>(weights.offset[static_cast<std::size_t>(p) + 1]);
        for (std::size_t e = begin; e < end; ++e) {
            const auto c = static_cast<std::size_t>(weights.cell[e]);
            for (std::size_t r = 0; r < m; ++r)
                out[m * c + r] += weights.weight[e] * values(static_cast<Eigen::Index>(r), p);
        }
    }
    return out;
}

Eigen::MatrixXd interpolate(const ParticleCellWeights& weights, const std::vector<double>& field,
                            int components, double outside) {
    core::check(components > 0, "interpolate: components must be positive, got ", components);
    const auto m = static_cast<std::size_t>(components);
    core::check(field.size() == m * static_cast<std::size_t>(weights.cell_count),
                "interpolate: ", field.size(), " field values for ", weights.cell_count,
                " cells x ", components, " components");
    const std::int64_t n = weights.particle_count();
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(components, n);
    for (std::int64_t p = 0; p < n; ++p) {
        const auto begin = static_cast<std::size_t>(weights.offset[static_cast<std::size_t>(p)]);
        const auto end = static_cast<std::size_t>(weights.offset[static_cast<std::size_t>(p) + 1]);
        if (begin == end) {
            out.col(p).setConstant(outside);
            continue;
        }
        for (std::size_t e = begin; e < end; ++e) {
            const auto c = static_cast<std::size_t>(weights.cell[e]);
            for (std::size_t r = 0; r < m; ++r)
                out(static_cast<Eigen::Index>(r), p) += weights.weight[e] * field[m * c + r];
        }
    }
    return out;
}

std::vector<double> void_fraction(const GridShape& grid, VoidFractionModel model,
                                  const Eigen::Matrix3Xd& centres, const Eigen::VectorXd& radii,
                                  double floor, const std::vector<double>* solid_fraction) {
    core::check(floor > 0 && floor < 1, "void fraction: the floor must be in (0, 1), got ", floor);
    const ParticleCellWeights w = cell_weights(grid, model, centres, radii);
    const auto cells = static_cast<std::size_t>(grid.count());
    if (solid_fraction != nullptr)
        core::check(solid_fraction->size() == cells, "void fraction: ", solid_fraction->size(),
                    " wall solid fractions for ", cells, " cells");
    const Eigen::RowVectorXd volume =
        (4.0 / 3.0 * std::numbers::pi * radii.array().cube()).matrix().transpose();
    std::vector<double> eps = deposit(w, volume);
    const double v_cell = grid.cell_volume();
    for (std::size_t c = 0; c < cells; ++c) {
        double wall = 0;
        if (solid_fraction != nullptr) {
            wall = (*solid_fraction)[c];
            core::check(wall >= 0 && wall <= 1,
                        "void fraction: wall solid fraction must be in [0, 1], got ", wall,
                        " in cell ", c);
        }
        eps[c] = std::max(floor, 1 - eps[c] / v_cell - wall);
    }
    return eps;
}

}  // namespace granair::cfd
