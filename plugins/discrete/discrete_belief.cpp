// `discrete`: the discrete-per-cell field belief (Choudhury-style; what POMCP and POMCP-GCB use).
//
// Every location holds an independent probability vector over the problem's value_support(location), uniform at
// the start (parameter `prior = uniform`) or the problem's own prior DiscreteField::value_prior
// (`prior = problem`: the rover's exact marginal of its field generator); a location whose support has a single value is known and holds no vector. A point reading
// of location c (one term, weight w) updates c alone, by the reading's noise model:
//   exact        collapses c onto the support value v whose w v is nearest the reading (the nearest one
//                even when none is within 1e-6 of it: the reading is the truth, the support only rounds it);
//   gaussian     multiplies c's weights by the Gaussian likelihood of the reading under each w v and
//                renormalises c;
//   problem      the same with the problem's own likelihood, FieldProblem::reading_likelihood (ISRS's
//                binary reading). (The reference code renormalised the previously updated cell instead
//                of c, a quirk we fix: here the cell that was multiplied is the cell that is renormalised.)
// A footprint (several terms) couples its cells, which an independent-per-cell belief cannot hold; each
// cell c it covers gets its exact marginal posterior under a Gaussian view of the rest of the footprint:
// the reading given c = v is  w_c v + sum_{j != c} w_j mean_j  with the noise variance plus
// sum_{j != c} w_j^2 var_j (for a problem-defined likelihood: evaluated at that mean). All covered cells are
// updated from the weights before the reading (assumed density filtering, one reading at a time).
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
#include <utility>
#include <cmath>
#include <limits>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_cache.hpp"
#include "aippms/core/settings_descriptors.hpp"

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
  std::vector<double> initial;  // the prior weights (uniform or the problem's), laid out like `values`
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

// How a reading weighs a cell's values. A point reading of the cell (one term) is exact Bayes; a term of
// a footprint sees the rest of the footprint through its mean and variance (see the header comment).
struct CellEvidence {
  const Measurement* measurement;
  const FieldProblem* problem;
  double weight;         // the cell's total weight in the functional
  double rest_mean;      // sum of the other terms' weight * mean
  double rest_variance;  // sum of the other terms' weight^2 * variance
};

// Applies one reading to one cell's weights (w, over values v, k of them) in place.
void update_cell(const CellEvidence& e, double* w, const double* v, int k) {
  const Measurement& m = *e.measurement;
  const aippms::NoiseKind kind = m.noise.kind;
  const double gaussian_variance =
      kind == aippms::NoiseKind::gaussian ? m.noise.variance + e.rest_variance : e.rest_variance;
  const bool exact = (kind == aippms::NoiseKind::exact || kind == aippms::NoiseKind::gaussian) &&
                     !(gaussian_variance > 0.0);  // variance 0: exact
  if (exact) {
    // The value nearest the reading (the reading is the truth, the support only rounds it).
    int nearest = 0;
    auto predicted = [&](int j) { return e.weight * v[j] + e.rest_mean; };
    for (int j = 1; j < k; ++j)
      if (std::abs(predicted(j) - m.reading) < std::abs(predicted(nearest) - m.reading)) nearest = j;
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
  if (kind != aippms::NoiseKind::problem) {
    // exp(-(o - x_j)^2 / (2 s2)) relative to its largest value over the values still possible (the
    // normalisation cancels the factor, and a reading far from every value cannot underflow to zero).
    double closest = std::numeric_limits<double>::infinity();
    for (int j = 0; j < k; ++j) {
      const double d = m.reading - (e.weight * v[j] + e.rest_mean);
      if (w[j] > 0.0) closest = std::min(closest, d * d);
    }
    for (int j = 0; j < k; ++j) {
      const double d = m.reading - (e.weight * v[j] + e.rest_mean);
      p[j] = w[j] * std::exp(-0.5 * (d * d - closest) / gaussian_variance);
    }
  } else {
    for (int j = 0; j < k; ++j) p[j] = w[j] * e.problem->reading_likelihood(m, e.weight * v[j] + e.rest_mean);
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
    if (m.terms.size() == 1) {
      const Layout::Cell& c = cell(m.terms[0].location);
      if (c.offset < 0) return;  // known: nothing to learn
      update(c, CellEvidence{&m, &problem(), m.terms[0].weight, 0.0, 0.0});
      return;
    }
    // A footprint: every uncertain cell it covers is updated from the weights before this reading.
    thread_local std::vector<std::pair<int, double>> cells;  // (location, total weight), distinct
    cells.clear();
    for (const auto& t : m.terms) {
      auto it = std::find_if(cells.begin(), cells.end(), [&](const auto& c) { return c.first == t.location; });
      if (it == cells.end()) cells.emplace_back(t.location, t.weight);
      else it->second += t.weight;
    }
    thread_local std::vector<double> means, variances;
    means.resize(cells.size());
    variances.resize(cells.size());
    double total_mean = 0.0, total_variance = 0.0;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      means[i] = cells[i].second * mean(cells[i].first);
      variances[i] = cells[i].second * cells[i].second * variance(cells[i].first);
      total_mean += means[i];
      total_variance += variances[i];
    }
    thread_local std::vector<double> updated;
    updated.clear();
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const Layout::Cell& c = cell(cells[i].first);
      if (c.offset < 0) continue;
      const std::size_t first = updated.size();
      updated.insert(updated.end(), &weights_[c.offset], &weights_[c.offset] + c.size);
      update_cell(CellEvidence{&m, &problem(), cells[i].second, total_mean - means[i],
                               std::max(total_variance - variances[i], 0.0)},
                  &updated[first], &layout_->values[c.offset], c.size);
    }
    std::size_t next = 0;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const Layout::Cell& c = cell(cells[i].first);
      if (c.offset < 0) continue;
      replace(c, &updated[next]);
      next += static_cast<std::size_t>(c.size);
    }
  }

  void update(const Layout::Cell& c, const CellEvidence& evidence) {
    double* w = &weights_[c.offset];
    const double* v = &layout_->values[c.offset];
    const double before = cell_variance(w, v, c.size);
    update_cell(evidence, w, v, c.size);
    // Rounding could take the running sum a hair below 0 once every cell is known.
    total_ = std::max(total_ + cell_variance(w, v, c.size) - before, 0.0);
  }

  void replace(const Layout::Cell& c, const double* weights) {
    double* w = &weights_[c.offset];
    const double* v = &layout_->values[c.offset];
    const double before = cell_variance(w, v, c.size);
    std::copy(weights, weights + c.size, w);
    total_ = std::max(total_ + cell_variance(w, v, c.size) - before, 0.0);
  }

  std::shared_ptr<const Layout> layout_;
  std::vector<double> weights_;
  double total_;
};

// The prior of location v over its `support`: uniform, or the problem's value_prior (normalised).
std::vector<double> prior_weights(const FieldProblem& problem, int v, std::span<const double> support,
                                  bool problem_prior) {
  const auto& values = aippms::require_problem_interface<aippms::DiscreteField>(problem, plugin_name);
  std::vector<double> weights(support.size(), 1.0 / static_cast<double>(support.size()));
  if (!problem_prior) return weights;
  const std::span<const double> prior = values.value_prior(v);
  if (prior.size() != support.size())
    throw aippms::UsageError(fmt::format("{}: problem '{}' states no value prior (prior = problem needs one)",
                                         plugin_name, problem.name()));
  double total = 0.0;
  for (double p : prior) total += p;
  for (std::size_t j = 0; j < prior.size(); ++j) weights[j] = prior[j] / total;
  return weights;
}

std::shared_ptr<const Layout> build_layout(const FieldProblem& problem, bool problem_prior) {
  const auto& values = aippms::require_problem_interface<aippms::DiscreteField>(problem, plugin_name);
  auto layout = std::make_shared<Layout>();
  const int n = problem.graph().size();
  layout->cells.resize(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) {
    const std::span<const double> support = values.value_support(v);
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
    const std::vector<double> prior = prior_weights(problem, v, support, problem_prior);
    layout->initial.insert(layout->initial.end(), prior.begin(), prior.end());
    layout->initial_total += cell_variance(&layout->initial[c.offset], &layout->values[c.offset], c.size);
  }
  return layout;
}

// The plugin's settings: each field's initializer is its parameter's default.
struct Settings {
  std::string prior = "uniform";  // uniform | problem
};

class DiscreteBeliefModel final : public aippms::BeliefModel {
 public:
  explicit DiscreteBeliefModel(bool problem_prior) : problem_prior_(problem_prior) {}

  std::shared_ptr<const aippms::Belief> initial_belief(std::shared_ptr<const aippms::Problem> problem,
                                                      aippms::Rng& /*rng*/) const override {
    auto field = aippms::require_field_problem(problem, plugin_name);
    auto layout = layouts_.get(field, [&](const FieldProblem& p) { return build_layout(p, problem_prior_); });
    return std::make_shared<DiscreteBelief>(field, field->initial_agent(), layout, layout->initial,
                                            layout->initial_total);
  }

 private:
  bool problem_prior_;
  mutable aippms::LastProblemCache<FieldProblem, Layout> layouts_;  // one layout per problem instance
};

// The parameters, each bound to its field of Settings (core/settings_schema.hpp).
void bind_parameters(aippms::SettingsSchema<Settings>& s) {
  s.bind_choice("prior", &Settings::prior, {"uniform", "problem"},
                "each location's prior: uniform over its values, or the problem's own prior "
                "(DiscreteField::value_prior; the rover's exact marginal)");
}

aippms::PluginDescriptor describe() {
  return aippms::belief_descriptor(
      plugin_name, "discrete belief: an independent distribution over each location's value support (Bayes per cell)",
      bind_parameters, aippms::Requirements{.field_problem = true, .discrete_field = true}, /*field_belief=*/true,
      [](const Settings& s) { return std::make_shared<DiscreteBeliefModel>(s.prior == "problem"); });
}

}  // namespace

AIPPMS_PLUGIN(describe)
