// The IMEX integrators (numerics.integrator = ark3 / ark4): the tableaux, the deterministic
// GMRES, the frozen density-diffusion operator, the implicit stage, and runs with them.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "case_io.hpp"
#include "krylov.hpp"
#include "rhs.hpp"
#include "simulation.hpp"
#include "tableau.hpp"
#include "thread_check.hpp"

namespace slosh {
namespace {

// ------------------------------------------------------------------ tableaux

using Mat = double[ArkTableau::kMaxStages][ArkTableau::kMaxStages];

// b . (A1 (A2 c)) and the other sums of the order conditions, for s stages
double dot(const double* a, const double* b, int s) {
  double r = 0;
  for (int i = 0; i < s; ++i) r += a[i] * b[i];
  return r;
}
void matvec(const Mat& A, const double* x, double* y, int s) {
  for (int i = 0; i < s; ++i) {
    y[i] = 0;
    for (int j = 0; j < s; ++j) y[i] += A[i][j] * x[j];
  }
}

// Order conditions of each tableau and of their coupling (Kennedy & Carpenter 2003, section 3:
// every tree with its vertices coloured explicit or implicit; b and c are shared, so a tree's
// colourings are the choices of ae or ai for each of its matrices), up to the scheme's order for
// the weights b and up to the embedded order for the weights d; row sums, explicitness of ae,
// the ESDIRK structure and stiff accuracy of ai.
void check_weights(const ArkTableau& t, const double* b, int order, const char* which) {
  SCOPED_TRACE(which);
  const int s = t.stages;
  const double tol = 1e-12;
  using Vec = std::array<double, ArkTableau::kMaxStages>;
  const auto had = [s](const Vec& x, const Vec& y) {
    Vec r{};
    for (int i = 0; i < s; ++i) r[i] = x[i] * y[i];
    return r;
  };
  const auto mul = [s](const Mat& A, const Vec& x) {
    Vec r{};
    matvec(A, x.data(), r.data(), s);
    return r;
  };
  const auto bdot = [&](const Vec& x) { return dot(b, x.data(), s); };
  Vec one{}, c{};
  for (int i = 0; i < s; ++i) {
    one[i] = 1.0;
    c[i] = t.c[i];
  }
  const Vec c2 = had(c, c), c3 = had(c2, c);
  EXPECT_NEAR(bdot(one), 1.0, tol);
  if (order >= 2) {
    EXPECT_NEAR(bdot(c), 0.5, tol);
  }
  if (order >= 3) {
    EXPECT_NEAR(bdot(c2), 1.0 / 3.0, tol);
  }
  if (order >= 4) {
    EXPECT_NEAR(bdot(c3), 0.25, tol);
  }
  if (order >= 5) {
    EXPECT_NEAR(bdot(had(c3, c)), 0.2, tol);
  }
  const Mat* As[2] = {&t.ae, &t.ai};
  for (const Mat* A1 : As) {
    const Vec Ac = mul(*A1, c), Ac2 = mul(*A1, c2), Ac3 = mul(*A1, c3);
    if (order >= 3) {
      EXPECT_NEAR(bdot(Ac), 1.0 / 6.0, tol);
    }
    if (order >= 4) {
      EXPECT_NEAR(bdot(had(c, Ac)), 1.0 / 8.0, tol);
      EXPECT_NEAR(bdot(Ac2), 1.0 / 12.0, tol);
    }
    if (order >= 5) {
      EXPECT_NEAR(bdot(had(c2, Ac)), 1.0 / 10.0, tol);
      EXPECT_NEAR(bdot(had(c, Ac2)), 1.0 / 15.0, tol);
      EXPECT_NEAR(bdot(Ac3), 1.0 / 20.0, tol);
    }
    for (const Mat* A2 : As) {
      const Vec A2c = mul(*A2, c);
      if (order >= 4) {
        EXPECT_NEAR(bdot(mul(*A1, A2c)), 1.0 / 24.0, tol);
      }
      if (order < 5) continue;
      EXPECT_NEAR(bdot(had(Ac, A2c)), 1.0 / 20.0, tol);
      EXPECT_NEAR(bdot(had(c, mul(*A1, A2c))), 1.0 / 30.0, tol);
      EXPECT_NEAR(bdot(mul(*A1, had(c, A2c))), 1.0 / 40.0, tol);
      EXPECT_NEAR(bdot(mul(*A1, mul(*A2, c2))), 1.0 / 60.0, tol);
      for (const Mat* A3 : As) {
        EXPECT_NEAR(bdot(mul(*A1, mul(*A2, mul(*A3, c)))), 1.0 / 120.0, tol);
      }
    }
  }
}

void check_tableau(const ArkTableau& t) {
  SCOPED_TRACE(t.name);
  const int s = t.stages;
  ASSERT_LE(s, ArkTableau::kMaxStages);
  const double tol = 1e-12;
  for (int i = 0; i < s; ++i) {
    double re = 0, ri = 0;
    for (int j = 0; j < s; ++j) {
      re += t.ae[i][j];
      ri += t.ai[i][j];
      if (j >= i) {
        EXPECT_EQ(t.ae[i][j], 0.0) << "ae not explicit at " << i << "," << j;
      }
      if (j > i) {
        EXPECT_EQ(t.ai[i][j], 0.0) << "ai not diagonally implicit at " << i << "," << j;
      }
    }
    EXPECT_NEAR(re, t.c[i], tol) << "row sum of ae, row " << i;
    EXPECT_NEAR(ri, t.c[i], tol) << "row sum of ai, row " << i;
    EXPECT_NEAR(t.ai[s - 1][i], t.b[i], tol) << "stiff accuracy";
    if (i > 0) {
      EXPECT_NEAR(t.ai[i][i], t.ai[1][1], tol) << "constant diagonal";
    }
  }
  EXPECT_EQ(t.ai[0][0], 0.0);
  check_weights(t, t.b, t.order, "b");
  check_weights(t, t.d, t.embedded_order, "d");
  // the embedded weights differ from b at the scheme's order: d does not satisfy b's conditions
  double dc[ArkTableau::kMaxStages];
  for (int i = 0; i < s; ++i) dc[i] = std::pow(t.c[i], t.order - 1);
  EXPECT_GT(std::fabs(dot(t.d, dc, s) - 1.0 / t.order), 1e-6);
}

TEST(ImexTableau, Ark3SatisfiesItsOrderConditions) { check_tableau(ark3_tableau()); }
TEST(ImexTableau, Ark4SatisfiesItsOrderConditions) { check_tableau(ark4_tableau()); }
TEST(ImexTableau, Ark5SatisfiesItsOrderConditions) { check_tableau(ark5_tableau()); }

// ------------------------------------------------------------------ GMRES

// 1D convection-diffusion on n points, (I - z (D2 + a D1)) x = b: non-symmetric, with a
// diagonal that varies, like the implicit stage.
struct TestSystem {
  std::size_t n;
  std::vector<double> diag, lower, upper;
  void apply(const double* x, double* y) const {
    for (std::size_t i = 0; i < n; ++i) {
      y[i] = diag[i] * x[i];
      if (i > 0) y[i] += lower[i] * x[i - 1];
      if (i + 1 < n) y[i] += upper[i] * x[i + 1];
    }
  }
};

TestSystem make_system(std::size_t n) {
  TestSystem s{n, std::vector<double>(n), std::vector<double>(n), std::vector<double>(n)};
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 5.0 + 20.0 * std::sin(0.01 * static_cast<double>(i)) *
                               std::sin(0.01 * static_cast<double>(i));
    s.diag[i] = 1.0 + 2.0 * z;
    s.lower[i] = -z * 1.3;
    s.upper[i] = -z * 0.7;
  }
  return s;
}

TEST(ImexKrylov, GmresSolvesANonSymmetricSystemToItsTolerance) {
  const std::size_t n = 3000;
  const TestSystem sys = make_system(n);
  std::vector<double> x_true(n), b(n), x(n, 0.0), inv(n), r(n);
  for (std::size_t i = 0; i < n; ++i) x_true[i] = std::cos(0.37 * static_cast<double>(i));
  sys.apply(x_true.data(), b.data());
  for (std::size_t i = 0; i < n; ++i) inv[i] = 1.0 / sys.diag[i];
  const LinearOperator op = [&](const double* in, double* out) { sys.apply(in, out); };
  KrylovWork work;
  for (double tol : {1e-6, 1e-10}) {
    const KrylovResult kr = gmres(op, b.data(), x.data(), n, inv.data(), tol, 0.0, 2000, 20,
                                  true, work);
    ASSERT_TRUE(kr.converged) << "tol " << tol << ": residual " << kr.residual_norm;
    sys.apply(x.data(), r.data());
    double rr = 0, bb = 0, err = 0, xx = 0;
    for (std::size_t i = 0; i < n; ++i) {
      rr += (b[i] - r[i]) * (b[i] - r[i]);
      bb += b[i] * b[i];
      err += (x[i] - x_true[i]) * (x[i] - x_true[i]);
      xx += x_true[i] * x_true[i];
    }
    // the true residual meets the tolerance (the estimate may be below it by round-off)
    EXPECT_LE(std::sqrt(rr), 1.01 * tol * std::sqrt(bb)) << "tol " << tol;
    EXPECT_GT(std::sqrt(rr), 1e-4 * tol * std::sqrt(bb)) << "it should stop near the tolerance";
    // cond(A) is about 30 here: the error follows the residual
    EXPECT_LE(std::sqrt(err), 100 * tol * std::sqrt(xx)) << "tol " << tol;
    EXPECT_GE(kr.iterations, 2);
  }
  // too few iterations: reported as not converged, with its residual
  const KrylovResult few =
      gmres(op, b.data(), x.data(), n, inv.data(), 1e-12, 0.0, 3, 20, true, work);
  EXPECT_FALSE(few.converged);
  EXPECT_EQ(few.iterations, 3);
  EXPECT_GT(few.residual_norm, 1e-12 * few.rhs_norm);
}

// The implicit stages start GMRES from the stage before's rate: the tolerance stays relative to
// ||b||, so a close first iterate needs fewer iterations, and one product for its residual.
TEST(ImexKrylov, GmresFromAGuessStopsEarlierAtTheSameTolerance) {
  const std::size_t n = 3000;
  const TestSystem sys = make_system(n);
  std::vector<double> x_true(n), b(n), inv(n), r(n);
  for (std::size_t i = 0; i < n; ++i) x_true[i] = std::cos(0.37 * static_cast<double>(i));
  sys.apply(x_true.data(), b.data());
  for (std::size_t i = 0; i < n; ++i) inv[i] = 1.0 / sys.diag[i];
  const LinearOperator op = [&](const double* in, double* out) { sys.apply(in, out); };
  KrylovWork work;
  const double tol = 1e-9;
  std::vector<double> x0(n, 0.0);
  const KrylovResult cold = gmres(op, b.data(), x0.data(), n, inv.data(), tol, 0.0, 2000, 20,
                                  true, work);
  ASSERT_TRUE(cold.converged);
  // a first iterate off by 1e-4 of the solution, smooth like a stage's change of rate
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i)
    x[i] = x_true[i] * (1.0 + 1e-4 * std::sin(0.003 * static_cast<double>(i)));
  const KrylovResult warm = gmres(op, b.data(), x.data(), n, inv.data(), tol, 0.0, 2000, 20,
                                  false, work);
  ASSERT_TRUE(warm.converged);
  EXPECT_GE(warm.products, warm.iterations + 1) << "the guess's residual costs one product";
  EXPECT_LT(warm.iterations, cold.iterations);
  sys.apply(x.data(), r.data());
  double rr = 0, bb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    rr += (b[i] - r[i]) * (b[i] - r[i]);
    bb += b[i] * b[i];
  }
  EXPECT_LE(std::sqrt(rr), 1.01 * tol * std::sqrt(bb)) << "same tolerance, relative to ||b||";
  // the solution itself as the guess: converged without an iteration
  std::vector<double> xs = x_true;
  const KrylovResult exact = gmres(op, b.data(), xs.data(), n, inv.data(), 1e-6, 0.0, 2000, 20,
                                   false, work);
  EXPECT_TRUE(exact.converged);
  EXPECT_EQ(exact.iterations, 0);
  EXPECT_EQ(exact.products, 1);
}

TEST(ImexKrylov, GmresRestartsAndIsThreadIndependent) {
  const std::size_t n = 2000;
  const TestSystem sys = make_system(n);
  std::vector<double> b(n), inv(n);
  for (std::size_t i = 0; i < n; ++i) {
    b[i] = std::sin(0.11 * static_cast<double>(i)) + 0.1;
    inv[i] = 1.0 / sys.diag[i];
  }
  const LinearOperator op = [&](const double* in, double* out) { sys.apply(in, out); };
  const int saved = omp_get_max_threads();
  std::vector<double> x1(n), x2(n);
  KrylovWork work;
  omp_set_num_threads(1);
  const KrylovResult a = gmres(op, b.data(), x1.data(), n, inv.data(), 1e-9, 0.0, 500, 4, true,
                               work);
  omp_set_num_threads(2);
  const KrylovResult c = gmres(op, b.data(), x2.data(), n, inv.data(), 1e-9, 0.0, 500, 4, true,
                               work);
  omp_set_num_threads(saved);
  ASSERT_TRUE(a.converged);
  EXPECT_GT(a.products, a.iterations) << "restart 4 should need restarts (true residuals)";
  EXPECT_EQ(a.iterations, c.iterations);
  EXPECT_EQ(std::memcmp(x1.data(), x2.data(), n * sizeof(double)), 0);
}

// ------------------------------------------------------------------ the operator

// A violent state: water-forced at N = 12 after 0.4 T with RK4 (the liquid has hit the floor
// and the roof region, ||D|| is large).
Simulation& violent_state() {
  static Simulation* sim = [] {
    Case c = builtin_case("water-forced");
    c.numerics.N = 12;
    c.time.periods = 0.4;
    auto* s = new Simulation(c, 3);
    const RunResult r = s->run();
    EXPECT_EQ(r.status, RunStatus::Ok) << r.message;
    return s;
  }();
  return *sim;
}

TEST(ImexOperator, AppliedToItsOwnDensityItIsTheDensityDiffusionOfTheRhs) {
  Simulation& sim = violent_state();
  const Particles& p = sim.particles();
  const std::size_t nf = p.size();
  Rhs rhs(sim.physics());
  Derivatives d;
  rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(), nf, d,
               true);
  Rhs op(sim.physics());
  op.set_delta_in_rho(false);  // d.rho_delta: the density diffusion alone
  // the classes of the first evaluation (prepare_delta does not reclassify): evaluate first
  op.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(), nf, d,
              true);
  op.prepare_delta(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(), nf);
  std::vector<double> Ar(nf);
  op.apply_delta(p.rho.data(), Ar.data());
  double maxd = 0, maxerr = 0, max_rate = 0;
  for (std::size_t i = 0; i < nf; ++i) {
    maxd = std::max(maxd, std::fabs(d.rho_delta[i]));
    maxerr = std::max(maxerr, std::fabs(Ar[i] - d.rho_delta[i]));
    max_rate = std::max(max_rate, op.delta_rate()[i]);
  }
  ASSERT_GT(maxd, 0.0);
  EXPECT_LE(maxerr, 1e-5 * maxd) << "max |D_0 rho - rho_delta| " << maxerr << " of " << maxd;
  EXPECT_GT(max_rate, 0.0);
  // linear and homogeneous: a constant field has no diffusion, a sum is the sum
  std::vector<double> one(nf, 1000.0), r2(nf), a2(nf), a3(nf);
  op.apply_delta(one.data(), a2.data());
  for (double v : a2) EXPECT_LE(std::fabs(v), 1e-9 * maxd);
  for (std::size_t i = 0; i < nf; ++i) r2[i] = 2.0 * p.rho[i] + one[i];
  op.apply_delta(r2.data(), a3.data());
  double lin = 0;
  for (std::size_t i = 0; i < nf; ++i) lin = std::max(lin, std::fabs(a3[i] - 2.0 * Ar[i]));
  EXPECT_LE(lin, 1e-9 * maxd);
}

// numerics.implicit_shifting: S_0 applied to the density it was prepared at is the
// shifting's continuity terms of the right-hand side at that state, and the operator is D_0 + S_0.
TEST(ImexOperator, ShiftingPartIsTheShiftingContinuityTermsOfTheRhs) {
  Simulation& sim = violent_state();
  const Particles& p = sim.particles();
  const std::size_t nf = p.size();
  ASSERT_TRUE(sim.physics().shifting);
  Rhs d0(sim.physics()), ds(sim.physics());
  d0.set_delta_in_rho(false);
  ds.set_delta_in_rho(false);
  ds.set_shift_implicit(true);
  ASSERT_TRUE(ds.shift_implicit());
  Derivatives e0, es;  // rho_delta: the density diffusion, and with the shifting's terms
  for (auto [op, d] : {std::pair{&d0, &e0}, std::pair{&ds, &es}}) {
    op->evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(), nf,
                 *d, true);
    op->prepare_delta(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(),
                      nf);
  }
  std::vector<double> A0(nf), As(nf), S(nf);
  d0.apply_delta(p.rho.data(), A0.data());
  ds.apply_delta(p.rho.data(), As.data());
  ds.apply_shift(p.rho.data(), S.data());
  double maxs = 0, err_s = 0, err_sum = 0, err_split = 0, maxd = 0;
  for (std::size_t i = 0; i < nf; ++i) {
    const double shift_rate = es.rho_delta[i] - e0.rho_delta[i];  // pass_main's drho_s
    // the explicit part keeps only the Lagrangian continuity term
    EXPECT_NEAR(es.rho[i] + shift_rate, e0.rho[i],
                1e-10 * (std::fabs(e0.rho[i]) + std::fabs(e0.rho_delta[i]) + 1.0)) << i;
    maxs = std::max(maxs, std::fabs(shift_rate));
    maxd = std::max(maxd, std::fabs(es.rho_delta[i]));
    err_s = std::max(err_s, std::fabs(S[i] - shift_rate));
    err_sum = std::max(err_sum, std::fabs(As[i] - es.rho_delta[i]));
    err_split = std::max(err_split, std::fabs(As[i] - A0[i] - S[i]));
  }
  ASSERT_GT(maxs, 0.0) << "no shifting at the violent state";
  EXPECT_LE(err_s, 1e-5 * maxs) << "S_0 rho against the shifting's continuity terms";
  EXPECT_LE(err_sum, 1e-5 * maxd) << "(D_0 + S_0) rho against rho_delta";
  EXPECT_LE(err_split, 1e-9 * maxd) << "apply_delta = D_0 + apply_shift";
  // linear: S_0(2 rho) = 2 S_0(rho)
  std::vector<double> r2(nf), S2(nf);
  for (std::size_t i = 0; i < nf; ++i) r2[i] = 2.0 * p.rho[i];
  ds.apply_shift(r2.data(), S2.data());
  for (std::size_t i = 0; i < nf; ++i) EXPECT_NEAR(S2[i], 2.0 * S[i], 1e-12 * maxs) << i;
}

// The implicit stage as simulation.cpp solves it: (I - z D_0) drho = z D_0 rho*. Its rate
// fi = drho / z is D_0(rho* + drho) up to the solver tolerance, and the power booked from fi
// is the pair-by-pair power of the density diffusion at the stage density.
TEST(ImexOperator, ImplicitStageRateIsTheOperatorAtTheStageDensity) {
  Simulation& sim = violent_state();
  const Particles& p = sim.particles();
  const std::size_t nf = p.size();
  const Physics& ph = sim.physics();
  Rhs op(ph);
  Derivatives d;
  op.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(), nf, d,
              true);
  op.prepare_delta(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(), p.m.data(), nf);
  double max_rate = 0;
  for (double r : op.delta_rate()) max_rate = std::max(max_rate, r);
  const double z = 40.0 / max_rate;  // far beyond the explicit limit: z max_rate = 40
  std::vector<double> b(nf), x(nf), inv(nf), Ax(nf), fi(nf), rho_s(nf), Ds(nf);
  op.apply_delta(p.rho.data(), b.data());
  for (std::size_t i = 0; i < nf; ++i) {
    b[i] *= z;
    inv[i] = 1.0 / (1.0 + z * op.delta_rate()[i]);
  }
  const LinearOperator A = [&](const double* in, double* out) {
    op.apply_delta(in, Ax.data());
    for (std::size_t i = 0; i < nf; ++i) out[i] = in[i] - z * Ax[i];
  };
  KrylovWork work;
  const double tol = 1e-10;
  const KrylovResult kr = gmres(A, b.data(), x.data(), nf, inv.data(), tol, 0.0, 500, 20, true,
                                work);
  ASSERT_TRUE(kr.converged) << kr.residual_norm;
  for (std::size_t i = 0; i < nf; ++i) {
    rho_s[i] = p.rho[i] + x[i];
    fi[i] = x[i] / z;
  }
  op.apply_delta(rho_s.data(), Ds.data());
  double maxD = 0, maxerr = 0;
  NeumaierSum P_fi, P_pairs;
  for (std::size_t i = 0; i < nf; ++i) {
    maxD = std::max(maxD, std::fabs(Ds[i]));
    maxerr = std::max(maxerr, std::fabs(fi[i] - Ds[i]));
    const double k = p.m[i] * ph.c0 * ph.c0 * (rho_s[i] - ph.rho0) / (rho_s[i] * rho_s[i]);
    P_fi.add(k * fi[i]);
    P_pairs.add(k * Ds[i]);
  }
  ASSERT_GT(maxD, 0.0);
  // ||r|| <= tol ||b|| with ||b|| = z ||D_0 rho*||: the rate error is of order tol ||D_0 rho*||
  EXPECT_LE(maxerr, 1e-6 * maxD) << "fi - D_0(rho_s)";
  EXPECT_NEAR(P_fi.value(), P_pairs.value(), 1e-6 * std::fabs(P_pairs.value()));
  EXPECT_LT(P_pairs.value(), 0.0) << "density diffusion dissipates";
  // stiff: the implicit step damps the diffusion rate (z D_0 is far beyond the explicit limit)
  double maxD0 = 0;
  for (std::size_t i = 0; i < nf; ++i) maxD0 = std::max(maxD0, std::fabs(b[i] / z));
  EXPECT_LT(maxD, maxD0);
}

// ------------------------------------------------------------------ runs

Case imex_case(Integrator integ, int N, double periods) {
  Case c = builtin_case("water-forced");
  c.numerics.integrator = integ;
  c.numerics.N = N;
  c.time.periods = periods;
  return c;
}

// max |R| at t = 0.05 s of water-forced N = 12 with every term on, fixed dt (the smooth
// release: no particle crosses a class threshold inside a step, classes are frozen per step)
double residual_at(Integrator integ, double dt) {
  Case c = imex_case(integ, 12, 0.05 * 6.51);
  c.numerics.dt_fixed = dt;
  Simulation sim(c, 1);
  const RunResult r = sim.run();
  EXPECT_EQ(r.status, RunStatus::Ok) << r.message;
  return r.max_abs_residual_over_dE;
}

TEST(ImexRun, ResidualFallsAtTheSchemesOrderUnderDtHalving) {
  // the residual of a step is of order dt^(p+1), over a fixed time dt^p: 2^p when halved.
  // ARK5 is held to order 4: on this case it falls as ARK4 does (measured over dt = 1.6e-4,
  // 8e-5, 4e-5, 2e-5 s: ratios 56, 18, 25 against ARK4's 24, 29, 28), order reduction of the
  // stiff density diffusion; its residual is smaller at equal dt (docs/numerics.md, "ark5")
  double fine[3] = {};
  int k = 0;
  for (Integrator integ : {Integrator::ARK3, Integrator::ARK4, Integrator::ARK5}) {
    const int order = integ == Integrator::ARK3 ? 3 : 4;
    const double a = residual_at(integ, 8e-5), b = residual_at(integ, 4e-5);
    SCOPED_TRACE(k);
    EXPECT_GT(a, 0.0);
    EXPECT_GE(a / b, 0.7 * std::pow(2.0, order)) << a << " -> " << b;
    EXPECT_LE(b, 1e-5);
    fine[k++] = b;
  }
  EXPECT_LT(fine[2], 0.7 * fine[1]) << "ARK5 " << fine[2] << " against ARK4 " << fine[1];
}

TEST(ImexRun, ViolentRunPassesTheBalanceAtTheAcousticStep) {
  Case c = imex_case(Integrator::ARK4, 12, 1.0);
  Simulation sim(c, 2);
  const RunResult r = sim.run();
  ASSERT_EQ(r.status, RunStatus::Ok) << r.message;
  EXPECT_LE(r.max_abs_residual_over_dE, c.balance.tolerance);
  EXPECT_EQ(r.checked_steps, r.steps);
  const double kappa = static_cast<double>(sim.steps()) / sim.acoustic_steps();
  EXPECT_LE(kappa, 1.5) << "the acoustic limit should set most steps";
  EXPECT_GT(sim.implicit_solves(), 0);
  EXPECT_GT(sim.integrals().E_delta, 0.0) << "density diffusion dissipates";
}

// The coupled tank is integrated in the same stages (explicit tableau); both the liquid's
// budget and the lab-frame budget of liquid and tank close.
TEST(ImexRun, CoupledRunPassesTheBalance) {
  Case c = builtin_case("water-coupled");
  c.numerics.integrator = Integrator::ARK4;
  c.numerics.N = 10;
  c.time.periods = 0.6;
  Simulation sim(c, 4);
  const RunResult r = sim.run();
  ASSERT_EQ(r.status, RunStatus::Ok) << r.message;
  EXPECT_LE(r.max_abs_residual_over_dE, c.balance.tolerance);
  EXPECT_LE(std::fabs(sim.residual_system()) / sim.dE(), c.balance.tolerance);
  EXPECT_GT(std::fabs(sim.tank().v), 0.0) << "the tank should move";
}

// The step-size control follows its error budget: with a budget 100 times smaller than the
// default it takes at least 1.5 times as many steps (here by shortening the next step, not
// by rejections), and the balance closes more tightly than with the default.
TEST(ImexRun, StepSizeControlShortensTheStep) {
  Case loose = imex_case(Integrator::ARK4, 10, 0.3);
  loose.numerics.delta_factor = 1e-4;  // the control's shortest step far below RK4's
  Case tight = loose;
  tight.numerics.error_per_period = 1e-6;
  Simulation a(loose, 5), b(tight, 5);
  const RunResult ra = a.run(), rb = b.run();
  ASSERT_EQ(ra.status, RunStatus::Ok) << ra.message;
  ASSERT_EQ(rb.status, RunStatus::Ok) << rb.message;
  EXPECT_GT(b.steps(), a.steps() + a.steps() / 2);
  EXPECT_LT(rb.max_abs_residual_over_dE, ra.max_abs_residual_over_dE);
}

// A step whose estimate exceeds four times its budget is redone shorter, and the rejected try
// leaves no trace. The first step (at rest nothing diffuses, so the control's RK4 floor is
// the acoustic step) is accepted at the acoustic limit with an estimate far above a budget
// this tight; the control then tries 0.2 of it, which is still too long, and redoes the step
// at most 0.2 of that. The state and the budget after it are those of a run without control
// taking the same step (its t_limit ends that step at the same time).
TEST(ImexRun, RejectedStepIsRedoneShorterAndLeavesNoTrace) {
  Case c = imex_case(Integrator::ARK4, 10, 0.3);
  c.numerics.delta_factor = 1e-12;  // the control's floor far below any step it tries
  c.numerics.error_per_period = 1e-12;
  Case free_run = c;
  free_run.numerics.error_per_period = 0.0;  // no control: the acoustic limit alone
  Simulation sim(c, 5), ref(free_run, 5);
  const double dt1 = sim.step();
  ASSERT_EQ(ref.step(), dt1);
  ASSERT_EQ(sim.rejected_steps(), 0);
  const double dt2 = sim.step();
  EXPECT_GE(sim.rejected_steps(), 1);
  EXPECT_LE(dt2, 0.04 * dt1 * (1.0 + 1e-12));
  EXPECT_EQ(sim.steps(), 2);
  const double dt_ref = ref.step(sim.time());  // the same step, taken once
  EXPECT_NEAR(dt_ref, dt2, 1e-12 * dt1);
  EXPECT_EQ(ref.rejected_steps(), 0);
  const double R = sim.residual(), R_ref = ref.residual();
  EXPECT_NEAR(R, R_ref, 1e-9 * std::fabs(R_ref) + 1e-18);
  EXPECT_NEAR(sim.E_M_plus_C(), ref.E_M_plus_C(), 1e-12 * std::fabs(ref.E_M_plus_C()));
  // and the shorter step has the smaller balance error: the free run's next step at the
  // acoustic limit, from the same state after step 1, errs more
  Simulation coarse(free_run, 5);
  coarse.step();
  const double R1 = coarse.residual();
  coarse.step();
  EXPECT_LT(std::fabs(R - R1), std::fabs(coarse.residual() - R1));
}

// time_step.limited_by: every step is counted once, under the limit that set it. RK4 in the
// release: the acoustic and the density-diffusion limits (and the output times); a fixed
// dt: only dt_fixed; ARK4 with a budget far below its acoustic steps' errors: the control.
TEST(ImexRun, LimitedByCountsWhatSetEachStep) {
  using S = Simulation;
  auto total = [](const Simulation& s) {
    long n = 0;
    for (long k : s.limited_by()) n += k;
    return n;
  };
  Simulation rk4(imex_case(Integrator::RK4, 10, 0.7), 3);
  ASSERT_EQ(rk4.run().status, RunStatus::Ok);
  EXPECT_EQ(total(rk4), rk4.steps());
  EXPECT_GT(rk4.limited_by()[S::kAcoustic], 0);
  EXPECT_GT(rk4.limited_by()[S::kDensityDiffusion], 0);
  EXPECT_GT(rk4.limited_by()[S::kOutputTime], 0);
  EXPECT_EQ(rk4.limited_by()[S::kErrorControl], 0);
  EXPECT_EQ(rk4.limited_by()[S::kFixed], 0);
  Case fixed = imex_case(Integrator::RK4, 10, 0.1);
  fixed.numerics.dt_fixed = 3e-5;
  Simulation f(fixed, 3);
  ASSERT_EQ(f.run().status, RunStatus::Ok);
  EXPECT_EQ(f.limited_by()[S::kFixed] + f.limited_by()[S::kOutputTime], f.steps());
  EXPECT_GT(f.limited_by()[S::kFixed], f.steps() / 2);
  Case tight = imex_case(Integrator::ARK4, 10, 0.1);
  tight.numerics.delta_factor = 1e-4;  // the control's floor far below the acoustic step
  tight.numerics.error_per_period = 1e-6;
  Simulation a(tight, 3);
  ASSERT_EQ(a.run().status, RunStatus::Ok);
  EXPECT_EQ(total(a), a.steps());
  EXPECT_GT(a.limited_by()[S::kErrorControl], a.steps() / 2);
  EXPECT_EQ(a.limited_by()[S::kDensityDiffusion], 0);  // not a limit of the IMEX schemes
  for (int k = 0; k < S::kStepLimits; ++k) EXPECT_STRNE(S::step_limit_name(k), "");
}

// The control never shortens a step below the one RK4 would take (its density-diffusion
// limit): with a budget no step can meet, the run goes on at that step instead of stopping
// with a collapsed time step, and takes no more steps than RK4 over the same window.
TEST(ImexRun, StepSizeControlStopsAtTheRk4Step) {
  Case c = imex_case(Integrator::ARK4, 10, 0.7);
  c.numerics.error_per_period = 1e-14;
  Case rk4 = c;
  rk4.numerics.integrator = Integrator::RK4;
  Simulation a(c, 3), b(rk4, 3);
  const RunResult ra = a.run(), rb = b.run();
  ASSERT_EQ(ra.status, RunStatus::Ok) << ra.message;
  ASSERT_EQ(rb.status, RunStatus::Ok) << rb.message;
  const double kappa_rk4 = static_cast<double>(b.steps()) / b.acoustic_steps();
  ASSERT_GT(kappa_rk4, 1.2) << "the density-diffusion limit should set some of RK4's steps";
  EXPECT_NEAR(static_cast<double>(a.steps()), static_cast<double>(b.steps()), 0.1 * b.steps());
  EXPECT_LE(ra.max_abs_residual_over_dE, c.balance.tolerance);
}

// A solve that does not reach its tolerance stops the run as a divergence that names the
// step, the time, the stage and the option to raise.
TEST(ImexRun, UnconvergedSolveStopsTheRunWithItsReason) {
  Case c = imex_case(Integrator::ARK3, 8, 0.05);
  c.numerics.implicit_max_iterations = 1;
  c.numerics.implicit_tolerance = 1e-14;
  Simulation sim(c, 1);
  const RunResult r = sim.run();
  ASSERT_EQ(r.status, RunStatus::Diverged);
  EXPECT_NE(r.message.find("at step 0"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("stage 2"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("numerics.implicit_max_iterations"), std::string::npos) << r.message;
}

TEST(ImexRun, OneAndTwoThreadsGiveBitwiseIdenticalSeries) {
  expect_same_bits_on_one_and_two_threads(imex_case(Integrator::ARK3, 12, 0.3), 7);
}

// ARK4 at N = 12 on the smoothed model of docs/numerics.md ("Smooth surface switches")
Case smoothed_model_case(double periods) {
  Case c = imex_case(Integrator::ARK4, 12, periods);
  c.numerics.fs_blend_surface = 0.1;
  c.numerics.fs_blend_layer = 0.04;
  c.numerics.shift_cap_knee = 0.8;
  return c;
}

// numerics.implicit_shifting on the smoothed model (docs/numerics.md): through the release and
// the first floor impact the balance holds, every step at the acoustic limit or the output
// times, and the shifting's energy (its continuity part booked from the implicit rate) is that
// of the explicit treatment of the same terms.
TEST(ImexRun, ImplicitShiftingPassesTheBalanceAndBooksTheShiftingsEnergy) {
  auto smoothed = [](bool implicit_shifting, double periods = 0.6) {
    Case c = smoothed_model_case(periods);
    c.numerics.implicit_shifting = implicit_shifting;
    return c;
  };
  Simulation imp(smoothed(true), 1), expl(smoothed(false), 1);
  const RunResult ri = imp.run(), re = expl.run();
  ASSERT_EQ(ri.status, RunStatus::Ok) << ri.message;
  ASSERT_EQ(re.status, RunStatus::Ok) << re.message;
  EXPECT_EQ(ri.checked_steps, ri.steps);
  EXPECT_LE(ri.max_abs_residual_over_dE, 1e-4);
  const double kappa = static_cast<double>(imp.steps()) / imp.acoustic_steps();
  EXPECT_LE(kappa, 1.2);
  const EnergyIntegrals& a = imp.integrals();
  const EnergyIntegrals& b = expl.integrals();
  ASSERT_GT(std::fabs(b.E_shift), 0.0);
  EXPECT_NEAR(a.E_shift, b.E_shift, 0.05 * std::fabs(b.E_shift));
  EXPECT_NEAR(a.E_delta, b.E_delta, 0.05 * std::fabs(b.E_delta));
  expect_same_bits_on_one_and_two_threads(smoothed(true, 0.2), 1);
}

// numerics.shift_relax (docs/numerics.md, "Relaxed shifting velocity"): the shifting velocity
// is a state that relaxes to the model's over tau. The balance holds with it (its terms are
// booked with the du the state uses); the lag changes the shifting's and the density
// diffusion's energies through the calm release by about a tenth (measured at N = 12 over
// 0.6 T: E_shift -8 % and -10 %, E_delta -9 % and -13 % with tau 1.5 and 3 h/c0), the state
// ends near its target, and 1 and 2 threads give the same bits.
TEST(ImexRun, RelaxedShiftingVelocityFollowsTheModelsAndPassesTheBalance) {
  auto smoothed = [](double relax, double periods = 0.6) {
    Case c = smoothed_model_case(periods);
    c.numerics.shift_relax = relax;
    return c;
  };
  Simulation plain(smoothed(0.0), 1), fast(smoothed(1.5), 1), slow(smoothed(3.0), 1);
  const RunResult rp = plain.run(), rf = fast.run(), rs = slow.run();
  for (const RunResult* r : {&rp, &rf, &rs}) {
    ASSERT_EQ(r->status, RunStatus::Ok) << r->message;
    EXPECT_EQ(r->checked_steps, r->steps);
    EXPECT_LE(r->max_abs_residual_over_dE, 1e-4);
  }
  EXPECT_TRUE(plain.particles().dux.empty());  // no state without the option
  ASSERT_EQ(slow.particles().dux.size(), slow.particles().size());
  const EnergyIntegrals& a = plain.integrals();
  const EnergyIntegrals& b = fast.integrals();
  ASSERT_GT(std::fabs(a.E_shift), 0.0);
  const EnergyIntegrals& c = slow.integrals();
  for (const EnergyIntegrals* r : {&b, &c}) {
    EXPECT_NEAR(r->E_shift, a.E_shift, 0.15 * std::fabs(a.E_shift));
    EXPECT_NEAR(r->E_delta, a.E_delta, 0.15 * std::fabs(a.E_delta));
  }
  // the longer lag moves them further from the plain scheme's
  EXPECT_GT(std::fabs(c.E_shift - a.E_shift), std::fabs(b.E_shift - a.E_shift));
  // the lagging state ends within a fraction of its target's spread of the model's du there
  slow.refresh_fields();
  const Particles& p = slow.particles();
  const Rhs& rhs = slow.rhs();
  double d2 = 0, t2 = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double tx = rhs.shift_target_x()[i], ty = rhs.shift_target_y()[i];
    d2 += (p.dux[i] - tx) * (p.dux[i] - tx) + (p.duy[i] - ty) * (p.duy[i] - ty);
    t2 += tx * tx + ty * ty;
  }
  ASSERT_GT(t2, 0.0);
  EXPECT_LT(std::sqrt(d2 / t2), 0.3);  // measured: 0.1
  expect_same_bits_on_one_and_two_threads(smoothed(3.0, 0.2), 1);
}

// ARK5 with the validation study's numerics (the smoothed model, shift_relax 1.5) through the
// calm release: the balance holds far below the step-size control's budget, every step at the
// acoustic limit or the output times (no impact yet), and 1 and 2 threads give the same bits.
TEST(ImexRun, Ark5WithTheRelaxedShiftingPassesTheBalanceOnAnyThreadCount) {
  Case c = smoothed_model_case(0.3);
  c.numerics.integrator = Integrator::ARK5;
  c.numerics.shift_relax = 1.5;
  Simulation sim(c, 1);
  const RunResult r = sim.run();
  ASSERT_EQ(r.status, RunStatus::Ok) << r.message;
  EXPECT_EQ(r.checked_steps, r.steps);
  EXPECT_LE(r.max_abs_residual_over_dE, 1e-5);
  EXPECT_GT(r.max_abs_residual_over_dE, 0.0);
  EXPECT_LE(static_cast<double>(sim.steps()) / sim.acoustic_steps(), 1.2);
  expect_same_bits_on_one_and_two_threads(c, 1);
}

}  // namespace

}  // namespace slosh
