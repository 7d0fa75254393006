#include "neighbours.hpp"

#include <algorithm>
#include <cmath>

namespace slosh {

void CellGrid::setup(double x0, double y0, double x1, double y1, double cell) {
  x0_ = x0;
  y0_ = y0;
  // cells a hair larger than asked: with cell == search radius, two points closer than the
  // radius by a few ulps can land two cells apart after rounding, and their pair is missed
  inv_cell_ = 1.0 / (cell * (1.0 + 1e-12));
  ncx_ = std::max(1, static_cast<int>(std::ceil((x1 - x0) * inv_cell_)));
  ncy_ = std::max(1, static_cast<int>(std::ceil((y1 - y0) * inv_cell_)));
}

int CellGrid::cell_of(double x, double y) const {
  int cx = static_cast<int>(std::floor((x - x0_) * inv_cell_));
  int cy = static_cast<int>(std::floor((y - y0_) * inv_cell_));
  cx = std::clamp(cx, 0, ncx_ - 1);
  cy = std::clamp(cy, 0, ncy_ - 1);
  return cy * ncx_ + cx;
}

void CellGrid::build(const double* x, const double* y, std::size_t n) {
  const std::size_t ncell = static_cast<std::size_t>(ncx_) * ncy_;
  start_.assign(ncell + 1, 0);
  cell_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = cell_of(x[i], y[i]);
    cell_[i] = static_cast<std::uint32_t>(c);
    ++start_[c + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
  order_.resize(n);
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) order_[fill[cell_[i]]++] = static_cast<std::uint32_t>(i);
}

void NeighbourList::build(const CellGrid& grid, const double* x, const double* y,
                          std::size_t nf, double radius) {
  const double r2max = radius * radius;
  const auto& start = grid.start();
  const auto& order = grid.order();
  const int ncx = grid.ncx(), ncy = grid.ncy();
  count_.assign(nf, 0);
  fluid_count_.assign(nf, 0);
  for (;;) {
    index_.resize(nf * capacity_ + kReadPad);
    std::uint32_t overflow = 0;
#pragma omp parallel for schedule(static) reduction(max : overflow)
    for (std::size_t i = 0; i < nf; ++i) {
      const double xi = x[i], yi = y[i];
      const int c = grid.cell_of(xi, yi);
      const int cx = c % ncx, cy = c / ncx;
      std::uint32_t* out = index_.data() + i * capacity_;
      std::uint32_t k = 0;
      const auto take = [&](std::uint32_t j) {
        const double rx = xi - x[j], ry = yi - y[j];
        if (rx * rx + ry * ry < r2max) {
          if (k < capacity_) out[k] = j;
          ++k;
        }
      };
      // the points of a cell are in index order (stable counting sort), so its fluid points
      // come first: sweep the fluid of the 3 x 3 cells, then their ghosts
      std::uint32_t ghost_from[9], ghost_to[9];
      int ncells = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        const int yy = cy + dy;
        if (yy < 0 || yy >= ncy) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = cx + dx;
          if (xx < 0 || xx >= ncx) continue;
          const int cc = yy * ncx + xx;
          std::uint32_t s = start[cc];
          const std::uint32_t e = start[cc + 1];
          for (; s < e; ++s) {
            const std::uint32_t j = order[s];
            if (j >= nf) break;
            if (j != i) take(j);
          }
          ghost_from[ncells] = s;
          ghost_to[ncells++] = e;
        }
      }
      const std::uint32_t nfl = k;
      fluid_count_[i] = std::min<std::uint32_t>(k, static_cast<std::uint32_t>(capacity_));
      for (int q = 0; q < ncells; ++q)
        for (std::uint32_t s = ghost_from[q]; s < ghost_to[q]; ++s) take(order[s]);
      count_[i] = k;
      if (k <= capacity_) {  // each part in index order (else the list is built again)
        std::sort(out, out + nfl);
        std::sort(out + nfl, out + k);
      }
      overflow = std::max(overflow, k);
    }
    if (overflow <= capacity_) return;
    capacity_ = static_cast<std::size_t>(overflow) + kSlack;
  }
}

void NeighbourList::filter(const NeighbourList& cand, const double* x, const double* y,
                           std::size_t nf, double radius) {
  const double r2max = radius * radius;
  const auto within = [=](std::size_t i, std::uint32_t j) {
    const double rx = x[i] - x[j], ry = y[i] - y[j];
    return rx * rx + ry * ry < r2max;
  };
  count_.resize(nf);
  fluid_count_.resize(nf);
  // the capacity of the filtered lists is their own (they are some 20 % shorter than the
  // candidates): it grows, and the lists are filtered again, when one does not fit
  capacity_ = std::min(capacity_, cand.capacity_ + 1);
  if (index_.size() != nf * capacity_ + kReadPad) {
    // first filter of these candidates' size: the longest list first, so that the lists are
    // allocated once, at their own size
    std::uint32_t longest = 0;
#pragma omp parallel for schedule(static) reduction(max : longest)
    for (std::size_t i = 0; i < nf; ++i) {
      const std::uint32_t* in = cand.of(i);
      std::uint32_t k = 0;
      for (std::uint32_t c = 0; c < cand.count(i); ++c) k += within(i, in[c]) ? 1u : 0u;
      longest = std::max(longest, k);
    }
    capacity_ = std::min(cand.capacity_ + 1, static_cast<std::size_t>(longest) + kSlack);
  }
  for (;;) {
    index_.resize(nf * capacity_ + kReadPad);
    std::uint32_t longest = 0;
#pragma omp parallel for schedule(static) reduction(max : longest)
    for (std::size_t i = 0; i < nf; ++i) {
      const std::uint32_t* __restrict in = cand.of(i);
      std::uint32_t* __restrict out = index_.data() + i * capacity_;
      const std::uint32_t nfl = cand.fluid_count(i), cnt = cand.count(i);
      const std::uint32_t last = static_cast<std::uint32_t>(capacity_) - 1;
      const double xi = x[i], yi = y[i];
      std::uint32_t k = 0;
      // kept only if within the radius (branch-free compaction); the fluid part, then the
      // ghosts
      const auto part = [&](std::uint32_t c0, std::uint32_t c1) {
        for (std::uint32_t c = c0; c < c1; ++c) {
          const std::uint32_t j = in[c];
          const double rx = xi - x[j], ry = yi - y[j];
          out[std::min(k, last)] = j;
          k += rx * rx + ry * ry < r2max ? 1u : 0u;
        }
      };
      part(0, nfl);
      fluid_count_[i] = k;
      part(nfl, cnt);
      count_[i] = k;
      longest = std::max(longest, k);
    }
    // the last slot is scratch (the compaction writes the rejected candidates of a full list
    // there): a list fits when it leaves it free
    if (longest < capacity_) return;
    capacity_ = std::min(cand.capacity_ + 1, static_cast<std::size_t>(longest) + kSlack);
  }
}

std::size_t NeighbourList::total_pairs() const {
  std::size_t s = 0;
  for (auto c : count_) s += c;
  return s;
}

}  // namespace slosh
