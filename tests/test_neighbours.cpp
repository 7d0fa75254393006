// Tests of solver/neighbours.hpp: the cell-linked list and the per-particle neighbour lists
// against a brute-force search, and the Verlet lists (candidates within 2h + skin, filtered
// at every stage) against a search at every stage.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <vector>

#include "case_io.hpp"
#include "neighbours.hpp"
#include "simulation.hpp"
#include "thread_check.hpp"

namespace slosh {
namespace {

struct Points {
  std::vector<double> x, y;
  std::size_t size() const { return x.size(); }
};

// The geometry Rhs uses: tank L x D, support 2h, grid padded by 2h on every side.
struct Geometry {
  double L = 0.1, D = 0.06, h = 0.003;
  double radius() const { return 2 * h; }
  CellGrid grid() const {
    CellGrid g;
    g.setup(-radius(), -radius(), L + radius(), D + radius(), radius());
    return g;
  }
};

double uniform(std::mt19937_64& gen, double a, double b) {
  return a + (b - a) * (static_cast<double>(gen() >> 11) * 0x1.0p-53);
}

// Uniform points in [-2h, L + 2h] x [-2h, D + 2h], i.e. in the fluid, near the walls and
// beyond them where ghosts live.
Points random_points(const Geometry& g, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  Points p;
  for (std::size_t i = 0; i < n; ++i) {
    p.x.push_back(uniform(gen, -g.radius(), g.L + g.radius()));
    p.y.push_back(uniform(gen, -g.radius(), g.D + g.radius()));
  }
  return p;
}

std::set<std::uint32_t> brute_force(const Points& p, std::size_t i, double radius) {
  std::set<std::uint32_t> s;
  for (std::size_t j = 0; j < p.size(); ++j) {
    if (j == i) continue;
    const double rx = p.x[i] - p.x[j], ry = p.y[i] - p.y[j];
    if (rx * rx + ry * ry < radius * radius) s.insert(static_cast<std::uint32_t>(j));
  }
  return s;
}

// Checks that the lists of the first nf points equal the brute-force sets (no duplicates),
// and returns the total number of pairs.
std::size_t expect_matches_brute_force(const Points& p, std::size_t nf, double radius,
                                       const CellGrid&, const NeighbourList& nl) {
  std::size_t total = 0;
  for (std::size_t i = 0; i < nf; ++i) {
    const auto expected = brute_force(p, i, radius);
    std::vector<std::uint32_t> got(nl.of(i), nl.of(i) + nl.count(i));
    const std::set<std::uint32_t> got_set(got.begin(), got.end());
    EXPECT_EQ(got_set.size(), got.size()) << "duplicate neighbours of " << i;
    EXPECT_EQ(got_set, expected) << "particle " << i << " at (" << p.x[i] << ", " << p.y[i] << ")";
    EXPECT_LE(nl.count(i), nl.capacity());
    // index order within each of the two parts (fluid neighbours, then ghosts)
    for (std::size_t k = 1; k < got.size(); ++k) {
      if (k == nl.fluid_count(i)) continue;  // first ghost: a new part starts
      EXPECT_LT(got[k - 1], got[k]) << "order of list " << i;
    }
    total += expected.size();
  }
  EXPECT_EQ(nl.total_pairs(), total);
  return total;
}

TEST(NeighboursCellGrid, IsAStableCountingSort) {
  const Geometry g;
  const Points p = random_points(g, 3000, 7);
  CellGrid grid = g.grid();
  grid.build(p.x.data(), p.y.data(), p.size());
  // grid covers [-2h, L + 2h] with cells of side 2h
  EXPECT_EQ(grid.ncx(), static_cast<int>(std::ceil((g.L + 2 * g.radius()) / g.radius())));
  EXPECT_EQ(grid.ncy(), static_cast<int>(std::ceil((g.D + 2 * g.radius()) / g.radius())));
  const auto& start = grid.start();
  const auto& order = grid.order();
  const std::size_t ncell = static_cast<std::size_t>(grid.ncx()) * grid.ncy();
  ASSERT_EQ(start.size(), ncell + 1);
  ASSERT_EQ(order.size(), p.size());
  EXPECT_EQ(start.front(), 0u);
  EXPECT_EQ(start.back(), p.size());
  std::vector<int> seen(p.size(), 0);
  for (std::size_t c = 0; c < ncell; ++c) {
    ASSERT_LE(start[c], start[c + 1]);
    for (std::uint32_t s = start[c]; s < start[c + 1]; ++s) {
      const std::uint32_t i = order[s];
      ASSERT_LT(i, p.size());
      ++seen[i];
      EXPECT_EQ(grid.cell_of(p.x[i], p.y[i]), static_cast<int>(c));
      if (s > start[c]) {
        EXPECT_LT(order[s - 1], i) << "unstable order in cell " << c;
      }
    }
  }
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(seen[i], 1) << "point " << i;
  // the cell of a point contains it (points inside the grid)
  const double cell = g.radius();
  for (std::size_t i = 0; i < 50; ++i) {
    const int c = grid.cell_of(p.x[i], p.y[i]);
    const int cx = c % grid.ncx(), cy = c / grid.ncx();
    EXPECT_LE(-g.radius() + cx * cell, p.x[i] + 1e-15);
    EXPECT_GE(-g.radius() + (cx + 1) * cell, p.x[i] - 1e-15);
    EXPECT_LE(-g.radius() + cy * cell, p.y[i] + 1e-15);
    EXPECT_GE(-g.radius() + (cy + 1) * cell, p.y[i] - 1e-15);
  }
}

TEST(NeighboursList, EqualsBruteForceOnRandomPointsIncludingBeyondWalls) {
  const Geometry g;
  for (std::uint64_t seed : {1u, 2u, 3u, 12345u}) {
    // density about 1 point per (h/2)^2 so that typical counts are ~40-60
    const std::size_t n = 2500 + 500 * (seed % 3);
    const Points p = random_points(g, n, seed);
    // the first nf points own lists; all n are candidates (fluid first, then "ghosts")
    for (std::size_t nf : {n, n / 2}) {
      CellGrid grid = g.grid();
      grid.build(p.x.data(), p.y.data(), p.size());
      NeighbourList nl;
      nl.build(grid, p.x.data(), p.y.data(), nf, g.radius());
      const std::size_t total = expect_matches_brute_force(p, nf, g.radius(), grid, nl);
      EXPECT_GT(total, 10 * nf) << "seed " << seed;  // the test exercises real lists
      // fluid neighbours (index < nf) first, fluid_count(i) of them, then the ghosts
      std::size_t ghost_pairs = 0;
      for (std::size_t i = 0; i < nf; ++i) {
        const std::uint32_t* nb = nl.of(i);
        ASSERT_LE(nl.fluid_count(i), nl.count(i));
        for (std::uint32_t k = 0; k < nl.count(i); ++k)
          ASSERT_EQ(nb[k] < nf, k < nl.fluid_count(i)) << "seed " << seed << " i " << i;
        ghost_pairs += nl.count(i) - nl.fluid_count(i);
      }
      if (nf < n) {
        EXPECT_GT(ghost_pairs, 10 * nf) << "seed " << seed;
      }
    }
  }
}

TEST(NeighboursList, PointsOnCellBoundariesAndAtTheGridBorder) {
  // Dyadic geometry (R = 1/4, L = 2, D = 1): every coordinate and distance below is exact in
  // floating point, so points lie exactly on cell boundaries and many pairs are exactly R
  // apart (not neighbours: r < radius strictly). Includes the padded border and points
  // slightly outside the grid (clamped into the border cells).
  Geometry g;
  g.L = 2.0;
  g.D = 1.0;
  g.h = 0.125;
  const double R = g.radius();
  Points p;
  for (int j = -2; j <= 2 * 4 + 2; ++j)      // y = -R .. D + R in steps of R / 2
    for (int i = -2; i <= 2 * 8 + 2; ++i) {  // x = -R .. L + R
      p.x.push_back(0.5 * R * i);
      p.y.push_back(0.5 * R * j);
    }
  p.x.push_back(-R * (1 + 1e-4));
  p.y.push_back(0.5);
  p.x.push_back(0.75);
  p.y.push_back(-R * (1 + 1e-4));
  // a pair just inside the radius: (1, 0.5) and (1 + 0.999999 R, 0.5)
  p.x.push_back(1.0 + 0.999999 * R);
  p.y.push_back(0.5);
  CellGrid grid = g.grid();
  grid.build(p.x.data(), p.y.data(), p.size());
  NeighbourList nl;
  nl.build(grid, p.x.data(), p.y.data(), p.size(), R);
  const std::size_t total = expect_matches_brute_force(p, p.size(), R, grid, nl);
  EXPECT_GT(total, 4 * p.size());
  // (1, 0.5) is the lattice point i = 8, j = 4
  const std::size_t centre = static_cast<std::size_t>((4 + 2) * 21 + (8 + 2));
  ASSERT_EQ(p.x[centre], 1.0);
  ASSERT_EQ(p.y[centre], 0.5);
  const std::vector<std::uint32_t> got(nl.of(centre), nl.of(centre) + nl.count(centre));
  const auto has = [&](std::size_t j) {
    return std::find(got.begin(), got.end(), static_cast<std::uint32_t>(j)) != got.end();
  };
  EXPECT_FALSE(has(centre + 2)) << "(1 + R, 0.5): r == radius is not a neighbour";
  EXPECT_TRUE(has(centre + 1)) << "(1 + R/2, 0.5)";
  EXPECT_TRUE(has(p.size() - 1)) << "r = 0.999999 R is a neighbour";
  // 8 lattice points at R/2 and R/sqrt(2)... : exactly the ones with i^2 + j^2 < 4
  EXPECT_EQ(got.size(), 8u + 1u);
}

// With the cell side exactly equal to the search radius, floor((y - y0) * inv_cell) can put
// two points that are closer than the radius by a few ulps two cells apart, and the 3 x 3 scan
// would miss the pair. Here y0 = -0.006, cell = 0.006: (0.054 + 0.006) / 0.006 rounds to
// 9.999999999999998 while 0.06 - 0.054 = 0.005999999999999998 < 0.006. CellGrid::setup makes
// its cells 1e-12 larger than asked to exclude this.
TEST(NeighboursList, PairJustInsideRadiusAcrossRoundedCellBoundaries) {
  const Geometry g;  // R = 0.006, grid from -0.006
  const double R = g.radius();
  Points p;
  p.x = {0.03, 0.03};
  p.y = {0.054, 0.06};
  const double d = p.y[1] - p.y[0];
  ASSERT_LT(d * d, R * R) << "the pair is within the radius in floating point";
  CellGrid grid = g.grid();
  grid.build(p.x.data(), p.y.data(), p.size());
  NeighbourList nl;
  nl.build(grid, p.x.data(), p.y.data(), p.size(), R);
  EXPECT_EQ(nl.count(0), 1u) << "cells " << grid.cell_of(p.x[0], p.y[0]) << " and "
                             << grid.cell_of(p.x[1], p.y[1]) << " (ncx " << grid.ncx() << ")";
  EXPECT_EQ(nl.count(1), 1u);
}

TEST(NeighboursList, CapacityGrowsForClusters) {
  const Geometry g;
  for (std::uint64_t seed : {11u, 22u}) {
    Points p = random_points(g, 1500, seed);
    // two dense clusters: 150 points within h / 2 of a point near the left wall and
    // 300 points within h of a point in the middle, far more than 64 neighbours
    std::mt19937_64 gen(seed + 100);
    const double cx[] = {0.001, 0.05}, cy[] = {0.002, 0.03}, rad[] = {0.5 * g.h, g.h};
    const int cnt[] = {150, 300};
    for (int c = 0; c < 2; ++c)
      for (int k = 0; k < cnt[c]; ++k) {
        p.x.push_back(cx[c] + uniform(gen, -rad[c], rad[c]));
        p.y.push_back(cy[c] + uniform(gen, -rad[c], rad[c]));
      }
    // place the clustered points first so that they own lists
    std::rotate(p.x.begin(), p.x.begin() + 1500, p.x.end());
    std::rotate(p.y.begin(), p.y.begin() + 1500, p.y.end());
    CellGrid grid = g.grid();
    grid.build(p.x.data(), p.y.data(), p.size());
    NeighbourList nl;
    EXPECT_EQ(nl.capacity(), 64u);
    nl.build(grid, p.x.data(), p.y.data(), p.size(), g.radius());
    std::uint32_t max_count = 0;
    for (std::size_t i = 0; i < p.size(); ++i) max_count = std::max(max_count, nl.count(i));
    EXPECT_GE(max_count, 299u);
    EXPECT_GE(nl.capacity(), max_count);
    expect_matches_brute_force(p, p.size(), g.radius(), grid, nl);
    // rebuilding a grown list on sparse points keeps it correct
    const Points q = random_points(g, 800, seed + 1);
    CellGrid grid2 = g.grid();
    grid2.build(q.x.data(), q.y.data(), q.size());
    nl.build(grid2, q.x.data(), q.y.data(), q.size(), g.radius());
    expect_matches_brute_force(q, q.size(), g.radius(), grid2, nl);
  }
}

TEST(NeighboursList, DeterministicAcrossBuildsAndThreadCounts) {
  const Geometry g;
  Points p = random_points(g, 4000, 99);
  for (int k = 0; k < 120; ++k) {  // one cluster to force growth during the build
    p.x.push_back(0.02 + 1e-5 * k);
    p.y.push_back(0.02 - 0.7e-5 * k);
  }
  const auto build = [&](int threads) {
    const int old = omp_get_max_threads();
    omp_set_num_threads(threads);
    CellGrid grid = g.grid();
    grid.build(p.x.data(), p.y.data(), p.size());
    NeighbourList nl;
    nl.build(grid, p.x.data(), p.y.data(), p.size(), g.radius());
    omp_set_num_threads(old);
    std::vector<std::vector<std::uint32_t>> lists(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) lists[i].assign(nl.of(i), nl.of(i) + nl.count(i));
    return lists;
  };
  const auto a = build(2), b = build(2), c = build(1), d = build(3);
  EXPECT_TRUE(a == b);
  EXPECT_TRUE(a == c);
  EXPECT_TRUE(a == d);
  // reuse of the same object gives the same lists as well
  CellGrid grid = g.grid();
  grid.build(p.x.data(), p.y.data(), p.size());
  NeighbourList nl;
  nl.build(grid, p.x.data(), p.y.data(), p.size(), g.radius());
  nl.build(grid, p.x.data(), p.y.data(), p.size(), g.radius());
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_EQ(nl.count(i), a[i].size());
    EXPECT_TRUE(std::equal(a[i].begin(), a[i].end(), nl.of(i))) << "list " << i;
  }
}

// The list of a particle holds its fluid neighbours, then its ghosts, each part in increasing
// index, whatever the cells: the order a list has is a function of the neighbour set alone.
TEST(NeighbourList, EachPartIsInIncreasingIndex) {
  const Geometry g;
  const Points p = random_points(g, 3000, 11);
  const std::size_t nf = 2000;  // the last 1000 points play the ghosts
  CellGrid grid = g.grid();
  grid.build(p.x.data(), p.y.data(), p.size());
  NeighbourList nl;
  nl.build(grid, p.x.data(), p.y.data(), nf, g.radius());
  std::size_t with_both = 0;
  for (std::size_t i = 0; i < nf; ++i) {
    const std::uint32_t* l = nl.of(i);
    const std::uint32_t nfl = nl.fluid_count(i), cnt = nl.count(i);
    EXPECT_TRUE(std::is_sorted(l, l + nfl)) << "fluid part of " << i;
    EXPECT_TRUE(std::is_sorted(l + nfl, l + cnt)) << "ghost part of " << i;
    for (std::uint32_t k = 0; k < cnt; ++k) EXPECT_EQ(l[k] < nf, k < nfl) << i;
    if (nfl > 0 && cnt > nfl) ++with_both;
  }
  EXPECT_GT(with_both, 100u);  // the test sees both parts
}

// Candidates within r + skin, filtered with r after every point moved by less than skin / 2,
// are the list a search with r at the new positions gives: the same indices in the same order.
TEST(NeighbourList, FilteredCandidatesEqualASearchAtTheNewPositions) {
  const Geometry g;
  const double skin = 0.2 * g.radius();
  Points p = random_points(g, 4000, 5);
  const std::size_t nf = 3000;
  CellGrid wide;
  wide.setup(-g.radius() - skin, -g.radius() - skin, g.L + g.radius() + skin,
             g.D + g.radius() + skin, g.radius() + skin);
  wide.build(p.x.data(), p.y.data(), p.size());
  NeighbourList cand;
  cand.build(wide, p.x.data(), p.y.data(), nf, g.radius() + skin);
  std::mt19937_64 gen(9);
  std::size_t changed = 0;
  for (int round = 0; round < 3; ++round) {
    NeighbourList before;
    CellGrid grid = g.grid();
    grid.build(p.x.data(), p.y.data(), p.size());
    before.build(grid, p.x.data(), p.y.data(), nf, g.radius());
    // move every point by up to 0.49 skin / 2 in total over the rounds (kept under skin / 2)
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double a = uniform(gen, 0.0, 2.0 * std::acos(-1.0));
      const double d = uniform(gen, 0.0, 0.49 * skin / 2 / 3);
      p.x[i] += d * std::cos(a);
      p.y[i] += d * std::sin(a);
    }
    grid.build(p.x.data(), p.y.data(), p.size());
    NeighbourList direct, filtered;
    direct.build(grid, p.x.data(), p.y.data(), nf, g.radius());
    filtered.filter(cand, p.x.data(), p.y.data(), nf, g.radius());
    for (std::size_t i = 0; i < nf; ++i) {
      ASSERT_EQ(filtered.count(i), direct.count(i)) << "round " << round << ", point " << i;
      ASSERT_EQ(filtered.fluid_count(i), direct.fluid_count(i)) << i;
      EXPECT_TRUE(std::equal(direct.of(i), direct.of(i) + direct.count(i), filtered.of(i))) << i;
      if (direct.count(i) != before.count(i)) ++changed;
    }
  }
  EXPECT_GT(changed, 50u);  // the motion changed some lists: the test can fail
}

// A list that grows to exactly the filtered capacity, with rejected candidates after its last
// neighbour: the compaction must not write them over that neighbour.
TEST(NeighbourList, FilterKeepsAListThatFillsItsCapacity) {
  const Geometry g;
  const double r = g.radius(), skin = 0.1 * r;
  const double cx = 0.5 * g.L, cy = 0.5 * g.D, pi = std::acos(-1.0);
  Points p;
  p.x.push_back(cx);
  p.y.push_back(cy);
  // points 1..20 at 0.5 r (neighbours), 21..40 at 1.05 r (candidates only)
  for (int k = 1; k <= 40; ++k) {
    const double d = (k <= 20 ? 0.5 : 1.05) * r, a = 2.0 * pi * k / 40.0;
    p.x.push_back(cx + d * std::cos(a));
    p.y.push_back(cy + d * std::sin(a));
  }
  const std::size_t nf = 1;
  CellGrid wide;
  wide.setup(-r - skin, -r - skin, g.L + r + skin, g.D + r + skin, r + skin);
  wide.build(p.x.data(), p.y.data(), p.size());
  NeighbourList cand;
  cand.build(wide, p.x.data(), p.y.data(), nf, r + skin);
  ASSERT_EQ(cand.count(0), 40u);
  NeighbourList filtered;
  filtered.filter(cand, p.x.data(), p.y.data(), nf, r);
  ASSERT_EQ(filtered.count(0), 20u);
  // the filtered capacity is now the longest list plus its slack: fill it exactly
  const std::size_t grow = filtered.capacity() - 20;
  ASSERT_LT(grow, 20u);
  for (std::size_t k = 21; k < 21 + grow; ++k) {
    p.x[k] = cx + 0.5 * (p.x[k] - cx) / 1.05;
    p.y[k] = cy + 0.5 * (p.y[k] - cy) / 1.05;
  }
  filtered.filter(cand, p.x.data(), p.y.data(), nf, r);
  CellGrid grid = g.grid();
  grid.build(p.x.data(), p.y.data(), p.size());
  NeighbourList direct;
  direct.build(grid, p.x.data(), p.y.data(), nf, r);
  ASSERT_EQ(direct.count(0), 20 + grow);
  ASSERT_EQ(filtered.count(0), direct.count(0));
  EXPECT_TRUE(std::equal(direct.of(0), direct.of(0) + direct.count(0), filtered.of(0)));
}

// The forced water case through its release and first impacts, with reorderings every 10
// steps: the Verlet lists give the bits of a search at every stage (neighbour_skin = 0), and
// they search far less often.
TEST(VerletSkin, RunsGiveTheBitsOfASearchAtEveryStage) {
  Case c = builtin_case("water-forced");
  c.numerics.N = 10;
  c.time.periods = 0.7;
  Case every = c;
  every.numerics.neighbour_skin = 0.0;
  Case wide = c;
  wide.numerics.neighbour_skin = 0.3;
  c.numerics.neighbour_skin = 0.1;
  Simulation a(every, 3), b(c, 3), w(wide, 3);
  const RunResult ra = a.run(), rb = b.run(), rw = w.run();
  expect_same_series_bits(ra, rb);
  expect_same_series_bits(ra, rw);
  EXPECT_GE(a.rhs().neighbour_searches(), static_cast<std::size_t>(4 * ra.steps));
  EXPECT_LT(b.rhs().neighbour_searches(), a.rhs().neighbour_searches() / 5);
  EXPECT_LE(w.rhs().neighbour_searches(), b.rhs().neighbour_searches());
}

}  // namespace
}  // namespace slosh
