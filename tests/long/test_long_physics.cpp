// The long physics and energy checks (label `long`, excluded from CI with ctest -LE long):
// the full-length variants of tests/test_physics.cpp and tests/test_energy.cpp, whose
// helpers they reuse (those files are included with SLOSH_TEST_HELPERS_ONLY defined, which
// leaves out their fast TESTs). Run times are for 2 threads on a 2-core machine.
#define SLOSH_TEST_HELPERS_ONLY
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include "../test_energy.cpp"
#include "../test_physics.cpp"
#pragma GCC diagnostic pop

namespace slosh {
namespace {

// Forced water at N = 16 for 2 periods: no divergence, no particle leaves (~1 min).
TEST(LongPhysicsForcedWater, TwoPeriodsStayInTankN16) {
  expect_forced_ok(run_forced(16, 2.0), 2.0);
}

// Issue 4's coupled balance: water-coupled at N = 16 over 2 periods, both residuals (tank frame
// and the lab-frame system with the tank) within the case tolerance after every step (~4 min on
// one core). Measured max |R|/dE 1.24e-4, E_diss/dE 0.763; before spray reflections booked
// their momentum in E_nc the system residual jumped to 1.01e-3 at t/T = 1.54.
TEST(LongCoupled, BalanceWithinToleranceEveryStepN16) {
  Case c = builtin_case("water-coupled");
  c.numerics.N = 16;
  c.time.periods = 2;
  Simulation sim(c, 1);
  const RunResult r = sim.run();
  EXPECT_EQ(r.status, RunStatus::Ok) << r.message;
  EXPECT_EQ(r.checked_steps, r.steps);
  EXPECT_LE(r.max_abs_residual_over_dE, c.balance.tolerance);
  EXPECT_NEAR(r.t_reached, 2.0 * sim.period(), 1e-9);
}

// The violent case with every term on, N = 20, 2 periods, through Simulation::run with the
// case's balance tolerance 1e-3 dE checked after every step.
TEST(LongPhysicsViolent, BalanceHoldsAtOneThousandthOfDeltaEN20) {
  Case c = builtin_case("water-forced");
  c.numerics.N = 20;
  c.time.periods = 2.0;
  c.balance.tolerance = 1e-3;
  ASSERT_TRUE(c.numerics.viscosity && c.numerics.turbulence && c.numerics.density_diffusion &&
              c.numerics.shifting);
  Simulation sim(c, 1);
  const RunResult r = sim.run();
  const auto& Ed = r.series.column("E_diss_over_dE");
  std::printf("[violent N=20 2 T] status %d, steps %ld, checked %ld, max |R|/dE = %.3e, "
              "E_diss/dE = %.4f, reflections %ld, %.1f s%s%s\n",
              static_cast<int>(r.status), r.steps, r.checked_steps, r.max_abs_residual_over_dE,
              Ed.back(), sim.reflections(), r.wall_seconds, r.message.empty() ? "" : ": ",
              r.message.c_str());
  // where the residual builds up: R / dE and the budget terms every 0.1 T
  const auto& tT = r.series.column("t_over_T");
  const auto& R = r.series.column("residual");
  const auto &EV = r.series.column("E_V"), &EVt = r.series.column("E_V_turb");
  const auto &Edl = r.series.column("E_delta"), &Es = r.series.column("E_shift");
  const auto &Et = r.series.column("E_tic"), &Ew = r.series.column("E_wall");
  double next = 0;
  for (std::size_t k = 0; k < tT.size(); ++k) {
    if (tT[k] + 1e-9 < next && k + 1 != tT.size()) continue;
    next += 0.1;
    std::printf("  t/T = %.3f: R/dE = %+.3e; E_V %.3e, E_V_turb %.3e, E_delta %.3e, E_shift "
                "%+.3e, E_tic %+.3e, E_wall %+.3e (/dE)\n",
                tT[k], R[k] / sim.dE(), EV[k] / sim.dE(), EVt[k] / sim.dE(), Edl[k] / sim.dE(),
                Es[k] / sim.dE(), Et[k] / sim.dE(), Ew[k] / sim.dE());
  }
  EXPECT_EQ(r.status, RunStatus::Ok) << r.message;
  EXPECT_EQ(r.checked_steps, r.steps);
  EXPECT_LE(r.max_abs_residual_over_dE, 1e-3);
  EXPECT_NEAR(r.t_reached, 2.0 * sim.period(), 1e-9);
  EXPECT_GT(Ed.back(), 0.0);
}

// The IMEX scheme on the smoothed model (smooth surface and layer switches of the shifting,
// soft cap of |delta u|; docs/numerics.md, "Smooth surface switches"): the violent case at
// N = 20 over 2 periods passes the balance after every step at a few acoustic steps per step
// (RK4 on the same model: kappa 30-33). Measured with numerics.implicit_shifting (the default):
// kappa 2.79, max |R|/dE 1.7e-4, E_diss/dE 1.457, 131 s on 2 threads (without it: kappa 2.64,
// 2.8e-4).
TEST(LongImexViolent, SmoothedModelPassesTwoPeriodsN20) {
  Case c = builtin_case("water-forced");
  c.numerics.N = 20;
  c.time.periods = 2.0;
  c.numerics.integrator = Integrator::ARK4;
  c.numerics.fs_blend_surface = 0.1;
  c.numerics.fs_blend_layer = 0.04;
  c.numerics.shift_cap_knee = 0.8;
  Simulation sim(c, 1);
  const RunResult r = sim.run();
  const double kappa = static_cast<double>(sim.steps()) / sim.acoustic_steps();
  std::printf("[ark4 smoothed N=20 2 T] status %d, steps %ld, kappa %.2f, max |R|/dE = %.3e, "
              "E_diss/dE = %.4f, %.1f s\n",
              static_cast<int>(r.status), r.steps, kappa, r.max_abs_residual_over_dE,
              r.series.column("E_diss_over_dE").back(), r.wall_seconds);
  ASSERT_EQ(r.status, RunStatus::Ok) << r.message;
  EXPECT_EQ(r.checked_steps, r.steps);
  EXPECT_LE(r.max_abs_residual_over_dE, c.balance.tolerance);
  EXPECT_NEAR(r.t_reached, 2.0 * sim.period(), 1e-9);
  EXPECT_LE(kappa, 4.0) << "measured 1.9-2.6 on four other seeds";
}

// F_y against the momentum balance over 2 periods at N = 20. Known failure since the fix
// 60b0906 (README, "Known problems"): 1.079 % RMS (81 631 steps, 385 with reflections left out);
// the difference is the net force of the u div du and TIC terms, which do not conserve momentum.
TEST(LongPhysicsForce, WallForceMatchesMomentumBalanceN20) {
  const ForceCheck f = force_check(20, 2.0);
  EXPECT_LT(f.rms_err, 0.01 * f.rms_F);
  EXPECT_GT(f.steps, 1000);
}

// ---- Known failures, moved out of the fast suite (CI) so that main stays green while they
// stay honest. Each one is an open physics problem described on its issue:
//  - Taylor-Green 30x30 over [0.1, 0.3] s: +8 % (resolution; 50 x 50 passes in the fast suite).
//  - LongPhysicsForce above: 1.079 % against 1 % (the scheme's momentum-non-conserving terms).

// 30 x 30 for 0.3 s, ln E_K fitted over [0.1, 0.3] s (50 x 50 over 0.5 s passes in the fast
// suite). Fails by resolution: decay rate +8.2 % (seeds 1-3: +8.1 to +9.1 %; +2.1 % at 40 x 40,
// +0.3 % at 50 x 50). At 30 x 30 the density diffusion, nu_delta = (C_delta 4 dr)^2 ||D||, takes
// 3.6-4.4 % of the kinetic-energy loss (0.5-0.7 % at 50 x 50), and between 0.1 and 0.2 s, while
// the shifting turns the strained lattice into an isotropic distribution, E_K loses 2 % against
// the closed form (0.8 % at 50 x 50). After that the rate is right: +3.4 % fitted over [0.1, 0.5].
TEST(PhysicsTaylorGreen, DecayRateAndBudget30x30) {
  expect_taylor_green(run_taylor_green(30, 0.3, 0.1));
}

}  // namespace
}  // namespace slosh
