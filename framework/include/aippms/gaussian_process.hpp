#pragma once
// Gaussian process over a fixed set of 2-D query points, conditioned one measurement at a time.
//
// The posterior is kept as Sigma = K - A^T A and mean = m0 + A^T alpha, where A = L^{-1} K_{M,Q} and
// L = chol(K_MM + diag(noise)). Conditioning appends one row to A in O(m n); the rows live in a persistent
// list of immutable nodes, so copying a posterior copies two n-vectors and a pointer, and the planner can
// branch thousands of beliefs from one parent without touching it.
//
// Kernels on a regular lattice (the grids of the rover and ISRS) depend only on the index offset: the
// prior detects such point sets and tabulates k by (dx, dy), so a prior column is a few memcpys.
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "aippms/export.hpp"
#include "aippms/random.hpp"

namespace aippms {

enum class KernelKind { squared_exponential, matern52 };

struct KernelSpec {
  KernelKind kind = KernelKind::squared_exponential;
  double length_scale = 1.0;  // must be > 0
  double signal_variance = 1.0;  // must be > 0
};

// Throws UsageError naming the offending field if the kernel cannot define a covariance.
AIPPMS_API void validate_kernel(const KernelSpec& kernel);

// k(a, b) for 2-D points, r = |a - b|.
// Squared exponential: s2 exp(-r^2 / (2 l^2));
// Matern 5/2: s2 (1 + sqrt5 r/l + 5 r^2/(3 l^2)) exp(-sqrt5 r/l).
AIPPMS_API double kernel_value(const KernelSpec& kernel, double ax, double ay, double bx, double by);

// Immutable and shared by every posterior built on it: query points (n x 2), constant prior mean, and the
// prior covariance K at the query points (n x n).
class AIPPMS_API GaussianProcessPrior {
 public:
  GaussianProcessPrior(Eigen::MatrixX2d points, KernelSpec kernel, double prior_mean);
  GaussianProcessPrior(const GaussianProcessPrior&) = delete;
  GaussianProcessPrior& operator=(const GaussianProcessPrior&) = delete;

  int size() const { return static_cast<int>(points_.rows()); }
  const Eigen::MatrixX2d& points() const { return points_; }
  const KernelSpec& kernel() const { return kernel_; }
  double prior_mean() const { return prior_mean_; }
  // K as a matrix exists for up to max_stored_points points (built on first use for a lattice, whose
  // columns come from the table; for other point sets it is what the columns are read from). For more
  // points (the evaluation GP's fine grid, whose K would take half a gigabyte) it is never built.
  static constexpr int max_stored_points = 2048;
  bool stores_covariance() const { return size() <= max_stored_points; }
  // K; throws aippms::Error when there are more than max_stored_points points.
  const Eigen::MatrixXd& covariance() const;
  void covariance_column(int query_index, Eigen::VectorXd& out) const;
  void covariance_column(int query_index, double* out) const;  // out has room for size() values
  double covariance_at(int i, int j) const;
  double variance_at(int /*i*/) const { return kernel_.signal_variance; }  // stationary kernels: k(x, x)

  // Whether the points are a regular lattice in row-major order (x fastest) whose coordinate differences
  // are exact in floating point, so that k is tabulated by index offset: the same values as kernel_value,
  // bit for bit, without evaluating exp.
  bool is_lattice() const { return lattice_columns_ > 0; }

 private:
  void detect_lattice();
  void build_covariance() const;

  Eigen::MatrixX2d points_;
  KernelSpec kernel_;
  double prior_mean_;
  // The lattice: columns x rows points; lattice_table_ holds k at offset (dx, dy) in row |dy| at
  // position dx + columns - 1, for dx in (-columns, columns), so a column of K is `rows` contiguous copies.
  int lattice_columns_ = 0;
  int lattice_rows_ = 0;
  std::vector<double> lattice_table_;
  mutable std::once_flag covariance_built_;
  mutable Eigen::MatrixXd covariance_;
};

// One term of a linear functional of the field: `weight` times the value at query point `index`.
struct LinearTerm {
  int index = 0;
  double weight = 1.0;
  bool operator==(const LinearTerm&) const = default;
};

// The posterior at the prior's query points after measurements of linear functionals of the field at
// the query points (a point reading is the one-term functional with weight 1).
// A value type: a copy shares the immutable parts and is independent of the original afterwards.
// Query indices outside [0, size()) throw std::out_of_range.
class AIPPMS_API GaussianProcessPosterior {
 public:
  explicit GaussianProcessPosterior(std::shared_ptr<const GaussianProcessPrior> prior);

  const std::shared_ptr<const GaussianProcessPrior>& prior() const { return prior_; }

  // Condition on `value` measured at query point `query_index` with Gaussian noise variance
  // `noise_variance` (>= 0; 1e-9 serves as an "exact" measurement). Repeated exact measurements at one
  // point are stable: the variance there goes to ~0, never negative or NaN.
  void condition(int query_index, double value, double noise_variance);
  GaussianProcessPosterior conditioned(int query_index, double value, double noise_variance) const;
  // Condition on `value` = sum_i weight_i f(x_{index_i}) + Gaussian noise (a footprint reading is an
  // average over its cells). Exact, and one row of A like a point reading: O(n (m + t)) for t terms.
  // Repeated indices are allowed; the terms must not be empty and their weights must be finite.
  void condition(std::span<const LinearTerm> terms, double value, double noise_variance);

  // How much trace() would drop if we conditioned at `query_index` with that noise, without doing it.
  // The drop does not depend on the measured value. O(m n).
  double trace_reduction(int query_index, double noise_variance) const;
  double trace_reduction(std::span<const LinearTerm> terms, double noise_variance) const;

  double mean(int query_index) const;
  double variance(int query_index) const;  // >= 0
  const Eigen::VectorXd& means() const { return means_; }
  const Eigen::VectorXd& variances() const { return variances_; }
  // TrSigma, the sum of the variances; kept up to date by condition(), so O(1).
  double trace() const { return trace_; }
  // Measurements the posterior holds as rows (repeats at one location may have been merged into one).
  int measurement_count() const { return measurement_count_; }

  // Joint sample of the field at `indices` from the posterior restricted to them (Cholesky with a small
  // jitter, so repeated or exactly measured points are fine). Requires out.size() == indices.size().
  void sample(std::span<const int> indices, Rng& rng, std::span<double> out) const;

  // Full posterior covariance (n x n) in O(n^2 m): for tests and plots, not for the hot path.
  Eigen::MatrixXd covariance() const;

 private:
  // One row of A with its alpha; defined in the source file.
  struct Row;
  // Sigma(q, :) = K(q, :) - l^T A into `out`, with l = A(:, q); also returns |l|^2 and l . alpha.
  void unscaled_row(int query_index, Eigen::VectorXd& out, double& l_norm_sq, double& l_dot_alpha) const;
  // The same for the functional w^T f: Cov(w^T f, f) into `out`, l = A w; returns the prior variance w^T K w.
  double unscaled_row(std::span<const LinearTerm> terms, Eigen::VectorXd& out, double& l_norm_sq,
                      double& l_dot_alpha) const;
  void append(std::span<const LinearTerm> terms, double value, double noise_variance);
  void check_terms(std::span<const LinearTerm> terms) const;
  // Repeated measurements at a few locations (ISRS senses every rock each time) would grow the rows
  // without bound; when there are at least twice as many measurements as distinct functionals measured,
  // the posterior is rebuilt from one aggregated measurement per functional (precision-weighted mean,
  // noise 1 / total precision), which is the same posterior exactly.
  void compact_if_repetitive();
  void check_index(int query_index) const;

  std::shared_ptr<const GaussianProcessPrior> prior_;
  std::shared_ptr<const Row> newest_row_;  // rows of A, newest first; null before any measurement
  Eigen::VectorXd means_;
  Eigen::VectorXd variances_;
  double trace_ = 0.0;
  int measurement_count_ = 0;
};

}  // namespace aippms
