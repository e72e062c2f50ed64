#include "aippms/gp/gaussian_process.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <map>
#include <cmath>
#include <stdexcept>
#include <string>
#include <new>
#include <utility>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "gp_common.hpp"

namespace aippms {

namespace {
// A length scale or signal variance past these makes its square (or its product with the 1e-12 pivot
// floor) underflow or overflow; the gp plugin declares the same range for its parameters.
constexpr double min_kernel_scale = 1e-150, max_kernel_scale = 1e150;
constexpr double max_prior_mean = 1e150;
}  // namespace

void validate_kernel(const KernelSpec& kernel) {
  // Written as !(x > 0) so that NaN is rejected too.
  if (!(kernel.length_scale > 0.0) || !std::isfinite(kernel.length_scale)) {
    throw UsageError(
        fmt::format("GP kernel length_scale must be a finite number > 0, got {}", kernel.length_scale));
  }
  if (!(kernel.signal_variance > 0.0) || !std::isfinite(kernel.signal_variance)) {
    throw UsageError(
        fmt::format("GP kernel signal_variance must be a finite number > 0, got {}", kernel.signal_variance));
  }
  // The kernel divides by 2 l^2 (0 for l below ~1e-162: the variance at distance 0 becomes 0/0), and the
  // pivots have a floor of 1e-12 s2: both must stay normal doubles.
  if (kernel.length_scale < min_kernel_scale || kernel.length_scale > max_kernel_scale) {
    throw UsageError(fmt::format("GP kernel length_scale = {} is not allowed: expected a number in [{}, {}] (its "
                                 "square must neither underflow nor overflow)",
                                 kernel.length_scale, min_kernel_scale, max_kernel_scale));
  }
  if (kernel.signal_variance < min_kernel_scale || kernel.signal_variance > max_kernel_scale) {
    throw UsageError(fmt::format("GP kernel signal_variance = {} is not allowed: expected a number in [{}, {}]",
                                 kernel.signal_variance, min_kernel_scale, max_kernel_scale));
  }
  if (kernel.kind != KernelKind::squared_exponential && kernel.kind != KernelKind::matern52) {
    throw UsageError("GP kernel kind must be squared_exponential or matern52");
  }
}

namespace {

// kernel_value without the check: the prior validated its kernel once.
inline double kernel_unchecked(const KernelSpec& kernel, double ax, double ay, double bx, double by) {
  const double dx = ax - bx, dy = ay - by;
  const double r_sq = dx * dx + dy * dy;
  const double l = kernel.length_scale;
  if (kernel.kind == KernelKind::squared_exponential) {
    return kernel.signal_variance * std::exp(-r_sq / (2.0 * l * l));
  }
  // With t = sqrt5 r / l, 5 r^2 / (3 l^2) is t^2 / 3.
  const double t = std::sqrt(5.0 * r_sq) / l;
  return kernel.signal_variance * (1.0 + t + t * t / 3.0) * std::exp(-t);
}

// Lattices with more points per side, or a larger table, are left to direct evaluation: the exactness
// check is quadratic in the side, and the table should stay small beside the posterior's rows.
constexpr Eigen::Index max_lattice_side = 4096;
constexpr std::size_t max_lattice_table = std::size_t{1} << 22;  // doubles (32 MiB)

}  // namespace

double kernel_value(const KernelSpec& kernel, double ax, double ay, double bx, double by) {
  validate_kernel(kernel);
  return kernel_unchecked(kernel, ax, ay, bx, by);
}

GaussianProcessPrior::GaussianProcessPrior(Eigen::MatrixX2d points, KernelSpec kernel, double prior_mean)
    : points_(std::move(points)), kernel_(kernel), prior_mean_(prior_mean) {
  validate_kernel(kernel_);
  if (points_.rows() == 0) throw UsageError("GP prior needs at least one query point");
  if (!points_.allFinite()) throw UsageError("GP prior query points must be finite");
  if (!std::isfinite(prior_mean_)) {
    throw UsageError(fmt::format("GP prior mean must be finite, got {}", prior_mean_));
  }
  // Readings are compared with the mean through squares and divided by pivots down to 1e-6: a mean past
  // 1e150 makes them inf, and every trial would fail on its first sampled reading.
  if (std::abs(prior_mean_) > max_prior_mean) {
    throw UsageError(fmt::format("GP prior mean = {} is not allowed: expected a number in [{}, {}] (the squares of "
                                 "readings' deviations from it must not overflow)",
                                 prior_mean_, -max_prior_mean, max_prior_mean));
  }
  // The kernel must be a number between any two points. Past some distance the Matern's (r/l)^2
  // overflows (inf * 0 = NaN), and the squared distance itself may; both grow with r, so the corners of
  // the points' bounding box decide.
  const Eigen::RowVector2d span = points_.colwise().maxCoeff() - points_.colwise().minCoeff();
  const double span_sq = span[0] * span[0] + span[1] * span[1];
  if (!std::isfinite(span_sq)) {
    throw UsageError(fmt::format("GP prior query points span {} x {}: too far apart for their squared distance to "
                                 "be a number", span[0], span[1]));
  }
  if (!std::isfinite(kernel_value(kernel_, 0.0, 0.0, span[0], span[1]))) {
    throw UsageError(fmt::format("GP kernel length_scale = {} is too small for query points {:.3g} apart: the {} "
                                 "kernel is not a number there; expected a length scale >= {:.3g}",
                                 kernel_.length_scale, std::sqrt(span_sq),
                                 kernel_.kind == KernelKind::matern52 ? "matern52" : "squared exponential",
                                 std::max(min_kernel_scale, std::sqrt(5.0 * span_sq) / max_kernel_scale)));
  }
  detect_lattice();
  row_cache_limit_ = size() > reference_order_max_points ? default_row_cache_limit : 0;
}

void GaussianProcessPrior::detect_lattice() {
  const Eigen::Index n = points_.rows();
  Eigen::Index columns = 1;
  while (columns < n && points_(columns, 1) == points_(0, 1)) ++columns;
  if (n % columns != 0) return;
  const Eigen::Index rows = n / columns;
  auto x = [&](Eigen::Index c) { return points_(c, 0); };
  auto y = [&](Eigen::Index r) { return points_(r * columns, 1); };
  for (Eigen::Index i = 0; i < n; ++i)
    if (points_(i, 0) != x(i % columns) || points_(i, 1) != y(i / columns)) return;
  // A regular grid, to rounding (the evaluation GP's 0.1 spacing is not exact in binary).
  auto regular = [](auto coordinate, Eigen::Index count, double& spacing) {
    spacing = count > 1 ? coordinate(1) - coordinate(0) : 1.0;
    if (!(spacing > 0.0)) return false;
    for (Eigen::Index a = 1; a < count; ++a)
      if (std::abs(coordinate(a) - coordinate(0) - static_cast<double>(a) * spacing) > 1e-9 * spacing * static_cast<double>(a))
        return false;
    return true;
  };
  double dx = 0.0, dy = 0.0;
  if (regular(x, columns, dx) && regular(y, rows, dy)) {
    grid_columns_ = static_cast<int>(columns);
    grid_rows_ = static_cast<int>(rows);
    grid_spacing_x_ = dx;
    grid_spacing_y_ = dy;
  }
  if (columns > max_lattice_side || rows > max_lattice_side) return;
  if (static_cast<std::size_t>(rows) * static_cast<std::size_t>(2 * columns - 1) > max_lattice_table) return;
  // kernel_value reads a pair only through |a - b| on each axis; when every difference equals the one
  // from the first point at the same index offset, the table below holds kernel_value of every pair
  // exactly. Irregular spacings usually fail at the first pairs.
  auto exact_differences = [](auto coordinate, Eigen::Index count) {
    for (Eigen::Index a = 1; a < count; ++a)
      for (Eigen::Index b = 0; b < a; ++b)
        if (std::abs(coordinate(a) - coordinate(b)) != std::abs(coordinate(a - b) - coordinate(0))) return false;
    return true;
  };
  if (!exact_differences(x, columns) || !exact_differences(y, rows)) return;
  const Eigen::Index width = 2 * columns - 1;
  lattice_table_.resize(static_cast<std::size_t>(rows * width));
  for (Eigen::Index v = 0; v < rows; ++v) {
    for (Eigen::Index u = 0; u < columns; ++u) {
      const double k = kernel_unchecked(kernel_, x(u), y(v), x(0), y(0));
      lattice_table_[static_cast<std::size_t>(v * width + columns - 1 + u)] = k;
      lattice_table_[static_cast<std::size_t>(v * width + columns - 1 - u)] = k;
    }
  }
  lattice_columns_ = static_cast<int>(columns);
  lattice_rows_ = static_cast<int>(rows);
}

void GaussianProcessPrior::build_covariance() const {
  const Eigen::Index n = points_.rows();
  covariance_.resize(n, n);
  if (is_lattice()) {
    for (Eigen::Index j = 0; j < n; ++j) covariance_column(static_cast<int>(j), covariance_.col(j).data());
    return;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = j; i < n; ++i) {
      const double k = kernel_unchecked(kernel_, points_(i, 0), points_(i, 1), points_(j, 0), points_(j, 1));
      covariance_(i, j) = k;
      covariance_(j, i) = k;
    }
  }
}

const Eigen::MatrixXd& GaussianProcessPrior::covariance() const {
  if (!stores_covariance())
    throw Error(fmt::format("GP prior over {} points does not store its covariance", points_.rows()));
  std::call_once(covariance_built_, [this] { build_covariance(); });
  return covariance_;
}

void GaussianProcessPrior::covariance_column(int q, Eigen::VectorXd& out) const {
  out.resize(points_.rows());
  covariance_column(q, out.data());
}

void GaussianProcessPrior::covariance_column(int q, double* out) const {
  const Eigen::Index n = points_.rows();
  if (is_lattice()) {
    // Row r of the lattice is one contiguous slice of the table's row |r - rq|.
    const int columns = lattice_columns_, width = 2 * lattice_columns_ - 1;
    const int cq = q % columns, rq = q / columns;
    for (int r = 0; r < lattice_rows_; ++r) {
      const double* from = lattice_table_.data() + static_cast<std::size_t>(std::abs(r - rq)) * width + (columns - 1 - cq);
      std::copy_n(from, columns, out + static_cast<std::ptrdiff_t>(r) * columns);
    }
    return;
  }
  if (stores_covariance()) {
    const Eigen::MatrixXd& k = covariance();
    std::copy_n(k.col(q).data(), n, out);  // K is symmetric; a column is contiguous
    return;
  }
  const double qx = points_(q, 0), qy = points_(q, 1);
  for (Eigen::Index i = 0; i < n; ++i) out[i] = kernel_unchecked(kernel_, points_(i, 0), points_(i, 1), qx, qy);
}

double GaussianProcessPrior::covariance_at(int i, int j) const {
  if (is_lattice()) {
    const int columns = lattice_columns_;
    const int dx = i % columns - j % columns, dy = std::abs(i / columns - j / columns);
    return lattice_table_[static_cast<std::size_t>(dy) * (2 * columns - 1) + (columns - 1 + dx)];
  }
  if (stores_covariance()) return covariance()(i, j);
  return kernel_unchecked(kernel_, points_(i, 0), points_(i, 1), points_(j, 0), points_(j, 1));
}

void GaussianProcessPrior::lattice_window(int q, int c0, int r0, int c1, int r1, double* out) const {
  if (!is_lattice()) {
    if (!is_grid()) throw Error("GP prior: lattice_window needs a regular grid");
    // k by the offsets in grid steps (not the points' own differences, which differ by rounding).
    const int cq = q % grid_columns_, rq = q / grid_columns_;
    for (int r = r0; r < r1; ++r)
      for (int c = c0; c < c1; ++c)
        *out++ = kernel_unchecked(kernel_, 0.0, 0.0, (c - cq) * grid_spacing_x_, (r - rq) * grid_spacing_y_);
    return;
  }
  const int columns = lattice_columns_, width = 2 * lattice_columns_ - 1;
  const int cq = q % columns, rq = q / columns;
  for (int r = r0; r < r1; ++r) {
    const double* from = lattice_table_.data() + static_cast<std::size_t>(std::abs(r - rq)) * width + (columns - 1 - cq) + c0;
    out = std::copy_n(from, c1 - c0, out);
  }
}

bool GaussianProcessPrior::reserve_row_cache(std::size_t bytes) const {
  std::size_t used = row_cache_bytes_.load(std::memory_order_relaxed);
  do {
    if (used + bytes > row_cache_limit_) return false;
  } while (!row_cache_bytes_.compare_exchange_weak(used, used + bytes, std::memory_order_relaxed));
  return true;
}

namespace {

// Freed GpVector buffers of one thread, by size. Small ones too: malloc's per-thread cache holds only a
// few blocks of a size, and a planning step frees hundreds at once (10 % of a step at 10 x 10).
class VectorShelves {
 public:
  static constexpr std::size_t max_kept_bytes = std::size_t{64} << 20;

  VectorShelves() = default;
  VectorShelves(const VectorShelves&) = delete;
  VectorShelves& operator=(const VectorShelves&) = delete;
  ~VectorShelves();

  double* take(Eigen::Index size) {
    for (Shelf& shelf : shelves_) {
      if (shelf.size != size || shelf.free.empty()) continue;
      double* p = shelf.free.back();
      shelf.free.pop_back();
      bytes_ -= bytes_of(size);
      return p;
    }
    return nullptr;
  }

  bool give(double* p, Eigen::Index size) {
    if (bytes_ + bytes_of(size) > max_kept_bytes) return false;
    Shelf* shelf = nullptr;
    for (Shelf& s : shelves_)
      if (s.size == size) shelf = &s;
    if (!shelf) shelf = &shelves_.emplace_back(Shelf{size, {}});
    shelf->free.push_back(p);
    bytes_ += bytes_of(size);
    return true;
  }

 private:
  struct Shelf {
    Eigen::Index size;
    std::vector<double*> free;
  };
  static std::size_t bytes_of(Eigen::Index size) { return static_cast<std::size_t>(size) * sizeof(double); }

  std::vector<Shelf> shelves_;  // a thread sees one or two sizes (the planner's prior, the evaluation's)
  std::size_t bytes_ = 0;
};

// The calling thread's shelves, made on first use; null once they are destroyed at thread exit (a vector
// freed later, by another thread-local's or a static's destructor, goes to the heap). Plain pointers and
// flags, so that the hot path reads them without a thread-local guard.
thread_local VectorShelves* thread_shelves = nullptr;
thread_local bool thread_shelves_destroyed = false;

VectorShelves::~VectorShelves() {
  thread_shelves = nullptr;
  thread_shelves_destroyed = true;
  for (Shelf& shelf : shelves_)
    for (double* p : shelf.free) ::operator delete(p);
}

VectorShelves* vector_shelves() {
  if (thread_shelves || thread_shelves_destroyed) return thread_shelves;
  thread_local VectorShelves shelves;  // destroyed at thread exit
  thread_shelves = &shelves;
  return thread_shelves;
}

double* allocate_vector(Eigen::Index size) {
  if (VectorShelves* shelves = vector_shelves())
    if (double* p = shelves->take(size)) return p;
  // operator new aligns to 16 bytes (__STDCPP_DEFAULT_NEW_ALIGNMENT__ on the platforms we build for).
  static_assert(__STDCPP_DEFAULT_NEW_ALIGNMENT__ >= 16);
  return static_cast<double*>(::operator new(static_cast<std::size_t>(size) * sizeof(double)));
}

void free_vector(double* p, Eigen::Index size) {
  if (!p) return;
  if (VectorShelves* shelves = vector_shelves(); shelves && shelves->give(p, size)) return;
  ::operator delete(p);
}

}  // namespace

namespace detail {

GpVector::GpVector(Eigen::Index size) : data_(size > 0 ? allocate_vector(size) : nullptr), size_(size) {}

GpVector::GpVector(const GpVector& other) : GpVector(other.size_) {
  if (size_ > 0) std::copy_n(other.data_, size_, data_);
}

GpVector& GpVector::operator=(const GpVector& other) {
  if (this == &other) return *this;
  if (size_ != other.size_) *this = GpVector(other.size_);
  if (size_ > 0) std::copy_n(other.data_, size_, data_);
  return *this;
}

GpVector& GpVector::operator=(GpVector&& other) noexcept {
  if (this == &other) return *this;
  free_vector(data_, size_);
  data_ = std::exchange(other.data_, nullptr);
  size_ = std::exchange(other.size_, 0);
  return *this;
}

GpVector::~GpVector() { free_vector(data_, size_); }

}  // namespace detail

using detail::GpVector;

namespace detail {

// Immutable once published; children point at their parent, never the other way round.
struct GpRow {
  GpVector values;  // one row of A = L^{-1} K_{M,Q}
  double alpha = 0.0;      // the matching entry of L^{-1} (y - m0)
  int location = 0;        // the measurement itself, for compaction: a point reading's location, or
  std::vector<LinearTerm> terms;  // the functional's terms (empty for a point reading)
  double value = 0.0;
  double noise_variance = 0.0;
  // At most the number of distinct functionals in the rows up to this one, and exactly that whenever
  // the compaction test could fire; so that test walks the rows only when it might compact.
  int distinct_floor = 0;
  // Mutable only so that the destructor can unlink the chain; see ~GpRow.
  mutable std::shared_ptr<const GpRow> parent;

  GpRow() = default;
  GpRow(const GpRow&) = delete;
  GpRow& operator=(const GpRow&) = delete;
  // Long chains would otherwise be freed by recursion, one stack frame per measurement.
  ~GpRow() { detail::release_chain(parent); }
};

}  // namespace detail

namespace {

using detail::GpRow;

using detail::check_noise;
using detail::pivot_squared;

bool is_point(std::span<const LinearTerm> terms) { return terms.size() == 1 && terms[0].weight == 1.0; }

// Compaction is considered from this many rows on.
constexpr int min_compaction_rows = 8;

// l = A(r, :) w for one row and the functional w.
inline double functional_of(const GpRow& row, std::span<const LinearTerm> terms, bool point) {
  if (point) return row.values[terms[0].index];
  double l = 0.0;
  for (const auto& t : terms) l += t.weight * row.values[t.index];
  return l;
}

// The rows one computation subtracts, oldest first, with their l. A planner's transition walks a few rows
// below its anchor, which fit the inline arrays (no allocation, no thread-local lookup); longer walks
// (a full computation, O(m n) anyway) use the heap.
class RowWalk {
 public:
  RowWalk() = default;
  RowWalk(const RowWalk&) = delete;
  RowWalk& operator=(const RowWalk&) = delete;
  std::size_t size() const { return size_; }
  const GpRow* const* rows() const { return rows_; }
  const double* l() const { return l_; }

  // `count` rows from `newest` back, oldest first (newest first in the reference order), with their l for
  // the functional; adds l^2 and l alpha to the sums in that order.
  void walk(const GpRow* newest, int count, std::span<const LinearTerm> terms, double& l_norm_sq,
            double& l_dot_alpha, bool newest_first = false) {
    size_ = static_cast<std::size_t>(std::max(count, 0));
    if (size_ <= inline_capacity) {
      rows_ = inline_rows_.data();
      l_ = inline_l_.data();
    } else {
      heap_rows_.resize(size_);
      heap_l_.resize(size_);
      rows_ = heap_rows_.data();
      l_ = heap_l_.data();
    }
    std::size_t k = size_;
    if (newest_first) {
      std::size_t j = 0;
      for (const GpRow* row = newest; j < size_; row = row->parent.get()) rows_[j++] = row;
    } else {
      for (const GpRow* row = newest; k > 0; row = row->parent.get()) rows_[--k] = row;
    }
    const bool point = is_point(terms);
    for (k = 0; k < size_; ++k) {
      const double l = functional_of(*rows_[k], terms, point);
      l_[k] = l;
      l_norm_sq += l * l;
      l_dot_alpha += l * rows_[k]->alpha;
    }
  }

 private:
  static constexpr std::size_t inline_capacity = 32;
  std::size_t size_ = 0;
  const GpRow** rows_ = nullptr;
  double* l_ = nullptr;
  std::array<const GpRow*, inline_capacity> inline_rows_;
  std::array<double, inline_capacity> inline_l_;
  std::vector<const GpRow*> heap_rows_;
  std::vector<double> heap_l_;
};

// The scaling and the moment update that the last pass over a new row of A folds in.
struct MomentUpdate {
  double inverse_d;  // a multiplication: a division per element cost more than all the rest
  double d;          // the reference order divides, as version 0.2 did
  bool divide;
  double alpha;
  const double* source_means;
  const double* source_variances;
  double* means;
  double* variances;
};

// One pass: out[i] = from[i] - l_0 r_0[i] - ... - l_{G-1} r_{G-1}[i], subtracted in that order (`from`
// may be `out`); with an update, out[i] is then scaled by 1/d and the moments written from it (the
// source moments may be the moments themselves).
//
// The vectors may alias only index for index (a read of i before the write of i), so no iteration
// depends on another: ivdep lets the compiler vectorize without proving that for every pointer pair.
#if defined(__clang__)
#define AIPPMS_INDEPENDENT_ITERATIONS _Pragma("clang loop vectorize(assume_safety)")
#elif defined(__GNUC__)
#define AIPPMS_INDEPENDENT_ITERATIONS _Pragma("GCC ivdep")
#else
#define AIPPMS_INDEPENDENT_ITERATIONS
#endif
template <int G, bool Update>
void row_pass(const double* from, double* out, Eigen::Index n, const GpRow* const* rows, const double* l,
              const MomentUpdate* u) {
  const double* r[G > 0 ? G : 1];
  double lr[G > 0 ? G : 1];
  for (int j = 0; j < G; ++j) r[j] = rows[j]->values.data(), lr[j] = l[j];
  if constexpr (Update) {
    const double inverse_d = u->inverse_d, alpha = u->alpha;
    const double* source_means = u->source_means;
    const double* source_variances = u->source_variances;
    double* means = u->means;
    double* variances = u->variances;
    if (u->divide) {
      const double d = u->d;
      AIPPMS_INDEPENDENT_ITERATIONS
      for (Eigen::Index i = 0; i < n; ++i) {
        double o = from[i];
        for (int j = 0; j < G; ++j) o -= lr[j] * r[j][i];
        const double a = o / d;
        out[i] = a;
        means[i] = source_means[i] + alpha * a;
        variances[i] = std::max(source_variances[i] - a * a, 0.0);
      }
      return;
    }
    AIPPMS_INDEPENDENT_ITERATIONS
    for (Eigen::Index i = 0; i < n; ++i) {
      double o = from[i];
      for (int j = 0; j < G; ++j) o -= lr[j] * r[j][i];
      const double a = o * inverse_d;
      out[i] = a;
      means[i] = source_means[i] + alpha * a;
      variances[i] = std::max(source_variances[i] - a * a, 0.0);
    }
  } else {
    AIPPMS_INDEPENDENT_ITERATIONS
    for (Eigen::Index i = 0; i < n; ++i) {
      double o = from[i];
      for (int j = 0; j < G; ++j) o -= lr[j] * r[j][i];
      out[i] = o;
    }
  }
}
#undef AIPPMS_INDEPENDENT_ITERATIONS

template <bool Update>
void row_pass(int g, const double* from, double* out, Eigen::Index n, const GpRow* const* rows, const double* l,
              const MomentUpdate* u) {
  switch (g) {
    case 0: return row_pass<0, Update>(from, out, n, rows, l, u);
    case 1: return row_pass<1, Update>(from, out, n, rows, l, u);
    case 2: return row_pass<2, Update>(from, out, n, rows, l, u);
    case 3: return row_pass<3, Update>(from, out, n, rows, l, u);
    default: return row_pass<4, Update>(from, out, n, rows, l, u);
  }
}

// out = from - sum_r l_r A(r, :) over the walked rows, oldest first, four rows per pass over the vector;
// with an update, the last pass also scales the row and writes the moments. Every path to a row of A goes
// through here in this order with this arithmetic, so a cached partial result continued here gives the
// same bits as the whole computation.
void subtract_rows(const RowWalk& walk, const double* from, double* out, Eigen::Index n,
                   const MomentUpdate* update = nullptr) {
  const std::size_t count = walk.size();
  std::size_t k = 0;
  do {
    const int g = static_cast<int>(std::min<std::size_t>(4, count - k));
    const bool last = k + static_cast<std::size_t>(g) == count;
    if (last && update) {
      row_pass<true>(g, from, out, n, walk.rows() + k, walk.l() + k, update);
    } else if (g > 0 || from != out) {
      row_pass<false>(g, from, out, n, walk.rows() + k, walk.l() + k, nullptr);
    }
    from = out;
    k += static_cast<std::size_t>(g);
  } while (k < count);
}

// Cov(w^T f, f) under the prior into `out` (size n); returns w^T K w.
double prior_row(const GaussianProcessPrior& prior, std::span<const LinearTerm> terms, double* out) {
  if (is_point(terms)) {
    prior.covariance_column(terms[0].index, out);
    return prior.variance_at(terms[0].index);
  }
  thread_local Eigen::VectorXd column;
  const Eigen::Index n = prior.size();
  Eigen::Map<Eigen::VectorXd> row(out, n);
  row.setZero();
  double prior_variance = 0.0;
  for (const auto& a : terms) {
    prior.covariance_column(a.index, column);
    row.noalias() += a.weight * column;
    for (const auto& b : terms) prior_variance += a.weight * b.weight * column[b.index];
  }
  return prior_variance;
}

}  // namespace

namespace detail {

// An anchor: Sigma(w, :) at one state of the rows (the chain ending at `row`), per functional w, filled
// when first asked. Entries are immutable once published; a point's entry is published by one
// compare-and-swap (readers take no lock), a multi-term functional's under the mutex.
class GpRowCache {
 public:
  struct Entry {
    GpVector row;  // Sigma_anchor(w, :)
    double l_norm_sq = 0.0;
    double l_dot_alpha = 0.0;
    double prior_variance = 0.0;  // w^T K w
  };

  GpRowCache(std::shared_ptr<const GaussianProcessPrior> prior, std::shared_ptr<const GpRow> row, int row_count,
             std::shared_ptr<GpRowCache> base)
      : prior_(std::move(prior)),
        row_(std::move(row)),
        row_count_(row_count),
        base_(std::move(base)),
        points_(std::make_unique<std::atomic<const Entry*>[]>(static_cast<std::size_t>(prior_->size()))) {}
  GpRowCache(const GpRowCache&) = delete;
  GpRowCache& operator=(const GpRowCache&) = delete;
  ~GpRowCache() {
    for (std::size_t q = 0; q < static_cast<std::size_t>(prior_->size()); ++q)
      delete points_[q].load(std::memory_order_relaxed);
    prior_->release_row_cache(bytes_);
  }

  int row_count() const { return row_count_; }
  const GpRow* row() const { return row_.get(); }

  // The entry if it was filled, else null.
  const Entry* find(std::span<const LinearTerm> terms) const {
    if (is_point(terms)) return points_[static_cast<std::size_t>(terms[0].index)].load(std::memory_order_acquire);
    std::lock_guard lock(mutex_);
    const auto it = functionals_.find(terms);
    return it == functionals_.end() ? nullptr : it->second.get();
  }

  // The entry, filled now if it is new; null when the byte budget has no room for it.
  const Entry* entry(std::span<const LinearTerm> terms) {
    if (const Entry* e = find(terms)) return e;
    const Eigen::Index n = prior_->size();
    const std::size_t bytes = sizeof(Entry) + static_cast<std::size_t>(n) * sizeof(double);
    if (!prior_->reserve_row_cache(bytes)) return nullptr;
    auto fresh = std::make_unique<Entry>();
    fill(terms, *fresh);
    // Another thread may have filled it meanwhile, with the same bits: keep the first.
    if (is_point(terms)) {
      const Entry* expected = nullptr;
      if (points_[static_cast<std::size_t>(terms[0].index)].compare_exchange_strong(expected, fresh.get(),
                                                                                     std::memory_order_acq_rel)) {
        add_bytes(bytes);
        return fresh.release();
      }
      prior_->release_row_cache(bytes);
      return expected;
    }
    std::lock_guard lock(mutex_);
    auto [it, inserted] = functionals_.try_emplace(std::vector<LinearTerm>(terms.begin(), terms.end()));
    if (inserted) {
      it->second = std::move(fresh);
      bytes_ += bytes;
    } else {
      prior_->release_row_cache(bytes);
    }
    return it->second.get();
  }

  // Keeps the chain of anchors short: a new anchor consults its base and the base's base (what the
  // planner's last two roots cached); anything older would only hold memory, since the real beliefs of an
  // episode form one long chain of anchors.
  void drop_base_of_base() {
    std::shared_ptr<GpRowCache> base = base_anchor();
    if (!base) return;
    std::shared_ptr<GpRowCache> base_of_base = base->base_anchor();
    if (!base_of_base) return;
    std::shared_ptr<GpRowCache> dropped;
    {
      std::lock_guard lock(base_of_base->mutex_);
      dropped = std::move(base_of_base->base_);
    }
    // `dropped`, and whatever only it held, is freed here, outside the lock.
  }

 private:
  // Functionals compared term by term (index, then weight), for the map of multi-term entries.
  struct TermsLess {
    using is_transparent = void;
    bool operator()(std::span<const LinearTerm> a, std::span<const LinearTerm> b) const {
      return std::lexicographical_compare(a.begin(), a.end(), b.begin(), b.end(),
                                          [](const LinearTerm& s, const LinearTerm& t) {
                                            return s.index != t.index ? s.index < t.index : s.weight < t.weight;
                                          });
    }
  };

  std::shared_ptr<GpRowCache> base_anchor() const {
    std::lock_guard lock(mutex_);
    return base_;
  }

  void add_bytes(std::size_t bytes) {
    std::lock_guard lock(mutex_);
    bytes_ += bytes;
  }

  // Sigma(w, :) at this anchor's state: from the entry of the nearest earlier anchor (at most two back)
  // that has one, continued over the rows since; else from the prior over all rows.
  void fill(std::span<const LinearTerm> terms, Entry& entry) const {
    const Eigen::Index n = prior_->size();
    entry.row = GpVector(n);
    std::shared_ptr<GpRowCache> earlier = base_anchor();
    const Entry* from = nullptr;
    for (int depth = 0; earlier && depth < 2; ++depth) {
      if ((from = earlier->find(terms)) != nullptr) break;
      earlier = earlier->base_anchor();
    }
    RowWalk walk;
    if (from) {
      entry.l_norm_sq = from->l_norm_sq;
      entry.l_dot_alpha = from->l_dot_alpha;
      entry.prior_variance = from->prior_variance;
      walk.walk(row_.get(), row_count_ - earlier->row_count(), terms, entry.l_norm_sq, entry.l_dot_alpha);
      subtract_rows(walk, from->row.data(), entry.row.data(), n);
    } else {
      entry.prior_variance = prior_row(*prior_, terms, entry.row.data());
      walk.walk(row_.get(), row_count_, terms, entry.l_norm_sq, entry.l_dot_alpha);
      subtract_rows(walk, entry.row.data(), entry.row.data(), n);
    }
  }

  std::shared_ptr<const GaussianProcessPrior> prior_;
  std::shared_ptr<const GpRow> row_;  // keeps the anchor's rows alive
  int row_count_;
  mutable std::mutex mutex_;  // guards base_, functionals_ and bytes_
  std::shared_ptr<GpRowCache> base_;
  std::unique_ptr<std::atomic<const Entry*>[]> points_;
  std::map<std::vector<LinearTerm>, std::unique_ptr<Entry>, TermsLess> functionals_;
  std::size_t bytes_ = 0;
};

}  // namespace detail

// ---- GaussianProcessPosterior ----

GaussianProcessPosterior::AnchorSlot& GaussianProcessPosterior::AnchorSlot::operator=(AnchorSlot&& other) noexcept {
  std::shared_ptr<RowCache> cache = std::move(other.cache_);
  std::lock_guard lock(mutex_);
  cache_ = std::move(cache);
  served_ = 0;
  return *this;
}

GaussianProcessPosterior::AnchorSlot& GaussianProcessPosterior::AnchorSlot::operator=(const AnchorSlot& other) {
  std::shared_ptr<RowCache> cache = other.get();
  std::lock_guard lock(mutex_);
  cache_ = std::move(cache);
  served_ = 0;
  return *this;
}

std::shared_ptr<GaussianProcessPosterior::RowCache> GaussianProcessPosterior::AnchorSlot::get() const {
  std::lock_guard lock(mutex_);
  return cache_;
}

void GaussianProcessPosterior::AnchorSlot::set(std::shared_ptr<RowCache> cache) {
  std::lock_guard lock(mutex_);
  cache_ = std::move(cache);
  served_ = 0;
}

GaussianProcessPosterior::GaussianProcessPosterior(std::shared_ptr<const GaussianProcessPrior> prior)
    : prior_(std::move(prior)) {
  if (!prior_) throw std::invalid_argument("GaussianProcessPosterior needs a prior");
  const Eigen::Index n = prior_->size();
  means_ = GpVector(n);
  variances_ = GpVector(n);
  means_.map().setConstant(prior_->prior_mean());
  variances_.map().setConstant(prior_->variance_at(0));
  trace_ = variances_.map().sum();
}

// Out of line, so that the vectors' recycling stays inside the library.
GaussianProcessPosterior::GaussianProcessPosterior(const GaussianProcessPosterior& other) = default;
GaussianProcessPosterior::GaussianProcessPosterior(GaussianProcessPosterior&& other) noexcept = default;
GaussianProcessPosterior& GaussianProcessPosterior::operator=(const GaussianProcessPosterior& other) = default;
GaussianProcessPosterior& GaussianProcessPosterior::operator=(GaussianProcessPosterior&& other) noexcept = default;
GaussianProcessPosterior::~GaussianProcessPosterior() = default;

GaussianProcessPosterior::GaussianProcessPosterior(const GaussianProcessPosterior& parent,
                                                   std::shared_ptr<RowCache> anchor, ChildTag)
    : prior_(parent.prior_),
      newest_row_(parent.newest_row_),
      measurement_count_(parent.measurement_count_),
      anchor_(std::move(anchor)) {}

void GaussianProcessPosterior::check_index(int query_index) const {
  if (query_index < 0 || query_index >= prior_->size()) {
    throw std::out_of_range(
        fmt::format("GP query index {} is out of range [0, {})", query_index, prior_->size()));
  }
}

void GaussianProcessPosterior::check_terms(std::span<const LinearTerm> terms) const {
  if (terms.empty()) throw std::invalid_argument("GP measurement needs at least one term");
  for (const auto& t : terms) {
    check_index(t.index);
    if (!std::isfinite(t.weight)) throw std::invalid_argument("GP measurement weights must be finite");
  }
}

std::shared_ptr<GaussianProcessPosterior::RowCache> GaussianProcessPosterior::make_anchor(
    const std::shared_ptr<RowCache>& base) const {
  auto anchor = std::make_shared<RowCache>(prior_, newest_row_, measurement_count_, base);
  anchor->drop_base_of_base();
  return anchor;
}

std::shared_ptr<GaussianProcessPosterior::RowCache> GaussianProcessPosterior::serve_row() const {
  std::lock_guard lock(anchor_.mutex_);
  ++anchor_.served_;
  if (anchor_.served_ >= anchor_after_requests && measurement_count_ > 0 && prior_->row_cache_limit() > 0) {
    const int since = measurement_count_ - (anchor_.cache_ ? anchor_.cache_->row_count() : 0);
    if (since >= anchor_min_distance) anchor_.cache_ = make_anchor(anchor_.cache_);
  }
  return anchor_.cache_;
}

void GaussianProcessPosterior::anchor() const {
  std::lock_guard lock(anchor_.mutex_);
  if (measurement_count_ == 0) return;  // the prior's columns are the rows already
  if (anchor_.cache_ && anchor_.cache_->row_count() == measurement_count_) return;
  anchor_.cache_ = make_anchor(anchor_.cache_);
}

int GaussianProcessPosterior::rows_since_anchor() const {
  const std::shared_ptr<RowCache> anchor = anchor_.get();
  return measurement_count_ - (anchor ? anchor->row_count() : 0);
}

namespace {

// Where a new row Sigma(w, :) starts and which rows it subtracts, at the state of `count` rows ending at
// `newest`: `anchor`'s entry and the rows since it, or (no anchor, or no room for an entry) the prior's
// row, written into `out`, and every row.
struct RowPlan {
  const double* start;
  double prior_variance;
  double l_norm_sq = 0.0;
  double l_dot_alpha = 0.0;
};
RowPlan plan_row(const GaussianProcessPrior& prior, const GpRow* newest, int count, std::span<const LinearTerm> terms,
                 detail::GpRowCache* anchor, double* out, RowWalk& walk) {
  if (const detail::GpRowCache::Entry* cached = anchor ? anchor->entry(terms) : nullptr) {
    RowPlan plan{cached->row.data(), cached->prior_variance, cached->l_norm_sq, cached->l_dot_alpha};
    walk.walk(newest, count - anchor->row_count(), terms, plan.l_norm_sq, plan.l_dot_alpha);
    assert((walk.size() == 0 ? newest : walk.rows()[0]->parent.get()) == anchor->row());
    return plan;
  }
  RowPlan plan{out, prior_row(prior, terms, out)};
  walk.walk(newest, count, terms, plan.l_norm_sq, plan.l_dot_alpha, prior.reference_row_order());
  return plan;
}

}  // namespace

void GaussianProcessPosterior::condition(int query_index, double value, double noise_variance) {
  const LinearTerm term{query_index, 1.0};
  condition(std::span<const LinearTerm>(&term, 1), value, noise_variance);
}

void GaussianProcessPosterior::condition(std::span<const LinearTerm> terms, double value, double noise_variance) {
  check_terms(terms);
  check_noise(noise_variance);
  if (!std::isfinite(value)) throw std::invalid_argument("GP measurement value must be finite");
  // The anchor stays valid (its rows are still this posterior's oldest), but rows served before were
  // served by another state.
  const std::shared_ptr<RowCache> anchor = anchor_.get();
  anchor_.set(anchor);
  append(terms, value, noise_variance, anchor.get(), *this);
  compact_if_repetitive();
}

GaussianProcessPosterior GaussianProcessPosterior::conditioned(int query_index, double value,
                                                               double noise_variance) const {
  const LinearTerm term{query_index, 1.0};
  return conditioned(std::span<const LinearTerm>(&term, 1), value, noise_variance);
}

GaussianProcessPosterior GaussianProcessPosterior::conditioned(std::span<const LinearTerm> terms, double value,
                                                               double noise_variance) const {
  check_terms(terms);
  check_noise(noise_variance);
  if (!std::isfinite(value)) throw std::invalid_argument("GP measurement value must be finite");
  std::shared_ptr<RowCache> anchor = serve_row();
  GaussianProcessPosterior child(*this, anchor, ChildTag{});
  child.append(terms, value, noise_variance, anchor.get(), *this);
  child.compact_if_repetitive();
  return child;
}

namespace {

// The distinct functionals measured in the rows from `newest` back (a point reading's location, or a
// multi-term functional compared term by term; footprints are few and short).
int count_distinct(const GpRow* newest, int n) {
  // Stamps instead of a cleared array: this runs on the planner's transitions, where n may be large.
  thread_local std::vector<unsigned> stamps;
  thread_local unsigned stamp = 0;
  thread_local std::vector<const GpRow*> functionals;
  if (stamps.size() < static_cast<std::size_t>(n)) stamps.resize(static_cast<std::size_t>(n), 0);
  if (++stamp == 0) {
    std::fill(stamps.begin(), stamps.end(), 0);
    stamp = 1;
  }
  functionals.clear();
  int points = 0;
  for (const GpRow* row = newest; row != nullptr; row = row->parent.get()) {
    if (row->terms.empty()) {
      unsigned& s = stamps[static_cast<std::size_t>(row->location)];
      if (s != stamp) {
        s = stamp;
        ++points;
      }
      continue;
    }
    if (std::none_of(functionals.begin(), functionals.end(), [&](const GpRow* f) { return f->terms == row->terms; }))
      functionals.push_back(row);
  }
  return points + static_cast<int>(functionals.size());
}

}  // namespace

void GaussianProcessPosterior::append(std::span<const LinearTerm> terms, double value, double noise_variance,
                                      RowCache* anchor, const GaussianProcessPosterior& source) {
  // The new row is computed in its final storage: one node, no temporaries.
  auto row = std::make_shared<GpRow>();
  const Eigen::Index n = prior_->size();
  row->values = GpVector(n);
  RowWalk walk;
  const RowPlan plan = plan_row(*prior_, newest_row_.get(), measurement_count_, terms, anchor, row->values.data(), walk);
  double weight_sum = 0.0;
  for (const auto& t : terms) weight_sum += t.weight;
  const double d =
      std::sqrt(pivot_squared(plan.prior_variance, plan.l_norm_sq, noise_variance, prior_->kernel().signal_variance));
  // The prior mean of the functional is m0 * sum(w) (a constant prior mean).
  const double prior_mean = is_point(terms) ? prior_->prior_mean() : prior_->prior_mean() * weight_sum;
  row->alpha = (value - prior_mean - plan.l_dot_alpha) / d;
  row->location = terms[0].index;
  if (!is_point(terms)) row->terms.assign(terms.begin(), terms.end());
  row->value = value;
  row->noise_variance = noise_variance;

  // The last pass over the row also scales it and writes the moments from `source`'s (a child's vectors
  // are written once).
  if (&source != this) {
    means_ = GpVector(n);
    variances_ = GpVector(n);
  }
  const MomentUpdate update{1.0 / d,          d,
                            prior_->reference_row_order(), row->alpha,
                            source.means_.data(), source.variances_.data(),
                            means_.data(),    variances_.data()};
  subtract_rows(walk, plan.start, row->values.data(), n, &update);
  // Summing the clamped variances keeps trace() equal to variances().sum() and never below zero.
  trace_ = variances_.map().sum();

  const int count = measurement_count_ + 1;
  row->distinct_floor = newest_row_ ? newest_row_->distinct_floor : 0;
  row->parent = std::move(newest_row_);
  // Only when it could compact: at least twice as many rows as (at least) distinct functionals.
  if (count >= min_compaction_rows && 2 * row->distinct_floor <= count)
    row->distinct_floor = count_distinct(row.get(), prior_->size());
  newest_row_ = std::move(row);
  measurement_count_ = count;
}

void GaussianProcessPosterior::compact_if_repetitive() {
  if (measurement_count_ < min_compaction_rows) return;
  // append() made the floor exact whenever this test can pass.
  if (2 * newest_row_->distinct_floor > measurement_count_) return;
  const int n = prior_->size();
  // A functional's key: a point reading's location (>= 0), or -(k + 1) for the k-th distinct multi-term
  // functional (compared term by term).
  thread_local std::vector<double> precision, weighted;
  thread_local std::vector<int> order;
  thread_local std::vector<const GpRow*> functionals;  // the k-th distinct multi-term functional's first row
  auto key_of = [&](const GpRow& row) {
    if (row.terms.empty()) return row.location;
    for (std::size_t k = 0; k < functionals.size(); ++k)
      if (functionals[k]->terms == row.terms) return -static_cast<int>(k) - 1;
    functionals.push_back(&row);
    return -static_cast<int>(functionals.size());
  };
  auto slot = [n](int key) { return key >= 0 ? key : n - key - 1; };
  // Oldest first, so the rebuilt rows come in the order the functionals were first measured.
  std::vector<const GpRow*> rows;
  rows.reserve(measurement_count_);
  for (const GpRow* row = newest_row_.get(); row != nullptr; row = row->parent.get()) rows.push_back(row);
  functionals.clear();
  precision.assign(n + rows.size(), 0.0);
  weighted.assign(n + rows.size(), 0.0);
  order.clear();
  std::vector<const GpRow*> first_row(n + rows.size(), nullptr);
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
    const GpRow& row = **it;
    const int s = slot(key_of(row));
    // A zero noise (allowed) would make the precision infinite; a floor far below the 1e-9 jitter keeps
    // it an ordinary, dominant weight.
    const double p = 1.0 / std::max(row.noise_variance, 1e-15);
    if (precision[s] == 0.0) {
      order.push_back(s);
      first_row[s] = &row;
    }
    precision[s] += p;
    weighted[s] += p * row.value;
  }
  // The rebuilt rows are new, so no anchor of the old ones applies to them.
  GaussianProcessPosterior rebuilt(prior_);
  for (int s : order) {
    const GpRow& row = *first_row[s];
    const LinearTerm point{row.location, 1.0};
    const std::span<const LinearTerm> terms =
        row.terms.empty() ? std::span<const LinearTerm>(&point, 1) : std::span<const LinearTerm>(row.terms);
    rebuilt.append(terms, weighted[s] / precision[s], 1.0 / precision[s], nullptr, rebuilt);
  }
  *this = std::move(rebuilt);
}

double GaussianProcessPosterior::trace_reduction(int query_index, double noise_variance) const {
  const LinearTerm term{query_index, 1.0};
  return trace_reduction(std::span<const LinearTerm>(&term, 1), noise_variance);
}

double GaussianProcessPosterior::trace_reduction(std::span<const LinearTerm> terms, double noise_variance) const {
  check_terms(terms);
  check_noise(noise_variance);
  const std::shared_ptr<RowCache> anchor = serve_row();
  // Per-thread scratch: planners call this for every candidate action, and a const posterior may be
  // shared between threads.
  thread_local Eigen::VectorXd scratch;
  scratch.resize(prior_->size());
  RowWalk walk;
  const RowPlan plan = plan_row(*prior_, newest_row_.get(), measurement_count_, terms, anchor.get(), scratch.data(), walk);
  subtract_rows(walk, plan.start, scratch.data(), scratch.size());
  const double d_sq = pivot_squared(plan.prior_variance, plan.l_norm_sq, noise_variance, prior_->kernel().signal_variance);
  // The same clamped update condition() applies, so the two agree to rounding.
  const auto variances = variances_.map();
  return (variances - (variances - scratch.cwiseAbs2() / d_sq).cwiseMax(0.0)).sum();
}

double GaussianProcessPosterior::mean(int query_index) const {
  check_index(query_index);
  return means_[query_index];
}

double GaussianProcessPosterior::variance(int query_index) const {
  check_index(query_index);
  return variances_[query_index];
}

void GaussianProcessPosterior::sample(std::span<const int> indices, Rng& rng, std::span<double> out) const {
  if (out.size() != indices.size()) {
    throw std::invalid_argument(fmt::format("GP sample: {} indices but room for {} values", indices.size(),
                                            out.size()));
  }
  for (int q : indices) check_index(q);
  const auto k = static_cast<Eigen::Index>(indices.size());
  if (k == 0) return;
  // Exactly measured or repeated indices make Sigma_II singular; a jitter small against the prior
  // variance keeps the factorisation defined, and grows only if rounding still defeats it.
  const double scale = prior_->kernel().signal_variance;
  const double first_jitter = 1e-10 * scale;
  if (k == 1) {
    // The planners' common case, one reading at one point: the variance is already at hand.
    out[0] = means_[indices[0]] + std::sqrt(variances_[indices[0]] + first_jitter) * rng.normal();
    return;
  }

  // Sigma_II = K_II - A_I^T A_I, with A_I the columns of A at the requested indices. Only the lower
  // triangle is formed (half the work); LLT and the eigen solver read nothing else.
  Eigen::MatrixXd a_columns(measurement_count_, k);
  Eigen::Index m = 0;
  for (const GpRow* row = newest_row_.get(); row != nullptr; row = row->parent.get(), ++m) {
    for (Eigen::Index j = 0; j < k; ++j) a_columns(m, j) = row->values[indices[j]];
  }
  Eigen::MatrixXd covariance(k, k);
  for (Eigen::Index j = 0; j < k; ++j) {
    for (Eigen::Index i = j; i < k; ++i) covariance(i, j) = prior_->covariance_at(indices[i], indices[j]);
  }
  if (measurement_count_ > 0) {
    covariance.selfadjointView<Eigen::Lower>().rankUpdate(a_columns.transpose(), -1.0);
  }

  const Eigen::VectorXd draw = detail::joint_draw(covariance, scale, rng);
  for (Eigen::Index j = 0; j < k; ++j) out[j] = means_[indices[j]] + draw[j];
}

Eigen::MatrixXd GaussianProcessPosterior::covariance() const {
  const Eigen::Index n = prior_->size();
  Eigen::MatrixXd a(measurement_count_, n);
  Eigen::Index m = 0;
  for (const GpRow* row = newest_row_.get(); row != nullptr; row = row->parent.get(), ++m) {
    a.row(m) = row->values.map().transpose();
  }
  Eigen::MatrixXd result = prior_->covariance();
  result.noalias() -= a.transpose() * a;
  return result;
}

}  // namespace aippms
