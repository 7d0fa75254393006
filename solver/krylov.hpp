// Restarted GMRES with right Jacobi preconditioning for the implicit stages of the IMEX
// integrator (simulation.cpp): the density-diffusion operator with frozen coefficients is a
// sparse, mildly non-symmetric matrix that exists only as a matrix-free product over the
// neighbour lists. Saad & Schultz, SIAM J. Sci. Stat. Comput. 7 (1986) 856; Saad, "Iterative
// methods for sparse linear systems", 2nd ed. (2003), algorithm 9.5 (right preconditioning,
// so that the residual it minimises and reports is that of the unpreconditioned system).
//
// Every inner product is summed block by block in a fixed order (blocks of kDotBlock
// entries, Neumaier-compensated, then over the blocks in order), so the iterates, the
// iteration count and the solution do not depend on the thread count, bit for bit.
#pragma once
#include <cstddef>
#include <functional>
#include <vector>

namespace slosh {

/// y = A x for vectors of length n.
using LinearOperator = std::function<void(const double* x, double* y)>;

struct KrylovResult {
  int iterations = 0;          // GMRES iterations (one operator product each)
  int products = 0;            // operator products in all (iterations and restart residuals)
  double residual_norm = 0;    // ||b - A x|| at the end (GMRES's estimate)
  double rhs_norm = 0;         // ||b||
  bool converged = false;
};

/// Work vectors, kept between solves so that a time step allocates nothing.
struct KrylovWork {
  std::vector<std::vector<double>> V;  // Krylov basis, restart + 1 vectors
  std::vector<double> w, z, r;
  std::vector<double> partial;         // block partial sums of the inner products
  // Hessenberg matrix (column-major, (restart + 1) x restart), Givens rotations, rotated rhs
  std::vector<double> H, cs, sn, g, y;
};

/// Deterministic inner product (see the file comment).
double block_dot(const double* a, const double* b, std::size_t n, std::vector<double>& partial);

/// Solves A x = b to ||b - A x|| <= max(rel_tol ||b||, abs_tol) with GMRES(restart), x holding
/// the initial guess on entry. inv_diag (may be null): the Jacobi preconditioner M^-1 = inv_diag.
/// After at most max_iter iterations it returns with converged = false. The true residual is
/// recomputed at every restart; the final one is GMRES's estimate |g_k|, which equals it in
/// exact arithmetic. zero_guess: x is taken as 0 whatever it holds (no product for r = b).
KrylovResult gmres(const LinearOperator& A, const double* b, double* x, std::size_t n,
                   const double* inv_diag, double rel_tol, double abs_tol, int max_iter,
                   int restart, bool zero_guess, KrylovWork& work);

}  // namespace slosh
