#pragma once
// ParticleCoupling: the CFD side of the two-way gas-particle coupling (eq. 7-13 of the
// die-filling paper, docs/references.md), between a particle state (from the DEM) and the
// GasSolver. Once per coupling interval:
//
//  1. map_particles(particles, u): with the particle-cell weights w_pc of void_fraction.hpp,
//     times the cells' open fraction (1 - alpha_c) and renormalised to sum 1 per particle where
//     walls are set, so a particle beside a wall puts its volume into the part of the cells
//     outside it (one set for everything below, so that deposit and interpolation are exact
//     transposes):
//       e_c      = max(floor, 1 - (sum_p w_pc V_p) / (V_c (1 - alpha_c))): the gas fraction of
//                  the part of the cell outside the walls (1 where alpha_c = 1);
//       eps_c    = (1 - alpha_c) e_c + alpha_c e_n, with e_n the mean e of the face neighbours
//                  weighted by their open fraction (1 - alpha) (e_n = e_c where all are
//                  covered): the covered part counts as gas at the packing beside the wall;
//       gamma_p  = beta(eps_c(p), |u_p - v_p|) V_p / (1 - eps_c(p))  (drag.hpp, kg/s), with
//                  eps_c(p) the eps of the cell holding the particle's centre (eq. 7-8 use the
//                  particle's cell) and u_p = sum_c w_pc u_c the gas velocity interpolated to
//                  it;
//       beta_c   = sum_p w_pc gamma_p / V_c               (kg m^-3 s^-1, the implicit exchange)
//       v_s,c    = sum_p w_pc gamma_p v_p / (beta_c V_c)  (m/s; 0 where beta_c = 0).
//     alpha_c is the immersed walls' solid fraction of the cell (set_solid_fraction, from
//     cell_solid_fraction below): eps is the gas fraction of the cell's part outside the walls,
//     which is what the drag law's packing sees and what the gas equations use there (the walls
//     themselves act on the gas through the GasSolver's immersed forcing, not through eps, so
//     their motion is not counted twice in the continuity equation). The GasSolver lets the gas
//     inside a moving wall move with it (its covered faces hold the wall's velocity and carry
//     the open cell's eps), so the covered part of a cell holds gas at that eps, and the blend
//     keeps eps continuous in time as a wall moves through a packed bed. Without it a cell
//     nearly covered has a sliver of open volume whose e goes to the floor or towards 1 (the
//     loose packing right at a wall), and the whole cell's d(eps)/dt is a gas source or sink
//     the bed can only feed at a large pressure (10^3-10^4 Pa in the die-filling scene).
//     Walls the particles cannot cross but the gas can (set_particle_walls: the scene's
//     `gas: false` walls, a distributor) confine the weights first (confine_to_walls,
//     void_fraction.hpp: no particle volume on a wall's far side); they take no part in alpha_c
//     or eps, the gas fills the whole cell there.
//  2. The caller hands eps, beta_c and v_s,c to the GasSolver and advances it.
//  3. particle_terms(gas): per particle what the DEM needs to recompute the drag at every one
//     of its steps with its current velocity v (eq. 1, 7): F = gamma_p (u_p - v) - V_p grad p_p,
//     gamma_p from step 1 (the coefficient the gas was advanced with) and u_p, grad p_p
//     interpolated with the same weights from the gas state after the advance.
// Newton's third law: with these fields the drag the particles get, sum_p gamma_p (u_p - v_p),
// equals the momentum the gas loses, sum_c beta_c (u_c - v_s,c) V_c, to round-off (interpolation
// and deposit are transposes, and beta_c v_s,c V_c = sum_p w_pc gamma_p v_p).
//
// A particle whose centre is outside the gas grid gets no weights: it does not count in eps,
// exchanges nothing, and particle_terms gives it gamma = 0, u = 0, grad p = 0 (no gas force).
#include <Eigen/Core>
#include <vector>

#include "cfd-node/physics/drag.hpp"
#include "cfd-node/physics/gas_solver.hpp"
#include "cfd-node/physics/void_fraction.hpp"

namespace granair::cfd {

struct CouplingSettings {
    DragLaw drag_law = DragLaw::gidaspow;
    VoidFractionModel void_fraction_model = VoidFractionModel::kernel;
    double void_fraction_floor = 0.1;  // in (0, 1): eps never below it (overfilled cells)
    double gas_density = 1.2;          // kg/m^3
    double gas_viscosity = 1.8e-5;     // Pa s
    bool solids_velocity = false;      // compute solids_velocity() (ContinuityForm::solids_flux)
    // Coarse-graining ratio l >= 1 (docs/coarse-graining.md): a particle of radius r is a parcel
    // of l^3 particles of diameter 2 r / l; its gamma is l^3 theirs (that diameter in Re and
    // the drag law), its volume (void fraction, -V grad p) its own.
    double coarse_grain = 1;
    // The particles' periodic axes (void_fraction.hpp, PeriodicAxes): the weights wrap there.
    PeriodicAxes periodic{};
    // One-way coupling (CfdScene.one_way): the gas sees no particles. map_particles leaves
    // eps = 1 in every cell (no particle volume is deposited), beta_c = 0 and v_s,c = 0 (no
    // momentum source), no solids velocity; gamma_p is the drag law's at eps = 1 (an isolated
    // sphere). The weights are still built: u_p and grad p_p are interpolated with them.
    bool one_way = false;
    // The terms that run (CfdScene.drag_off, pressure_gradient_off): without the drag gamma_p
    // is not computed (0: no drag, no momentum exchange) and particle_terms leaves u_p out (0);
    // without the pressure gradient it leaves grad p_p out (0).
    bool drag = true;
    bool pressure_gradient = true;
};

// The particles as the coupling needs them (3 x N positions in m, velocities in m/s; N radii).
struct ParticleSample {
    Eigen::Matrix3Xd position;
    Eigen::Matrix3Xd velocity;
    Eigen::VectorXd radius;
};

// Per particle, for the DEM's per-substep drag (exchange.proto ParticleFluidForces).
struct ParticleFluidTerms {
    Eigen::VectorXd drag_coefficient;    // gamma_p, kg/s
    Eigen::Matrix3Xd gas_velocity;       // u_p, m/s
    Eigen::Matrix3Xd pressure_gradient;  // grad p at the particle, Pa/m
    Eigen::Matrix3Xd force(const Eigen::Matrix3Xd& velocity, const Eigen::VectorXd& radius) const;
};

class ParticleCoupling {
  public:
    ParticleCoupling(const GridShape& grid, const CouplingSettings& settings);

    // The immersed walls' volume fraction per cell (count() values in [0, 1]); empty: none.
    void set_solid_fraction(std::vector<double> alpha);
    // The walls the particles cannot cross and the gas can, where they are at time t (s); the
    // next map_particles confines the kernel weights to the particles' side of them. Empty:
    // none. Not used by the centre model (void_fraction.hpp: its one cell is never across).
    void set_particle_walls(std::vector<geometry::Sdf> walls, double t);
    // Step 1 of the header; gas_velocity: 3 per cell (GasSolver::velocity()), m/s.
    void map_particles(const ParticleSample& particles, const std::vector<double>& gas_velocity);

    const std::vector<double>& void_fraction() const { return eps_; }
    const std::vector<double>& solid_fraction() const { return alpha_; }
    const std::vector<double>& exchange_beta() const { return beta_; }
    const std::vector<double>& exchange_velocity() const { return v_s_; }
    // v_solid,c = sum_p w_pc V_p v_p / sum_p w_pc V_p (3 per cell, m/s; 0 where no particles;
    // in a covered cell that of its open neighbours): for GasSolver::set_solids_velocity
    // (ContinuityForm::solids_flux). Empty unless settings.solids_velocity.
    const std::vector<double>& solids_velocity() const { return vsolid_; }
    const Eigen::VectorXd& drag_coefficient() const { return gamma_; }
    std::int64_t particles_outside() const { return outside_; }

    // Step 3 of the header, from the gas state now.
    ParticleFluidTerms particle_terms(const GasSolver& gas) const;

  private:
    void particle_drag(const ParticleSample& particles, const std::vector<double>& gas_velocity);

    GridShape grid_;
    CouplingSettings settings_;
    std::vector<double> alpha_;
    std::vector<geometry::Sdf> particle_walls_;
    double particle_walls_time_ = 0;
    std::vector<double> particle_walls_solid_;  // their cell_solid_fraction at that time
    ParticleCellWeights weights_;
    std::vector<double> eps_, beta_, v_s_, vsolid_;
    Eigen::VectorXd gamma_;
    std::int64_t outside_ = 0;
};

// The solid fraction of every cell covered by the walls at time t (s): the GasSolver's rule at
// the cell centre, alpha = clamp(1/2 - phi/h, 0, 1), phi the distance to the nearest wall (their
// union) and h = sum_a |n_a| h_a the cell's extent along the wall normal n.
std::vector<double> cell_solid_fraction(const GridShape& grid,
                                        const std::vector<ImmersedWall>& walls, double t);

}  // namespace granair::cfd
