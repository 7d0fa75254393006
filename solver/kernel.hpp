// Wendland C2 kernel in 2D (MODEL.md section 1), support radius 2h = 4 dr (h = 2 dr):
//   W(q) = alpha_D (1 - q/2)^4 (2q + 1),  q = r/h < 2,  alpha_D = 7 / (4 pi h^2).
// The gradient is returned as a scalar F(r) with grad_i W_ij = F(r) * r_ij, r_ij = r_i - r_j,
// which needs no square root beyond the one for q.
#pragma once
#include <algorithm>
#include <cmath>
#include <numbers>

namespace slosh {

class WendlandC2 {
 public:
  explicit WendlandC2(double h)
      : h_(h), inv_h_(1.0 / h), alpha_(7.0 / (4.0 * std::numbers::pi * h * h)) {}

  double h() const { return h_; }
  /// Support radius 2h.
  double support() const { return 2.0 * h_; }

  double W(double r) const {
    const double q = r * inv_h_;
    if (q >= 2.0) return 0.0;
    const double s = 1.0 - 0.5 * q;
    const double s2 = s * s;
    return alpha_ * s2 * s2 * (2.0 * q + 1.0);
  }

  /// dW/dr / r = -5 alpha (1 - q/2)^3 / h^2, so grad_i W_ij = F * (r_i - r_j).
  double F(double r) const {
    const double q = r * inv_h_;
    if (q >= 2.0) return 0.0;
    const double s = 1.0 - 0.5 * q;
    return -5.0 * alpha_ * s * s * s * inv_h_ * inv_h_;
  }

  /// F(r) without a branch (zero from r = 2h on), for the vectorised pair loops.
  double F_masked(double r) const {
    const double s = std::max(0.0, 1.0 - 0.5 * r * inv_h_);
    return -5.0 * alpha_ * s * s * s * inv_h_ * inv_h_;
  }

  /// dW/dr.
  double dWdr(double r) const { return F(r) * r; }

  /// W(r) and F(r) together, both zero from r = 2h on. Branch-free (a max instead of a test),
  /// so that the pair loops, whose lists also hold candidates a little beyond the support,
  /// vectorise; within the support it gives the bits of W() and F().
  void W_and_F(double r, double& W, double& F) const {
    const double q = r * inv_h_;
    const double s = std::max(0.0, 1.0 - 0.5 * q);
    const double s3 = s * s * s;
    W = alpha_ * s3 * s * (2.0 * q + 1.0);
    F = -5.0 * alpha_ * s3 * inv_h_ * inv_h_;
  }

 private:
  double h_, inv_h_, alpha_;
};

}  // namespace slosh
