// The energy budget of MODEL.md section 5 and INTERFACE.md (sign conventions):
//   R(t) = [E_M + E_C](t) - [E_M + E_C](0) - E_ext(t) + E_diss(t),
//   E_diss = E_V + E_V_turb + E_N,  E_N = E_delta + E_shift + E_tic + E_hyd + E_wall,
// checked in the conservative limit (R is the time-integration error only and shrinks with
// dt), one term at a time, for the signs of the viscous terms, for the wall exchange of the
// pressure-continuity power, against the momentum balance (F_y), for thread independence
// and for the semi-discrete identity dE_M/dt + dE_C/dt = sum of the stage powers.
// The violent long run (N = 20, 2 periods) is in tests/long/test_long_physics.cpp.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "case.hpp"
#include "case_io.hpp"
#include "energy.hpp"
#include "ghosts.hpp"
#include "kernel.hpp"
#include "motion.hpp"
#include "particles.hpp"
#include "rhs.hpp"
#include "simulation.hpp"
#include "thread_check.hpp"
#include "summation.hpp"

namespace slosh {
namespace {

// ------------------------------------------------------------------ set-ups

// The conservative limit (the base of the one-term runs; the tilted release adds the wall
// correction back): inviscid, no turbulence, no density diffusion, no shifting, no
// tensile control, mirror ghosts without the hydrostatic correction of their pressure (whose
// work E_hyd is a term of its own, checked as one of the one-term runs), tank at rest, fixed
// time step, no lattice noise. The spray reflection keeps its default (on); its energy change
// is booked exactly in E_wall.
Case conservative_case(int N, double dt) {
  Case c = builtin_case("hydrostatic");
  c.numerics.N = N;
  c.fluid.mu = 0;
  c.numerics.viscosity = false;
  c.numerics.turbulence = false;
  c.numerics.density_diffusion = false;
  c.numerics.shifting = false;
  c.numerics.tensile_control = false;
  c.numerics.wall_hydrostatic = false;
  c.motion.law = MotionLawKind::None;
  c.numerics.dt_fixed = dt;
  c.ensemble.noise = 0;
  c.tank.meniscus_height = 0;
  return c;
}

// Tilts the free surface of the initial lattice by the shear map y' = y (1 + s (x - L/2) / L)
// (masses and densities kept), so that the liquid is released from rest and sloshes.
void tilt(Particles& p, double L, double s) {
  for (std::size_t i = 0; i < p.size(); ++i) p.y[i] *= 1.0 + s * (p.x[i] - 0.5 * L) / L;
}

// The same shear map, with each column in hydrostatic balance under its own tilted surface
// eta(x) = H f(x), f = 1 + s (x - L/2) / L: rho = rho0 exp(g (eta - y') / c0^2) (the EOS
// p = c0^2 (rho - rho0) integrated), and the mass m = rho dx dr f of the stretched cell. The
// kept densities of tilt() are those of the untilted depth, 5 % off at the walls for s = 0.1:
// that mismatch releases an acoustic pulse whose highest modes RK4 damps at dt = 1e-4 s
// (0.5 of the acoustic limit), which is not the asymptotic regime of the dt-halving check
// (measured at N = 12 over 0.5 s: max|R| ratio 4.4 between dt = 1e-4 and 5e-5 s, 25 between
// 5e-5 and 2.5e-5 s).
void tilt_hydrostatic(Particles& p, const Case& c, double s) {
  const double L = c.tank.L, H = c.tank.fill_height;
  const double rho0 = c.fluid.rho0, g = c.fluid.g, c0 = c.fluid.c0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double f = 1.0 + s * (p.x[i] - 0.5 * L) / L;
    p.y[i] *= f;
    const double rho = rho0 * std::exp(g * (H * f - p.y[i]) / (c0 * c0));
    p.m[i] *= rho / p.rho[i] * f;
    p.rho[i] = rho;
  }
}

struct BalanceRun {
  double E0 = 0;           // [E_M + E_C](0) after the tilt
  double EM0 = 0;          // E_M(0)
  double dEMC = 0;         // [E_M + E_C](t_end) - [E_M + E_C](0)
  double max_abs_R = 0;    // max over the steps of |R|
  double R_end = 0;
  EnergyIntegrals I;
  long steps = 0;
  double E_K_max = 0;      // largest kinetic energy reached
  long reflections = 0;    // spray reflections at the walls
};

// Runs the case from the hydrostatic tilted lattice to t_end with Simulation::step, checking
// the state and the residual (computed here: Simulation::residual() refers to the state before
// the tilt) after every step.
BalanceRun run_balance(const Case& c, double slope, double t_end) {
  Simulation sim(c, 1);
  tilt_hydrostatic(sim.particles(), c, slope);
  BalanceRun b;
  const Physics& ph = sim.physics();
  const Energies e0 = particle_energies(sim.particles(), ph.rho0, ph.c0, ph.g);
  b.E0 = e0.mechanical() + e0.E_C;
  b.EM0 = e0.mechanical();
  while (sim.time() < t_end * (1 - 1e-12)) {
    sim.step(t_end);
    sim.check_state(++b.steps);
    const Energies e = particle_energies(sim.particles(), ph.rho0, ph.c0, ph.g);
    const EnergyIntegrals& I = sim.integrals();
    const double R = e.mechanical() + e.E_C - b.E0 - I.E_ext + I.E_diss();
    b.max_abs_R = std::max(b.max_abs_R, std::fabs(R));
    b.E_K_max = std::max(b.E_K_max, e.E_K);
    b.R_end = R;
    b.dEMC = e.mechanical() + e.E_C - b.E0;
  }
  b.I = sim.integrals();
  b.reflections = sim.reflections();
  return b;
}

constexpr double kSlope = 0.1;

// ------------------------------------------------------------------ conservative limit

// The tilted release at N = 12 for 0.5 s with dt = 5e-5 s and 2.5e-5 s (the acoustic limit
// 1.5 h / c0 is 1.9e-4 s), run once. The walls are the product's: mirror ghosts with the
// hydrostatic correction of their pressure (Adami et al. 2012), whose work E_hyd is booked in
// E_N like every other term. Without it the mirror walls do not hold this inviscid liquid:
// the bottom corner particles drift through the floor under the tension of the first row
// (201 spray reflections by 0.5 s at dt = 5e-5 s, the first at 0.108 s), and each reflection
// is a jump that RK4 does not integrate. The spray reflection stays on (its energy change is
// booked exactly in E_wall); the test asserts that no particle needs it.
struct ConservativePair {
  BalanceRun a, b;  // dt, dt / 2
  double dt = 5e-5;
  double t_end = 0.5;
};

Case conservative_wall_case(double dt) {
  Case c = conservative_case(12, dt);
  c.numerics.wall_hydrostatic = true;
  return c;
}

const ConservativePair& conservative_pair() {
  static const ConservativePair pair = [] {
    ConservativePair p;
    p.a = run_balance(conservative_wall_case(p.dt), kSlope, p.t_end);
    p.b = run_balance(conservative_wall_case(0.5 * p.dt), kSlope, p.t_end);
    std::printf(
        "[conservative N=12, tilt %.2f] E_M(0) = %.6e J/m, max E_K = %.3e J/m\n"
        "  over %.2f s: dt = %.2e: max|R| = %.3e (%.2e E_M(0)), %ld reflections, E_hyd = "
        "%.2e E_M(0); dt/2: max|R| = %.3e, %ld reflections; ratio %.2f\n",
        kSlope, p.a.EM0, p.a.E_K_max, p.t_end, p.dt, p.a.max_abs_R, p.a.max_abs_R / p.a.EM0,
        p.a.reflections, p.a.I.E_hyd / p.a.EM0, p.b.max_abs_R, p.b.reflections,
        p.a.max_abs_R / p.b.max_abs_R);
    return p;
  }();
  return pair;
}

// Nothing but the pressure-continuity exchange and the wall correction does work: the
// dissipative terms are off, the tank is at rest, and no particle is reflected.
void expect_no_dissipation(const BalanceRun& r) {
  EXPECT_EQ(r.I.E_V, 0.0);
  EXPECT_EQ(r.I.E_V_turb, 0.0);
  EXPECT_EQ(r.I.E_delta, 0.0);
  EXPECT_EQ(r.I.E_shift, 0.0);
  EXPECT_EQ(r.I.E_tic, 0.0);
  EXPECT_EQ(r.I.E_ext, 0.0);
  EXPECT_EQ(r.I.E_wall, 0.0);
  EXPECT_LE(std::fabs(r.I.E_pc), 1e-12 * r.EM0);
  EXPECT_TRUE(std::isfinite(r.I.E_hyd));
}

#ifndef SLOSH_TEST_HELPERS_ONLY
// Issue 3's conservative limit. Over 0.5 s: |R| <= 1e-6 E_M(0), and R shrinks at least 8 times
// when dt is halved (RK4: the energy error of an oscillation is of order dt^5 per unit time,
// so ~32; measured 25).
TEST(EnergyConservative, TiltedReleaseOverHalfASecond) {
  const ConservativePair& p = conservative_pair();
  EXPECT_GT(p.a.E_K_max, 1e-4 * p.a.EM0) << "the tilted liquid should slosh";
  EXPECT_LE(p.a.max_abs_R, 1e-6 * p.a.EM0);
  EXPECT_LE(p.b.max_abs_R, 1e-6 * p.b.EM0);
  EXPECT_GE(p.a.max_abs_R / p.b.max_abs_R, 8.0) << "halving dt should cut max|R| by ~16-32";
  EXPECT_EQ(p.a.reflections, 0) << "particles crossed the mirror walls (dt = " << p.dt << ")";
  EXPECT_EQ(p.b.reflections, 0) << "particles crossed the mirror walls (dt = " << 0.5 * p.dt
                                << ")";
  expect_no_dissipation(p.a);
  expect_no_dissipation(p.b);
}
#endif

// ------------------------------------------------------------------ one term at a time

enum class Term { Viscosity, Turbulence, Diffusion, Shifting, Forcing, WallHydrostatic };

const char* term_name(Term t) {
  switch (t) {
    case Term::Viscosity: return "viscosity";
    case Term::Turbulence: return "turbulence";
    case Term::Diffusion: return "density diffusion";
    case Term::Shifting: return "shifting";
    case Term::Forcing: return "forcing";
    case Term::WallHydrostatic: return "hydrostatic wall correction";
  }
  return "";
}

// Time steps: the residual is the RK4 error of the acoustic modes the release excites
// (measured at N = 12 over 0.05 s, |R| / |integral| at dt = 2.5e-5 s: viscosity 1.4e-7,
// turbulence 1.5e-6, diffusion 5.6e-7, shifting 2.8e-7, forcing 4.2e-6; at 1.25e-5 s every
// ratio is below 1.4e-7). The hydrostatic wall correction does little work in this gentle
// slosh (2.4e-6 J/m = 5.5e-7 E_M(0) in 0.05 s: the near-floor particles hardly move
// vertically), so the absolute RK4 residual weighs more: 4.6e-6 of it at 2.5e-5 s, 1.4e-7 at
// 1.25e-5 s.
double one_term_dt(Term t) {
  return (t == Term::Turbulence || t == Term::Forcing || t == Term::WallHydrostatic) ? 1.25e-5
                                                                                    : 2.5e-5;
}

// How large the term's integral must get (in E_M(0)) for the check to mean something; the
// hydrostatic wall correction's, see above, is still 1e6 times the residual at 1.25e-5 s (which
// is 1.4e-7 of it).
double one_term_min_share(Term t) { return t == Term::WallHydrostatic ? 2e-7 : 1e-5; }

Case one_term_case(Term t) {
  Case c = conservative_case(12, one_term_dt(t));
  switch (t) {
    case Term::Viscosity:
      c.numerics.viscosity = true;
      c.fluid.mu = 0.5;  // nu = 5e-4 m^2/s: viscous time H^2 / nu = 1.8 s
      break;
    case Term::Turbulence:
      c.numerics.turbulence = true;
      c.numerics.C_S = 1.0;  // nu_T 31 times the paper's, so that it matters in 0.05 s
      break;
    case Term::Diffusion: c.numerics.density_diffusion = true; break;
    case Term::Shifting:
      c.numerics.shifting = true;
      c.numerics.shift_U = 0.2;  // a few times the slosh velocity (the tank is at rest)
      break;
    case Term::Forcing:
      c.motion.law = MotionLawKind::DampedCosine;
      c.motion.A = 0.01;  // peak tank acceleration A (2 pi f)^2 = 1.7 g
      break;
    case Term::WallHydrostatic: c.numerics.wall_hydrostatic = true; break;
  }
  return c;
}

// The integral of the switched-on term, with the sign that makes dE_M+C equal to it.
double term_integral(Term t, const EnergyIntegrals& I) {
  switch (t) {
    case Term::Viscosity: return -I.E_V;
    case Term::Turbulence: return -I.E_V_turb;
    case Term::Diffusion: return -I.E_delta;
    case Term::Shifting: return -I.E_shift;
    case Term::Forcing: return I.E_ext;
    case Term::WallHydrostatic: return -I.E_hyd;
  }
  return 0;
}

struct OneTermRun {
  double max_abs_diff = 0;  // max_t |dE_M+C(t) - X(t)|
  double max_abs_X = 0;     // max_t |X(t)|
  double EM0 = 0, X_end = 0, dEMC_end = 0;
  EnergyIntegrals I;
};

OneTermRun run_one_term(Term t, double t_end) {
  const Case c = one_term_case(t);
  Simulation sim(c, 1);
  tilt(sim.particles(), c.tank.L, kSlope);
  const Physics& ph = sim.physics();
  const Energies e0 = particle_energies(sim.particles(), ph.rho0, ph.c0, ph.g);
  const double E0 = e0.mechanical() + e0.E_C;
  OneTermRun r;
  r.EM0 = e0.mechanical();
  long steps = 0;
  while (sim.time() < t_end * (1 - 1e-12)) {
    sim.step(t_end);
    sim.check_state(++steps);
    const Energies e = particle_energies(sim.particles(), ph.rho0, ph.c0, ph.g);
    const double X = term_integral(t, sim.integrals());
    r.dEMC_end = e.mechanical() + e.E_C - E0;
    r.X_end = X;
    r.max_abs_diff = std::max(r.max_abs_diff, std::fabs(r.dEMC_end - X));
    r.max_abs_X = std::max(r.max_abs_X, std::fabs(X));
  }
  r.I = sim.integrals();
  std::printf("[one term: %s, dt %.3g s] dE_M+C = %+.9e J/m, integral = %+.9e J/m; "
              "max|diff| / max|integral| = %.3e (max|integral| %.3e J/m)\n",
              term_name(t), one_term_dt(t), r.dEMC_end, r.X_end, r.max_abs_diff / r.max_abs_X,
              r.max_abs_X);
  return r;
}

#ifndef SLOSH_TEST_HELPERS_ONLY
class EnergyOneTerm : public ::testing::TestWithParam<Term> {};

// From the conservative set-up, one term at a time for 0.05 s: at every step the change of
// E_M + E_C equals the integral of that term's power within 1e-6 of its largest magnitude.
TEST_P(EnergyOneTerm, ChangeOfEMCEqualsIntegralOfItsPower) {
  const Term t = GetParam();
  const OneTermRun r = run_one_term(t, 0.05);
  ASSERT_GT(r.max_abs_X, one_term_min_share(t) * r.EM0) << "the term should matter";
  EXPECT_LE(r.max_abs_diff, 1e-6 * r.max_abs_X);
  // the terms that are off contribute exactly nothing
  const EnergyIntegrals& I = r.I;
  if (t != Term::Viscosity) {
    EXPECT_EQ(I.E_V, 0.0);
  }
  if (t != Term::Turbulence) {
    EXPECT_EQ(I.E_V_turb, 0.0);
  }
  if (t != Term::Diffusion) {
    EXPECT_EQ(I.E_delta, 0.0);
  }
  if (t != Term::Shifting) {
    EXPECT_EQ(I.E_shift, 0.0);
  }
  if (t != Term::Forcing) {
    EXPECT_EQ(I.E_ext, 0.0);
  }
  if (t != Term::WallHydrostatic) {
    EXPECT_EQ(I.E_hyd, 0.0);
  }
  EXPECT_EQ(I.E_tic, 0.0);
  EXPECT_EQ(I.E_wall, 0.0);
  EXPECT_LE(std::fabs(I.E_pc), 1e-12 * r.EM0);
  if (t == Term::Viscosity) {
    EXPECT_GT(I.E_V, 0.0);
  }
  if (t == Term::Turbulence) {
    EXPECT_GT(I.E_V_turb, 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Energy, EnergyOneTerm,
                         ::testing::Values(Term::Viscosity, Term::Turbulence, Term::Diffusion,
                                           Term::Shifting, Term::Forcing, Term::WallHydrostatic),
                         [](const ::testing::TestParamInfo<Term>& i) {
                           switch (i.param) {
                             case Term::Viscosity: return std::string("Viscosity");
                             case Term::Turbulence: return std::string("Turbulence");
                             case Term::Diffusion: return std::string("DensityDiffusion");
                             case Term::Shifting: return std::string("Shifting");
                             case Term::Forcing: return std::string("Forcing");
                             case Term::WallHydrostatic: return std::string("WallHydrostatic");
                           }
                           return std::string("X");
                         });
#endif

// ------------------------------------------------------------------ signs

#ifndef SLOSH_TEST_HELPERS_ONLY
TEST(EnergySigns, ViscousDissipationNeverDecreasesInForcedWater) {
  Case c = builtin_case("water-forced");
  c.numerics.N = 12;
  c.time.periods = 0.6;
  Simulation sim(c, 1);
  const RunResult r = sim.run();
  ASSERT_EQ(r.status, RunStatus::Ok) << r.message;
  const auto& EV = r.series.column("E_V");
  const auto& EVt = r.series.column("E_V_turb");
  ASSERT_GE(EV.size(), 10u);
  for (std::size_t k = 1; k < EV.size(); ++k) {
    EXPECT_GE(EV[k], EV[k - 1]) << "row " << k;
    EXPECT_GE(EVt[k], EVt[k - 1]) << "row " << k;
  }
  EXPECT_GT(EV.back(), 0.0);
  EXPECT_GT(EVt.back(), 0.0);
  std::printf("[signs] E_V = %.3e, E_V_turb = %.3e, E_delta = %.3e, E_shift = %.3e J/m\n",
              EV.back(), EVt.back(), r.series.column("E_delta").back(),
              r.series.column("E_shift").back());
}

#endif

// ------------------------------------------------------------------ disturbed states

// A disturbed state: the forced-water case at N = 12 after `periods` periods.
std::unique_ptr<Simulation> disturbed(double periods) {
  Case c = builtin_case("water-forced");
  c.numerics.N = 12;
  auto sim = std::make_unique<Simulation>(c, 1);
  const double t = periods * sim->period();
  while (sim->time() < t * (1 - 1e-12)) {
    sim->step(t);
    sim->check_state(sim->steps());
  }
  return sim;
}

// The same physics with every term off except pressure and continuity.
Physics pressure_only(Physics ph) {
  ph.viscosity = ph.turbulence = ph.diffusion = ph.shifting = ph.tensile_control = false;
  return ph;
}

// Sum over particles of |m u . a| + |m p / rho^2 drho/dt| for a pressure-continuity-only
// evaluation: the scale of the pressure-continuity power before cancellation.
double pc_scale(const Particles& p, const Physics& ph) {
  Rhs rhs(pressure_only(ph));
  Derivatives d;
  rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(),
               p.size(), d);
  const auto& pr = rhs.pressure();
  NeumaierSum s;
  for (std::size_t i = 0; i < p.size(); ++i) {
    s.add(std::fabs(p.m[i] * (p.u[i] * d.u[i] + p.v[i] * d.v[i])));
    s.add(std::fabs(p.m[i] * pr[i] / (p.rho[i] * p.rho[i]) * d.rho[i]));
  }
  return s.value();
}

// The pressure-continuity power exchanged with the wall ghosts, recomputed here pair by pair
// from the last evaluation of `rhs` (ghosts carry their source's p and V):
//   sum_i V_i sum_{g ghost} [u_i . (-(p_i + p_g) grad_i W_ig V_g) + p_i / rho_i dc_ig],
//   dc_ig = -rho_i (u_g - u_i) . grad_i W_ig V_g.
struct WallExchange {
  double sum = 0;       // signed total (should be P_pc_wall)
  double abs_pairs = 0; // sum of |pair term|: the scale before cancellation
  double abs_particles = 0;  // sum over fluid particles of |their wall exchange|
};

// Sums term(i, j, s, rx, ry, F) over the pairs of a fluid particle i and a wall ghost j (of
// source s) within the kernel support, in the last evaluation of `rhs`; r_ij = (rx, ry),
// grad_i W_ij = F r_ij.
template <class PairTerm>
WallExchange sum_wall_pairs(const Rhs& rhs, std::size_t nf, PairTerm&& term_of) {
  const GhostSet& g = rhs.ghosts();
  const auto &X = rhs.point_x(), &Y = rhs.point_y();
  const WendlandC2& W = rhs.kernel();
  const double h2 = W.h() * W.h();
  NeumaierSum sum, abs_pairs, abs_particles;
  for (std::size_t i = 0; i < nf; ++i) {
    NeumaierSum mine;
    for (std::size_t k = 0; k < g.size(); ++k) {
      const std::size_t j = nf + k, s = g.src[k];
      const double rx = X[i] - X[j], ry = Y[i] - Y[j], r2 = rx * rx + ry * ry;
      if (r2 >= W.support() * W.support() || r2 <= 1e-24 * h2) continue;
      const double term = term_of(i, j, s, rx, ry, W.F(std::sqrt(r2)));
      sum.add(term);
      mine.add(term);
      abs_pairs.add(std::fabs(term));
    }
    abs_particles.add(std::fabs(mine.value()));
  }
  return {sum.value(), abs_pairs.value(), abs_particles.value()};
}

WallExchange wall_exchange(const Rhs& rhs, const Particles& p) {
  const auto &U = rhs.point_u(), &V = rhs.point_v();
  const auto& pr = rhs.pressure();
  return sum_wall_pairs(rhs, p.size(), [&](std::size_t i, std::size_t j, std::size_t s,
                                            double rx, double ry, double F) {
    const double Vi = p.m[i] / p.rho[i], Vj = p.m[s] / p.rho[s];
    const double fx = F * rx, fy = F * ry;
    const double fpx = -(pr[i] + pr[s]) * Vj * fx, fpy = -(pr[i] + pr[s]) * Vj * fy;
    const double dc = -p.rho[i] * ((U[j] - U[i]) * fx + (V[j] - V[i]) * fy) * Vj;
    return Vi * (U[i] * fpx + V[i] * fpy + pr[i] / p.rho[i] * dc);
  });
}

// The power of the hydrostatic correction of the ghost pressure (numerics.wall_hydrostatic),
// recomputed here pair by pair from its formula, dp_g = rho_s f . (x_g - x_s) with
// f = -phi j, phi = g + a_tank (Adami et al. 2012, eq. 27, one fluid source):
//   sum_i V_i sum_{g ghost} u_i . (-dp_g grad_i W_ig V_g).
WallExchange hydrostatic_wall_power(const Rhs& rhs, const Particles& p, double phi) {
  const auto& Y = rhs.point_y();
  return sum_wall_pairs(rhs, p.size(), [&](std::size_t i, std::size_t j, std::size_t s,
                                            double rx, double ry, double F) {
    const double Vi = p.m[i] / p.rho[i], Vg = p.m[s] / p.rho[s];
    const double dp = -phi * p.rho[s] * (Y[j] - p.y[s]);
    return Vi * (-dp * Vg * F) * (p.u[i] * rx + p.v[i] * ry);
  });
}

#ifndef SLOSH_TEST_HELPERS_ONLY
TEST(EnergyWalls, PressureContinuityExchangeWithMirrorWallsCancels) {
  for (double periods : {0.3, 0.55}) {
    const auto sim = disturbed(periods);
    const Particles& p = sim->particles();
    Rhs rhs(sim->physics());
    Derivatives d;
    StageTotals T = rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(),
                                 p.m.data(), p.size(), d);
    rhs.add_body_force(sim->tank().a, d, T);
    const WallExchange w = wall_exchange(rhs, p);
    const double S = pc_scale(p, sim->physics());
    std::printf("[walls t/T=%.2f] P_pc_wall = %.3e W/m (recomputed %.3e), sum |pair| %.3e, "
                "sum |particle| %.3e W/m (ratio %.2e); P_pc = %.3e W/m, pressure-continuity "
                "scale %.3e W/m (ratio %.2e); |P_ext| = %.3e W/m, ghosts %zu\n",
                periods, T.P_pc_wall, w.sum, w.abs_pairs, w.abs_particles,
                std::fabs(T.P_pc_wall) / w.abs_pairs, T.P_pc, S, std::fabs(T.P_pc) / S,
                std::fabs(T.P_ext), rhs.ghost_count());
    ASSERT_GT(rhs.ghost_count(), 0u);
    ASSERT_GT(S, 0.0);
    // the exchange is not zero particle by particle, only in the sum
    EXPECT_GT(w.abs_particles, 1e-3 * std::fabs(T.P_ext));
    EXPECT_LE(std::fabs(w.sum - T.P_pc_wall), 1e-12 * w.abs_pairs);
    EXPECT_LE(std::fabs(T.P_pc_wall), 1e-10 * w.abs_pairs);
    EXPECT_LE(std::fabs(T.P_pc), 1e-10 * S);
  }
}

// dE_M+C/dt = sum_i [m u . du/dt + m g dy/dt + m p / rho^2 drho/dt] of an evaluation of `rhs`
// at the state p, with its scale sum of |terms|.
struct RateOfEMC {
  NeumaierSum sum, scale;
  double value() const { return sum.value(); }
};

RateOfEMC rate_of_EMC(const Particles& p, const Physics& ph, const Rhs& rhs,
                      const Derivatives& d) {
  const auto& pr = rhs.pressure();
  RateOfEMC r;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double a = p.m[i] * (p.u[i] * d.u[i] + p.v[i] * d.v[i]);
    const double b = p.m[i] * ph.g * d.y[i];
    const double c = p.m[i] * pr[i] / (p.rho[i] * p.rho[i]) * d.rho[i];
    r.sum.add(a);
    r.sum.add(b);
    r.sum.add(c);
    r.scale.add(std::fabs(a) + std::fabs(b) + std::fabs(c));
  }
  return r;
}

// With the hydrostatic correction the ghost pressure is p_s + dp_g: the mirror part p_s still
// cancels pairwise (test above), the correction's exchange does not, so its power P_hyd is a
// budget term of its own. Checked: P_hyd equals its pair-by-pair recomputation; it does not
// vanish in the sum; and with pressure and continuity only, dE_M+C/dt = P_pc + P_hyd + P_ext
// holds to round-off, while leaving P_hyd out would break it by orders of magnitude.
TEST(EnergyWalls, HydrostaticCorrectionPowerIsItsOwnBudgetTerm) {
  for (double periods : {0.3, 0.55}) {
    const auto sim = disturbed(periods);
    ASSERT_TRUE(sim->config().numerics.wall_hydrostatic);
    const Particles& p = sim->particles();
    const Physics& ph = sim->physics();
    const double a = sim->tank().a, phi = ph.g + a;
    Rhs rhs(ph);
    Derivatives d;
    StageTotals T = rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(),
                                 p.m.data(), p.size(), d);
    rhs.add_body_force(a, d, T);
    const WallExchange w = hydrostatic_wall_power(rhs, p, phi);
    // pressure and continuity only: the whole rate of E_M + E_C
    Rhs rp(pressure_only(ph));
    Derivatives dp;
    StageTotals Tp = rp.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(),
                                 p.m.data(), p.size(), dp);
    rp.add_body_force(a, dp, Tp);
    const RateOfEMC lhs = rate_of_EMC(p, ph, rp, dp);
    const double rhs_sum = Tp.P_pc + Tp.P_hyd + Tp.P_ext;
    std::printf("[walls hydrostatic t/T=%.2f] phi = %.3f m/s^2: P_hyd = %.6e W/m (recomputed "
                "%.6e), sum |pair| %.3e, sum |particle| %.3e; pressure-continuity only: "
                "dE_M+C/dt = %+.9e, P_pc + P_hyd + P_ext = %+.9e W/m (P_pc %.2e, P_hyd %.3e, "
                "P_ext %.3e), |diff| / scale %.2e (scale %.3e)\n",
                periods, phi, T.P_hyd, w.sum, w.abs_pairs, w.abs_particles, lhs.value(), rhs_sum,
                Tp.P_pc, Tp.P_hyd, Tp.P_ext, std::fabs(lhs.value() - rhs_sum) / lhs.scale.value(),
                lhs.scale.value());
    ASSERT_GT(w.abs_pairs, 0.0);
    EXPECT_LE(std::fabs(w.sum - T.P_hyd), 1e-12 * w.abs_pairs);
    EXPECT_EQ(Tp.P_hyd, T.P_hyd) << "the correction's power depends on the other terms";
    // it does not cancel in the sum
    EXPECT_GT(std::fabs(T.P_hyd), 1e-3 * w.abs_pairs);
    EXPECT_LE(std::fabs(lhs.value() - rhs_sum), 1e-12 * lhs.scale.value());
    EXPECT_LE(std::fabs(Tp.P_pc), 1e-10 * lhs.scale.value());
    EXPECT_GT(std::fabs(Tp.P_hyd), 1e-8 * lhs.scale.value())
        << "the identity would hold without it";
  }
}

TEST(EnergySemiDiscrete, PowerSumEqualsRateOfEMC) {
  for (double periods : {0.3, 0.55}) {
    const auto sim = disturbed(periods);
    const Particles& p = sim->particles();
    const Physics& ph = sim->physics();
    Rhs rhs(ph);
    Derivatives d;
    StageTotals T = rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(),
                                 p.m.data(), p.size(), d);
    rhs.add_body_force(sim->tank().a, d, T);
    const RateOfEMC lhs = rate_of_EMC(p, ph, rhs, d);
    const double rhs_sum =
        T.P_V + T.P_V_turb + T.P_delta + T.P_shift + T.P_tic + T.P_hyd + T.P_pc + T.P_ext;
    std::printf("[semi-discrete t/T=%.2f] dE_M+C/dt = %+.12e, sum P = %+.12e W/m, |diff| / "
                "scale = %.2e (scale %.3e)\n",
                periods, lhs.value(), rhs_sum, std::fabs(lhs.value() - rhs_sum) / lhs.scale.value(),
                lhs.scale.value());
    EXPECT_LE(std::fabs(lhs.value() - rhs_sum), 1e-12 * lhs.scale.value());
  }
}

#endif

// ------------------------------------------------------------------ force

// F_y (the RK4-weighted wall force of a step) against the momentum balance of that step,
//   F_y = M (g + <a_tank>) + [sum m v (t + dt) - sum m v (t)] / dt,
// <a_tank> = (a(t) + 4 a(t + dt/2) + a(t + dt)) / 6 (the RK4 stage weights). Steps with a
// spray reflection (which reverses a particle's velocity outside the RK4 step) are left out.
struct ForceCheck {
  double rms_err = 0, rms_F = 0, max_err = 0;
  long steps = 0, skipped = 0;
  double rms_err_all = 0;  // including the reflection steps
  // the net forces of the two momentum-non-conserving terms, and the error left with them
  double rms_tic = 0, rms_udiv = 0, rms_err_complete = 0;
};

// `exact`: switch off the two terms that do not conserve momentum (the quasi-Lagrangian
// -rho0 u_i div(du) term and the tensile-instability control), for which the identity holds
// to round-off.
ForceCheck force_check(int N, double periods, bool exact = false) {
  Case c = builtin_case("water-forced");
  c.numerics.N = N;
  if (exact) {
    c.numerics.shifting_u_div_du = false;
    c.numerics.tensile_control = false;
  }
  Simulation sim(c, 1);
  sim.set_momentum_diagnostics(true);
  const auto law = make_motion_law(c.motion);
  const double t_end = periods * sim.period(), M = sim.liquid_mass(), g = c.fluid.g;
  auto mom = [&] {
    NeumaierSum s;
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i) s.add(p.m[i] * p.v[i]);
    return s.value();
  };
  ForceCheck f;
  double se = 0, sF = 0, seall = 0, stic = 0, sud = 0, sec = 0;
  long n_all = 0;
  while (sim.time() < t_end * (1 - 1e-12)) {
    const double t0 = sim.time(), P0 = mom();
    const long refl0 = sim.reflections();
    const double dt = sim.step(t_end);
    sim.check_state(sim.steps());
    const double a =
        (law->at(t0).a + 4 * law->at(t0 + 0.5 * dt).a + law->at(t0 + dt).a) / 6.0;
    const double F_bal = M * (g + a) + (mom() - P0) / dt;
    const double e = sim.last_force() - F_bal;
    seall += e * e;
    ++n_all;
    if (sim.reflections() != refl0) {
      ++f.skipped;
      continue;
    }
    se += e * e;
    sF += sim.last_force() * sim.last_force();
    const double ftic = sim.last_force_tic(), fud = sim.last_force_udiv();
    stic += ftic * ftic;
    sud += fud * fud;
    sec += (e + ftic + fud) * (e + ftic + fud);
    f.max_err = std::max(f.max_err, std::fabs(e));
    ++f.steps;
  }
  f.rms_err = std::sqrt(se / f.steps);
  f.rms_F = std::sqrt(sF / f.steps);
  f.rms_err_all = std::sqrt(seall / n_all);
  f.rms_tic = std::sqrt(stic / f.steps);
  f.rms_udiv = std::sqrt(sud / f.steps);
  f.rms_err_complete = std::sqrt(sec / f.steps);
  std::printf("[force N=%d %.2f T%s] RMS(F_y - balance) = %.4e N/m = %.4g %% of RMS(F_y) = "
              "%.4e N/m; max err %.3e N/m; %ld steps, %ld with reflections left out (RMS with "
              "them %.4g %%)\n",
              N, periods, exact ? ", no u div du, no TIC" : "", f.rms_err,
              100 * f.rms_err / f.rms_F, f.rms_F, f.max_err, f.steps, f.skipped,
              100 * f.rms_err_all / f.rms_F);
  std::printf("  net forces (RMS, %% of RMS(F_y)): TIC %.4g %%, u div du (fluid pairs) %.4g %%; "
              "F_y + both - balance: %.3e %%\n",
              100 * f.rms_tic / f.rms_F, 100 * f.rms_udiv / f.rms_F,
              100 * f.rms_err_complete / f.rms_F);
  return f;
}

#ifndef SLOSH_TEST_HELPERS_ONLY
// Without the two momentum-non-conserving terms the wall force is exactly the momentum
// change: this isolates the F_y bookkeeping from the physics of those terms.
TEST(EnergyForce, WallForceIsExactMomentumChangeWithConservativeTerms) {
  const ForceCheck f = force_check(12, 0.6, true);
  EXPECT_LT(f.rms_err, 1e-9 * f.rms_F);
  EXPECT_EQ(f.skipped, 0);
  EXPECT_GT(f.steps, 100);
}

// With every term on, over 0.6 periods at N = 12: 0.023 % RMS with the hydrostatic wall
// correction (the tensile control then does almost no work, see docs/model.md); 1.67 % before it, when
// this test was a known failure of the long suite. The net forces: TIC 0.024 %, the fluid
// pairs' u div du 0.0034 % of RMS(F_y); with them the identity holds to 2e-14.
TEST(EnergyForce, WallForceMatchesMomentumBalanceN12) {
  const ForceCheck f = force_check(12, 0.6);
  EXPECT_LT(f.rms_err, 0.01 * f.rms_F);
  EXPECT_GT(f.steps, 100);
  // With every term on, the net forces of TIC and u div du are all that the wall force
  // misses: every other pair term is antisymmetric.
  EXPECT_LT(f.rms_err_complete, 1e-9 * f.rms_F);
  EXPECT_GT(f.rms_tic + f.rms_udiv, 0.0);
}

// The diagnostic pass only adds numbers: a run with it equals one without, bit for bit.
TEST(EnergyForce, MomentumDiagnosticsLeaveTheRunUnchanged) {
  Case c = builtin_case("water-forced");
  c.numerics.N = 10;
  Simulation a(c, 1), b(c, 1);
  b.set_momentum_diagnostics(true);
  double forces = 0;
  for (int k = 0; k < 60; ++k) {
    a.step(1.0);
    b.step(1.0);
    forces += std::fabs(b.last_force_tic()) + std::fabs(b.last_force_udiv());
  }
  EXPECT_EQ(a.last_force_tic(), 0.0);
  EXPECT_GT(forces, 0.0);
  EXPECT_EQ(a.time(), b.time());
  EXPECT_EQ(a.last_force(), b.last_force());
  const Particles &pa = a.particles(), &pb = b.particles();
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) {
    ASSERT_EQ(pa.x[i], pb.x[i]) << i;
    ASSERT_EQ(pa.v[i], pb.v[i]) << i;
    ASSERT_EQ(pa.rho[i], pb.rho[i]) << i;
  }
  EXPECT_EQ(a.residual(), b.residual());
}

// ------------------------------------------------------------------ threads

TEST(EnergyThreads, OneAndTwoThreadsGiveBitwiseIdenticalSeries) {
  Case c = builtin_case("water-forced");
  c.numerics.N = 12;
  c.time.periods = 0.3;
  expect_same_bits_on_one_and_two_threads(c, 7);
}
#endif

}  // namespace
}  // namespace slosh
