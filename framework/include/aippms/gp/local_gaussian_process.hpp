#pragma once
// Local conditioning for large lattices: a GP posterior whose rows of A keep only the points near the
// measurement (a box of the lattice around the functional's terms), so that a transition costs O(w k) for
// a window of w points and the k earlier rows that reach the measured points (plus a walk over the rows'
// windows), whatever the number n of points; and a copy shares everything but the window it changed.
//
// It is GaussianProcessPosterior's formulation (Sigma = K - A^T A, one row of A per measurement, repeated
// functionals merged exactly) with two truncations, which are the whole error:
//   - the prior covariance of a measured point is taken only within cutoff * l of it (a box); what is
//     dropped is at most k(cutoff * l) (kernel_at_cutoff()):
//       squared exponential: s2 exp(-c^2 / 2)            (1.3e-14 s2 at the default c = 8)
//       Matern 5/2:          s2 (1 + t + t^2/3) exp(-t)  with t = sqrt5 c (2e-6 s2 at 8, 9e-12 s2 at 14: use ~14);
//   - a row keeps the box of its entries above row_tolerance sqrt(s2) (1e-13 sqrt(s2)); it is first
//     computed over that box united with the windows of the earlier rows it subtracts (a row's support
//     lies within those), clipped to max_window_reach times the cutoff around the terms.
// Errors in the rows enter the mean through alpha (the standardised innovations), which exact readings
// (noise 1e-9) make large: the cutoff must leave the dropped covariance far below the noise. Tested
// against GaussianProcessPosterior on random instances (points, exact points, footprints, neighbour
// differences, consistent repeats, noise 1e-9 to 1; tests/framework/local_gaussian_process_test.cpp):
// at the default cutoff mean and variance agree within 1e-6 (measured: 3e-9 and 2e-16; at a cutoff of 6,
// 3.4e-4 in mean). Functionals of cells far apart (the difference of two distant points) couple distant
// regions; their windows cover their terms' bounding box, but the approximation is meant for the local
// readings of grid problems.
//
// Means and variances: a shared base vector (n values) and a chain of patches, each the window one
// measurement changed; a read walks the chain. Conditioning in place folds a chain longer than
// max_patch_depth into a new base. A const posterior that has served fold_after_children children while
// at least fold_min_depth patches deep (a planner's root) folds once for all its later children, so
// that a tree's nodes are a few patches deep and do not each fold (an O(n) copy); past max_patch_depth
// every child starts from its parent folded. TrSigma is kept up to date from each window's change.
#include <memory>
#include <span>
#include <vector>

#include "aippms/core/export.hpp"
#include "aippms/gp/gaussian_process.hpp"
#include "aippms/core/random.hpp"

namespace aippms {

namespace detail {
struct LocalRow;      // one truncated row of A (local_gaussian_process.cpp)
struct LocalPatch;    // the means and variances of one window after a measurement
struct LocalMoments;  // a full base of means and variances
struct LocalFold;     // one state's children served, and its moments folded into a base for them

// Columns [c0, c1) of rows [r0, r1) of a lattice.
struct LatticeWindow {
  int c0 = 0, r0 = 0, c1 = 0, r1 = 0;
  int width() const { return c1 - c0; }
  int area() const { return (c1 - c0) * (r1 - r0); }
  bool contains(int c, int r) const { return c >= c0 && c < c1 && r >= r0 && r < r1; }
};
}  // namespace detail

class AIPPMS_API LocalGaussianProcessPosterior {
 public:
  static constexpr double default_cutoff = 8.0;  // length scales
  // A patch chain longer than this is folded into a new base (a read walks at most this many patches).
  static constexpr int max_patch_depth = 64;
  static constexpr int fold_after_children = 8;
  static constexpr int fold_min_depth = 16;
  // A row keeps the box of its entries above this, times sqrt(s2): every entry dropped is below it.
  static constexpr double row_tolerance = 1e-13;
  // A row's window reaches at most this many cutoffs from its terms (1 breaks the 1e-6 bound in the
  // tests; 2 keeps their errors as they were without a clip, 2.8e-9 in mean).
  static constexpr int max_window_reach = 2;

  // The prior must be a regular grid (GaussianProcessPrior::is_grid()); cutoff, in length scales, must be a
  // finite number > 0. Both throw UsageError otherwise.
  LocalGaussianProcessPosterior(std::shared_ptr<const GaussianProcessPrior> prior, double cutoff = default_cutoff);

  // k at cutoff length scales over the signal variance: the largest prior covariance a row drops.
  static double kernel_at_cutoff(const KernelSpec& kernel, double cutoff);

  const std::shared_ptr<const GaussianProcessPrior>& prior() const { return prior_; }
  double cutoff() const { return cutoff_; }
  // Lattice steps a window reaches on each side of a measured point, along x and along y.
  int reach_x() const { return reach_x_; }
  int reach_y() const { return reach_y_; }

  // As GaussianProcessPosterior's.
  void condition(int query_index, double value, double noise_variance);
  void condition(std::span<const LinearTerm> terms, double value, double noise_variance);
  LocalGaussianProcessPosterior conditioned(std::span<const LinearTerm> terms, double value,
                                            double noise_variance) const;
  double mean(int query_index) const;
  double variance(int query_index) const;  // >= 0
  double trace() const { return trace_; }
  int measurement_count() const { return measurement_count_; }
  void sample(std::span<const int> indices, Rng& rng, std::span<double> out) const;
  // Every point's mean and variance: O(n) plus the patches.
  std::vector<double> means() const;
  std::vector<double> variances() const;
  // means() into `out`, reusing its storage (the evaluation GP reads them every step).
  void means_into(std::vector<double>& out) const;

 private:
  void append(std::span<const LinearTerm> terms, double value, double noise_variance);
  void compact_if_repetitive();
  void check_index(int query_index) const;
  void check_terms(std::span<const LinearTerm> terms) const;
  // The terms' bounding box widened by `reach` times the cutoff's reach on each side, clipped to the lattice.
  detail::LatticeWindow window_of(std::span<const LinearTerm> terms, int reach = 1) const;
  // The current means and variances over `window`, row by row.
  void gather(const detail::LatticeWindow& window, double* means, double* variances) const;
  void materialize(std::vector<double>* means, std::vector<double>* variances) const;

  std::shared_ptr<const GaussianProcessPrior> prior_;
  double cutoff_;
  int reach_x_ = 0, reach_y_ = 0;
  std::shared_ptr<const detail::LocalMoments> prior_moments_;  // the prior's, for rebuilds
  std::shared_ptr<const detail::LocalMoments> base_;
  std::shared_ptr<const detail::LocalPatch> patch_;  // newest first; null: the base as it is
  int patch_depth_ = 0;
  std::shared_ptr<detail::LocalFold> fold_;  // this state's; copies at the same state share it
  std::shared_ptr<const detail::LocalRow> newest_row_;
  double trace_ = 0.0;
  int measurement_count_ = 0;
};

}  // namespace aippms
