// Shared by the RK4 and IMEX thread tests and the neighbour-skin test: two runs of a case
// (1 and 2 OpenMP threads; two Verlet skins) give the same series, bit for bit.
#pragma once
#include <gtest/gtest.h>
#include <omp.h>

#include <cstdint>
#include <cstring>

#include "simulation.hpp"

namespace slosh {

// Two runs gave the same status, steps and series, bit for bit.
inline void expect_same_series_bits(const RunResult& r1, const RunResult& r2) {
  ASSERT_EQ(r1.status, RunStatus::Ok) << r1.message;
  ASSERT_EQ(r2.status, RunStatus::Ok) << r2.message;
  EXPECT_EQ(r1.steps, r2.steps);
  ASSERT_EQ(r1.series.names, r2.series.names);
  ASSERT_EQ(r1.series.rows(), r2.series.rows());
  long differing = 0;
  for (std::size_t k = 0; k < r1.series.names.size(); ++k) {
    const auto& a = r1.series.columns[k];
    const auto& b = r2.series.columns[k];
    for (std::size_t i = 0; i < a.size(); ++i)
      if (std::memcmp(&a[i], &b[i], sizeof(double)) != 0) {
        if (differing++ < 5)
          ADD_FAILURE() << r1.series.names[k] << " row " << i << ": " << a[i] << " vs " << b[i];
      }
  }
  EXPECT_EQ(differing, 0);
}

inline void expect_same_bits_on_one_and_two_threads(const Case& c, std::uint64_t seed) {
  const int saved = omp_get_max_threads();
  auto run_with = [&](int threads) {
    omp_set_num_threads(threads);
    Simulation sim(c, seed);
    return sim.run();
  };
  const RunResult r1 = run_with(1);
  const RunResult r2 = run_with(2);
  omp_set_num_threads(saved);
  expect_same_series_bits(r1, r2);
}

}  // namespace slosh
