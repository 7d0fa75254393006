// Tests of the particle shifting velocity of rhs.cpp (MODEL.md section 3, consistent
// delta+-SPH shifting of Sun et al. 2019 with the cap of Antuono et al. 2021):
//   du*_i = -2h U_max sum_j [1 + R (W_ij / W(dr))^n] grad_i W_ij V_j,  |du| <= cap U_max,
//   du = 0 on the free surface, tangential in the surface layer, du* inside.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "case.hpp"
#include "initial.hpp"
#include "kernel.hpp"
#include "particles.hpp"
#include "rhs.hpp"
#include "terms.hpp"

namespace slosh {
namespace {

// Doubly periodic unit box, no gravity, no motion; only the shifting velocity matters.
Case periodic_case(int N, double noise) {
  Case c;
  c.tank.periodic = true;
  c.tank.L = c.tank.D = 1.0;
  c.tank.fill_height = 1.0;
  c.fluid.g = 0.0;
  c.fluid.c0 = 10.0;
  c.motion.law = MotionLawKind::None;
  c.numerics.N = N;
  c.numerics.shift_U = 1.0;
  c.numerics.viscosity = false;
  c.numerics.turbulence = false;
  c.numerics.density_diffusion = false;
  c.numerics.shifting = true;
  c.ensemble.noise = noise;
  return c;
}

double wrap(double x, double len) { return x - len * std::floor(x / len); }

// Brute-force periodic (minimum image) statistics of the particle distribution.
struct Uniformity {
  double sd_kernel_sum = 0;  // standard deviation of sum_j W_ij V_j (self included)
  double sd_nn = 0;          // standard deviation of the nearest-neighbour distance
  double mean_kernel_sum = 0;
};

Uniformity uniformity(const Particles& p, double L, double D, const WendlandC2& k) {
  const std::size_t n = p.size();
  std::vector<double> ks(n), nn(n);
  for (std::size_t i = 0; i < n; ++i) {
    double s = k.W(0.0) * p.m[i] / p.rho[i], dmin = 1e300;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
      dx -= L * std::round(dx / L);
      dy -= D * std::round(dy / D);
      const double r = std::hypot(dx, dy);
      s += k.W(r) * p.m[j] / p.rho[j];
      dmin = std::min(dmin, r);
    }
    ks[i] = s;
    nn[i] = dmin;
  }
  const auto sd = [](const std::vector<double>& a, double* mean_out) {
    double m = 0;
    for (double v : a) m += v;
    m /= a.size();
    double s2 = 0;
    for (double v : a) s2 += (v - m) * (v - m);
    if (mean_out) *mean_out = m;
    return std::sqrt(s2 / a.size());
  };
  Uniformity u;
  u.sd_kernel_sum = sd(ks, &u.mean_kernel_sum);
  u.sd_nn = sd(nn, nullptr);
  return u;
}

TEST(ShiftingPeriodic, NoisyLatticeRelaxesTowardUniformity) {
  const Case c = periodic_case(20, 0.2);
  const Physics ph = Physics::from_case(c);
  ASSERT_DOUBLE_EQ(ph.dr, 0.05);
  ASSERT_EQ(ph.g, 0.0);
  Particles p = initial_particles(c, ph.dr, 2024);
  ASSERT_EQ(p.size(), 400u);
  for (std::size_t i = 0; i < p.size(); ++i) {  // the noise may push a particle out of the box
    p.x[i] = wrap(p.x[i], 1.0);
    p.y[i] = wrap(p.y[i], 1.0);
  }
  Rhs rhs(ph);
  const Uniformity u0 = uniformity(p, 1.0, 1.0, rhs.kernel());
  EXPECT_NEAR(u0.mean_kernel_sum, 1.0, 0.01);
  ASSERT_GT(u0.sd_kernel_sum, 1e-3);  // the noise is visible
  // frozen flow: dr/dt = du only, explicit Euler, 2h U_max dt = h^2 / 4
  const double dt = ph.h / (8.0 * ph.shift_U);
  Derivatives d;
  const int steps = 40;
  double max_shift = 0;
  for (int s = 0; s < steps; ++s) {
    rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(),
                 p.size(), d);
    const auto& dux = rhs.shift_x();
    const auto& duy = rhs.shift_y();
    ASSERT_EQ(dux.size(), p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      // d.x = u + du with u = 0
      ASSERT_EQ(d.x[i], dux[i]);
      ASSERT_EQ(d.y[i], duy[i]);
      const double mag = std::hypot(dux[i], duy[i]);
      ASSERT_LE(mag, ph.shift_cap * ph.shift_U * (1 + 1e-12));
      max_shift = std::max(max_shift, mag);
      p.x[i] = wrap(p.x[i] + dt * dux[i], 1.0);
      p.y[i] = wrap(p.y[i] + dt * duy[i], 1.0);
    }
  }
  EXPECT_GT(max_shift, 0.0);
  const Uniformity u1 = uniformity(p, 1.0, 1.0, rhs.kernel());
  EXPECT_LT(u1.sd_kernel_sum, 0.5 * u0.sd_kernel_sum)
      << "kernel-sum sd " << u0.sd_kernel_sum << " -> " << u1.sd_kernel_sum;
  EXPECT_LT(u1.sd_nn, 0.5 * u0.sd_nn) << "nearest-neighbour sd " << u0.sd_nn << " -> " << u1.sd_nn;
  // the mean spacing stays that of the lattice: no clumping
  EXPECT_NEAR(u1.mean_kernel_sum, 1.0, 0.01);
}

TEST(ShiftingPeriodic, VanishesOnTheUnperturbedLattice) {
  const Case c = periodic_case(20, 0.0);
  const Physics ph = Physics::from_case(c);
  Particles p = initial_particles(c, ph.dr, 1);
  Rhs rhs(ph);
  Derivatives d;
  rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(), p.size(), d);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_NEAR(rhs.shift_x()[i], 0.0, 1e-12 * ph.shift_U) << "particle " << i;
    EXPECT_NEAR(rhs.shift_y()[i], 0.0, 1e-12 * ph.shift_U) << "particle " << i;
    EXPECT_NEAR(rhs.lambda()[i], 1.0, 0.05);
  }
}

// The periodic box has no free surface: a disordered arrangement there has particles with
// lambda below the case's surface thresholds, and they must keep their full shifting velocity.
TEST(ShiftingPeriodic, NoFreeSurfaceClassesInTheBox) {
  const Case c = periodic_case(20, 0.45);
  const Physics ph = Physics::from_case(c);
  Particles p = initial_particles(c, ph.dr, 3);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = wrap(p.x[i], 1.0);
    p.y[i] = wrap(p.y[i], 1.0);
  }
  Rhs rhs(ph);
  Derivatives d;
  rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(),
               p.size(), d);
  const auto flags = rhs.free_surface_flags(p.size());
  int low = 0, low_shifted = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(flags[i], 0) << "particle " << i << ", lambda " << rhs.lambda()[i];
    if (rhs.lambda()[i] < c.numerics.fs_lambda_layer) {
      ++low;
      if (std::hypot(rhs.shift_x()[i], rhs.shift_y()[i]) > 0.0) ++low_shifted;
    }
  }
  EXPECT_GT(low, 0) << "the noise should put some lambda below " << c.numerics.fs_lambda_layer;
  EXPECT_EQ(low_shifted, low);
}

// V_j = m_j / rho_j of every point of the last evaluation: the fluid, then the ghosts (their
// source's volume).
std::vector<double> point_volumes(const Rhs& rhs, const Particles& p) {
  const std::size_t nf = p.size();
  const auto& g = rhs.ghosts();
  std::vector<double> V(rhs.point_x().size());
  for (std::size_t i = 0; i < nf; ++i) V[i] = p.m[i] / p.rho[i];
  for (std::size_t k = 0; k < g.size(); ++k) V[nf + k] = V[g.src[k]];
  return V;
}

// du*_i = -2h U_max sum_j [1 + R (W_ij / W(dr))^n] grad_i W_ij V_j summed over every point
// (no neighbour list), before the surface rules and the cap; tol: 1e-10 of the sum of the
// absolute terms.
struct RawShift {
  double x, y, tol;
};
RawShift brute_force_shift(const Rhs& rhs, std::size_t i, const std::vector<double>& V,
                           const Physics& ph) {
  const auto& px = rhs.point_x();
  const auto& py = rhs.point_y();
  const WendlandC2 kern(ph.h);
  const double W0 = kern.W(ph.dr);
  double sx = 0, sy = 0, sabs = 0;
  for (std::size_t j = 0; j < px.size(); ++j) {
    if (j == i) continue;
    const double rx = px[i] - px[j], ry = py[i] - py[j];
    const double r = std::hypot(rx, ry);
    if (r >= kern.support()) continue;
    const double fac = 1.0 + ph.shift_R * std::pow(kern.W(r) / W0, ph.shift_n);
    sx += fac * kern.F(r) * rx * V[j];
    sy += fac * kern.F(r) * ry * V[j];
    sabs += fac * std::abs(kern.F(r)) * r * V[j];
  }
  const double pref = -2.0 * ph.h * ph.shift_U;
  return {pref * sx, pref * sy, 1e-10 * std::abs(pref) * sabs};
}

// Positions of a periodic box wrapped into it, then one evaluation of the right-hand side.
void wrap_and_evaluate(Rhs& rhs, const Physics& ph, Particles& p) {
  if (ph.domain.periodic)
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.x[i] = wrap(p.x[i], ph.domain.L);
      p.y[i] = wrap(p.y[i], ph.domain.D);
    }
  Derivatives d;
  rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(),
               p.size(), d);
}

TEST(ShiftingFormula, MatchesBruteForceSumAndCap) {
  // periodic box (every particle inside: lambda ~ 1), then the tank (walls, free surface)
  for (int variant = 0; variant < 2; ++variant) {
    Case c = variant == 0 ? periodic_case(20, 0.3) : Case{};
    if (variant == 1) {
      c.numerics.N = 20;
      c.ensemble.noise = 0.1;
      c.motion.law = MotionLawKind::None;
      c.numerics.shift_U = 0.05;
    }
    const Physics ph = Physics::from_case(c);
    Particles p = initial_particles(c, ph.dr, 77);
    Rhs rhs(ph);
    wrap_and_evaluate(rhs, ph, p);
    const std::size_t nf = p.size();
    const std::vector<double> V = point_volumes(rhs, p);
    const double cap = ph.shift_cap * ph.shift_U;
    int full = 0, capped = 0;
    for (std::size_t i = 0; i < nf; ++i) {
      const double mag = std::hypot(rhs.shift_x()[i], rhs.shift_y()[i]);
      EXPECT_LE(mag, cap * (1 + 1e-12)) << "particle " << i;
      if (rhs.lambda()[i] <= ph.lambda_layer) continue;
      const RawShift raw = brute_force_shift(rhs, i, V, ph);
      double ex = raw.x, ey = raw.y;
      const double emag = std::hypot(ex, ey);
      if (emag > cap) {
        ++capped;
        ex *= cap / emag;
        ey *= cap / emag;
      } else {
        ++full;
      }
      const double tol = raw.tol;
      EXPECT_NEAR(rhs.shift_x()[i], ex, tol) << "particle " << i << " variant " << variant;
      EXPECT_NEAR(rhs.shift_y()[i], ey, tol) << "particle " << i << " variant " << variant;
    }
    EXPECT_GT(full, 100) << "variant " << variant;
    if (variant == 0) {
      EXPECT_GT(capped, 0) << "the cap is exercised by the noisy box";
    }
  }
}

// numerics.shift_cap_knee k < 1: |du| bends from k cap towards the cap as a C2 function of the
// raw |du| and keeps its direction; the noisy periodic box puts particles on the bend.
TEST(ShiftingFormula, SoftCapBendsTheRawShiftBelowTheCap) {
  Case c = periodic_case(20, 0.3);
  c.numerics.shift_cap_knee = 0.5;
  const Physics ph = Physics::from_case(c);
  Particles p = initial_particles(c, ph.dr, 77);
  Rhs rhs(ph);
  wrap_and_evaluate(rhs, ph, p);
  const std::vector<double> V = point_volumes(rhs, p);
  const double cap = ph.shift_cap * ph.shift_U, knee = 0.5 * cap;
  int bent = 0, above_cap = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const RawShift raw = brute_force_shift(rhs, i, V, ph);
    const double emag = std::hypot(raw.x, raw.y);
    const double mag = std::hypot(rhs.shift_x()[i], rhs.shift_y()[i]);
    EXPECT_LT(mag, cap) << "particle " << i;
    double f = 1.0;
    if (emag > knee) {
      ++bent;
      if (emag > cap) ++above_cap;
      f = (knee + (cap - knee) * std::tanh((emag - knee) / (cap - knee))) / emag;
      EXPECT_LT(mag, emag) << "particle " << i;
    }
    EXPECT_NEAR(rhs.shift_x()[i], f * raw.x, raw.tol) << "particle " << i;
    EXPECT_NEAR(rhs.shift_y()[i], f * raw.y, raw.tol) << "particle " << i;
  }
  EXPECT_GT(bent, 0) << "the bend is exercised by the noisy box";
  EXPECT_GT(above_cap, 0) << "raw shifts beyond the cap are exercised";
}

TEST(ShiftingSmooth, SoftCapIsC2AtTheKneeAndBelowTheCap) {
  const double c = 2.0, k = 0.8, m0 = k * c;
  EXPECT_EQ(terms::soft_cap(0.3, c, k), 0.3);
  EXPECT_EQ(terms::soft_cap(m0, c, k), m0);
  EXPECT_EQ(terms::soft_cap(1.5, c, 1.0), 1.5);  // k = 1: the hard cap
  EXPECT_EQ(terms::soft_cap(2.5, c, 1.0), c);
  // one-sided differences at the knee, w = (1 - k) c: slope 1 - e^2/(3 w^2), second
  // difference e^-2 (f(m0 + 2e) - 2 f(m0 + e) + f(m0)) = -2 e / w^2 + O(e^2): curvature 0
  const double w = (1.0 - k) * c, e = 1e-4;
  const double up1 = terms::soft_cap(m0 + e, c, k), up2 = terms::soft_cap(m0 + 2 * e, c, k);
  EXPECT_NEAR((up1 - m0) / e, 1.0, e * e / (w * w));
  EXPECT_NEAR((up2 - 2 * up1 + m0) / (e * e), 0.0, 3.0 * e / (w * w));
  double prev = 0.0;
  for (int n = 1; n <= 500; ++n) {  // increasing, below c, towards c
    const double m = n * 0.01, v = terms::soft_cap(m, c, k);
    EXPECT_GT(v, prev) << m;
    EXPECT_LT(v, c) << m;
    EXPECT_LE(v, m) << m;
    prev = v;
  }
  EXPECT_GT(terms::soft_cap(5.0, c, k), c * (1 - 1e-6));
}

TEST(ShiftingFreeSurface, ZeroOnSurfaceTangentialInLayer) {
  Case c;  // tank L = 0.1, H = 0.03
  c.numerics.N = 30;
  c.ensemble.noise = 0.05;
  c.motion.law = MotionLawKind::None;
  c.numerics.shift_U = 0.05;
  const Physics ph = Physics::from_case(c);
  Particles p = initial_particles(c, ph.dr, 5);
  // a splash: a few isolated particles above the surface, which must get lambda < 0.4
  for (int k = 0; k < 3; ++k) {
    p.x.push_back(0.03 + 0.02 * k);
    p.y.push_back(c.tank.fill_height + 0.01);
    p.u.push_back(0.0);
    p.v.push_back(0.0);
    p.rho.push_back(c.fluid.rho0);
    p.m.push_back(p.m[0]);
    p.id.push_back(static_cast<std::int64_t>(p.id.size()));
  }
  Rhs rhs(ph);
  Derivatives d;
  rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(), p.size(), d);
  const std::size_t nf = p.size();
  const auto& lam = rhs.lambda();
  // n = normalised renormalised gradient of lambda (ghosts carry their source's lambda)
  std::vector<double> lam_pts(rhs.point_x().size());
  for (std::size_t i = 0; i < nf; ++i) lam_pts[i] = lam[i];
  for (std::size_t k = 0; k < rhs.ghosts().size(); ++k) lam_pts[nf + k] = lam[rhs.ghosts().src[k]];
  std::vector<double> glx, gly;
  rhs.renormalised_gradient(lam_pts, nf, glx, gly);
  int surface = 0, layer = 0, inside = 0, nonzero_layer = 0;
  for (std::size_t i = 0; i < nf; ++i) {
    const double dux = rhs.shift_x()[i], duy = rhs.shift_y()[i];
    if (lam[i] < ph.lambda_surface) {
      ++surface;
      EXPECT_EQ(dux, 0.0) << "surface particle " << i;
      EXPECT_EQ(duy, 0.0) << "surface particle " << i;
    } else if (lam[i] < ph.lambda_layer) {
      ++layer;
      const double nn = std::hypot(glx[i], gly[i]);
      ASSERT_GT(nn, 0.0);
      const double mag = std::hypot(dux, duy);
      if (mag > 0) ++nonzero_layer;
      EXPECT_LT(std::abs(dux * glx[i] + duy * gly[i]) / nn, 1e-9 * ph.shift_U)
          << "layer particle " << i << " has a normal shift";
    } else {
      ++inside;
    }
  }
  EXPECT_GE(surface, 3);  // the splash particles at least
  EXPECT_GT(layer, 50);
  EXPECT_GT(nonzero_layer, layer / 2);
  EXPECT_GT(inside, static_cast<int>(nf / 2));
  for (std::size_t i = nf - 3; i < nf; ++i) EXPECT_LT(lam[i], ph.lambda_surface);
}

TEST(ShiftingSmooth, StepIsC2AndBounded) {
  EXPECT_EQ(terms::smooth_step(-0.1), 0.0);
  EXPECT_EQ(terms::smooth_step(0.0), 0.0);
  EXPECT_EQ(terms::smooth_step(1.0), 1.0);
  EXPECT_EQ(terms::smooth_step(1.3), 1.0);
  EXPECT_DOUBLE_EQ(terms::smooth_step(0.5), 0.5);
  // slope and curvature vanish at both ends (C2): one-sided differences
  const double e = 1e-4;
  EXPECT_LT(terms::smooth_step(e) / e, 1e-6);
  EXPECT_LT((1.0 - terms::smooth_step(1.0 - e)) / e, 1e-6);
  EXPECT_LT(std::abs(terms::smooth_step(2 * e) - 2 * terms::smooth_step(e)) / (e * e), 1e-2);
  double prev = 0.0;
  for (int k = 1; k <= 1000; ++k) {  // increasing, symmetric about 1/2
    const double s = k / 1000.0, v = terms::smooth_step(s);
    EXPECT_GT(v, prev) << s;
    EXPECT_NEAR(v + terms::smooth_step(1.0 - s), 1.0, 1e-14) << s;
    prev = v;
  }
}

// With numerics.fs_blend_surface / fs_blend_layer the switches are ramps of lambda: du = a (du*
// - (1 - b)(du*.n) n), then capped as the sharp one. Checked against a brute-force du* and n
// for every particle of a noisy tank with a splash, for equal widths, unequal ones and a sharp
// layer switch beside a smooth surface one, and equal to the sharp classes' du bit for bit
// away from the ramps.
TEST(ShiftingSmooth, RampsFollowTheirFormulaAndAgreeWithTheClassesAwayFromThem) {
  Case c;  // tank L = 0.1, H = 0.03
  c.numerics.N = 30;
  c.ensemble.noise = 0.05;
  c.motion.law = MotionLawKind::None;
  Particles p = initial_particles(c, Physics::from_case(c).dr, 5);
  for (int k = 0; k < 3; ++k) {  // a splash
    p.x.push_back(0.03 + 0.02 * k);
    p.y.push_back(c.tank.fill_height + 0.004 + 0.001 * k);
    p.u.push_back(0.0);
    p.v.push_back(0.0);
    p.rho.push_back(c.fluid.rho0);
    p.m.push_back(p.m[0]);
    p.id.push_back(static_cast<std::int64_t>(p.id.size()));
  }
  const std::size_t nf = p.size();
  Rhs sharp(Physics::from_case(c));
  Derivatives d;
  sharp.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(), nf, d);
  const double widths[][2] = {{0.1, 0.1}, {0.06, 0.14}, {0.1, 0.0}};
  for (const auto& w : widths) {
    Case smooth_case = c;
    smooth_case.numerics.fs_blend_surface = w[0];
    smooth_case.numerics.fs_blend_layer = w[1];
    const Physics ph = Physics::from_case(smooth_case);
    Rhs smooth(ph);
    smooth.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(),
                    nf, d);
    const auto& lam = smooth.lambda();
    const auto& gh = smooth.ghosts();
    const std::vector<double> V = point_volumes(smooth, p);
    std::vector<double> lam_pts(V.size());  // ghosts carry their source's lambda
    for (std::size_t i = 0; i < nf; ++i) lam_pts[i] = lam[i];
    for (std::size_t k = 0; k < gh.size(); ++k) lam_pts[nf + k] = lam[gh.src[k]];
    std::vector<double> glx, gly;
    smooth.renormalised_gradient(lam_pts, nf, glx, gly);
    const double cap = ph.shift_cap * ph.shift_U;
    const std::string variant =
        " widths " + std::to_string(w[0]) + ", " + std::to_string(w[1]);
    int ramp_surface = 0, ramp_layer = 0, same = 0;
    for (std::size_t i = 0; i < nf; ++i) {
      const RawShift raw = brute_force_shift(smooth, i, V, ph);
      double ex = raw.x, ey = raw.y;
      const double a = terms::smooth_step((lam[i] - ph.lambda_surface) / w[0] + 0.5);
      const double b = w[1] > 0 ? terms::smooth_step((lam[i] - ph.lambda_layer) / w[1] + 0.5)
                                : (lam[i] >= ph.lambda_layer ? 1.0 : 0.0);
      if (b < 1.0 && a > 0.0) {
        const double nn = std::hypot(glx[i], gly[i]);
        ASSERT_GT(nn, 0.0) << "particle " << i << variant;
        const double nx = glx[i] / nn, ny = gly[i] / nn, dn = (1.0 - b) * (ex * nx + ey * ny);
        ex -= dn * nx;
        ey -= dn * ny;
      }
      ex *= a;
      ey *= a;
      const double mag = std::hypot(ex, ey), f = mag > cap ? cap / mag : 1.0;
      const double tol = raw.tol;
      EXPECT_NEAR(smooth.shift_x()[i], f * ex, tol) << "particle " << i << " lambda " << lam[i]
                                                     << variant;
      EXPECT_NEAR(smooth.shift_y()[i], f * ey, tol) << "particle " << i << " lambda " << lam[i]
                                                     << variant;
      EXPECT_LE(std::hypot(smooth.shift_x()[i], smooth.shift_y()[i]), cap * (1 + 1e-12));
      if (a > 0.0 && a < 1.0) ++ramp_surface;
      if (b > 0.0 && b < 1.0) ++ramp_layer;
      const bool away = std::abs(lam[i] - ph.lambda_surface) > 0.5 * w[0] &&
                        std::abs(lam[i] - ph.lambda_layer) > 0.5 * w[1];
      if (away) {
        ++same;
        EXPECT_EQ(smooth.shift_x()[i], sharp.shift_x()[i]) << "particle " << i << variant;
        EXPECT_EQ(smooth.shift_y()[i], sharp.shift_y()[i]) << "particle " << i << variant;
      }
    }
    if (w[1] > 0) {
      EXPECT_GT(ramp_layer, 3) << variant;
    }
    EXPECT_GT(ramp_surface, 0) << variant;
    EXPECT_GT(same, static_cast<int>(nf / 2)) << variant;
  }
}

}  // namespace
}  // namespace slosh
