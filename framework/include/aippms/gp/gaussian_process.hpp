#pragma once
// Gaussian process over a fixed set of 2-D query points, conditioned one measurement at a time.
//
// The posterior is kept as Sigma = K - A^T A and mean = m0 + A^T alpha, where A = L^{-1} K_{M,Q} and
// L = chol(K_MM + diag(noise)). Conditioning appends one row to A; the rows live in a persistent list of
// immutable nodes, so copying a posterior copies two n-vectors and a few pointers, and the planner can
// branch thousands of beliefs from one parent without touching it.
//
// The new row needs Sigma(q, :) = K(q, :) - sum_r A(r, q) A(r, :) over all m rows, O(m n). A planner
// conditions many children of one root belief, each a few rows deeper, so a posterior can be anchored: a
// cache, shared by its copies and descendants, of Sigma_anchor(q, :) (with the matching |l|^2 and l.alpha)
// per functional q, filled when first asked. A descendant d rows below its anchor starts from the cached
// row and applies only its own d rows: O(n d) instead of O(n m). Rows are always applied oldest first, the
// cache holds exactly the partial result at the anchor, so anchored and unanchored results are the same
// bits; the cache changes the time, never the value. A const posterior anchors itself once it has served
// anchor_after_requests rows (children made by conditioned(), or trace_reduction()) while at least
// anchor_min_distance rows newer than its anchor; anchor() does it on request. An anchor fills a new
// entry from the entry of one of the two anchors before it when they have one (what the planner's
// previous roots cached), else from the prior; anchors further back are dropped. All caches of one prior
// together hold at most row_cache_limit() bytes; past it a request is computed in full.
//
// Kernels on a regular lattice (the grids of the rover and ISRS) depend only on the index offset: the
// prior detects such point sets and tabulates k by (dx, dy), so a prior column is a few memcpys.
#include <atomic>
#include <cstddef>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "aippms/core/export.hpp"
#include "aippms/core/random.hpp"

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
  // The lattice's points per row (x) and rows (y); 0 when it is not a lattice.
  int lattice_columns() const { return lattice_columns_; }
  int lattice_rows() const { return lattice_rows_; }
  // Whether the points are a row-major grid with regular spacing to rounding (every lattice is one; the
  // evaluation GP's 0.1 grid is one but not a lattice), its shape and spacings.
  bool is_grid() const { return grid_columns_ > 0; }
  int grid_columns() const { return grid_columns_; }
  int grid_rows() const { return grid_rows_; }
  double grid_spacing_x() const { return grid_spacing_x_; }
  double grid_spacing_y() const { return grid_spacing_y_; }
  // k(q, x) for the grid points x in columns [c0, c1) of rows [r0, r1), row by row, into `out` (room for
  // (c1 - c0) (r1 - r0) values): on a lattice the table's values (the same bits as kernel_value), on
  // another regular grid the kernel at the offsets in grid steps times the spacings. Grids only.
  void lattice_window(int q, int c0, int r0, int c1, int r1, double* out) const;

  // The posterior row caches over this prior (see the header comment) together hold at most this many
  // bytes; 0 turns caching off. Set it before sharing the prior. The default is 0 up to
  // reference_order_max_points points (the paper's 10 x 10 maps, whose rows cost little) and
  // default_row_cache_limit above.
  static constexpr std::size_t default_row_cache_limit = std::size_t{128} << 20;
  static constexpr int reference_order_max_points = max_stored_points;
  std::size_t row_cache_limit() const { return row_cache_limit_; }
  // With caching off, posteriors subtract rows newest first and divide by the pivot: the arithmetic of
  // version 0.2, so that every published result is reproduced bit for bit. With caching on they subtract
  // oldest first (an anchor's cached partial result is then continued exactly) and multiply by 1/d; the
  // two orders differ by rounding only.
  bool reference_row_order() const { return row_cache_limit_ == 0; }
  void set_row_cache_limit(std::size_t bytes) { row_cache_limit_ = bytes; }
  std::size_t row_cache_bytes() const { return row_cache_bytes_.load(std::memory_order_relaxed); }
  // For the caches: take `bytes` from the budget if it has room (true), and give them back.
  bool reserve_row_cache(std::size_t bytes) const;
  void release_row_cache(std::size_t bytes) const { row_cache_bytes_.fetch_sub(bytes, std::memory_order_relaxed); }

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
  int grid_columns_ = 0, grid_rows_ = 0;
  double grid_spacing_x_ = 0.0, grid_spacing_y_ = 0.0;
  std::vector<double> lattice_table_;
  mutable std::once_flag covariance_built_;
  mutable Eigen::MatrixXd covariance_;
  std::size_t row_cache_limit_ = 0;  // set by the constructor
  mutable std::atomic<std::size_t> row_cache_bytes_{0};
};

namespace detail {
struct GpRow;      // one row of A with its alpha (gaussian_process.cpp)
class GpRowCache;  // an anchor's cache of Sigma rows (gaussian_process.cpp)

// A vector of doubles whose storage is recycled: a planning step makes and drops thousands of posteriors,
// each with three n-vectors, and malloc hands large freed blocks back to the kernel and faults them in
// again (up to half the time of a step at 100 x 100) and keeps few small ones at hand. Freed buffers are
// kept per thread (at most 64 MiB) for the next vector of that size. Members in gaussian_process.cpp.
class GpVector {
 public:
  GpVector() = default;
  explicit GpVector(Eigen::Index size);  // uninitialised values
  GpVector(const GpVector& other);
  GpVector(GpVector&& other) noexcept : data_(other.data_), size_(other.size_) { other.data_ = nullptr, other.size_ = 0; }
  GpVector& operator=(const GpVector& other);
  GpVector& operator=(GpVector&& other) noexcept;
  ~GpVector();

  Eigen::Index size() const { return size_; }
  double* data() { return data_; }
  const double* data() const { return data_; }
  double operator[](Eigen::Index i) const { return data_[i]; }
  // Buffers are 16-byte aligned, as Eigen's own vectors.
  Eigen::Map<const Eigen::VectorXd, Eigen::Aligned16> map() const { return {data_, size_}; }
  Eigen::Map<Eigen::VectorXd, Eigen::Aligned16> map() { return {data_, size_}; }

 private:
  double* data_ = nullptr;
  Eigen::Index size_ = 0;
};
}  // namespace detail

// One term of a linear functional of the field: `weight` times the value at query point `index`.
struct LinearTerm {
  int index = 0;
  double weight = 1.0;
  bool operator==(const LinearTerm&) const = default;
};

// The posterior at the prior's query points after measurements of linear functionals of the field at
// the query points (a point reading is the one-term functional with weight 1).
// A value type: a copy shares the immutable parts (and the anchor) and is independent of the original
// afterwards. A const posterior may be read by several threads at once. Query indices outside
// [0, size()) throw std::out_of_range.
class AIPPMS_API GaussianProcessPosterior {
 public:
  explicit GaussianProcessPosterior(std::shared_ptr<const GaussianProcessPrior> prior);
  GaussianProcessPosterior(const GaussianProcessPosterior& other);
  GaussianProcessPosterior(GaussianProcessPosterior&& other) noexcept;
  GaussianProcessPosterior& operator=(const GaussianProcessPosterior& other);
  GaussianProcessPosterior& operator=(GaussianProcessPosterior&& other) noexcept;
  ~GaussianProcessPosterior();

  const std::shared_ptr<const GaussianProcessPrior>& prior() const { return prior_; }

  // Condition on `value` measured at query point `query_index` with Gaussian noise variance
  // `noise_variance` (>= 0; 1e-9 serves as an "exact" measurement). Repeated exact measurements at one
  // point are stable: the variance there goes to ~0, never negative or NaN.
  void condition(int query_index, double value, double noise_variance);
  GaussianProcessPosterior conditioned(int query_index, double value, double noise_variance) const;
  // Condition on `value` = sum_i weight_i f(x_{index_i}) + Gaussian noise (a footprint reading is an
  // average over its cells). Exact, and one row of A like a point reading: O(n (m + t)) for t terms, or
  // O(n (d + t)) d rows below an anchor that holds the functional's row.
  // Repeated indices are allowed; the terms must not be empty and their weights must be finite.
  void condition(std::span<const LinearTerm> terms, double value, double noise_variance);
  // A child conditioned on one functional, this posterior unchanged: the planner's transition. It counts
  // as a row served by this posterior (see anchoring in the header comment).
  GaussianProcessPosterior conditioned(std::span<const LinearTerm> terms, double value, double noise_variance) const;

  // How much trace() would drop if we conditioned at `query_index` with that noise, without doing it.
  // The drop does not depend on the measured value. O(m n), or O(n d) below an anchor; a row served.
  double trace_reduction(int query_index, double noise_variance) const;
  double trace_reduction(std::span<const LinearTerm> terms, double noise_variance) const;

  // Anchors this posterior now (the automatic rule does it after anchor_after_requests rows served): its
  // copies and descendants compute rows from a cache at this state. Nothing to do without measurements.
  void anchor() const;
  // A planner's root serves 10 to 30 rows per planning step, most tree nodes a few: an anchor's rows pay
  // for their fill only when they are used several times (measured on the rover: 8 beat 4 and 16).
  static constexpr int anchor_after_requests = 8;
  static constexpr int anchor_min_distance = 2;
  // Rows of A newer than this posterior's anchor (measurement_count() when it has none).
  int rows_since_anchor() const;

  double mean(int query_index) const;
  double variance(int query_index) const;  // >= 0
  // Views of the posterior's vectors, valid while it lives and is not conditioned again.
  Eigen::Map<const Eigen::VectorXd, Eigen::Aligned16> means() const { return means_.map(); }
  Eigen::Map<const Eigen::VectorXd, Eigen::Aligned16> variances() const { return variances_.map(); }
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
  using Row = detail::GpRow;
  using RowCache = detail::GpRowCache;

  // The mutable part of a const posterior: its anchor and the rows it served since it last changed,
  // behind a lock because a const posterior may be shared by threads. A copy takes the anchor, not the
  // count.
  class AnchorSlot {
   public:
    AnchorSlot() = default;
    explicit AnchorSlot(std::shared_ptr<RowCache> cache) : cache_(std::move(cache)) {}
    AnchorSlot(const AnchorSlot& other) : cache_(other.get()) {}
    // A posterior being moved from is not shared, so no lock.
    AnchorSlot(AnchorSlot&& other) noexcept : cache_(std::move(other.cache_)) {}
    AnchorSlot& operator=(const AnchorSlot& other);
    AnchorSlot& operator=(AnchorSlot&& other) noexcept;
    std::shared_ptr<RowCache> get() const;
    void set(std::shared_ptr<RowCache> cache);

   private:
    friend class GaussianProcessPosterior;
    mutable std::mutex mutex_;
    std::shared_ptr<RowCache> cache_;
    int served_ = 0;
  };

  // The anchor to compute a row with, after counting the request (and anchoring if the rule says so).
  std::shared_ptr<RowCache> serve_row() const;
  std::shared_ptr<RowCache> make_anchor(const std::shared_ptr<RowCache>& base) const;
  // Appends the row of the functional w: Sigma(w, :) = Cov(w^T f, f) - sum_r l_r A(r, :) with l = A w,
  // from `anchor`'s cached row when it has one, divided by the pivot. The moments are updated from
  // `source`'s (this posterior, or the parent a child is made from, so that the child's vectors are
  // written once, in the same pass).
  void append(std::span<const LinearTerm> terms, double value, double noise_variance, RowCache* anchor,
              const GaussianProcessPosterior& source);
  void check_terms(std::span<const LinearTerm> terms) const;
  // Repeated measurements at a few locations (ISRS senses every rock each time) would grow the rows
  // without bound; when there are at least twice as many measurements as distinct functionals measured,
  // the posterior is rebuilt from one aggregated measurement per functional (precision-weighted mean,
  // noise 1 / total precision), which is the same posterior exactly.
  void compact_if_repetitive();
  void check_index(int query_index) const;
  struct ChildTag {};
  // A child of `parent` whose moments append() will write: shares the prior and rows, takes `anchor`.
  GaussianProcessPosterior(const GaussianProcessPosterior& parent, std::shared_ptr<RowCache> anchor, ChildTag);

  std::shared_ptr<const GaussianProcessPrior> prior_;
  std::shared_ptr<const Row> newest_row_;  // rows of A, newest first; null before any measurement
  detail::GpVector means_;
  detail::GpVector variances_;
  double trace_ = 0.0;
  int measurement_count_ = 0;
  mutable AnchorSlot anchor_;  // changed by const requests: see serve_row()
};

}  // namespace aippms
