// `discrete`: the discrete-per-cell field belief (Choudhury-style; what POMCP and POMCP-GCB use).
//
// Every location holds an independent probability vector over problem.value_support(location), uniform at
// the start; a location whose support has a single value is known and holds no vector. A measurement at
// location c updates c alone:
//   exact        collapses c onto the support value nearest the reading (the nearest one even when none
//                is within 1e-6 of it: the reading is the truth, the support only rounds it);
//   gaussian,    multiplies c's weights by the likelihood of the reading under each support value and
//   binary_flip  renormalises c. (The reference code renormalised the previously updated cell instead of
//                c, a quirk we fix: here the cell that was multiplied is the cell that is renormalised.)
// A reading that every value of c's support makes impossible (all weights 0 after the product, e.g. a
// binary flip with p = 1 contradicting a known rock) leaves c unchanged: it says nothing this belief
// can represent, and collapsing onto an arbitrary value would be worse than ignoring it. Gaussian
// likelihoods are applied relative to the largest one (the normalisation cancels the factor), so a
// reading far from every value cannot underflow to an all-zero cell.
//
// Storage: one flat vector of the weights of the uncertain locations, copied whole per update (for the
// 10 x 10 rover with 10 sample types: 1000 doubles, one allocation and an 8 KB memcpy), and TrSigma kept
// incrementally (the updated cells' old variance out, the new one in). The layout (which location's
// weights live where, the support values) is built once per problem and shared by every belief.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/error.hpp"
#include "aippms/field.hpp"
#include "aippms/plugin.hpp"

namespace {

using aippms::AgentState;
using aippms::FieldBelief;
using aippms::FieldProblem;
using aippms::Measurement;

constexpr const char* plugin_name = "discrete";

// Immutable, one per problem instance.
struct Layout {
  struct Cell {
    int offset = -1;   // first weight in the flat vector, -1 for a known location
    int size = 1;      // number of support values
    double known = 0;  // the value of a known location
  };
  std::vector<Cell> cells;
  std::vector<double> values;   // support values of the uncertain locations, laid out like the weights
  std::vector<double> initial;  // uniform weights, laid out like `values`
  double initial_total = 0.0;
  static constexpr double certain[1] = {1.0};  // probabilities() of a known location
};

double cell_mean(const double* w, const double* v, int k) {
  double mean = 0.0;
  for (int j = 0; j < k; ++j) mean += w[j] * v[j];
  return mean;
}
double cell_variance(const double* w, const double* v, int k) {
  const double mean = cell_mean(w, v, k);
  double variance = 0.0;
  for (int j = 0; j < k; ++j) variance += w[j] * (v[j] - mean) * (v[j] - mean);
  return variance;
}

// Applies one measurement to one cell's weights (w, over values v, k of them) in place.
void update_cell(const Measurement& m, double* w, const double* v, int k) {
  const bool exact = m.model == aippms::SensorModel::exact ||
                     (m.model == aippms::SensorModel::gaussian && !(m.parameter > 0.0));  // variance 0: exact
  if (exact) {
    int nearest = 0;
    for (int j = 1; j < k; ++j)
      if (std::abs(v[j] - m.reading) < std::abs(v[nearest] - m.reading)) nearest = j;
    std::fill(w, w + k, 0.0);
    w[nearest] = 1.0;
    return;
  }
  // Unnormalised posterior into a scratch copy, so that an impossible reading can leave w as it was.
  double scratch[64];
  std::vector<double> heap;
  double* p = scratch;
  if (k > 64) {
    heap.resize(static_cast<std::size_t>(k));
    p = heap.data();
  }
  if (m.model == aippms::SensorModel::gaussian) {
    // exp(-(o - v)^2 / (2 s2)) relative to its largest value over the values still possible.
    double closest = std::numeric_limits<double>::infinity();
    for (int j = 0; j < k; ++j)
      if (w[j] > 0.0) closest = std::min(closest, (m.reading - v[j]) * (m.reading - v[j]));
    for (int j = 0; j < k; ++j) {
      const double d2 = (m.reading - v[j]) * (m.reading - v[j]);
      p[j] = w[j] * std::exp(-0.5 * (d2 - closest) / m.parameter);
    }
  } else {
    for (int j = 0; j < k; ++j) p[j] = w[j] * aippms::measurement_likelihood(m, v[j]);
  }
  double total = 0.0;
  for (int j = 0; j < k; ++j) total += p[j];
  if (!(total > 0.0) || !std::isfinite(total)) return;  // impossible reading: the cell is unchanged
  const double scale = 1.0 / total;
  for (int j = 0; j < k; ++j) w[j] = p[j] * scale;
}

class DiscreteBelief final : public FieldBelief {
 public:
  DiscreteBelief(std::shared_ptr<const FieldProblem> problem, AgentState agent, std::shared_ptr<const Layout> layout,
                 std::vector<double> weights, double total)
      : FieldBelief(std::move(problem), std::move(agent)),
        layout_(std::move(layout)),
        weights_(std::move(weights)),
        total_(total) {}

  double mean(int location) const override {
    const Layout::Cell& c = cell(location);
    if (c.offset < 0) return c.known;
    return cell_mean(&weights_[c.offset], &layout_->values[c.offset], c.size);
  }
  double variance(int location) const override {
    const Layout::Cell& c = cell(location);
    if (c.offset < 0) return 0.0;
    return cell_variance(&weights_[c.offset], &layout_->values[c.offset], c.size);
  }
  double total_variance() const override { return total_; }

  void sample_field(std::span<const int> locations, aippms::Rng& rng, std::span<double> out) const override {
    if (out.size() != locations.size())
      throw std::invalid_argument(fmt::format("{}: sample_field got {} locations but room for {} values", plugin_name,
                                              locations.size(), out.size()));
    for (std::size_t i = 0; i < locations.size(); ++i) {
      const Layout::Cell& c = cell(locations[i]);
      if (c.offset < 0) {
        out[i] = c.known;
        continue;
      }
      const int j = rng.categorical(std::span<const double>(&weights_[c.offset], static_cast<std::size_t>(c.size)));
      out[i] = layout_->values[c.offset + std::max(j, 0)];
    }
  }

  std::shared_ptr<const FieldBelief> conditioned(AgentState next_agent,
                                                 std::span<const Measurement> measurements) const override {
    auto child = std::make_shared<DiscreteBelief>(problem_pointer(), std::move(next_agent), layout_, weights_, total_);
    for (const Measurement& m : measurements) child->apply(m);
    return child;
  }

  std::span<const double> probabilities(int location) const override {
    const Layout::Cell& c = cell(location);
    if (c.offset < 0) return Layout::certain;
    return {&weights_[c.offset], static_cast<std::size_t>(c.size)};
  }

 private:
  const Layout::Cell& cell(int location) const {
    if (location < 0 || location >= static_cast<int>(layout_->cells.size()))
      throw std::out_of_range(fmt::format("{}: location {} is out of range [0, {})", plugin_name, location,
                                          layout_->cells.size()));
    return layout_->cells[static_cast<std::size_t>(location)];
  }

  void apply(const Measurement& m) {
    if (!std::isfinite(m.reading))
      throw std::invalid_argument(fmt::format("{}: measurement reading must be finite", plugin_name));
    const Layout::Cell& c = cell(m.location);
    if (c.offset < 0) return;  // known: nothing to learn
    double* w = &weights_[c.offset];
    const double* v = &layout_->values[c.offset];
    const double before = cell_variance(w, v, c.size);
    update_cell(m, w, v, c.size);
    // Rounding could take the running sum a hair below 0 once every cell is known.
    total_ = std::max(total_ + cell_variance(w, v, c.size) - before, 0.0);
  }

  std::shared_ptr<const Layout> layout_;
  std::vector<double> weights_;
  double total_;
};

std::shared_ptr<const Layout> build_layout(const FieldProblem& problem) {
  auto layout = std::make_shared<Layout>();
  const int n = problem.graph().size();
  layout->cells.resize(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) {
    const std::span<const double> support = problem.value_support(v);
    if (support.empty())
      throw aippms::UsageError(
          fmt::format("{}: problem '{}' gives location {} no value support", plugin_name, problem.name(), v));
    for (double s : support)
      if (!std::isfinite(s))
        throw aippms::UsageError(fmt::format("{}: problem '{}' gives location {} a non-finite support value",
                                             plugin_name, problem.name(), v));
    Layout::Cell& c = layout->cells[static_cast<std::size_t>(v)];
    c.size = static_cast<int>(support.size());
    if (support.size() == 1) {
      c.known = support[0];
      continue;
    }
    c.offset = static_cast<int>(layout->values.size());
    layout->values.insert(layout->values.end(), support.begin(), support.end());
    layout->initial.insert(layout->initial.end(), support.size(), 1.0 / static_cast<double>(support.size()));
    layout->initial_total += cell_variance(&layout->initial[c.offset], &layout->values[c.offset], c.size);
  }
  return layout;
}

class DiscreteBeliefModel final : public aippms::BeliefModel {
 public:
  std::shared_ptr<const aippms::Belief> initial_belief(std::shared_ptr<const aippms::Problem> problem) const override {
    auto field = aippms::require_field_problem(problem, plugin_name);
    auto layout = layout_for(field);
    return std::make_shared<DiscreteBelief>(field, field->initial_agent(), layout, layout->initial,
                                            layout->initial_total);
  }

 private:
  // One layout per problem instance; the last one is kept in case a solver asks for the initial belief
  // again. Owners are compared, not addresses, since a freed problem's address may be reused.
  std::shared_ptr<const Layout> layout_for(const std::shared_ptr<const FieldProblem>& problem) const {
    {
      std::lock_guard lock(mutex_);
      if (!cached_problem_.expired() && !cached_problem_.owner_before(problem) &&
          !problem.owner_before(cached_problem_))
        return cached_layout_;
    }
    auto layout = build_layout(*problem);
    std::lock_guard lock(mutex_);
    cached_problem_ = problem;
    cached_layout_ = layout;
    return layout;
  }

  mutable std::mutex mutex_;
  mutable std::weak_ptr<const FieldProblem> cached_problem_;
  mutable std::shared_ptr<const Layout> cached_layout_;
};

aippms::PluginDescriptor describe() {
  aippms::PluginDescriptor d;
  d.kind = aippms::PluginKind::belief;
  d.name = plugin_name;
  d.summary = "discrete belief: an independent distribution over each location's value support (Bayes per cell)";
  d.create_belief = [](const aippms::ParamValues&) { return std::make_shared<DiscreteBeliefModel>(); };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
