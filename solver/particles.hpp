// Fluid particles in structure-of-arrays, double precision (STYLE.md). The integrated
// state is (x, y, u, v, rho) in the tank frame; masses are constant (paper eq. 2).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace slosh {

struct Particles {
  std::vector<double> x, y;    // position (m), tank frame
  std::vector<double> u, v;    // velocity (m/s), tank frame
  std::vector<double> rho;     // density (kg/m^3)
  std::vector<double> m;       // mass per metre of depth (kg/m)
  std::vector<std::int64_t> id;  // stable particle identity (initial lattice order)
  /// The relaxed shifting velocity (m/s; numerics.shift_relax > 0), a state of the IMEX
  /// integrator; empty otherwise. resize() leaves it alone, permute() reorders it with the rest.
  std::vector<double> dux, duy;

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);
  /// Reorders every array: new[k] = old[order[k]].
  void permute(const std::vector<std::uint32_t>& order);
};

/// Geometry the neighbour search and the ghosts need.
struct Domain {
  double L = 0.1, D = 0.06;  // tank (or periodic box) width and height
  bool periodic = false;
};

}  // namespace slosh
