#include "aippms/gp/local_gaussian_process.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <utility>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "gp_common.hpp"

namespace aippms {

namespace detail {

// One row of A restricted to its window (row by row), with what compaction needs to rebuild it.
struct LocalRow {
  LatticeWindow window;
  std::vector<double> values;
  double alpha = 0.0;
  std::vector<LinearTerm> terms;
  double value = 0.0;
  double noise_variance = 0.0;
  int distinct_floor = 0;  // as GpRow's: a floor on the distinct functionals up to this row
  mutable std::shared_ptr<const LocalRow> parent;

  LocalRow() = default;
  LocalRow(const LocalRow&) = delete;
  LocalRow& operator=(const LocalRow&) = delete;
  // Long chains would otherwise be freed by recursion.
  ~LocalRow() { detail::release_chain(parent); }
  double at(int c, int r) const {
    return window.contains(c, r) ? values[static_cast<std::size_t>((r - window.r0) * window.width() + c - window.c0)]
                                 : 0.0;
  }
};

struct LocalPatch {
  LatticeWindow window;
  std::vector<double> means, variances;
  std::shared_ptr<const LocalPatch> parent;
};

struct LocalMoments {
  std::vector<double> means, variances;
};

struct LocalFold {
  std::atomic<int> served{0};
  std::once_flag once;
  std::shared_ptr<const LocalMoments> base;
};

}  // namespace detail

using detail::LatticeWindow;
using detail::LocalFold;
using detail::LocalMoments;
using detail::LocalPatch;
using detail::LocalRow;

namespace {

bool is_point(std::span<const LinearTerm> terms) { return terms.size() == 1 && terms[0].weight == 1.0; }

LatticeWindow intersect(const LatticeWindow& a, const LatticeWindow& b) {
  LatticeWindow w{std::max(a.c0, b.c0), std::max(a.r0, b.r0), std::min(a.c1, b.c1), std::min(a.r1, b.r1)};
  if (w.c1 < w.c0) w.c1 = w.c0;
  if (w.r1 < w.r0) w.r1 = w.r0;
  return w;
}

// Copies `from`'s values (laid out over `from_window`) into `to` (over `to_window`) where they overlap.
void copy_overlap(const LatticeWindow& from_window, const double* from, const LatticeWindow& to_window, double* to) {
  const LatticeWindow o = intersect(from_window, to_window);
  for (int r = o.r0; r < o.r1; ++r)
    std::copy_n(from + (r - from_window.r0) * from_window.width() + (o.c0 - from_window.c0), o.width(),
                to + (r - to_window.r0) * to_window.width() + (o.c0 - to_window.c0));
}

constexpr int min_compaction_rows = 8;

}  // namespace

double LocalGaussianProcessPosterior::kernel_at_cutoff(const KernelSpec& kernel, double cutoff) {
  KernelSpec unit = kernel;
  unit.signal_variance = 1.0;
  return kernel_value(unit, 0.0, 0.0, cutoff * kernel.length_scale, 0.0);
}

LocalGaussianProcessPosterior::LocalGaussianProcessPosterior(std::shared_ptr<const GaussianProcessPrior> prior,
                                                             double cutoff)
    : prior_(std::move(prior)), cutoff_(cutoff) {
  if (!prior_) throw UsageError("local GP posterior needs a prior");
  if (!(cutoff_ > 0.0) || !std::isfinite(cutoff_))
    throw UsageError(fmt::format("GP cutoff must be a finite number of length scales > 0, got {}", cutoff_));
  if (!prior_->is_grid())
    throw UsageError("local GP conditioning needs the query points to be a regular grid (a lattice)");
  const int columns = prior_->grid_columns(), rows = prior_->grid_rows();
  const double radius = cutoff_ * prior_->kernel().length_scale;
  // Every point within the radius along an axis is in the window; the lattice spacing is exact.
  auto reach = [&](int count, double spacing) {
    if (count <= 1) return 0;
    return static_cast<int>(std::min<double>(count - 1, std::floor(radius / spacing)));
  };
  reach_x_ = reach(columns, prior_->grid_spacing_x());
  reach_y_ = reach(rows, prior_->grid_spacing_y());
  auto moments = std::make_shared<LocalMoments>();
  const auto n = static_cast<std::size_t>(prior_->size());
  moments->means.assign(n, prior_->prior_mean());
  moments->variances.assign(n, prior_->kernel().signal_variance);
  prior_moments_ = moments;
  base_ = prior_moments_;
  fold_ = std::make_shared<LocalFold>();
  trace_ = static_cast<double>(n) * prior_->kernel().signal_variance;
}

void LocalGaussianProcessPosterior::check_index(int query_index) const {
  if (query_index < 0 || query_index >= prior_->size())
    throw std::out_of_range(fmt::format("GP query index {} is out of range [0, {})", query_index, prior_->size()));
}

void LocalGaussianProcessPosterior::check_terms(std::span<const LinearTerm> terms) const {
  if (terms.empty()) throw std::invalid_argument("GP measurement needs at least one term");
  for (const auto& t : terms) {
    check_index(t.index);
    if (!std::isfinite(t.weight)) throw std::invalid_argument("GP measurement weights must be finite");
  }
}

LatticeWindow LocalGaussianProcessPosterior::window_of(std::span<const LinearTerm> terms, int reach) const {
  const int columns = prior_->grid_columns();
  int c_min = columns, c_max = -1, r_min = prior_->grid_rows(), r_max = -1;
  for (const auto& t : terms) {
    const int c = t.index % columns, r = t.index / columns;
    c_min = std::min(c_min, c), c_max = std::max(c_max, c);
    r_min = std::min(r_min, r), r_max = std::max(r_max, r);
  }
  const long rx = static_cast<long>(reach_x_) * reach, ry = static_cast<long>(reach_y_) * reach;
  return {static_cast<int>(std::max<long>(0, c_min - rx)), static_cast<int>(std::max<long>(0, r_min - ry)),
          static_cast<int>(std::min<long>(columns, c_max + rx + 1)),
          static_cast<int>(std::min<long>(prior_->grid_rows(), r_max + ry + 1))};
}

void LocalGaussianProcessPosterior::gather(const LatticeWindow& window, double* means, double* variances) const {
  // The newest patches that overlap the window, back to the first that covers it whole (which then
  // stands for everything older), applied oldest first so that each point's newest value is left.
  const LocalPatch* chain[max_patch_depth + 1];
  int depth = 0;
  const LocalPatch* cover = nullptr;
  for (const LocalPatch* p = patch_.get(); p != nullptr; p = p->parent.get()) {
    const LatticeWindow o = intersect(p->window, window);
    if (o.area() == 0) continue;
    if (o.area() == window.area()) {
      cover = p;
      break;
    }
    chain[depth++] = p;
  }
  if (cover) {
    copy_overlap(cover->window, cover->means.data(), window, means);
    copy_overlap(cover->window, cover->variances.data(), window, variances);
  } else {
    const int columns = prior_->grid_columns();
    for (int r = window.r0; r < window.r1; ++r) {
      const std::size_t from = static_cast<std::size_t>(r) * columns + window.c0;
      const std::size_t to = static_cast<std::size_t>(r - window.r0) * window.width();
      std::copy_n(base_->means.data() + from, window.width(), means + to);
      std::copy_n(base_->variances.data() + from, window.width(), variances + to);
    }
  }
  while (depth-- > 0) {
    copy_overlap(chain[depth]->window, chain[depth]->means.data(), window, means);
    copy_overlap(chain[depth]->window, chain[depth]->variances.data(), window, variances);
  }
}

void LocalGaussianProcessPosterior::materialize(std::vector<double>* means, std::vector<double>* variances) const {
  const LatticeWindow all{0, 0, prior_->grid_columns(), prior_->grid_rows()};
  std::vector<double> m(static_cast<std::size_t>(prior_->size())), v(m.size());
  gather(all, m.data(), v.data());
  if (means) *means = std::move(m);
  if (variances) *variances = std::move(v);
}

double LocalGaussianProcessPosterior::mean(int query_index) const {
  check_index(query_index);
  const int columns = prior_->grid_columns(), c = query_index % columns, r = query_index / columns;
  for (const LocalPatch* p = patch_.get(); p != nullptr; p = p->parent.get())
    if (p->window.contains(c, r)) return p->means[static_cast<std::size_t>((r - p->window.r0) * p->window.width() + c - p->window.c0)];
  return base_->means[static_cast<std::size_t>(query_index)];
}

double LocalGaussianProcessPosterior::variance(int query_index) const {
  check_index(query_index);
  const int columns = prior_->grid_columns(), c = query_index % columns, r = query_index / columns;
  for (const LocalPatch* p = patch_.get(); p != nullptr; p = p->parent.get())
    if (p->window.contains(c, r))
      return p->variances[static_cast<std::size_t>((r - p->window.r0) * p->window.width() + c - p->window.c0)];
  return base_->variances[static_cast<std::size_t>(query_index)];
}

std::vector<double> LocalGaussianProcessPosterior::means() const {
  std::vector<double> m;
  materialize(&m, nullptr);
  return m;
}

void LocalGaussianProcessPosterior::means_into(std::vector<double>& out) const {
  const LatticeWindow all{0, 0, prior_->grid_columns(), prior_->grid_rows()};
  thread_local std::vector<double> variances;
  out.resize(static_cast<std::size_t>(prior_->size()));
  variances.resize(out.size());
  gather(all, out.data(), variances.data());
}

std::vector<double> LocalGaussianProcessPosterior::variances() const {
  std::vector<double> v;
  materialize(nullptr, &v);
  return v;
}

void LocalGaussianProcessPosterior::condition(int query_index, double value, double noise_variance) {
  const LinearTerm term{query_index, 1.0};
  condition(std::span<const LinearTerm>(&term, 1), value, noise_variance);
}

void LocalGaussianProcessPosterior::condition(std::span<const LinearTerm> terms, double value,
                                              double noise_variance) {
  check_terms(terms);
  detail::check_noise(noise_variance);
  if (!std::isfinite(value)) throw std::invalid_argument("GP measurement value must be finite");
  append(terms, value, noise_variance);
  compact_if_repetitive();
}

LocalGaussianProcessPosterior LocalGaussianProcessPosterior::conditioned(std::span<const LinearTerm> terms,
                                                                         double value, double noise_variance) const {
  LocalGaussianProcessPosterior child(*this);
  const int served = fold_->served.fetch_add(1, std::memory_order_relaxed) + 1;
  if (patch_depth_ >= max_patch_depth || (patch_depth_ >= fold_min_depth && served >= fold_after_children)) {
    std::call_once(fold_->once, [&] {
      auto folded = std::make_shared<LocalMoments>();
      materialize(&folded->means, &folded->variances);
      fold_->base = std::move(folded);
    });
    child.base_ = fold_->base;
    child.patch_.reset();
    child.patch_depth_ = 0;
  }
  child.condition(terms, value, noise_variance);
  return child;
}

void LocalGaussianProcessPosterior::append(std::span<const LinearTerm> terms, double value, double noise_variance) {
  const int columns = prior_->grid_columns();
  auto row = std::make_shared<LocalRow>();
  // Cov(f_w, f) over a window, less the earlier rows' part: the new row times d. Only rows whose window
  // holds a measured point have l != 0; they are subtracted over the overlap.
  std::vector<double>& s = row->values;
  double prior_variance = 0.0, weight_sum = 0.0, l_norm_sq = 0.0, l_dot_alpha = 0.0;
  auto compute = [&](const LatticeWindow& w) {
    const auto area = static_cast<std::size_t>(w.area());
    prior_variance = weight_sum = l_norm_sq = l_dot_alpha = 0.0;
    if (is_point(terms)) {
      s.resize(area);
      prior_->lattice_window(terms[0].index, w.c0, w.r0, w.c1, w.r1, s.data());
      prior_variance = prior_->variance_at(terms[0].index);
      weight_sum = 1.0;
    } else {
      s.assign(area, 0.0);
      thread_local std::vector<double> column;
      column.resize(area);
      for (const auto& a : terms) {
        prior_->lattice_window(a.index, w.c0, w.r0, w.c1, w.r1, column.data());
        for (std::size_t i = 0; i < area; ++i) s[i] += a.weight * column[i];
        for (const auto& b : terms) prior_variance += a.weight * b.weight * prior_->covariance_at(a.index, b.index);
        weight_sum += a.weight;
      }
    }
    for (const LocalRow* r = newest_row_.get(); r != nullptr; r = r->parent.get()) {
      double l = 0.0;
      for (const auto& t : terms) l += t.weight * r->at(t.index % columns, t.index / columns);
      if (l == 0.0) continue;
      l_norm_sq += l * l;
      l_dot_alpha += l * r->alpha;
      const LatticeWindow o = intersect(r->window, w);
      for (int y = o.r0; y < o.r1; ++y) {
        const double* from = r->values.data() + (y - r->window.r0) * r->window.width() + (o.c0 - r->window.c0);
        double* to = s.data() + (y - w.r0) * w.width() + (o.c0 - w.c0);
        for (int x = 0; x < o.width(); ++x) to[x] -= l * from[x];
      }
    }
    return std::sqrt(detail::pivot_squared(prior_variance, l_norm_sq, noise_variance, prior_->kernel().signal_variance));
  };
  // Where the row can be non-negligible: the prior covariance within the cutoff of the terms, and the
  // windows of the earlier rows it subtracts (a row's support is within the union of those).
  LatticeWindow window = window_of(terms);
  for (const LocalRow* r = newest_row_.get(); r != nullptr; r = r->parent.get()) {
    bool reaches = false;
    for (const auto& t : terms) reaches |= r->window.contains(t.index % columns, t.index / columns);
    if (!reaches) continue;
    window = {std::min(window.c0, r->window.c0), std::min(window.r0, r->window.r0), std::max(window.c1, r->window.c1),
              std::max(window.r1, r->window.r1)};
  }
  // Bounded at twice the cutoff: along a path of readings the union would otherwise grow with the path.
  window = intersect(window, window_of(terms, max_window_reach));
  const double d = compute(window);
  // Kept: the box of the entries above the tolerance (and the measured points); what is dropped is below it.
  const double threshold = row_tolerance * std::sqrt(prior_->kernel().signal_variance) * d;
  LatticeWindow kept = window_of(terms, 0);
  for (int y = window.r0; y < window.r1; ++y)
    for (int x = window.c0; x < window.c1; ++x)
      if (std::abs(s[static_cast<std::size_t>((y - window.r0) * window.width() + x - window.c0)]) > threshold)
        kept = {std::min(kept.c0, x), std::min(kept.r0, y), std::max(kept.c1, x + 1), std::max(kept.r1, y + 1)};
  if (kept.area() < window.area()) {
    std::vector<double> trimmed(static_cast<std::size_t>(kept.area()));
    copy_overlap(window, s.data(), kept, trimmed.data());
    s = std::move(trimmed);
  }
  row->window = kept;
  const LatticeWindow& w = row->window;
  const auto area = static_cast<std::size_t>(w.area());
  row->alpha = (value - prior_->prior_mean() * weight_sum - l_dot_alpha) / d;
  for (double& v : s) v /= d;
  if (!is_point(terms)) row->terms.assign(terms.begin(), terms.end());
  else row->terms.assign(1, terms[0]);
  row->value = value;
  row->noise_variance = noise_variance;

  // The window's moments, updated; TrSigma changes by the window's change of variance. A base no one
  // else holds, with no patches over it (a posterior conditioned in place, as the evaluation GP's, once
  // it has folded), is updated where it is: the same values as a patch, without a patch per measurement.
  double change = 0.0;
  auto update = [&](double& mean, double& variance, std::size_t i) {
    mean += row->alpha * s[i];
    const double before = variance;
    variance = std::max(before - s[i] * s[i], 0.0);
    change += variance - before;
  };
  fold_ = std::make_shared<LocalFold>();  // a new state
  if (!patch_ && base_.use_count() == 1) {
    auto& base = const_cast<LocalMoments&>(*base_);  // owned by this posterior alone
    std::size_t i = 0;
    for (int y = w.r0; y < w.r1; ++y)
      for (int x = w.c0; x < w.c1; ++x, ++i) {
        const auto at = static_cast<std::size_t>(y) * columns + x;
        update(base.means[at], base.variances[at], i);
      }
    trace_ = std::max(trace_ + change, 0.0);
  } else {
    auto patch = std::make_shared<LocalPatch>();
    patch->window = w;
    patch->means.resize(area);
    patch->variances.resize(area);
    gather(w, patch->means.data(), patch->variances.data());
    for (std::size_t i = 0; i < area; ++i) update(patch->means[i], patch->variances[i], i);
    trace_ = std::max(trace_ + change, 0.0);
    patch->parent = std::move(patch_);
    patch_ = std::move(patch);
    ++patch_depth_;
  }
  if (patch_depth_ > max_patch_depth) {
    auto folded = std::make_shared<LocalMoments>();
    materialize(&folded->means, &folded->variances);
    base_ = std::move(folded);
    patch_.reset();
    patch_depth_ = 0;
  }

  const int count = measurement_count_ + 1;
  row->distinct_floor = newest_row_ ? newest_row_->distinct_floor : 0;
  row->parent = std::move(newest_row_);
  if (count >= min_compaction_rows && 2 * row->distinct_floor <= count) {
    // The exact count of distinct functionals, only when compaction could fire (rows are few beside n).
    std::vector<const LocalRow*> seen;
    for (const LocalRow* r = row.get(); r != nullptr; r = r->parent.get())
      if (std::none_of(seen.begin(), seen.end(), [&](const LocalRow* f) { return f->terms == r->terms; }))
        seen.push_back(r);
    row->distinct_floor = static_cast<int>(seen.size());
  }
  newest_row_ = std::move(row);
  measurement_count_ = count;
}

void LocalGaussianProcessPosterior::compact_if_repetitive() {
  if (measurement_count_ < min_compaction_rows || 2 * newest_row_->distinct_floor > measurement_count_) return;
  // As GaussianProcessPosterior's: one aggregated measurement per functional (precision-weighted mean,
  // noise 1 / total precision), in the order they were first measured.
  std::vector<const LocalRow*> rows;
  for (const LocalRow* r = newest_row_.get(); r != nullptr; r = r->parent.get()) rows.push_back(r);
  struct Aggregate {
    const LocalRow* first;
    double precision = 0.0, weighted = 0.0;
  };
  std::vector<Aggregate> aggregates;
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
    const LocalRow& r = **it;
    auto found = std::find_if(aggregates.begin(), aggregates.end(),
                              [&](const Aggregate& a) { return a.first->terms == r.terms; });
    if (found == aggregates.end()) found = aggregates.insert(aggregates.end(), Aggregate{&r});
    const double p = 1.0 / std::max(r.noise_variance, 1e-15);
    found->precision += p;
    found->weighted += p * r.value;
  }
  LocalGaussianProcessPosterior rebuilt(*this);
  rebuilt.base_ = prior_moments_;
  rebuilt.patch_.reset();
  rebuilt.patch_depth_ = 0;
  rebuilt.newest_row_.reset();
  rebuilt.measurement_count_ = 0;
  rebuilt.trace_ = static_cast<double>(prior_->size()) * prior_->kernel().signal_variance;
  for (const Aggregate& a : aggregates)
    rebuilt.append(a.first->terms, a.weighted / a.precision, 1.0 / a.precision);
  *this = std::move(rebuilt);
}

void LocalGaussianProcessPosterior::sample(std::span<const int> indices, Rng& rng, std::span<double> out) const {
  if (out.size() != indices.size())
    throw std::invalid_argument(fmt::format("GP sample: {} indices but room for {} values", indices.size(), out.size()));
  for (int q : indices) check_index(q);
  const auto k = static_cast<Eigen::Index>(indices.size());
  if (k == 0) return;
  const double scale = prior_->kernel().signal_variance;
  if (k == 1) {
    out[0] = mean(indices[0]) + std::sqrt(variance(indices[0]) + 1e-10 * scale) * rng.normal();
    return;
  }
  const int columns = prior_->grid_columns();
  Eigen::MatrixXd covariance(k, k);
  for (Eigen::Index j = 0; j < k; ++j)
    for (Eigen::Index i = j; i < k; ++i) covariance(i, j) = prior_->covariance_at(indices[i], indices[j]);
  Eigen::VectorXd a(k);
  for (const LocalRow* r = newest_row_.get(); r != nullptr; r = r->parent.get()) {
    for (Eigen::Index j = 0; j < k; ++j) a[j] = r->at(indices[j] % columns, indices[j] / columns);
    for (Eigen::Index j = 0; j < k; ++j)
      for (Eigen::Index i = j; i < k; ++i) covariance(i, j) -= a[i] * a[j];
  }
  const Eigen::VectorXd draw = detail::joint_draw(covariance, scale, rng);
  for (Eigen::Index j = 0; j < k; ++j) out[j] = mean(indices[j]) + draw[j];
}

}  // namespace aippms
