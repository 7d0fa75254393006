// The delta-LES-SPH right-hand side (paper eqs. 2-4, MODEL.md sections 2-4) with the power
// of every term (MODEL.md section 5), evaluated on one stage state.
//
// Passes per stage (all over per-particle neighbour lists, so every sum runs in a fixed
// order and the result does not depend on the thread count):
//   0. ghosts (ghosts.hpp), cell list and neighbour lists (neighbours.hpp);
//   1. renormalisation matrix B_i = sum r_ji (x) grad W V_j (symmetric, because grad W is
//      parallel to r), L_i = B_i^-1, lambda_i = min eig(B_i), renormalised <grad rho>_i and
//      grad u_i, ||D_i||, and the raw shifting sum;
//   2. free-surface normal from <grad lambda> for the surface layer, final delta u;
//   3. the fused main pass: continuity, density diffusion, pressure, ALE shifting terms,
//      laminar + turbulent viscosity, wall force.
// The body force -(g + a_tank) and the hydrostatic correction of the wall ghosts (ghosts.hpp),
// both proportional to phi = g + a_tank, are added by add_body_force() once the caller knows
// a_tank (for the coupled law a_tank depends on the wall force of this very stage); passes 1
// and 3 compute the correction's contributions per unit phi.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "case.hpp"
#include "ghosts.hpp"
#include "kernel.hpp"
#include "neighbours.hpp"
#include "particles.hpp"
#include "terms.hpp"

namespace slosh {

/// Everything the right-hand side needs from a case, resolved once.
struct Physics {
  Domain domain;
  double dr, h, l;        // particle spacing, smoothing length h = 2 dr, support l = 2h
  double rho0, mu, c0, g;
  bool no_slip;
  bool viscosity, turbulence, diffusion, shifting, u_div_du;
  bool tensile_control;   // TIC (Sun et al., CPC 224, 2018)
  /// Hydrostatic correction of the wall ghosts (Adami, Hu & Adams, JCP 231, 2012, eq. 27 with
  /// one fluid source): p_g = p_s + rho_s f . (x_g - x_s), rho_g from the equation of state.
  bool wall_hydrostatic;
  double C_S, C_delta;
  double shift_R;
  int shift_n;
  double shift_U;          // U_max of the shifting velocity
  double shift_cap;        // |delta u| <= shift_cap U_max
  double shift_cap_knee;   // the cap bends smoothly from this fraction of it (1: hard cap)
  double fs_blend_surface; // width in lambda of the smooth surface switch (0: sharp class)
  double fs_blend_layer;   // width in lambda of the smooth layer switch (0: sharp class)
  double lambda_surface, lambda_layer;
  /// Below this smallest eigenvalue of B the renormalisation is not applied (L = I):
  /// particles with almost no neighbours on one side (spray) have a near-singular B.
  double lambda_renorm;
  /// Verlet skin of the neighbour lists (m): neighbour_skin(case), numerics.neighbour_skin x
  /// 2h, or 0 where the band of ghosts 2h + skin would reach half the box.
  double skin = 0.0;
  static Physics from_case(const Case& c);
};

/// Sums over the fluid of one stage (compensated, fixed order). Powers in W per metre.
///
/// Rhs::evaluate() returns them without the parts that scale with phi = g + a_tank: the body
/// force and the hydrostatic wall correction (ghost pressure and density p_s + phi dp_g,
/// rho_s + phi dp_g / c0^2). It returns those parts per unit phi (the `_phi` fields), and
/// Rhs::add_body_force(a_tank) folds them in, once the caller knows a_tank (for the coupled
/// law a_tank depends on the wall force of this very stage, F_y = Fy_wall + phi Fy_wall_phi,
/// so the tank equation is solved for phi exactly).
struct StageTotals {
  double P_V = 0, P_V_turb = 0;  // laminar / turbulent viscous power
  double P_delta = 0;            // density-diffusion power (eq. 7)
  double P_shift = 0;            // all delta u terms + sum m g dv (E_P moves with u + du)
  double P_tic = 0;              // power of the tensile-instability control
  double P_pc = 0;               // pressure + continuity power (zero up to round-off)
  double P_pc_wall = 0;          // its part exchanged with the wall ghosts
  /// Power of the hydrostatic wall correction of the ghost pressure (its force on the fluid):
  /// sum_i V_i u_i . sum_g -phi dp_g grad_i W_ig V_g. Not zero in the sum (the correction of a
  /// pair and of its mirrored pair differ), so it is a budget term of its own, part of E_N.
  double P_hyd = 0;
  double P_ext = 0;              // -a_tank sum m v, set by add_body_force
  double Fy_wall = 0;            // vertical force of the tank (ghosts) on the liquid, N/m
  // per unit phi = g + a_tank (hydrostatic wall correction), folded in by add_body_force:
  double P_hyd_phi = 0, P_delta_phi = 0, P_shift_phi = 0, Fy_wall_phi = 0;
  double mom_y = 0;              // sum m v (tank frame)
  /// Net vertical force of the two terms that do not conserve momentum (only with
  /// Rhs::set_momentum_diagnostics, else 0): the tensile control, sum_i V_i a_tic,y, and the
  /// u div du term over fluid pairs, -rho0 sum_i V_i v_i sum_j (du_j - du_i) . grad W V_j (its
  /// ghost pairs are part of Fy_wall). Every other pair term is antisymmetric, so
  /// Fy_wall + Fy_tic + Fy_udiv = sum m dv/dt + M (g + a_tank) up to round-off.
  double Fy_tic = 0, Fy_udiv = 0;
  double max_speed = 0;          // max |u|
  double max_nu_T = 0;           // max turbulent kinematic viscosity
  /// max_i sum_j delta_ij (-F_ij) V_j (1/s): the largest diagonal coefficient of the
  /// density-diffusion operator drho_i/dt = sum_j delta_ij (rho_j - rho_i)(-F_ij) V_j + ...
  double max_delta_rate = 0;
};

/// Time derivatives of the fluid state. With Rhs::set_delta_in_rho(false) (the IMEX
/// integrator, which treats it implicitly), rho leaves out, and rho_delta holds, the part of
/// drho/dt that the density diffusion contributes without the hydrostatic wall correction (D_0
/// of Rhs::apply_delta, evaluated at the state itself), and with Rhs::set_shift_implicit(true)
/// also the shifting's continuity terms (S_0); otherwise rho includes it and rho_delta is not
/// filled.
struct Derivatives {
  std::vector<double> x, y, u, v, rho, rho_delta;
  void resize(std::size_t n);
};

class Rhs {
 public:
  explicit Rhs(const Physics& phys);

  /// Evaluates all terms except the body force at the state (x, y, u, v, rho) with masses m.
  ///
  /// `classify`: recompute the particle classes from lambda (free surface / surface layer /
  /// interior, renormalised or not). The time integrator classifies at the first stage of a
  /// step only and keeps the classes for the other three, so that within a step the
  /// right-hand side is a smooth function of the state: otherwise a particle that crosses a
  /// lambda threshold between two stages makes the RK4 step first-order accurate, and the
  /// energy-balance residual stops shrinking with dt (measured: at N = 16 it went from a
  /// dt^5 convergence to dt^1 as soon as the surface broke up).
  StageTotals evaluate(const double* x, const double* y, const double* u, const double* v,
                       const double* rho, const double* m, std::size_t nf, Derivatives& d,
                       bool classify = true);

  /// The implicit stages of the IMEX integrator (simulation.cpp). prepare_delta() builds the
  /// ghosts, neighbour lists and renormalisation of the state (x, y, u, v, rho) without
  /// reclassifying, and freezes the density-diffusion operator there: positions, volumes
  /// V_j = m_j / rho_j, L_i, ||D_i|| and so delta_ij. apply_delta() is then the linear map
  ///   D_0(r)_i = sum_j delta_ij [(r_j - r_i) - 1/2 (<grad r>_i + <grad r>_j) . r_ji] (-F_ij) V_j,
  ///   <grad r>_i = L_i sum_j (r_j - r_i) grad_i W_ij V_j,
  /// the paper's eq. 3 with the hydrostatic wall correction left out (ghost values are the
  /// mirrored source values; the correction is proportional to phi and stays explicit).
  /// Applied to the rho it was prepared at, it is Derivatives::rho_delta of evaluate() at
  /// that state up to the single precision of its pair coefficients. evaluate_density() then evaluates every term at the same
  /// positions and velocities with the density rho (the implicit stage's), reusing the
  /// ghosts and neighbour lists.
  void prepare_delta(const double* x, const double* y, const double* u, const double* v,
                     const double* rho, const double* m, std::size_t nf);
  void apply_delta(const double* r, double* out);
  /// sum_j delta_ij (-F_ij) V_j (1/s) of the prepared operator, less S_0's diagonal: minus the
  /// diagonal of its plain-difference part (the Jacobi preconditioner).
  const std::vector<double>& delta_rate() const { return rate_; }
  StageTotals evaluate_density(const double* rho, const double* m, std::size_t nf,
                               Derivatives& d);

  /// Adds -(g + a_tank) to dv/dt, sets totals.P_ext = -a_tank sum m v, and folds in the
  /// hydrostatic wall correction with phi = g + a_tank (derivatives, P_hyd, P_delta, P_shift,
  /// Fy_wall; see StageTotals). Call it once per evaluate().
  void add_body_force(double a_tank, Derivatives& d, StageTotals& totals);

  /// Also compute StageTotals::Fy_tic and Fy_udiv, in a pass of their own (off by default;
  /// it leaves every other result unchanged, bit for bit).
  void set_momentum_diagnostics(bool on) { diag_momentum_ = on; }
  /// Whether Derivatives::rho includes the density diffusion's rho_delta (on by default; the
  /// IMEX integrator turns it off and treats rho_delta implicitly). Nothing else changes.
  void set_delta_in_rho(bool on) { delta_in_rho_ = on; }
  /// With the density diffusion implicit (set_delta_in_rho(false), numerics.implicit_shifting):
  /// also the shifting's continuity terms (the ALE part of eq. 2), with the shifting velocity
  /// frozen at the state prepare_delta() was called at. Derivatives::rho_delta then holds both,
  /// and apply_delta() is D_0 + S_0 with
  ///   S_0(r)_i = sum_j [(r_j - r_i) du_j + 2 r_i du_i] . grad_i W_ij V_j.
  void set_shift_implicit(bool on) { shift_implicit_ = on; }
  bool shift_implicit() const { return shift_implicit_ && !delta_in_rho_ && phys_.shifting; }
  /// The relaxed shifting velocity (numerics.shift_relax): with dux, duy not null, every term
  /// of the next evaluations uses these fluid shifting velocities (their ghosts mirrored) as
  /// delta u, and the model's delta u at the evaluated state, the value they relax to, is in
  /// shift_target_x/y. The arrays must stay valid until the next call; null is delta u itself.
  void set_shift_state(const double* dux, const double* duy) {
    ext_dux_ = dux;
    ext_duy_ = duy;
  }
  const std::vector<double>& shift_target_x() const { return tdux_; }
  const std::vector<double>& shift_target_y() const { return tduy_; }
  /// S_0(r) alone, of the prepared operator: the shifting's share of an implicit rate.
  void apply_shift(const double* r, double* out);


  const Physics& physics() const { return phys_; }
  const WendlandC2& kernel() const { return kernel_; }

  // Per-particle fields of the last evaluation (fluid part), for output and tests.
  // (views of the fluid part of the point arrays: valid until the next evaluation)
  std::span<const double> lambda() const { return {plam_.data(), nf_}; }
  std::span<const double> pressure() const { return {pp_.data(), nf_}; }
  std::span<const double> norm_D() const { return {pnD_.data(), nf_}; }
  std::span<const double> shift_x() const { return {pdux_.data(), nf_}; }
  std::span<const double> shift_y() const { return {pduy_.data(), nf_}; }
  const std::vector<double>& grad_rho_x() const { return gx_; }
  const std::vector<double>& grad_rho_y() const { return gy_; }
  /// grad u as (du/dx, du/dy, dv/dx, dv/dy), renormalised.
  const std::vector<double>& grad_u() const { return gu_; }
  /// 0 interior, 1 surface layer, 2 free surface (by lambda).
  std::vector<std::int8_t> free_surface_flags(std::size_t nf) const;
  const NeighbourList& neighbours() const { return nbr_; }
  /// Forget the Verlet candidates (the particle arrays were permuted or replaced): the next
  /// evaluation searches the neighbours again. Results do not change, only the cost.
  void invalidate_neighbours() { cand_valid_ = false; }
  /// Neighbour searches (cell list and candidate lists) so far.
  std::size_t neighbour_searches() const { return searches_; }
  const GhostSet& ghosts() const { return ghosts_; }
  std::size_t ghost_count() const { return ghosts_.size(); }
  /// Points (fluid then ghosts) of the last evaluation.
  const std::vector<double>& point_x() const { return px_; }
  const std::vector<double>& point_y() const { return py_; }
  const std::vector<double>& point_u() const { return pu_; }
  const std::vector<double>& point_v() const { return pv_; }
  const std::vector<double>& point_visc_u() const { return puv_; }
  const std::vector<double>& point_visc_v() const { return pvv_; }
  /// Pressure of every point (fluid then ghosts) of the last evaluation, the ghosts' with the
  /// hydrostatic wall correction of the phi given to the last add_body_force.
  std::vector<double> point_pressure() const;

  /// Renormalised gradient L_i sum (f_j - f_i) grad_i W_ij V_j of a scalar field given at
  /// every point (fluid then ghosts) of the last evaluated state, for the nf fluid particles.
  void renormalised_gradient(const std::vector<double>& f_points, std::size_t nf,
                             std::vector<double>& gx, std::vector<double>& gy) const;

 private:
  void load_points(const double* x, const double* y, const double* u, const double* v,
                   const double* rho, const double* m, std::size_t nf);
  void pass_renormalisation(std::size_t nf);
  void pass_shifting(std::size_t nf);
  void mark_bulk(std::size_t nf);
  // implicit_stage (evaluate_density): the power of the shifting's continuity terms is the
  // implicit stage's to book (from the rate it integrates), so it is left out of P_shift
  StageTotals pass_main(const double* m, std::size_t nf, Derivatives& d, bool implicit_stage);
  void copy_to_ghosts(std::size_t nf, bool shifting_only);
  void pass_momentum_diagnostics(std::size_t nf, StageTotals& t) const;
  void set_densities(const double* rho, const double* m, std::size_t nf);
  // the operators' argument r at the fluid points and the ghosts (their sources' values)
  void fill_operator_argument(const double* r);
  // (S_0 r)_i of the argument fill_operator_argument() set
  double shift_row(std::size_t i) const;
  StageTotals evaluate_passes(const double* m, std::size_t nf, Derivatives& d,
                              bool implicit_stage);
  // the geometry of pair (i, j) (r_ij, grad_i W_ij, V_j); false for coincident points, whose
  // grad W is zero. The one definition of a pair for pass_main and the diagnostics.
  bool pair_geometry(double xi, double yi, std::uint32_t j, terms::Pair& q) const;
  // |r_ij|^2 at or below which two points count as coincident (grad W = 0)
  double coincident_r2() const { return 1e-24 * phys_.h * phys_.h; }

  Physics phys_;
  WendlandC2 kernel_;
  double W0_;  // W(dr)
  GhostSet ghosts_;
  CellGrid grid_;
  NeighbourList nbr_;
  // Verlet candidates within 2h + skin, the fluid positions they were searched at, and
  // whether they are valid
  NeighbourList cand_;
  std::vector<double> cand_x_, cand_y_;
  bool cand_valid_ = false;
  std::size_t searches_ = 0;
  // points: fluid [0, nf), ghosts [nf, n)
  std::vector<double> px_, py_, pu_, pv_, puv_, pvv_, prho_, pp_, pV_;
  std::vector<double> pgx_, pgy_, pnD_, plam_, pdux_, pduy_;
  // hydrostatic wall correction per unit phi: ghost pressure dp_g = -rho_s (y_g - y_s), one
  // per ghost (pdp1_[k] for point nf + k; fluid points have none), and the part of <grad rho>
  // that it adds (every point)
  std::vector<double> pdp1_, pgx1_, pgy1_;
  double phi_ = 0;  // g + a_tank of the last add_body_force
  // fluid only
  std::vector<double> L_;   // (Lxx, Lxy, Lyy) per particle
  std::vector<double> gu_;  // grad u, 4 per particle
  std::vector<double> gx_, gy_;  // <grad rho> with the hydrostatic part of the last phi
  std::size_t nf_ = 0;           // fluid particles of the last evaluation
  // particle classes, frozen between classifications: bit 0 renormalised, bits 1-2 the
  // free-surface class (0 interior, 1 layer, 2 surface); bulk_: interior with interior
  // neighbours only (the zone of the tensile-instability control)
  std::vector<std::uint8_t> class_, bulk_;
  bool classify_ = true;
  bool diag_momentum_ = false;
  bool delta_in_rho_ = true;
  bool shift_implicit_ = false;

  // the stage totals of each block of particles (pass_main), summed in block order
  std::vector<double> block_sums_;
  // per unit phi: accelerations and drho/dt of the hydrostatic wall correction
  std::vector<double> a1x_, a1y_, drho1_;
  // the frozen density-diffusion operator (prepare_delta): its diagonal rate, and scratch
  // for its argument at every point and its renormalised gradient
  std::vector<double> rate_, op_r_, op_gx_, op_gy_;
  // its pair coefficients, pair k of particle i at op_start_[i] + k: F_ij V_j (the gradient)
  // and delta_ij (-F_ij) V_j (the diffusion), in single precision
  std::vector<std::size_t> op_start_;
  std::vector<float> op_w_, op_c_;
  // S_0 (shift_implicit): du_j . grad_i W_ij V_j per pair, in single precision, and the
  // diagonal sum_j (2 du_i - du_j) . grad_i W_ij V_j
  std::vector<float> op_s_;
  std::vector<double> op_sd_;
  // the relaxed shifting velocity (set_shift_state) and the model's delta u it relaxes to
  const double* ext_dux_ = nullptr;
  const double* ext_duy_ = nullptr;
  std::vector<double> tdux_, tduy_;
};

}  // namespace slosh
