// Tests of harness/convergence: observed order, Richardson extrapolation and GCI (Celik et al.
// 2008, J. Fluids Eng. 130, 078001) for scalars and for time histories.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "convergence.hpp"
#include "convergence_study.hpp"
#include "errors.hpp"
#include "mpi_dist.hpp"

namespace slosh {
namespace {

constexpr double kPhiExact = 2.0;
constexpr double kC = 3.0;

// phi(N) = phi_exact + C h^p with h = 1/N.
std::vector<double> synthetic(const std::vector<double>& N, double p, double C = kC) {
  std::vector<double> phi;
  for (double n : N) phi.push_back(kPhiExact + C * std::pow(1.0 / n, p));
  return phi;
}

void expect_recovers(const std::vector<double>& N, double p, double C = kC) {
  const OrderEstimate est = observed_order(N, synthetic(N, p, C));
  EXPECT_EQ(est.status, "monotone") << est.reason;
  ASSERT_TRUE(est.p.has_value()) << est.reason;
  EXPECT_NEAR(*est.p, p, 1e-9);
  ASSERT_TRUE(est.phi_extrapolated.has_value());
  EXPECT_NEAR(*est.phi_extrapolated, kPhiExact, 1e-9);
  EXPECT_EQ(est.method, "celik2008-three-level");
}

TEST(ObservedOrder, RecoversOrderForRatioTwo) {
  expect_recovers({25, 50, 100}, 1.5);
  expect_recovers({25, 50, 100}, 2.0);
  expect_recovers({25, 50, 100}, 2.0, -0.7);  // converging from below
}

TEST(ObservedOrder, RecoversOrderForNonIntegerNonConstantRatio) {
  expect_recovers({30, 47, 100}, 1.5);
  expect_recovers({30, 47, 100}, 2.0);
  expect_recovers({30, 47, 100}, 2.0, -5.0);
}

TEST(ObservedOrder, RecoversOrderWhereFixedPointIterationDiverges) {
  // r21 = 1.1, r32 = 3: Celik's fixed-point map has slope ~ -7 here; the bracketing solver
  // of the same equation takes over.
  expect_recovers({330, 300, 100}, 2.0);
  expect_recovers({330, 300, 100}, 1.5);
}

TEST(ObservedOrder, ShrinkingCoarseDifferenceIsNotDivergenceForUnequalRatios) {
  // r21 = 2, r32 = 1.11: |eps32| < |eps21| although the data converge with p = 2, because the
  // coarse pair is much closer in resolution.
  const std::vector<double> N{100, 50, 45};
  const std::vector<double> phi = synthetic(N, 2.0);
  ASSERT_LT(std::abs(phi[2] - phi[1]), std::abs(phi[1] - phi[0]));
  expect_recovers(N, 2.0);
}

TEST(ObservedOrder, AcceptsLevelsInAnyOrder) {
  const std::vector<double> N{47, 100, 30};
  const OrderEstimate est = observed_order(N, synthetic(N, 1.5));
  ASSERT_TRUE(est.p.has_value());
  EXPECT_NEAR(*est.p, 1.5, 1e-9);
  EXPECT_EQ(est.N_used, (std::vector<double>{100, 47, 30}));
  EXPECT_DOUBLE_EQ(est.r21, 100.0 / 47.0);
  EXPECT_DOUBLE_EQ(est.r32, 47.0 / 30.0);
}

TEST(ObservedOrder, ConstantRatioHasClosedForm) {
  // p = ln|eps32/eps21| / ln r for any monotone data when r21 == r32.
  const OrderEstimate est = observed_order({40, 80, 160}, {0.7, 0.9, 1.0});
  ASSERT_TRUE(est.p.has_value()) << est.reason;
  EXPECT_NEAR(*est.p, std::log(0.2 / 0.1) / std::log(2.0), 1e-12);  // = 1
  EXPECT_NEAR(*est.phi_extrapolated, 1.1, 1e-12);
  EXPECT_NEAR(*est.eps21, -0.1, 1e-15);
  EXPECT_NEAR(*est.eps32, -0.2, 1e-15);
}

TEST(ObservedOrder, ErrorEstimatesFollowCelikEquations) {
  const std::vector<double> N{25, 50, 100};
  const std::vector<double> phi = synthetic(N, 2.0);  // phi[2] is the finest
  const OrderEstimate est = observed_order(N, phi);
  ASSERT_TRUE(est.p.has_value());
  const double phi1 = phi[2], phi2 = phi[1];
  const double e_a = std::abs((phi1 - phi2) / phi1);
  EXPECT_NEAR(*est.e_a21, e_a, 1e-15);
  EXPECT_NEAR(*est.e_ext21, std::abs((kPhiExact - phi1) / kPhiExact), 1e-12);
  EXPECT_EQ(est.safety_factor, 1.25);
  EXPECT_NEAR(*est.gci_fine, 1.25 * e_a / (4.0 - 1.0), 1e-12);
  EXPECT_NEAR(*est.gci_coarse, 1.25 * e_a * 4.0 / (4.0 - 1.0), 1e-12);
}

TEST(ObservedOrder, ReproducesCelik2008Table1) {
  // Celik et al. 2008, Table 1, first column: 2D grids of 18000, 8000 and 4500 cells, so the
  // representative spacing is h = (A / N_cells)^(1/2) and the resolution per length N_cells^(1/2).
  const std::vector<double> cells{18000, 8000, 4500};
  std::vector<double> N;
  for (double c : cells) N.push_back(std::sqrt(c));
  const OrderEstimate est = observed_order(N, {6.063, 5.972, 5.863});
  EXPECT_EQ(est.status, "monotone");
  EXPECT_NEAR(est.r21, 1.5, 1e-12);
  EXPECT_NEAR(est.r32, 1.333, 5e-4);
  ASSERT_TRUE(est.p.has_value());
  EXPECT_NEAR(*est.p, 1.53, 5e-3);                   // published: 1.53
  EXPECT_NEAR(*est.phi_extrapolated, 6.1685, 5e-5);  // published: 6.1685
  EXPECT_NEAR(*est.e_a21, 0.015, 5e-4);              // published: 1.5 %
  EXPECT_NEAR(*est.e_ext21, 0.017, 5e-4);            // published: 1.7 %
  EXPECT_NEAR(*est.gci_fine, 0.022, 5e-4);           // published: 2.2 %
}

TEST(ObservedOrder, OscillatoryDataHaveNoOrder) {
  const OrderEstimate est = observed_order({25, 50, 100}, {1.0, 1.1, 0.95});
  EXPECT_EQ(est.status, "oscillatory");
  EXPECT_FALSE(est.p.has_value());
  EXPECT_FALSE(est.phi_extrapolated.has_value());
  EXPECT_FALSE(est.gci_fine.has_value());
  EXPECT_NE(est.reason.find("oscillat"), std::string::npos) << est.reason;
}

TEST(ObservedOrder, DivergentDataHaveNoOrder) {
  // Coarse to fine: 1.3, 1.2, 1.0; the differences grow from 0.1 to 0.2 under refinement.
  const OrderEstimate est = observed_order({25, 50, 100}, {1.3, 1.2, 1.0});
  EXPECT_EQ(est.status, "divergent");
  EXPECT_FALSE(est.p.has_value());
  EXPECT_FALSE(est.gci_fine.has_value());
  EXPECT_FALSE(est.reason.empty());
}

TEST(ObservedOrder, DivergenceAccountsForUnequalRatios) {
  // r21 = 1.1, r32 = 3: eps32/eps21 = 5 > 1, but per unit of ln h the difference grows
  // (5 < ln 3 / ln 1.1 = 11.5), so no positive order exists.
  const OrderEstimate est = observed_order({330, 300, 100}, {1.0, 1.1, 1.6});
  EXPECT_EQ(est.status, "divergent");
  EXPECT_FALSE(est.p.has_value());
}

TEST(ObservedOrder, IdenticalValuesAreConvergedToRoundoff) {
  const OrderEstimate est = observed_order({25, 50, 100}, {3.0, 3.0, 3.0 * (1.0 + 1e-16)});
  EXPECT_EQ(est.status, "converged-to-roundoff");
  EXPECT_FALSE(est.p.has_value());
  EXPECT_FALSE(est.reason.empty());
  EXPECT_DOUBLE_EQ(*est.phi_extrapolated, 3.0);
  EXPECT_EQ(observed_order({25, 50, 100}, {0.0, 0.0, 0.0}).status, "converged-to-roundoff");
}

TEST(ObservedOrder, FewerThanThreeLevelsAreInsufficient) {
  const OrderEstimate est = observed_order({50, 100}, {1.0, 1.1});
  EXPECT_EQ(est.status, "insufficient");
  EXPECT_FALSE(est.p.has_value());
  EXPECT_DOUBLE_EQ(est.r21, 2.0);
  EXPECT_FALSE(est.reason.empty());
  EXPECT_EQ(observed_order({}, {}).status, "insufficient");
}

TEST(ObservedOrder, MoreThanThreeLevelsUseTheThreeFinest) {
  std::vector<double> N{25, 50, 100, 200};
  std::vector<double> phi = synthetic(N, 2.0);
  phi[0] = -100.0;  // the coarsest level is far off the asymptotic range and must be ignored
  const OrderEstimate est = observed_order(N, phi);
  ASSERT_TRUE(est.p.has_value()) << est.reason;
  EXPECT_NEAR(*est.p, 2.0, 1e-9);
  EXPECT_EQ(est.N_used, (std::vector<double>{200, 100, 50}));
  EXPECT_NE(est.reason.find("three finest"), std::string::npos) << est.reason;
}

TEST(ObservedOrder, RejectsMalformedInput) {
  EXPECT_THROW(observed_order({25, 50, 100}, {1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(observed_order({25, 50, 50}, {1.0, 2.0, 3.0}), std::invalid_argument);
  EXPECT_THROW(observed_order({-25, 50, 100}, {1.0, 2.0, 3.0}), std::invalid_argument);
  EXPECT_THROW(observed_order({25, 50, 100}, {1.0, NAN, 3.0}), std::invalid_argument);
}

// f_N(t) = g(t) + C(t)/N^p on a common grid of n points in [0, 4].
std::vector<std::vector<double>> synthetic_series(const std::vector<double>& N, double p) {
  std::vector<std::vector<double>> series;
  for (double n : N) {
    std::vector<double> f;
    for (int k = 0; k < 201; ++k) {
      const double t = 0.02 * k;
      f.push_back(std::sin(3.0 * t) + (1.0 + t * t) * std::cos(t) / std::pow(n, p));
    }
    series.push_back(f);
  }
  return series;
}

TEST(ObservedOrderHistory, RecoversOrderTwo) {
  for (const std::vector<double>& N :
       {std::vector<double>{25, 50, 100}, std::vector<double>{30, 47, 100},
        std::vector<double>{100, 30, 47}}) {
    const OrderEstimate est = observed_order_history(N, synthetic_series(N, 2.0));
    EXPECT_EQ(est.status, "monotone") << est.reason;
    ASSERT_TRUE(est.p.has_value()) << est.reason;
    EXPECT_NEAR(*est.p, 2.0, 1e-9);
    EXPECT_EQ(est.method, "l2-norm-history");
    EXPECT_FALSE(est.phi_extrapolated.has_value());
    ASSERT_TRUE(est.gci_fine.has_value());
    EXPECT_NEAR(*est.gci_fine, 1.25 * *est.e_a21 / (std::pow(est.r21, 2.0) - 1.0), 1e-12);
  }
}

TEST(ObservedOrderHistory, ConstantRatioHasClosedForm) {
  const std::vector<double> N{25, 50, 100};
  const auto series = synthetic_series(N, 1.5);
  const OrderEstimate est = observed_order_history(N, series);
  ASSERT_TRUE(est.p.has_value());
  EXPECT_NEAR(*est.p, std::log(*est.eps32 / *est.eps21) / std::log(2.0), 1e-12);
  EXPECT_NEAR(*est.p, 1.5, 1e-9);
}

TEST(ObservedOrderHistory, GrowingDifferencesAreDivergent) {
  const std::vector<double> N{25, 50, 100};
  const OrderEstimate est = observed_order_history(N, synthetic_series(N, -1.0));
  EXPECT_EQ(est.status, "divergent");
  EXPECT_FALSE(est.p.has_value());
  EXPECT_FALSE(est.reason.empty());
}

TEST(ObservedOrderHistory, IdenticalSeriesAreConvergedToRoundoff) {
  const std::vector<double> f{1.0, 2.0, 3.0};
  const OrderEstimate est = observed_order_history({25, 50, 100}, {f, f, f});
  EXPECT_EQ(est.status, "converged-to-roundoff");
  EXPECT_FALSE(est.p.has_value());
}

TEST(ObservedOrderHistory, InsufficientAndMalformedInput) {
  EXPECT_EQ(observed_order_history({50, 100}, {{1.0}, {1.0}}).status, "insufficient");
  EXPECT_THROW(observed_order_history({25, 50, 100}, {{1.0}, {1.0}}), std::invalid_argument);
  EXPECT_THROW(observed_order_history({25, 50, 100}, {{1.0}, {1.0, 2.0}, {1.0}}),
               std::invalid_argument);
  EXPECT_THROW(observed_order_history({25, 50, 100}, {{}, {}, {}}), std::invalid_argument);
}

// ---- the study around the estimate ----------------------------------------------------------

TEST(StudyPresets, QuickComesFirstAndUnknownNamesTheOption) {
  const std::vector<std::string> names = study_preset_names();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "quick");
  for (const std::string& n : names) {
    const StudyPreset& p = study_preset(n);
    EXPECT_EQ(p.name, n);
    EXPECT_GE(p.N.size(), 3u) << n << ": an order needs three levels";
    EXPECT_TRUE(std::is_sorted(p.N.begin(), p.N.end())) << n;
    EXPECT_GE(p.reps, 2) << n << ": an ensemble needs a spread";
    EXPECT_GT(p.periods, 0) << n;
    EXPECT_FALSE(p.why.empty()) << n;
  }
  EXPECT_EQ(study_preset("paper").N, std::vector<int>({50, 100, 200}));
  try {
    study_preset("nope");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--preset"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("quick"), std::string::npos) << e.what();
  }
}

TEST(StudyEta, ScalesTheTimeSoFarByTheWorkLeft) {
  const StudyEta eta({1.0, 2.0, 3.0});
  EXPECT_EQ(eta.seconds_left(0, 0.0, 5.0), -1);  // nothing done yet: unknown
  // done 1 + 2 x 0.5 = 2 of 6 in 20 s: 4 units left at 10 s each
  EXPECT_DOUBLE_EQ(eta.seconds_left(1, 0.5, 20.0), 40.0);
  EXPECT_DOUBLE_EQ(eta.seconds_left(2, 1.0, 33.0), 0.0);
  EXPECT_EQ(eta.seconds_left(3, 0.5, 20.0), -1);  // not an item
  Case a, b;
  a.numerics.N = 12;
  b.numerics.N = 24;
  a.time.periods = b.time.periods = 1;
  EXPECT_GT(work_weight(b) / work_weight(a), 4.0);  // particles alone grow 4x
  b.numerics.N = 12;
  b.time.periods = 2;
  EXPECT_DOUBLE_EQ(work_weight(b), 2 * work_weight(a));
}

}  // namespace
}  // namespace slosh
