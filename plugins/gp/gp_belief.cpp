// `gp`: the Gaussian-process field belief (the paper's belief for MCTS-DPW).
//
// The field is a GP over the location graph's vertices: query point i is vertex i at
// problem.graph().coordinates(i). Every measurement is a linear functional of the field (a point reading,
// or a footprint's weighted average) and enters exactly, with the noise variance its SensorNoise gives
// a GP (Gaussian: as is; exact: the 1e-9 jitter; a problem's own sensor: the Gaussian approximation the
// problem declares, such as ISRS's 1 - p for a binary reading that is right with probability p).
//
// The prior (kernel, length scale, constant mean) is the problem's suggested_gp_prior() unless the
// parameters override it. It is built once per problem instance and shared by every belief of a trial;
// a belief holds a GaussianProcessPosterior, whose copy shares the measurement rows (and the anchor
// the posterior computes new rows from), so conditioned() costs one allocation for the belief, the
// posterior's two n-vectors and one row per measurement.
//
// On grids of more than 10000 cells (conditioning = auto) or on request (local), the belief is a
// LocalGaussianProcessPosterior instead: each measurement's row kept within `cutoff` length scales, so a
// transition costs the same whatever the map's size (local_gaussian_process.hpp has the error bound).
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>
#include <variant>

#include <Eigen/Core>
#include <fmt/format.h>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/gp/gaussian_process.hpp"
#include "aippms/gp/local_gaussian_process.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_cache.hpp"
#include "aippms/core/settings_descriptors.hpp"

namespace {

using aippms::AgentState;
using aippms::FieldBelief;
using aippms::FieldProblem;
using aippms::GaussianProcessPosterior;
using aippms::GaussianProcessPrior;
using aippms::LocalGaussianProcessPosterior;
using aippms::Measurement;

constexpr const char* plugin_name = "gp";
constexpr const char* use_problem = "problem";

// Posterior: GaussianProcessPosterior (exact) or LocalGaussianProcessPosterior (local conditioning).
template <class Posterior>
class GpBelief final : public FieldBelief {
 public:
  GpBelief(std::shared_ptr<const FieldProblem> problem, AgentState agent, Posterior posterior)
      : FieldBelief(std::move(problem), std::move(agent)), posterior_(std::move(posterior)) {}

  const Posterior& posterior() const { return posterior_; }

  double mean(int location) const override { return posterior_.mean(location); }
  double variance(int location) const override { return posterior_.variance(location); }
  double total_variance() const override { return posterior_.trace(); }
  void sample_field(std::span<const int> locations, aippms::Rng& rng, std::span<double> out) const override {
    posterior_.sample(locations, rng, out);
  }
  std::shared_ptr<const FieldBelief> conditioned(AgentState next_agent,
                                                 std::span<const Measurement> measurements) const override {
    // The first measurement makes the child's posterior from this one (a row this posterior serves, which
    // is what lets a planner's root anchor itself: see gaussian_process.hpp); the rest condition the
    // child in place. This belief is left as it was.
    // The terms in the GP's type: on the stack for the few a reading has, on the heap past that.
    std::array<aippms::LinearTerm, 8> few;
    std::vector<aippms::LinearTerm> many;
    auto terms_of = [&](const Measurement& m) -> std::span<const aippms::LinearTerm> {
      aippms::LinearTerm* out = few.data();
      if (m.terms.size() > few.size()) {
        many.resize(m.terms.size());
        out = many.data();
      }
      std::size_t k = 0;
      for (const auto& t : m.terms) out[k++] = {t.location, t.weight};
      return {out, k};
    };
    if (measurements.empty())
      return std::make_shared<GpBelief>(problem_pointer(), std::move(next_agent), posterior_);
    const Measurement& first = measurements.front();
    auto child = std::make_shared<GpBelief>(problem_pointer(), std::move(next_agent),
                                            posterior_.conditioned(terms_of(first), first.reading,
                                                                   first.noise.gaussian_variance()));
    for (const Measurement& m : measurements.subspan(1))
      child->posterior_.condition(terms_of(m), m.reading, m.noise.gaussian_variance());
    return child;
  }

 private:
  Posterior posterior_;
};

// The parameters as given: empty optionals mean "what the problem suggests".
struct GpSettings {
  std::optional<aippms::KernelKind> kernel;
  std::optional<double> length_scale;
  std::optional<double> prior_mean;
  std::string conditioning = "auto";  // auto, exact or local
  double cutoff = LocalGaussianProcessPosterior::default_cutoff;
};

aippms::KernelKind kernel_kind(const std::string& name, const std::string& source) {
  if (name == "squared_exponential") return aippms::KernelKind::squared_exponential;
  if (name == "matern52") return aippms::KernelKind::matern52;
  throw aippms::UsageError(fmt::format("{}: kernel '{}' ({}) is not known: expected squared_exponential or matern52",
                                       plugin_name, name, source));
}

// "problem" or a number (the ParamSpec has checked the text already; this guards direct construction).
std::optional<double> number_or_problem(const aippms::ParamValues& values, const std::string& key) {
  const aippms::ParamValue& value = values.get(key);
  if (const auto* d = std::get_if<double>(&value)) return *d;
  if (const auto* i = std::get_if<std::int64_t>(&value)) return static_cast<double>(*i);
  const std::string& text = values.text(key);
  if (text == use_problem) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size())
    throw aippms::UsageError(
        fmt::format("{}: parameter '{}' = '{}' is not allowed: expected problem or a number", plugin_name, key, text));
  return v;
}

class GpBeliefModel final : public aippms::BeliefModel {
 public:
  explicit GpBeliefModel(GpSettings settings) : settings_(settings) {}

  std::shared_ptr<const aippms::Belief> initial_belief(std::shared_ptr<const aippms::Problem> problem,
                                                      aippms::Rng& /*rng*/) const override {
    auto field = aippms::require_field_problem(problem, plugin_name);
    auto prior = priors_.get(field, [&](const FieldProblem& p) { return build_prior(p); });
    if (local_for(*prior, *field))
      return std::make_shared<GpBelief<LocalGaussianProcessPosterior>>(
          field, field->initial_agent(), LocalGaussianProcessPosterior(std::move(prior), settings_.cutoff));
    return std::make_shared<GpBelief<GaussianProcessPosterior>>(field, field->initial_agent(),
                                                                GaussianProcessPosterior(std::move(prior)));
  }

 // auto: local on lattices of more than 100 x 100 cells. Up to there the exact posterior with anchors
  // plans as fast (BM_MctsDpwRoverScale, CPU ms/step: 50 x 50 exact 2.2, local 16; 100 x 100 exact 7.6,
  // local 8.6); beyond it its memory grows with n times the measurements.
  static constexpr int local_above_points = 10000;

 private:
  bool local_for(const GaussianProcessPrior& prior, const FieldProblem& problem) const {
    if (settings_.conditioning == "exact") return false;
    if (settings_.conditioning == "local") {
      if (!prior.is_grid())
        throw aippms::UsageError(fmt::format("{}: conditioning = local needs a grid problem; problem '{}' is not a "
                                             "regular grid (use conditioning = exact)",
                                             plugin_name, problem.name()));
      return true;
    }
    return prior.is_grid() && prior.size() > local_above_points;
  }

  std::shared_ptr<const GaussianProcessPrior> build_prior(const FieldProblem& problem) const {
    const aippms::GaussianProcessSuggestion suggestion = problem.suggested_gp_prior();
    aippms::KernelSpec kernel;
    kernel.kind = settings_.kernel ? *settings_.kernel
                                   : kernel_kind(suggestion.kernel, "suggested by problem '" + problem.name() + "'");
    kernel.length_scale = settings_.length_scale.value_or(suggestion.length_scale);
    const double prior_mean = settings_.prior_mean.value_or(suggestion.prior_mean);

    const aippms::LocationGraph& graph = problem.graph();
    Eigen::MatrixX2d points(graph.size(), 2);
    for (int i = 0; i < graph.size(); ++i) {
      const aippms::Point2 p = graph.coordinates(i);
      points(i, 0) = p.x;
      points(i, 1) = p.y;
    }
    try {
      return std::make_shared<const GaussianProcessPrior>(std::move(points), kernel, prior_mean);
    } catch (const aippms::UsageError& e) {
      // A problem may suggest what the parameters would have refused (a length scale of 0, say).
      throw aippms::UsageError(fmt::format("{} on problem '{}': {}", plugin_name, problem.name(), e.what()));
    }
  }

  GpSettings settings_;
  mutable aippms::LastProblemCache<FieldProblem, GaussianProcessPrior> priors_;  // one prior per problem instance
};

aippms::ParamSpec problem_or_number(std::string name, std::string help, double min, double max) {
  aippms::ParamSpec spec = aippms::ParamSpec::text(std::move(name), use_problem, std::move(help));
  spec.words = {use_problem};
  spec.words_or_integer = false;  // any real number, not only integers
  spec.min = min;
  spec.max = max;
  return spec;
}

// The ranges the core's GP prior accepts (gaussian_process.cpp), declared here so that a value outside
// them is refused with the parameter's name before any trial, rather than by every trial's prior: a
// length scale whose square underflows makes the kernel 0/0, a mean past 1e150 makes readings' squared
// deviations overflow.
constexpr double min_length_scale = 1e-150, max_length_scale = 1e150, max_prior_mean = 1e150;

// What a trial's gp belief holds at its peak, estimated before the run (PluginDescriptor::belief_bytes):
// GaussianProcessPosterior (exact) or LocalGaussianProcessPosterior (local) for n locations after
// `load.readings` real measurements, while a planner's tree holds `load.tree_beliefs` beliefs
// `load.depth` steps deep at most.
double memory_bytes(const aippms::ParamValues& values, const aippms::FieldProblem& field,
                    const aippms::BeliefLoad& load) {
  using aippms::GaussianProcessPrior;
  const aippms::LocationGraph& graph = field.graph();
  const double n = graph.size();
  const std::string& conditioning = values.text("conditioning");
  const bool local = conditioning == "local" ||
                     (conditioning == "auto" && graph.is_grid() && graph.size() > GpBeliefModel::local_above_points);
  const double vector = 8.0 * n;  // the means, the variances, or an exact row
  // The lattice table (k by index offset) of a grid; K itself for up to 2048 points (built on first use).
  double bytes = graph.is_grid() ? 2.0 * vector : 0.0;
  if (n <= GaussianProcessPrior::max_stored_points) bytes += 8.0 * n * n;
  if (!local) {
    // A row per reading; per tree belief its means, variances and row (freed beliefs' vectors wait on
    // the shelves for the next step's, so they count once); above 2048 points the anchors' caches, a
    // row per location the tree measures (within `depth` moves of the root on a grid) for two anchors.
    bytes += load.readings * vector + 2.0 * vector + load.tree_beliefs * 3.0 * vector;
    if (n > GaussianProcessPrior::reference_order_max_points) {
      const double measured =
          graph.is_grid() ? 2.0 * load.depth * load.depth + 2.0 * load.depth + 1.0 : load.tree_beliefs * load.depth;
      bytes += std::min(static_cast<double>(GaussianProcessPrior::default_row_cache_limit),
                        2.0 * std::min(n, measured) * vector);
    }
    return bytes;
  }
  // Local: a window of the cutoff around each reading (its row, and a patch of means and variances for a
  // shared state), bases of means and variances (the prior's, the root's, a fold's), a patch per tree belief.
  const double length_scale = values.text("length_scale") != use_problem ? std::stod(values.text("length_scale"))
                                                                        : field.suggested_gp_prior().length_scale;
  const double reach = std::floor(values.real("cutoff") * length_scale);
  const double side = std::min<double>(graph.is_grid() ? graph.grid_size() : 1.0, 2.0 * reach + 1.0);
  const double window = 8.0 * side * side;
  return bytes + load.readings * 3.0 * window + 3.0 * 2.0 * vector + load.tree_beliefs * 3.0 * window;
}

// The parameters, each bound to its field of GpSettings (core/settings_schema.hpp); kernel, length_scale
// and prior_mean (a word or a number, held as optionals) are read by their own readers.
void bind_parameters(aippms::SettingsSchema<GpSettings>& s) {
  using aippms::ParamSpec;
  using aippms::ParamValues;
  s.add(ParamSpec::choice("kernel", use_problem, {use_problem, "squared_exponential", "matern52"},
                          "GP kernel; problem = the kernel the problem suggests"),
        [](const ParamValues& values, GpSettings& settings) {
          const std::string& kernel = values.text("kernel");
          if (kernel != use_problem) settings.kernel = kernel_kind(kernel, "parameter kernel");
        });
  s.add(problem_or_number("length_scale", "kernel length scale on location coordinates; problem = the problem's",
                          min_length_scale, max_length_scale),
        [](const ParamValues& values, GpSettings& settings) {
          settings.length_scale = number_or_problem(values, "length_scale");
        });
  s.add(problem_or_number("prior_mean", "constant prior mean of the field; problem = the problem's", -max_prior_mean,
                          max_prior_mean),
        [](const ParamValues& values, GpSettings& settings) {
          settings.prior_mean = number_or_problem(values, "prior_mean");
        });
  s.bind_choice("conditioning", &GpSettings::conditioning, {"auto", "exact", "local"},
                "exact: every measurement conditions the whole map; local: only within cutoff length scales of "
                "it (grids only); auto: local on grids of more than 10000 cells");
  s.bind("cutoff", &GpSettings::cutoff,
         "local conditioning's reach, in length scales (squared exponential: the prior "
         "covariance it drops is below exp(-cutoff^2 / 2) of the variance; matern52 "
         "needs about 14 for the default's accuracy)")
      .above(0.0);
}

const GpSettings& checked(const GpSettings& s) {
  // The schema refuses these already; direct construction is checked here too.
  if (!(s.cutoff > 0.0) || !std::isfinite(s.cutoff))
    throw aippms::UsageError(fmt::format("{}: parameter 'cutoff' = {} is not allowed: expected a number > 0",
                                         plugin_name, s.cutoff));
  return s;
}

aippms::PluginDescriptor describe() {
  auto d = aippms::belief_descriptor(
      plugin_name, "Gaussian-process belief over the field at the graph's locations (incremental conditioning)",
      bind_parameters, aippms::Requirements{.field_problem = true}, /*field_belief=*/true,
      [](const GpSettings& s) { return std::make_shared<GpBeliefModel>(checked(s)); });
  d.belief_bytes = memory_bytes;
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
