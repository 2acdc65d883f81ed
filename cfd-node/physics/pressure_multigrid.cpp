#include "cfd-node/physics/pressure_multigrid.hpp"

#include <algorithm>
#include <cstdlib>

namespace granair::cfd {
namespace {

using Matrix = PressureMultigrid::Matrix;
using StorageIndex = PressureMultigrid::StorageIndex;

std::size_t at(std::int64_t i) {
    return static_cast<std::size_t>(i);
}

}  // namespace

std::vector<Eigen::Index> PressureMultigrid::level_sizes() const {
    std::vector<Eigen::Index> sizes;
    for (std::size_t l = 0; l < level_count_; ++l)
        sizes.push_back(levels_[l].a.rows());
    return sizes;
}

void PressureMultigrid::setup(const Eigen::Ref<const Matrix, Eigen::StandardCompressedFormat>& a) {
    m_isInitialized = true;
    level_count_ = 0;
    rows_ = a.rows();
    const std::int64_t count = cells_[0] * cells_[1] * cells_[2];
    if (a.rows() != a.cols() || count != a.rows() || cells_[0] < 1 || cells_[1] < 1 ||
        cells_[2] < 1) {
        info_ = Eigen::InvalidInput;
        return;
    }
    info_ = Eigen::Success;
    // Level 0: a copy of the matrix into the storage of the last compute() (same pattern: no
    // allocation).
    if (levels_.empty()) levels_.emplace_back();
    Level& top = levels_[0];
    top.cells = cells_;
    top.a.resize(a.rows(), a.cols());
    top.a.resizeNonZeros(a.nonZeros());
    std::copy(a.outerIndexPtr(), a.outerIndexPtr() + a.cols() + 1, top.a.outerIndexPtr());
    std::copy(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), top.a.innerIndexPtr());
    std::copy(a.valuePtr(), a.valuePtr() + a.nonZeros(), top.a.valuePtr());
    level_count_ = 1;
    for (;;) {
        Level& fine = levels_[level_count_ - 1];
        double strength[3];
        if (!scan(fine, coupled_, strength)) {
            info_ = Eigen::NumericalIssue;  // a diagonal entry <= 0: not positive (semi-)definite
            return;
        }
        if (fine.a.rows() <= coarsest_rows_) break;
        double strongest = 0;
        for (int ax = 0; ax < 3; ++ax)
            if (fine.cells[ax] > 1) strongest = std::max(strongest, strength[ax]);
        std::array<std::int64_t, 3> coarse_cells = fine.cells;
        bool coarsen[3];
        for (int ax = 0; ax < 3; ++ax) {
            coarsen[ax] = fine.cells[ax] > 1 && strongest > 0 && strength[ax] >= 0.5 * strongest;
            if (coarsen[ax]) coarse_cells[ax] = fine.cells[ax] / 2;
        }
        if (!coarsen[0] && !coarsen[1] && !coarsen[2]) break;

        fine.aggregate.assign(at(fine.a.rows()), -1);
        for (std::int64_t k = 0, c = 0; k < fine.cells[2]; ++k)
            for (std::int64_t j = 0; j < fine.cells[1]; ++j)
                for (std::int64_t i = 0; i < fine.cells[0]; ++i, ++c) {
                    if (!coupled_[at(c)]) continue;
                    const std::int64_t idx[3] = {i, j, k};
                    std::int64_t ci[3];
                    for (int ax = 0; ax < 3; ++ax)
                        ci[ax] =
                            coarsen[ax] ? std::min(idx[ax] / 2, coarse_cells[ax] - 1) : idx[ax];
                    fine.aggregate[at(c)] = static_cast<StorageIndex>(
                        ci[0] + coarse_cells[0] * (ci[1] + coarse_cells[1] * ci[2]));
                }
        if (levels_.size() == level_count_) levels_.emplace_back();
        Level& coarse = levels_[level_count_];  // a deque: `fine` stays valid
        coarse.cells = coarse_cells;
        galerkin(fine, coarse_cells[0] * coarse_cells[1] * coarse_cells[2], coarse.a);
        ++level_count_;
    }
    for (std::size_t l = 0; l < level_count_; ++l) {
        levels_[l].b.resize(levels_[l].a.rows());
        levels_[l].x.resize(levels_[l].a.rows());
    }
    levels_[level_count_ - 1].aggregate.clear();
    // A tiny diagonal shift (relative 1e-10): a semi-definite coarsest matrix (a closed, unpinned
    // fluid region: its constant is a null vector) then still factors with positive pivots. The
    // residual of a compatible system has no component along that null vector, and elsewhere
    // the shift is far below what a preconditioner notices.
    coarsest_matrix_ = levels_[level_count_ - 1].a;
    const Level& last = levels_[level_count_ - 1];
    for (Eigen::Index c = 0; c < coarsest_matrix_.rows(); ++c)
        coarsest_matrix_.valuePtr()[last.diag_position[at(c)]] *= 1 + 1e-10;
    coarsest_.compute(coarsest_matrix_);
    if (coarsest_.info() != Eigen::Success) info_ = coarsest_.info();
}

bool PressureMultigrid::scan(Level& l, std::vector<char>& coupled, double strength[3]) const {
    const Eigen::Index n = l.a.rows();
    const std::int64_t n0 = l.cells[0], n01 = l.cells[0] * l.cells[1];
    const StorageIndex* outer = l.a.outerIndexPtr();
    const StorageIndex* inner = l.a.innerIndexPtr();
    const double* value = l.a.valuePtr();
    l.inv_diag.resize(n);
    l.diag_position.resize(at(n));
    coupled.assign(at(n), 0);
    std::int64_t links[3] = {0, 0, 0};
    for (int ax = 0; ax < 3; ++ax)
        strength[ax] = 0;
    for (Eigen::Index c = 0; c < n; ++c) {
        double diag = 0;
        for (StorageIndex k = outer[c]; k < outer[c + 1]; ++k) {
            // The link's axis from the index distance (wrap-around links included): < n0
            // along x, < n0 n1 along y, else z.
            const std::int64_t d = std::abs(static_cast<std::int64_t>(inner[k]) - c);
            if (d == 0) {
                diag = value[k];
                l.diag_position[at(c)] = k;
            } else if (value[k] != 0) {
                coupled[at(c)] = 1;
                const int axis = d < n0 ? 0 : d < n01 ? 1 : 2;
                strength[axis] += std::abs(value[k]);
                ++links[axis];
            }
        }
        if (!(diag > 0)) return false;
        l.inv_diag[c] = 1 / diag;
    }
    for (int ax = 0; ax < 3; ++ax)
        if (links[ax] > 0) strength[ax] /= static_cast<double>(links[ax]);
    return true;
}

// A_c = P^T A P for the piecewise-constant P of fine.aggregate: A_c(I, J) = the sum of a_ij
// over i in I, j in J, accumulated column by column (Gustavson) straight into compressed
// storage, with the indices of each column sorted. An aggregate whose coarse diagonal vanishes
// (no rows, or a closed group of rows with no link outside and no Dirichlet part: for a
// compatible system its right side is then 0) gets a positive diagonal, the sum of its rows'
// (1 if none), so that A_c stays positive definite and the aggregate inert.
void PressureMultigrid::galerkin(const Level& fine, Eigen::Index coarse_rows, Matrix& coarse) {
    const Eigen::Index n = fine.a.rows(), nc = coarse_rows;
    // Rows of each aggregate (counting sort).
    members_start_.assign(at(nc) + 1, 0);
    for (StorageIndex agg : fine.aggregate)
        if (agg >= 0) ++members_start_[at(agg) + 1];
    for (Eigen::Index c = 0; c < nc; ++c)
        members_start_[at(c) + 1] += members_start_[at(c)];
    members_.resize(at(members_start_.back()));
    next_.assign(members_start_.begin(), members_start_.end() - 1);
    for (Eigen::Index i = 0; i < n; ++i) {
        const StorageIndex agg = fine.aggregate[at(i)];
        if (agg >= 0) members_[at(next_[at(agg)]++)] = static_cast<StorageIndex>(i);
    }
    const StorageIndex* outer = fine.a.outerIndexPtr();
    const StorageIndex* inner = fine.a.innerIndexPtr();
    const double* value = fine.a.valuePtr();
    sum_.assign(at(nc), 0.0);
    mark_.assign(at(nc), -1);
    coarse.resize(nc, nc);
    // Entries: at most those of the fine rows, and at least one per coarse row.
    coarse.reserve(std::min(fine.a.nonZeros(),
                            fine.a.nonZeros() * nc / std::max<Eigen::Index>(n, 1) + 2 * nc) +
                   nc);
    for (Eigen::Index cj = 0; cj < nc; ++cj) {
        const auto col = static_cast<StorageIndex>(cj);
        touched_.clear();
        double own_diag = 0;  // sum of the aggregate's fine diagonal entries
        for (StorageIndex m = members_start_[at(cj)]; m < members_start_[at(cj) + 1]; ++m) {
            const StorageIndex j = members_[at(m)];
            own_diag += value[fine.diag_position[at(j)]];
            for (StorageIndex k = outer[j]; k < outer[j + 1]; ++k) {
                const StorageIndex ci = fine.aggregate[at(inner[k])];
                if (ci < 0) continue;
                if (mark_[at(ci)] != col) {
                    mark_[at(ci)] = col;
                    sum_[at(ci)] = 0;
                    touched_.push_back(ci);
                }
                sum_[at(ci)] += value[k];
            }
        }
        if (mark_[at(cj)] != col) {
            mark_[at(cj)] = col;
            sum_[at(cj)] = 0;
            touched_.push_back(col);
        }
        double& diag = sum_[at(cj)];
        if (diag <= 1e-12 * own_diag) diag = own_diag > 0 ? own_diag : 1.0;
        std::sort(touched_.begin(), touched_.end());
        coarse.startVec(cj);
        for (StorageIndex ci : touched_)
            coarse.insertBack(ci, col) = sum_[at(ci)];
    }
    coarse.finalize();
}

void PressureMultigrid::apply(const Vector& b, Vector& x) const {
    if (info_ != Eigen::Success || level_count_ == 0) {
        x = b;
        return;
    }
    cycle(0, b, x);
}

void PressureMultigrid::cycle(std::size_t level, const Vector& b, Vector& x) const {
    if (level + 1 == level_count_) {
        x = coarsest_.solve(b);
        return;
    }
    const Level& l = levels_[level];
    const Level& c = levels_[level + 1];
    const StorageIndex* outer = l.a.outerIndexPtr();
    const StorageIndex* inner = l.a.innerIndexPtr();
    const StorageIndex* diag = l.diag_position.data();
    const double* value = l.a.valuePtr();
    const Eigen::Index n = l.a.cols();
    // Forward Gauss-Seidel sweep from x = 0: row i meets only the x_j, j < i, already relaxed
    // (column i of the symmetric A is row i, its indices sorted, the diagonal at diag[i]).
    for (Eigen::Index i = 0; i < n; ++i) {
        double s = b[i];
        for (StorageIndex k = outer[i]; k < diag[i]; ++k)
            s -= value[k] * x[inner[k]];
        x[i] = s * l.inv_diag[i];
    }
    // Its residual b - A x is -(strictly upper part of A) x, as row i was satisfied with the
    // x_j, j > i, still 0. Restricted: b_c = P^T r.
    c.b.setZero();
    for (Eigen::Index i = 0; i < n; ++i) {
        const StorageIndex agg = l.aggregate[at(i)];
        if (agg < 0) continue;
        double r = 0;
        for (StorageIndex k = diag[i] + 1; k < outer[i + 1]; ++k)
            r -= value[k] * x[inner[k]];
        c.b[agg] += r;
    }
    cycle(level + 1, c.b, c.x);
    for (Eigen::Index i = 0; i < n; ++i) {
        const StorageIndex agg = l.aggregate[at(i)];
        if (agg >= 0) x[i] += kCoarseScale * c.x[agg];
    }
    // Backward sweep: the adjoint of the forward one.
    for (Eigen::Index i = n - 1; i >= 0; --i) {
        double s = b[i];
        for (StorageIndex k = outer[i]; k < outer[i + 1]; ++k)
            s -= value[k] * x[inner[k]];
        x[i] += s * l.inv_diag[i];
    }
}

}  // namespace granair::cfd
