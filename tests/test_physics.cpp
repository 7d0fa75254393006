// Physics checks of the solver core against closed-form answers (MODEL.md section 8):
// hydrostatics in the tank at rest, the decaying Taylor-Green vortex in the periodic box,
// and a short forced-water run that must stay in the tank. The longer variants (forced water
// at N = 16 for 2 periods) and the known failures are in tests/long/test_long_physics.cpp,
// which includes this file with SLOSH_TEST_HELPERS_ONLY defined to reuse the helpers without
// the fast TESTs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "case.hpp"
#include "case_io.hpp"
#include "energy.hpp"
#include "ghosts.hpp"
#include "kernel.hpp"
#include "particles.hpp"
#include "rhs.hpp"
#include "simulation.hpp"

namespace slosh {
namespace {

constexpr double kPi = std::numbers::pi;

// ------------------------------------------------------------------ hydrostatics

struct HydrostaticResult {
  std::size_t n0 = 0, n1 = 0;
  double max_speed = 0;      // max |u| over every step
  double Fy_end = 0;         // F_y of the last step (N/m)
  double Mg = 0;             // M g (N/m)
  double p_ref = 0;          // rho0 g H
  double p_wall_force = 0;   // F_y / L
  double p_shepard = 0;      // mirror-Shepard interpolation, mean over the bottom points
  double p_shepard_depth = 0;  // rho0 g (H - ybar): hydrostatic p at the kernel's mean depth
  double p_mls = 0;          // linear MLS interpolation over the fluid, mean over the points
  double max_dev_shepard = 0;  // max_k |p_shepard(x_k) - rho0 g H| / (rho0 g H)
  double max_dev_depth = 0;    // max_k |p_shepard(x_k) - rho0 g (H - ybar_k)| / (rho0 g H)
  double max_dev_mls = 0;      // max_k |p_mls(x_k) - rho0 g H| / (rho0 g H)
  long reflections = 0;
  double max_abs_residual_over_E = 0;
};

// Interpolates the particle pressure onto n_pts points of the bottom wall y = 0, at
// x_k = (k + 1/2) L / n_pts:
//  - Shepard, over the fluid particles and the solver's wall ghosts with the pressure they
//    carry (with numerics.wall_hydrostatic the hydrostatic extension p_s + 2 rho_s g y_s below
//    the floor, so that the sum is exact for a hydrostatic field): p(x) = sum p_j W V_j /
//    sum W V_j. This is the measure the test asserts (against rho0 g H).
//  - For diagnosis only (printed, not asserted): the hydrostatic pressure at the kernel-
//    weighted mean distance from the wall, rho0 g (H - ybar), ybar = sum |y_j| W V_j /
//    sum W V_j (0.42 h for a continuum), which is what the Shepard sum would read with ghosts
//    that carry their source's pressure (an even extension about the wall, first-order
//    there); and a linear moving-least-squares fit over the fluid alone (weights W V_j,
//    basis 1, x - x_k, y), which extrapolates the near-wall pressure gradient to the wall.
// `sim` must have evaluated its fields at the current state (evaluate_fields()).
void interpolate_bottom(const Simulation& sim, int n_pts, HydrostaticResult& r) {
  const Particles& p = sim.particles();
  const Physics& ph = sim.physics();
  const WendlandC2 W(ph.h);
  const std::size_t nf = p.size();
  // all points of the last evaluation: fluid, then ghosts (which keep their source's volume)
  const GhostSet& g = sim.rhs().ghosts();
  const std::vector<double>& X = sim.rhs().point_x();
  const std::vector<double>& Y = sim.rhs().point_y();
  const std::vector<double> P = sim.rhs().point_pressure();
  std::vector<double> V(nf);
  for (std::size_t j = 0; j < nf; ++j) V[j] = p.m[j] / p.rho[j];
  for (std::size_t k = 0; k < g.size(); ++k) V.push_back(V[g.src[k]]);
  const double H = sim.config().tank.fill_height, L = sim.config().tank.L;
  const double p_ref = ph.rho0 * ph.g * H;
  double sum_sh = 0, sum_dep = 0, sum_mls = 0;
  for (int k = 0; k < n_pts; ++k) {
    const double x0 = (k + 0.5) * L / n_pts, y0 = 0.0;
    double sw = 0, swp = 0, swy = 0;
    for (std::size_t j = 0; j < X.size(); ++j) {
      const double w = W.W(std::hypot(X[j] - x0, Y[j] - y0)) * V[j];
      sw += w;
      swp += w * P[j];
      swy += w * std::fabs(Y[j]);
    }
    const double psh = swp / sw, ybar = swy / sw;
    const double pdep = ph.rho0 * ph.g * (H - ybar);
    // linear MLS over the fluid: minimise sum w (a + b dx + c dy - p)^2
    double M[3][3] = {}, b[3] = {};
    for (std::size_t j = 0; j < nf; ++j) {
      const double dx = X[j] - x0, dy = Y[j] - y0;
      const double w = W.W(std::hypot(dx, dy)) * V[j];
      if (w == 0.0) continue;
      const double e[3] = {1.0, dx, dy};
      for (int a = 0; a < 3; ++a) {
        b[a] += w * e[a] * P[j];
        for (int c = 0; c < 3; ++c) M[a][c] += w * e[a] * e[c];
      }
    }
    // Cramer's rule for the constant coefficient
    auto det3 = [](double A[3][3]) {
      return A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
             A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
             A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    };
    double A0[3][3];
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) A0[a][c] = (c == 0) ? b[a] : M[a][c];
    const double pmls = det3(A0) / det3(M);
    sum_sh += psh;
    sum_dep += pdep;
    sum_mls += pmls;
    r.max_dev_shepard = std::max(r.max_dev_shepard, std::fabs(psh - p_ref) / p_ref);
    r.max_dev_depth = std::max(r.max_dev_depth, std::fabs(psh - pdep) / p_ref);
    r.max_dev_mls = std::max(r.max_dev_mls, std::fabs(pmls - p_ref) / p_ref);
  }
  r.p_shepard = sum_sh / n_pts;
  r.p_shepard_depth = sum_dep / n_pts;
  r.p_mls = sum_mls / n_pts;
}

[[maybe_unused]] HydrostaticResult run_hydrostatic(int N, double t_end) {
  Case c = builtin_case("hydrostatic");
  c.numerics.N = N;
  c.time.periods = t_end * c.motion.f;  // t_end = periods T
  Simulation sim(c, 1);
  HydrostaticResult r;
  r.n0 = sim.particles().size();
  const double E0 = sim.E_M_plus_C();
  const double T_end = c.time.periods * sim.period();
  long steps = 0;
  auto max_speed = [&] {
    double m = 0;
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i) m = std::max(m, std::hypot(p.u[i], p.v[i]));
    return m;
  };
  while (sim.time() < T_end * (1 - 1e-12)) {
    sim.step(T_end);
    sim.check_state(++steps);  // throws DivergenceError (fails the test) on a lost particle
    r.max_speed = std::max(r.max_speed, max_speed());
    const double R = sim.E_M_plus_C() - E0 - sim.integrals().E_ext + sim.integrals().E_diss();
    r.max_abs_residual_over_E = std::max(r.max_abs_residual_over_E, std::fabs(R) / E0);
  }
  r.n1 = sim.particles().size();
  r.reflections = sim.reflections();
  r.Fy_end = sim.last_force();
  r.Mg = sim.liquid_mass() * c.fluid.g;
  r.p_ref = c.fluid.rho0 * c.fluid.g * c.tank.fill_height;
  r.p_wall_force = r.Fy_end / c.tank.L;
  sim.evaluate_fields();  // pressure at the final state (overwrites last_force)
  interpolate_bottom(sim, 20, r);
  std::printf(
      "[hydrostatic N=%d t=%.2f s] steps %ld, reflections %ld, max|u| = %.3e m/s (%.4f "
      "sqrt(gH)), F_y/(Mg) - 1 = %+.3e, F_y/L / (rho0 g H) - 1 = %+.3e,\n"
      "  Shepard+mirrors: mean p/(rho0 g H) - 1 = %+.3e, max point |dev| %.3e; diagnostics: "
      "hydrostatic p at the kernel's mean depth / (rho0 g H) - 1 = %+.3e (max point |Shepard - "
      "it| %.3e), linear MLS p/(rho0 g H) - 1 = %+.3e (max point %.3e); max |R|/E(0) = %.3e\n",
      N, t_end, steps, r.reflections, r.max_speed,
      r.max_speed / std::sqrt(c.fluid.g * c.tank.fill_height), r.Fy_end / r.Mg - 1,
      r.p_wall_force / r.p_ref - 1, r.p_shepard / r.p_ref - 1, r.max_dev_shepard,
      r.p_shepard_depth / r.p_ref - 1, r.max_dev_depth, r.p_mls / r.p_ref - 1, r.max_dev_mls,
      r.max_abs_residual_over_E);
  return r;
}

[[maybe_unused]] void expect_hydrostatic(const HydrostaticResult& r, double gH) {
  EXPECT_EQ(r.n1, r.n0) << "particle count changed";
  // check_state passes also when the spray reflection has put back a particle that crossed a
  // wall; a liquid at rest should need no reflection at all
  EXPECT_EQ(r.reflections, 0) << "particles crossed a wall and were reflected back";
  EXPECT_LT(r.max_speed, 0.01 * std::sqrt(gH)) << "spurious currents too strong";
  EXPECT_LT(std::fabs(r.Fy_end - r.Mg) / r.Mg, 0.02) << "F_y = " << r.Fy_end << ", M g = " << r.Mg;
  EXPECT_LT(std::fabs(r.p_wall_force - r.p_ref) / r.p_ref, 0.02)
      << "F_y / L = " << r.p_wall_force << " Pa, rho0 g H = " << r.p_ref << " Pa";
  EXPECT_LT(std::fabs(r.p_shepard - r.p_ref) / r.p_ref, 0.02)
      << "mean mirror-Shepard bottom pressure " << r.p_shepard << " Pa vs rho0 g H = " << r.p_ref
      << " Pa";
  EXPECT_LT(r.max_dev_shepard, 0.02) << "mirror-Shepard bottom pressure at some point of the "
                                        "floor (mean " << r.p_shepard << " Pa) vs rho0 g H = "
                                     << r.p_ref << " Pa";
}


// ------------------------------------------------------------------ Taylor-Green

struct TaylorGreenResult {
  double rate = 0;           // fitted -d ln E_K / dt
  double rate_exact = 0;     // 16 pi^2 nu / Lb^2
  double max_rel_balance = 0;  // max_t |E_K+C(0) - E_K+C(t) - E_diss(t)| / E_diss(t)
  double share_V = 0;        // E_V / E_diss at the end
  long steps = 0;
  double E_diss = 0, E_V = 0, E_N = 0;
};

// The decaying Taylor-Green vortex of MODEL.md section 8 in the built-in periodic box
// (Lb = 1 m, U = 1 m/s, nu = 0.01 m^2/s, Re = 100, c0 = 10 U).
//
// Turbulence stays off (as in the built-in case): at Re = 100 the vortex is laminar and
// resolved, and the Smagorinsky viscosity nu_T = (C_S l)^2 ||D|| with l = 4 dr would add
// (0.18 * 0.08)^2 * 2 k U = 2.6e-3 m^2/s at 50 x 50, 26 % of nu, which is a model error
// against the laminar closed form and not what this test measures.
// Shifting and density diffusion stay on; the budget then includes E_N, and the test checks
// the general balance and that the laminar term carries almost all of E_diss.
// The particles start on the case's lattice with its seeded noise (0.01 dr, seed 1). Without the
// noise the lattice stays mirror-symmetric about the saddle and vortex lines, the shifting sum
// stays small, and the strained lattice collapses at the saddle points at t ~ 0.18 s: decay rate
// +27 % at 50 x 50 (docs/VALIDATION.md, "Taylor–Green vortex").
[[maybe_unused]] TaylorGreenResult run_taylor_green(int N, double t_end, double fit_from) {
  Case c = builtin_case("taylor-green");
  c.numerics.N = N;
  c.time.periods = t_end * c.motion.f;
  Simulation sim(c, 1);  // the case's initial field is the vortex (tank.vortex_U = 1)
  const double Lb = c.tank.L;
  const Physics& ph = sim.physics();
  auto EKC = [&](double* EK) {
    const Energies e = particle_energies(sim.particles(), ph.rho0, ph.c0, ph.g);
    if (EK) *EK = e.E_K;
    return e.E_K + e.E_C + e.E_P;
  };
  double EK0 = 0;
  const double E0 = EKC(&EK0);
  std::vector<double> ts, lnE;
  TaylorGreenResult r;
  const double T_end = c.time.periods * sim.period();
  while (sim.time() < T_end * (1 - 1e-12)) {
    sim.step(T_end);
    sim.check_state(++r.steps);
    double EK = 0;
    const double E = EKC(&EK);
    const EnergyIntegrals& I = sim.integrals();
    if (sim.time() >= fit_from - 1e-12) {
      ts.push_back(sim.time());
      lnE.push_back(std::log(EK));
    }
    const double R = E0 - E - I.E_diss() + I.E_ext;
    if (I.E_diss() > 0) r.max_rel_balance = std::max(r.max_rel_balance, std::fabs(R) / I.E_diss());
  }
  // least-squares slope of ln E_K(t)
  double st = 0, sy = 0, stt = 0, sty = 0;
  const double n = static_cast<double>(ts.size());
  for (std::size_t i = 0; i < ts.size(); ++i) {
    st += ts[i];
    sy += lnE[i];
    stt += ts[i] * ts[i];
    sty += ts[i] * lnE[i];
  }
  r.rate = -(n * sty - st * sy) / (n * stt - st * st);
  const double nu = c.fluid.mu / c.fluid.rho0;
  r.rate_exact = 16 * kPi * kPi * nu / (Lb * Lb);
  const EnergyIntegrals& I = sim.integrals();
  r.E_diss = I.E_diss();
  r.E_V = I.E_V;
  r.E_N = I.E_N();
  r.share_V = I.E_V / I.E_diss();
  std::printf(
      "[taylor-green %dx%d t=%.2f s] steps %ld, decay rate %.5f 1/s vs exact %.5f (%+.3f %%), "
      "max |balance|/E_diss = %.3e, E_V/E_diss = %.4f (E_N/E_diss = %.4f)\n",
      N, N, t_end, r.steps, r.rate, r.rate_exact, 100 * (r.rate / r.rate_exact - 1),
      r.max_rel_balance, r.share_V, r.E_N / r.E_diss);
  return r;
}

[[maybe_unused]] void expect_taylor_green(const TaylorGreenResult& r) {
  EXPECT_LT(std::fabs(r.rate / r.rate_exact - 1), 0.05)
      << "decay rate " << r.rate << " vs 16 pi^2 nu / Lb^2 = " << r.rate_exact;
  EXPECT_LT(r.max_rel_balance, 1e-6) << "E_K+C(0) - E_K+C(t) != E_diss(t)";
  EXPECT_GT(r.share_V, 0.9) << "E_V / E_diss";
}


// ------------------------------------------------------------------ forced water

struct ForcedRun {
  RunResult r;
  std::size_t n0 = 0, n1 = 0;
  double T = 0;
};

ForcedRun run_forced(int N, double periods) {
  Case c = builtin_case("water-forced");
  c.numerics.N = N;
  c.time.periods = periods;
  Simulation sim(c, 1);
  ForcedRun f;
  f.n0 = sim.particles().size();
  f.T = sim.period();
  f.r = sim.run();
  f.n1 = sim.particles().size();
  std::printf("[water-forced N=%d %.2f T] status %d, steps %ld, reflections %ld, max |R|/dE %.3e, "
              "%.1f s%s%s\n",
              N, periods, static_cast<int>(f.r.status), f.r.steps, sim.reflections(),
              f.r.max_abs_residual_over_dE, f.r.wall_seconds, f.r.message.empty() ? "" : ": ",
              f.r.message.c_str());
  return f;
}

void expect_forced_ok(const ForcedRun& f, double periods) {
  EXPECT_EQ(f.r.status, RunStatus::Ok) << f.r.message;
  EXPECT_NEAR(f.r.t_reached, periods * f.T, 1e-9);
  EXPECT_EQ(f.r.checked_steps, f.r.steps);
  EXPECT_EQ(f.n1, f.n0);
}

#ifndef SLOSH_TEST_HELPERS_ONLY
// Taylor-Green at 50 x 50 (issue 2), 0.5 s, ln E_K fitted over [0.1, 0.5] s: decay rate within
// 5 % of 16 pi^2 nu / Lb^2, balance within 1e-6 of E_diss, E_V / E_diss > 0.9.
TEST(PhysicsTaylorGreen, DecayRateAndBudget50x50) {
  expect_taylor_green(run_taylor_green(50, 0.5, 0.1));
}

// The built-in hydrostatic case (0.01 dr noise, shifting off) with the hydrostatic correction
// of the wall-ghost pressure: N = 12 for 0.3 s (~5 s on one core), and issue 2's check, N = 20
// for 1 s (~50 s on one core, ~30 s on two). Without the correction (ghosts carrying their
// source's pressure) the first row sank into the floor: 253 reflections and max |u| =
// 0.155 sqrt(gH) at N = 12.
TEST(PhysicsHydrostatic, TankAtRestStaysHydrostaticN12) {
  const Case c = builtin_case("hydrostatic");
  ASSERT_TRUE(c.numerics.wall_hydrostatic);
  const HydrostaticResult r = run_hydrostatic(12, 0.3);
  expect_hydrostatic(r, c.fluid.g * c.tank.fill_height);
}

TEST(PhysicsHydrostatic, TankAtRestStaysHydrostaticN20) {
  const Case c = builtin_case("hydrostatic");
  const HydrostaticResult r = run_hydrostatic(20, 1.0);
  expect_hydrostatic(r, c.fluid.g * c.tank.fill_height);
}

// The resting tank with the shifting at the forced cases' velocity scale (shift_U 2.33 m/s):
// the shifting moves the liquid and feeds energy in (E_diss < 0, docs/VALIDATION.md,
// hydrostatics), and with the smoothed surface switches and soft cap of the validation study
// that energy is booked: the balance holds to 2.6e-5 dE over 1 s (measured), 1e-4 asserted
// over 0.35 s. With the sharp switches and hard cap it fails at t = 0.30 s.
TEST(PhysicsHydrostatic, ShiftedRestingTankKeepsItsBalanceOnTheSmoothedModel) {
  Case c = builtin_case("hydrostatic");
  c.numerics.N = 12;
  c.numerics.shifting = true;
  c.numerics.shift_U = 2.33;
  c.numerics.fs_blend_surface = 0.1;
  c.numerics.fs_blend_layer = 0.04;
  c.numerics.shift_cap_knee = 0.8;
  c.time.periods = 0.35 * c.motion.f;
  Simulation sim(c, 1);
  const RunResult r = sim.run();
  const double dE = sim.dE();
  std::printf("[shifted resting tank N=12 0.35 s] status %d, steps %ld, max |R|/dE %.3e, "
              "E_diss/dE %.3e\n",
              static_cast<int>(r.status), r.steps, r.max_abs_residual_over_dE,
              sim.integrals().E_diss() / dE);
  ASSERT_EQ(r.status, RunStatus::Ok) << r.message;
  EXPECT_EQ(r.checked_steps, r.steps);
  EXPECT_LT(r.max_abs_residual_over_dE, 1e-4);
  EXPECT_LT(sim.integrals().E_diss() / dE, -1e-3) << "the shifting feeds energy in";
}

// 0.6 periods of the built-in forced-water case at N = 12 (the first upward acceleration
// of about 10 g and the start of the first impact); 2 periods at N = 16 are in the long suite.
TEST(PhysicsForcedWater, ShortRunStaysInTankN12) { expect_forced_ok(run_forced(12, 0.6), 0.6); }
#endif

}  // namespace
}  // namespace slosh
