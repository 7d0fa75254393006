// The pair terms of the delta-LES-SPH right-hand side (paper eqs. 2-4; MODEL.md sections 2-3),
// one function each, called from the fused neighbour loop in rhs.cpp. Every function
// returns the contribution of neighbour j to particle i; the per-particle sums are turned
// into accelerations (divided by rho_i) and powers in rhs.cpp, next to each other, so the
// energy bookkeeping of a term cannot drift from the term.
//
// Conventions: r_ij = r_i - r_j, grad_i W_ij = F(r) r_ij = (fx, fy), V_j = m_j / rho_j,
// x_ji = x_j - x_i for any quantity.
#pragma once
#include <cmath>

namespace slosh::terms {

struct Pair {
  double rx, ry;  // r_ij
  double r2;      // |r_ij|^2
  double inv_r2;  // 1 / |r_ij|^2, zero for coincident points (whose F is zero too)
  double F;       // grad_i W_ij = F r_ij
  double fx, fy;  // grad_i W_ij
  double Vj;      // volume of j
};

struct Vec {
  double x = 0, y = 0;
};

// Continuity, Lagrangian part (eq. 2, line 1): -rho_i u_ji . grad_i W_ij V_j.
inline double continuity(const Pair& q, double rho_i, double u_jix, double u_jiy) {
  return -rho_i * (u_jix * q.fx + u_jiy * q.fy) * q.Vj;
}

// Continuity, ALE terms of the shifting velocity (eq. 2, lines 1-2):
//   [-rho_i du_ji + (rho_j du_j + rho_i du_i)] . grad_i W_ij V_j.
// Evaluated as (rho_j - rho_i) du_j + 2 rho_i du_i (the same sum, fewer operations per pair).
inline double continuity_shift(const Pair& q, double rho_i, double rho_j, double dux_i,
                               double duy_i, double dux_j, double duy_j) {
  const double drho = rho_j - rho_i;
  const double ax = drho * dux_j + 2.0 * rho_i * dux_i;
  const double ay = drho * duy_j + 2.0 * rho_i * duy_i;
  return (ax * q.fx + ay * q.fy) * q.Vj;
}

// Density diffusion of delta-LES-SPH (eq. 3): delta_ij psi_ji . grad_i W_ij V_j with
//   psi_ji = [(rho_j - rho_i) - 1/2 (<grad rho>_i + <grad rho>_j) . r_ji] r_ji / |r_ji|^2.
// Since r_ji . grad_i W_ij = -F |r|^2, psi_ji . grad_i W_ij = -F [...].
inline double density_diffusion(const Pair& q, double delta_ij, double rho_i, double rho_j,
                                double gx_i, double gy_i, double gx_j, double gy_j) {
  const double bracket = (rho_j - rho_i) + 0.5 * ((gx_i + gx_j) * q.rx + (gy_i + gy_j) * q.ry);
  return delta_ij * bracket * (-q.F) * q.Vj;
}

// Pressure (eq. 2, line 3), times rho_i: -(p_j + p_i) grad_i W_ij V_j.
inline Vec pressure(const Pair& q, double p_i, double p_j) {
  const double s = -(p_j + p_i) * q.Vj;
  return {s * q.fx, s * q.fy};
}

// Tensile-instability control (Sun, Colagrossi, Marrone, Antuono & Zhang, Comput. Phys.
// Commun. 224, 2018): an interior particle in tension (p_i < 0) takes -(p_j - p_i) instead of
// -(p_j + p_i) in the pressure term, i.e. this extra term, times rho_i: 2 p_i grad_i W_ij V_j.
// It keeps a liquid held by tension (the layer on the floor while the tank decelerates at up to
// 9 g) from pairing into rows; it is not antisymmetric, so its power is its own budget term.
inline Vec tensile_control(const Pair& q, double p_i) {
  const double s = 2.0 * p_i * q.Vj;
  return {s * q.fx, s * q.fy};
}

// du_ji . grad_i W_ij, as du_j . grad W - du_i . grad W: the divergence part of the
// quasi-Lagrangian term below (sj - si there), for the momentum diagnostics.
inline double shift_divergence(const Pair& q, double dux_i, double duy_i, double dux_j,
                               double duy_j) {
  return (dux_j * q.fx + duy_j * q.fy) - (dux_i * q.fx + duy_i * q.fy);
}

// ALE momentum term (eq. 2, line 4), times rho_i:
//   rho0 (u_j (du_j . grad W) + u_i (du_i . grad W)) V_j,
// and, times `u_div_du` (1 or 0: a factor rather than a branch, for the vectorised loop), the term -rho0 u_i (du_ji . grad W) V_j of the quasi-Lagrangian
// scheme (Antuono et al. 2021; Sun et al. 2019) that makes the ALE convection vanish for a
// uniform velocity field.
inline Vec momentum_shift(const Pair& q, double rho0, double u_div_du, double ux_i, double uy_i,
                          double ux_j, double uy_j, double dux_i, double duy_i, double dux_j,
                          double duy_j) {
  const double sj = dux_j * q.fx + duy_j * q.fy;
  const double si = dux_i * q.fx + duy_i * q.fy;
  // u_j sj + u_i si - u_div_du u_i (sj - si), with u_i's two parts together
  const double wi = si - u_div_du * (sj - si);
  const double s = rho0 * q.Vj;
  return {s * (ux_j * sj + ux_i * wi), s * (uy_j * sj + uy_i * wi)};
}

// Viscous force (eq. 4), times rho_i: K mu_eff pi_ij grad_i W_ij V_j,
//   pi_ij = u_ij . r_ij / |r_ij|^2, K = 2 (n + 2) = 8 in 2D.
inline Vec viscous(const Pair& q, double K_mu, double u_ijx, double u_ijy) {
  const double pi_ij = (u_ijx * q.rx + u_ijy * q.ry) * q.inv_r2;
  const double s = K_mu * pi_ij * q.Vj;
  return {s * q.fx, s * q.fy};
}

/// The C2 smooth step: 0 for s <= 0, 1 for s >= 1, 6s^5 - 15s^4 + 10s^3 between.
inline double smooth_step(double s) {
  if (s <= 0.0) return 0.0;
  if (s >= 1.0) return 1.0;
  return s * s * s * (s * (6.0 * s - 15.0) + 10.0);
}

/// The soft cap of a magnitude m at c with knee k in (0, 1): m below k c, and above it
/// k c + (1 - k) c tanh((m - k c) / ((1 - k) c)), which tends to c from below. Value, first
/// and second derivative are continuous at the knee (tanh(0) = tanh''(0) = 0, tanh'(0) = 1),
/// so the cap is C2 in m. k >= 1 is the hard cap min(m, c).
inline double soft_cap(double m, double c, double k) {
  if (k >= 1.0) return m < c ? m : c;
  const double m0 = k * c;
  if (m <= m0) return m;
  const double w = (1.0 - k) * c;
  return m0 + w * std::tanh((m - m0) / w);
}

// Harmonic mean 2 a b / (a + b); zero when a + b is zero (MODEL.md section 3).
// Written with selects only (no division by zero even in a lane that is discarded), so that
// the pair loops vectorise.
inline double harmonic_mean(double a, double b) {
  const double s = a + b;
  const double safe = s > 0.0 ? s : 1.0;
  return s > 0.0 ? 2.0 * a * b / safe : 0.0;
}

}  // namespace slosh::terms
