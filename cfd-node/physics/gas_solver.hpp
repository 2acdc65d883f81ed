#pragma once
// GasSolver: the volume-averaged, incompressible gas equations (11)-(12) of the die-filling
// paper (Yao et al. 2018, docs/references.md) on a uniform staggered (MAC) grid, with the
// momentum exchange f of eq. (13) given per cell.
//
//   d(eps)/dt + div(eps u) = 0                                                      (11)
//   eps rho (du/dt + u.grad u) = -eps grad p - f + div(eps tau) + eps rho g         (12)
//   f = beta (u - v_s)  (N m^-3; beta >= 0 in kg m^-3 s^-1, v_s the particle velocity, m/s)
//
// Units SI: u, v_s m/s; p Pa (the full pressure, including the hydrostatic part); rho kg/m^3;
// mu Pa s; eps dimensionless in (0, 1]. (12) is (11) subtracted from the conservative form.
//
// Grid (core::GridShape, cell (i,j,k) = index i + n0*(j + n1*k)): p, eps, beta, v_s at cell
// centres; the normal velocity u_a on the faces normal to axis a. Face array of axis a has
// (n_a + 1) x n_b x n_c entries, index i_a + (n_a+1)*(...) with the same i-fastest ordering (for
// a = 0: i + (n0+1)*(j + n1*k)); face i_a lies between cells i_a - 1 and i_a. On a periodic axis
// face n_a is face 0 (the array entry is kept equal to it).
// Face values: eps_f, beta_f = mean of the two cells (a boundary face: its cell); v_s,f the
// beta-weighted mean, so beta_f v_s,f = mean of beta v_s (momentum exchanged as the cells give it).
//
// One step dt (projection, non-incremental: p is the full pressure):
//  1. predictor, per active face, with A = eps_f rho/dt + beta_f + chi_f:
//       A u* = eps_f rho/dt u^n + eps_f rho (g - u.grad u) + mu div(eps grad u)
//              + beta_f v_s,f + chi_f u_wall
//     (chi_f: the IBM penalty of the blended forcing below, 0 otherwise);
//     advection explicit, first-order upwind (non-conservative form); viscous term explicit,
//     as mu div(eps grad u_a) (the part of div(eps tau) that remains for div u = 0 and uniform
//     eps; the transpose and bulk terms are omitted); exchange and IBM penalty implicit.
//  2. pressure: div(eps_f^2/A grad p) = div(eps_f u*) + (eps^{n+1} - eps^n)/dt, solved by
//     Eigen's ConjugateGradient to `pressure_tolerance` (relative, ||r||/||b||), from the last
//     step's p, preconditioned by (options.pressure_preconditioner):
//       multigrid (default): one V-cycle of an aggregation multigrid (pressure_multigrid.hpp:
//         2x2x2 cell aggregates, Galerkin coarse matrices, symmetric Gauss-Seidel); CG
//         iterations nearly independent of the grid;
//       incomplete_cholesky: Eigen's IncompleteCholesky; iterations double per grid
//         refinement.
//     The matrix and the preconditioner are rebuilt whenever the faces are (eps, beta, walls
//     or dt changed); bench/gas_solver.md has the iterations and the cost of both.
//  3. correction u = u* - (eps_f/A) grad p, so div(eps_f u) + (eps^{n+1} - eps^n)/dt = 0 to the
//     solver tolerance (continuity_residual()).
// Continuity (options.continuity): the d(eps)/dt above is
//  void_fraction_rate (default): (eps^{n+1} - eps^n)/dt from the particles' eps fields, so
//    div(eps_f u) + d(eps)/dt = 0 holds to the solver tolerance against those fields;
//  solids_flux: div(s_f) (the particles' continuity, d(1 - eps)/dt = -div(s)), s_f the
//    particles' volume flux through the face, the mean of (1 - eps) v_solid of the two cells
//    (set_solids_velocity; a covered face: (1 - eps_f) u_wall, as the gas inside a wall moves
//    with it; a domain face: its cell's at an outlet, 0 elsewhere). Then gas and particle
//    volume are conserved together, div(eps_f u + s_f) = 0: a bed moving rigidly with a wall
//    carries the gas along exactly (u = v, p = 0), which the kernel eps fields, translating
//    against the central eps_f, do not give near a moving wall. The particles' eps then
//    follows the solids flux only to the discretisation error.
// Void fraction: set_void_fraction() gives eps at the end of the next advance(); over its
// substeps eps moves linearly, and eps_f uses the end value throughout (so the matrix is built
// once per advance and the continuity holds per substep and over the whole interval).
//
// Boundaries per domain face (0..5 = x-, x+, y-, y+, z-, z+):
//  wall: no slip, u = wall_velocity (tangential components; the normal one is 0), ghost cells.
//  inlet: superficial velocity into the domain = speed (or profile(x) at the face centre): the
//         flux eps_f u per unit area, so the gas on the face moves at speed / eps of its cell
//         (a particle-free inlet cell: speed itself); the tangential velocity 0.
//  outlet: p = pressure on the face (Dirichlet at h/2), zero normal gradient of velocity.
//  periodic: both faces of the axis must be periodic.
// Without an outlet the pressure is fixed up to a constant: the first cell with an open face gets
// its diagonal doubled (an extra link to p = 0), which leaves the solution exact for a compatible
// right side (net inflow = -d/dt of the total eps; then that cell's p is 0); an incompatible one
// shows up as a mass source in that cell (continuity_residual()).
//
// Immersed walls (SDF-IBM): each face centre x gets phi(x) = min over the walls (their union)
// and the solid fraction alpha = clamp(0.5 - phi/h, 0, 1), h = the cell extent along grad phi
// (sum_a |n_a| h_a): the fraction of a cell-sized segment along the normal that lies in the
// solid. The wall velocity is that of the nearest wall. The walls are evaluated at time() when
// advance() starts (every advance while any are set). Two forcings (options.immersed_forcing):
//  sharp (default): faces with phi <= 0 are covered: u = u_wall, fixed (no flow through them, no
//    pressure correction). A fluid face whose stencil reaches a covered face uses a ghost value
//    that puts u_wall at the interpolated wall position (linear in phi, at least half way to
//    the covered face): second order where the wall lies at least h/2 from the fluid face (a
//    wall on cell faces, as in the grid-aligned case), first order where it is closer.
//  blended: alpha = 1 faces are covered; 0 < alpha < 1 gets an implicit penalty
//    chi = (eps_f rho/dt) alpha/(1-alpha) in A, which for beta = 0 is exactly direct forcing
//    u = (1-alpha) u_fluid + alpha u_wall and enters the pressure equation, so (11) stays exact;
//    first order, and its steady state depends on dt.
// Cells whose faces are all fixed get p = 0 and are left out of the continuity.
// Sealed regions: the open cells that no outlet reaches through interior faces (the whole gas in
// a closed box; a pocket enclosed by immersed walls). Each is pinned at its lowest cell (a link
// to p = 0 that fixes its constant). Incompressible gas there has a solution only if the walls
// and the particles leave its volume unchanged: advance() throws core::Error, naming the region
// and the rate, when they do not (beyond round-off), and takes the round-off out otherwise.
//
// Time step (explicit advection and diffusion): max_dt() = 1 / (X/cfl + Y) with
//   X = max over cells of sum_a max(|u_a| on the cell's two a-faces) / h_a   (CFL, cfl = 0.5)
//   Y = 2 nu sum_a 1/h_a^2 * eps_max/eps_min                       (viscous: nu dt/h^2 <= 1/6)
// so that X dt + Y dt <= 1 keeps the explicit update positive with both limits active.
// advance(T) takes n = ceil(T / max_dt()) equal substeps (dt = T/n, at most max_dt()).
//
// Call order: construct; optionally set_immersed_walls, reset_void_fraction, set_exchange;
// then per coupling interval: set_void_fraction(eps at t + T), set_exchange(...), advance(T);
// read velocity(), pressure(), pressure_gradient(), momentum_source().
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include "cfd-node/physics/pressure_multigrid.hpp"
#include "common/core/grid.hpp"
#include "common/core/model_options.hpp"
#include "common/geometry/sdf.hpp"

namespace granair::cfd {

using core::GridShape;
using core::Vec3;

enum class BoundaryType { wall, inlet, outlet, periodic };

// How immersed walls act on the gas (header comment, "Immersed walls").
using core::ImmersedForcing;

// The d(eps)/dt of the continuity equation (header comment, "Continuity").
using core::ContinuityForm;

// The preconditioner of the pressure CG (header comment, step 2). Both give the same p to the
// tolerance; multigrid is the faster from about 10^3 cells on, and as fast below (where it is a
// direct solve); bench/gas_solver.md has the figures.
enum class PressurePreconditioner { incomplete_cholesky, multigrid };

struct BoundaryCondition {
    BoundaryType type = BoundaryType::wall;
    Vec3 wall_velocity = Vec3::Zero();           // wall: m/s (tangential part used)
    double speed = 0;                            // inlet: m/s into the domain, superficial
    std::function<double(const Vec3&)> profile;  // inlet: m/s at a face centre; overrides speed
    double pressure = 0;                         // outlet: Pa
    // inlet: a factor in time t (s) on speed or profile; empty: 1. The gas takes it at the
    // midpoint of each advance() (the inflow of an interval is then its integral where the
    // factor is linear over the interval).
    std::function<double(double)> ramp;

    static BoundaryCondition wall(const Vec3& velocity = Vec3::Zero());
    static BoundaryCondition inlet(double speed);
    static BoundaryCondition inlet(std::function<double(const Vec3&)> profile);
    // An inlet on domain face `face` (0..5) whose speed is a product of parabolas across the
    // face, 0 on its edges, along each tangential axis that is not periodic (uniform along a
    // periodic one): the developed laminar profile of a channel, and close to a duct's. Scaled
    // so that its mean over the face centres of `grid` is mean_speed (the inflow is exactly
    // mean_speed x area): per axis 3/2 (1 - s^2) / (1 + 1/(2 n^2)), s in [-1, 1] across the
    // face and n its cells (1 + 1/(2 n^2) is the mean of 3/2 (1 - s^2) at cell midpoints).
    static BoundaryCondition parabolic_inlet(const GridShape& grid, int face, double mean_speed,
                                             const std::array<bool, 3>& periodic_axes);
    static BoundaryCondition outlet(double pressure = 0);
    static BoundaryCondition periodic();
};

struct GasSolverOptions {
    double density = 1.2;               // kg/m^3
    double viscosity = 1.8e-5;          // Pa s
    Vec3 gravity{0, 0, -9.81};          // m/s^2
    double cfl = 0.5;                   // |u| dt / h <= cfl
    double pressure_tolerance = 1e-10;  // relative residual of the pressure solve
    int max_pressure_iterations = 5000;
    PressurePreconditioner pressure_preconditioner = PressurePreconditioner::multigrid;
    std::array<BoundaryCondition, 6> boundaries{};  // x-, x+, y-, y+, z-, z+ (default: walls)
    ImmersedForcing immersed_forcing = ImmersedForcing::sharp;
    ContinuityForm continuity = ContinuityForm::void_fraction_rate;
};

// A wall inside the grid. velocity(x, t) (m/s); empty: the SDF's own velocity_at(x, t).
// Pass a constant velocity as a Vec3, not an Eigen expression such as Vec3::Zero() (that one
// converts to both Vec3 and std::function, which is ambiguous).
struct ImmersedWall {
    geometry::Sdf sdf;
    std::function<Vec3(const Vec3&, double)> velocity;

    explicit ImmersedWall(geometry::Sdf s) : sdf(std::move(s)) {}
    ImmersedWall(geometry::Sdf s, const Vec3& v)
        : sdf(std::move(s)), velocity([v](const Vec3&, double) { return v; }) {}
    ImmersedWall(geometry::Sdf s, std::function<Vec3(const Vec3&, double)> v)
        : sdf(std::move(s)), velocity(std::move(v)) {}
};

struct PressureSolveInfo {
    int iterations = 0;
    double relative_residual = 0;  // ||M p - b|| / ||b|| (Eigen's error())
    double rhs_norm = 0;           // ||b||_2 (s^-1): the continuity residual is <= tol * this
};

class GasSolver {
  public:
    GasSolver(const GridShape& grid, const GasSolverOptions& options);

    // eps per cell (count()), in (0, 1]: the value at the end of the next advance().
    void set_void_fraction(const std::vector<double>& eps);
    // eps now and at the end of the next advance() (no d(eps)/dt): the initial state.
    void reset_void_fraction(const std::vector<double>& eps);
    // beta per cell (kg m^-3 s^-1, >= 0) and v_s (3 per cell, m/s), constant over advance().
    void set_exchange(const std::vector<double>& beta,
                      const std::vector<double>& particle_velocity);
    void set_immersed_walls(std::vector<ImmersedWall> walls);
    // The particles' volume-weighted velocity per cell (3 per cell, m/s; 0 where none), for
    // ContinuityForm::solids_flux; constant over advance().
    void set_solids_velocity(const std::vector<double>& velocity);

    double max_dt() const;
    // Advances by `interval` (s) in substeps() equal steps; returns their number.
    int advance(double interval);
    // state_io.cpp: the fields the next step reads, as bytes (a checkpoint), and back into a
    // solver built from the same grid and options: it then runs on bit for bit. restore_state
    // throws core::InputError for a state of another format or grid.
    std::string save_state() const;
    void restore_state(const std::string& bytes);

    const GridShape& grid() const { return grid_; }
    double time() const { return time_; }
    int substeps() const { return substeps_; }
    std::vector<double> velocity() const;  // 3 per cell, mean of the two faces (m/s)
    const std::vector<double>& pressure() const { return p_; }  // Pa, per cell
    std::vector<double> pressure_gradient() const;  // 3 per cell (Pa/m), mean of face gradients
    const std::vector<double>& void_fraction() const { return eps_; }
    const std::vector<double>& face_velocity(int axis) const { return u_[axis]; }
    // Last substep: sum over faces of beta_f (u_f - v_s,f) V_f e_axis (N); V_f = cell volume,
    // half at domain boundary faces. The gas loses this momentum per second: it equals the
    // drag on the particles (f of eq. 13 integrated), up to the face averaging of u.
    const Vec3& momentum_source() const { return momentum_source_; }
    const PressureSolveInfo& last_solve() const { return solve_info_; }
    const GasSolverOptions& options() const { return opt_; }
    // Last substep: max over cells of |(eps^{n+1} - eps^n)/dt + div(eps_f u)| (s^-1).
    double continuity_residual() const { return continuity_residual_; }

  private:
    enum class FaceKind : std::uint8_t { interior, outlet, fixed, alias };
    struct Neighbour {
        std::int64_t index;  // face index, or -1: ghost = factor * u_here + add
        double factor;
        double add;
    };

    std::int64_t face_count(int a) const;
    std::int64_t face_index(int a, std::int64_t i, std::int64_t j, std::int64_t k) const;
    std::int64_t cell_index(std::int64_t i, std::int64_t j, std::int64_t k) const;
    Neighbour neighbour(int a, const std::int64_t idx[3], int b, int s) const;
    Vec3 face_centre(int a, const std::int64_t idx[3]) const;
    // state_io.cpp: one walk over the saved fields for both directions (io(x) writes or reads x).
    template <class IO>
    void state_io(IO& io);
    void update_faces(double dt);  // face kinds, eps_f, beta_f, v_s,f, alpha, A, matrix
    void step(double dt, const std::vector<double>& eps_old, const std::vector<double>& eps_new);
    double divergence(std::int64_t cell, const std::array<std::vector<double>, 3>& u) const;
    double divergence_of(std::int64_t cell, const std::array<std::vector<double>, 3>& flux) const;
    // sum over the cell's faces of flux(axis, face) out of it, over h: the divergence.
    template <class Flux>
    double face_divergence(std::int64_t cell, Flux&& flux) const {
        const std::int64_t i = cell % n_[0], j = (cell / n_[0]) % n_[1], k = cell / (n_[0] * n_[1]);
        double div = 0;
        for (int a = 0; a < 3; ++a) {
            std::int64_t hi[3] = {i, j, k};
            hi[a] += 1;
            div += (flux(a, face_index(a, hi[0], hi[1], hi[2])) - flux(a, face_index(a, i, j, k))) /
                   h_[a];
        }
        return div;
    }
    // d(eps)/dt of cell c over a step dt (header, "Continuity").
    double eps_rate(std::int64_t cell, double dt, const std::vector<double>& eps_old,
                    const std::vector<double>& eps_new) const;
    // The two cells beside face idx of axis a (the same cell twice for a boundary face; across
    // the wrap on a periodic axis).
    std::array<std::int64_t, 2> cells_beside(int a, const std::int64_t* idx) const;
    void sync_periodic();
    // Calls fn(idx, f) for every face normal to axis a (idx = its (i, j, k), i fastest; f = its
    // index in the face arrays of axis a).
    template <class Fn>
    void for_each_face(int a, Fn&& fn) {
        const std::int64_t d[3] = {n_[0] + (a == 0), n_[1] + (a == 1), n_[2] + (a == 2)};
        for (std::int64_t k = 0; k < d[2]; ++k)
            for (std::int64_t j = 0; j < d[1]; ++j)
                for (std::int64_t i = 0; i < d[0]; ++i) {
                    const std::int64_t idx[3] = {i, j, k};
                    fn(idx, i + d[0] * (j + d[1] * k));
                }
    }

    GridShape grid_;
    GasSolverOptions opt_;
    std::int64_t n_[3];
    double h_[3];
    bool periodic_[3];
    bool has_outlet_ = false;
    double time_ = 0;
    double inlet_time_ = 0;  // s: when the inlets' ramps are evaluated (the advance's midpoint)
    int substeps_ = 0;

    std::vector<double> p_, eps_, eps_next_, beta_, vs_, vsolid_;
    std::array<std::vector<double>, 3> u_, ustar_, eps_f_, beta_f_, vs_f_, alpha_, phi_, uwall_,
        a_f_, solids_flux_;
    std::array<std::vector<FaceKind>, 3> kind_;
    std::vector<ImmersedWall> walls_;

    bool dirty_ = true;
    double matrix_dt_ = -1;
    Eigen::SparseMatrix<double> matrix_;
    Eigen::VectorXd pin_rhs_;  // the Dirichlet (outlet) part of the right side
    std::vector<char> open_;   // per cell: has a face the pressure acts on
    // The gas regions that no outlet reaches: the open cells connected through interior faces
    // (found from the matrix at each build). Each is pinned at its first cell, and at each solve
    // the gas volume it must gain or lose is checked (incompressible gas cannot).
    struct SealedRegion {
        std::vector<std::int64_t> cells;  // cells[0], the lowest, is pinned
    };
    std::vector<SealedRegion> sealed_;
    void find_sealed_regions(const std::vector<char>& outlet_cell);
    // Refuses a region whose gas must change volume; takes the round-off out of the others.
    void check_sealed_regions(Eigen::VectorXd& b) const;
    // One of the two is used (options.pressure_preconditioner).
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                             Eigen::IncompleteCholesky<double>>
        cg_ic_;
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                             PressureMultigrid>
        cg_mg_;
    PressureSolveInfo solve_info_;
    Vec3 momentum_source_ = Vec3::Zero();
    double continuity_residual_ = 0;
};

}  // namespace granair::cfd
