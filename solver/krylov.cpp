#include "krylov.hpp"

#include <algorithm>
#include <cmath>

#include "summation.hpp"

namespace slosh {

namespace {
constexpr std::size_t kDotBlock = 256;

// x = a x + b y, elementwise (deterministic: no reduction)
void axpby(double a, double* x, double b, const double* y, std::size_t n) {
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) x[i] = a * x[i] + b * y[i];
}
}  // namespace

double block_dot(const double* a, const double* b, std::size_t n, std::vector<double>& partial) {
  const std::size_t nb = (n + kDotBlock - 1) / kDotBlock;
  partial.resize(nb);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < nb; ++k) {
    NeumaierSum s;
    const std::size_t end = std::min(n, (k + 1) * kDotBlock);
    for (std::size_t i = k * kDotBlock; i < end; ++i) s.add(a[i] * b[i]);
    partial[k] = s.value();
  }
  return compensated_sum(partial.data(), nb);
}

KrylovResult gmres(const LinearOperator& A, const double* b, double* x, std::size_t n,
                   const double* inv_diag, double rel_tol, double abs_tol, int max_iter,
                   int restart, bool zero_guess, KrylovWork& W) {
  KrylovResult res;
  const int m = std::max(1, restart);
  W.V.resize(m + 1);
  for (auto& v : W.V) v.resize(n);
  W.w.resize(n);
  W.z.resize(n);
  W.r.resize(n);
  res.rhs_norm = std::sqrt(block_dot(b, b, n, W.partial));
  const double target = std::max(rel_tol * res.rhs_norm, abs_tol);
  W.H.resize((m + 1) * m);
  W.cs.resize(m);
  W.sn.resize(m);
  W.g.resize(m + 1);
  W.y.resize(m);
  std::vector<double>& H = W.H;
  std::vector<double>& cs = W.cs;
  std::vector<double>& sn = W.sn;
  std::vector<double>& g = W.g;
  std::vector<double>& y = W.y;
  auto precondition = [&](const double* in, double* out) {
    if (inv_diag) {
#pragma omp parallel for schedule(static)
      for (std::size_t i = 0; i < n; ++i) out[i] = inv_diag[i] * in[i];
    } else {
      std::copy(in, in + n, out);
    }
  };
  auto true_residual = [&] {  // r = b - A x, returns ||r||
    A(x, W.r.data());
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) W.r[i] = b[i] - W.r[i];
    return std::sqrt(block_dot(W.r.data(), W.r.data(), n, W.partial));
  };
  double beta;
  if (zero_guess) {  // r = b without a product
    std::copy(b, b + n, W.r.begin());
    std::fill(x, x + n, 0.0);
    beta = res.rhs_norm;
  } else {
    beta = true_residual();
    ++res.products;
  }
  while (true) {
    res.residual_norm = beta;
    if (beta <= target) {
      res.converged = true;
      return res;
    }
    if (res.iterations >= max_iter) return res;
    // Arnoldi with modified Gram-Schmidt on V, starting from r / beta
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) W.V[0][i] = W.r[i] / beta;
    std::fill(g.begin(), g.end(), 0.0);
    g[0] = beta;
    int k = 0;
    for (; k < m && res.iterations < max_iter; ++k) {
      precondition(W.V[k].data(), W.z.data());
      A(W.z.data(), W.w.data());
      ++res.iterations;
      ++res.products;
      for (int j = 0; j <= k; ++j) {
        const double hjk = block_dot(W.w.data(), W.V[j].data(), n, W.partial);
        H[k * (m + 1) + j] = hjk;
        axpby(1.0, W.w.data(), -hjk, W.V[j].data(), n);
      }
      const double hk1 = std::sqrt(block_dot(W.w.data(), W.w.data(), n, W.partial));
      H[k * (m + 1) + k + 1] = hk1;
      if (hk1 > 0.0) {
#pragma omp parallel for schedule(static)
        for (std::size_t i = 0; i < n; ++i) W.V[k + 1][i] = W.w[i] / hk1;
      }
      // apply the earlier rotations to the new column, then a new one that zeroes h_{k+1,k}
      double* h = &H[k * (m + 1)];
      for (int j = 0; j < k; ++j) {
        const double t = cs[j] * h[j] + sn[j] * h[j + 1];
        h[j + 1] = -sn[j] * h[j] + cs[j] * h[j + 1];
        h[j] = t;
      }
      const double den = std::hypot(h[k], h[k + 1]);
      cs[k] = den > 0.0 ? h[k] / den : 1.0;
      sn[k] = den > 0.0 ? h[k + 1] / den : 0.0;
      h[k] = den;
      h[k + 1] = 0.0;
      g[k + 1] = -sn[k] * g[k];
      g[k] = cs[k] * g[k];
      if (std::fabs(g[k + 1]) <= target || hk1 == 0.0) {
        ++k;
        break;
      }
    }
    // y = H^-1 g (upper triangular k x k), x += M^-1 V y
    for (int i = k - 1; i >= 0; --i) {
      double s = g[i];
      for (int j = i + 1; j < k; ++j) s -= H[j * (m + 1) + i] * y[j];
      y[i] = s / H[i * (m + 1) + i];
    }
    std::fill(W.w.begin(), W.w.end(), 0.0);
    for (int j = 0; j < k; ++j) axpby(1.0, W.w.data(), y[j], W.V[j].data(), n);
    precondition(W.w.data(), W.z.data());
    axpby(1.0, x, 1.0, W.z.data(), n);
    // converged by the estimate |g_k|: done (in exact arithmetic it is the true residual);
    // otherwise restart from the true residual
    if (std::fabs(g[k]) <= target) {
      res.residual_norm = std::fabs(g[k]);
      res.converged = true;
      return res;
    }
    if (res.iterations >= max_iter) {
      res.residual_norm = std::fabs(g[k]);
      return res;
    }
    beta = true_residual();
    ++res.products;
  }
}

}  // namespace slosh
