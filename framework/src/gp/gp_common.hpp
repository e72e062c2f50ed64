#pragma once
// Arithmetic shared by the exact posterior (gaussian_process.cpp) and the local one
// (local_gaussian_process.cpp), so that the two agree wherever the local one keeps every entry.
#include <algorithm>
#include <cmath>
#include <memory>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/core/random.hpp"

namespace aippms::detail {

// Smallest pivot, relative to the prior variance, so that noise 0 at an exactly known point cannot divide
// by zero; far below the 1e-9 "exact" jitter, so it does not change ordinary results.
inline constexpr double min_pivot_ratio = 1e-12;

// d^2 = K(q,q) + s2 - |l|^2, with the posterior variance clamped at 0 first: rounding can make it slightly
// negative after repeated exact measurements, and then the noise alone must carry the pivot.
// `scale` is the kernel's signal variance: a functional's prior variance may be ~0 (the difference of
// two nearly identical points), and the floor must not vanish with it.
inline double pivot_squared(double prior_variance, double l_norm_sq, double noise_variance, double scale) {
  const double d_sq = std::max(prior_variance - l_norm_sq, 0.0) + noise_variance;
  return std::max(d_sq, min_pivot_ratio * std::max(prior_variance, scale));
}

inline void check_noise(double noise_variance) {
  if (!(noise_variance >= 0.0) || !std::isfinite(noise_variance)) {
    throw UsageError(fmt::format("GP noise variance must be a finite number >= 0, got {}", noise_variance));
  }
}

// A draw from N(0, Sigma) for the covariance whose lower triangle is given (k >= 2 points; Sigma is
// overwritten). Exactly measured or repeated points make Sigma singular; a jitter small against the
// prior variance `scale` keeps the factorisation defined, and grows only if rounding still defeats it.
inline Eigen::VectorXd joint_draw(Eigen::MatrixXd& covariance, double scale, Rng& rng) {
  const Eigen::Index k = covariance.rows();
  Eigen::VectorXd z(k);
  for (Eigen::Index j = 0; j < k; ++j) z[j] = rng.normal();
  Eigen::VectorXd draw;
  const Eigen::VectorXd diagonal = covariance.diagonal();
  for (double jitter = 1e-10 * scale; jitter <= 1e-4 * scale && draw.size() == 0; jitter *= 100.0) {
    covariance.diagonal() = diagonal.array() + jitter;
    const Eigen::LLT<Eigen::MatrixXd> llt(covariance);
    if (llt.info() == Eigen::Success) draw = llt.matrixL() * z;
  }
  if (draw.size() == 0) {
    // Last resort for a badly conditioned request: a symmetric square root with negative modes dropped.
    covariance.diagonal() = diagonal;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(covariance);
    draw = eigen.eigenvectors() * (eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt().cwiseProduct(z));
  }
  return draw;
}

// Drops a row's link to its parent chain iteratively: freeing a long chain of measurement rows by
// recursion would take one stack frame per measurement. For the destructors of the rows.
template <class Row>
void release_chain(std::shared_ptr<const Row>& parent) {
  std::shared_ptr<const Row> next = std::move(parent);
  while (next && next.use_count() == 1) next = std::move(next->parent);
}

}  // namespace aippms::detail
