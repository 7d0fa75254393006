// Cell-linked list with cell size equal to the kernel support 2h, and the per-stage
// neighbour lists built from it. Each fluid particle owns its list (no pair symmetry),
// so the sums of every particle run in a fixed order whatever the thread count.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace slosh {

class CellGrid {
 public:
  /// Grid covering [x0, x1] x [y0, y1] with square cells of side `cell`.
  void setup(double x0, double y0, double x1, double y1, double cell);
  /// Counting sort of n points by cell (stable, deterministic). Points outside the grid are
  /// clamped into the border cells.
  void build(const double* x, const double* y, std::size_t n);
  int cell_of(double x, double y) const;
  int ncx() const { return ncx_; }
  int ncy() const { return ncy_; }
  /// Points of cell c are order()[start()[c] .. start()[c+1]).
  const std::vector<std::uint32_t>& start() const { return start_; }
  const std::vector<std::uint32_t>& order() const { return order_; }

 private:
  double x0_ = 0, y0_ = 0, inv_cell_ = 1;
  int ncx_ = 0, ncy_ = 0;
  std::vector<std::uint32_t> start_, order_, cell_;
};

/// Fixed-capacity neighbour lists: the neighbours of fluid particle i are
/// index[i * capacity .. i * capacity + count[i]): first its fluid neighbours (points below
/// nf), fluid_count(i) of them, then its ghost neighbours, each part in increasing index, so
/// that the pair loops can treat the wall terms in the ghost part only, and so that a list
/// depends on the set of neighbours alone, not on the cells or on when it was built. The
/// capacity grows automatically when a particle has more neighbours.
///
/// Verlet lists: build() with radius r + skin gives candidates; filter() of those candidates
/// with radius r is then the list build() with radius r would give (the same indices in the
/// same order) while no point has moved more than skin / 2 since the candidates were built.
class NeighbourList {
 public:
  /// of(i)[k] may be read (not used) for k < count(i) + kReadPad: the vectorised pair loops
  /// load a full vector of indices and discard the lanes past count(i).
  static constexpr std::size_t kReadPad = 16;
  /// Room left above the longest list when the capacity grows.
  static constexpr std::size_t kSlack = 4;

  /// Neighbours within `radius` of each of the first nf points among all n points
  /// (fluid first, then ghosts). Excludes i itself.
  void build(const CellGrid& grid, const double* x, const double* y, std::size_t nf,
             double radius);
  /// The neighbours within `radius` among the candidates `cand` (a list of the same nf fluid
  /// points built with a radius at least as large).
  void filter(const NeighbourList& cand, const double* x, const double* y, std::size_t nf,
              double radius);
  std::size_t capacity() const { return capacity_; }
  const std::uint32_t* of(std::size_t i) const { return index_.data() + i * capacity_; }
  std::uint32_t count(std::size_t i) const { return count_[i]; }
  /// The first fluid_count(i) neighbours of i are fluid points, the others ghosts.
  std::uint32_t fluid_count(std::size_t i) const { return fluid_count_[i]; }
  std::size_t total_pairs() const;

 private:
  std::size_t capacity_ = 64;
  std::vector<std::uint32_t> count_, fluid_count_, index_;
};

}  // namespace slosh
