#pragma once
// The `gcb` rollout policy (generalised cost-benefit, Choudhury et al. 2020), header-only so that the
// tests can check its utilities exactly (tests/plugins/gcb_test.cpp); gcb_rollout.cpp registers it.
//
// For every feasible action a of the belief's agent:
//   cost(a)    = problem.field.action_cost(agent, a), at least min_cost (a zero-cost action would divide by 0);
//   utility(a) = lambda * problem.mdp.expected_reward(belief, a) for actions that collect reward (the problem
//                returns a value), otherwise the expected information gain: with maxprob(b, v) the largest
//                probability the belief b gives location v's value,
//                  gain = avg_v maxprob(b', v) - avg_v maxprob(b, v)
//                for b' = b updated with ONE observation simulated from b: the values the action reads
//                (problem.mdp.observed_locations) are drawn jointly from b (sample_field, then
//                field_from_sample), put into a scratch state whose other locations hold NaN, and
//                problem.field.step() makes the observation.
// and a is drawn with probability proportional to exp(utility(a) / cost(a)).
//
// maxprob(b, v): the largest entry of b.probabilities(v) when the belief has per-location probabilities
// (then only the observed locations can change, so the sum runs over those alone, still divided by the
// total number of locations); otherwise (the GP) the largest of the Gaussian densities N(s; mean(v),
// variance(v)) over the support values s of v, normalised over the support (a single-value support gives 1),
// summed over every location, with avg maxprob(b) computed once per call.
//
// Scratch storage is thread_local: the policy object is const and may serve several threads.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/random.hpp"

namespace aippms::gcb {

// The problem as GCB reads it: a field problem with its belief-MDP model (the locations an action reads,
// expected rewards) and its discrete values (maxprob). Implicit, so a field problem can be passed where
// one is expected; a UsageError if the problem lacks either interface.
struct GcbProblem {
  GcbProblem(const FieldProblem& problem)  // NOLINT(google-explicit-constructor)
      : field(problem),
        mdp(require_problem_interface<BeliefMdpModel>(problem, "gcb")),
        values(require_problem_interface<DiscreteField>(problem, "gcb")) {}
  const FieldProblem& field;
  const BeliefMdpModel& mdp;
  const DiscreteField& values;
};

// Costs below this count as this (no division by zero for a free action).
constexpr double min_cost = 1e-6;
// The smallest variance a Gaussian maxprob uses (an exactly known GP location has ~1e-9).
constexpr double min_variance = 1e-12;

// Whether a support is evenly spaced (ascending), remembered for the last support seen: problems hand out
// one span for many locations (the rover the same one for all), so a pass over the locations checks the
// spacing once. Local to one pass, so a pointer cannot outlive its problem.
struct SupportShape {
  const double* data = nullptr;
  std::size_t size = 0;
  bool even = false;
  double spacing = 0.0;

  void look_at(std::span<const double> support) {
    if (support.data() == data && support.size() == size) return;
    data = support.data();
    size = support.size();
    const std::size_t k = support.size();
    spacing = k > 1 ? (support[k - 1] - support[0]) / static_cast<double>(k - 1) : 0.0;
    even = spacing > 0.0 && std::isfinite(spacing);
    for (std::size_t i = 1; i < k && even; ++i) even = std::abs(support[i] - support[i - 1] - spacing) <= 1e-9 * spacing;
  }
};

// maxprob(b, v) from the belief's Gaussian marginal at v, normalised over the problem's support of v.
// The densities are taken relative to the largest one (at the support value closest to the mean), so
// nothing underflows to 0/0 and the largest normalised density is 1 / sum. This runs for every location
// of every simulated belief, so an evenly spaced support (the rover's k / beta) gets its weights by the
// geometric recurrence of Gaussian weights on a lattice: three exp() per location instead of one per value.
inline double gaussian_max_probability(const GcbProblem& problem, const FieldBelief& belief, int v,
                                       SupportShape& shape) {
  const std::span<const double> support = problem.values.value_support(v);
  const std::size_t k = support.size();
  if (k <= 1) return 1.0;
  const double mu = belief.mean(v);
  if (!std::isfinite(mu)) return 1.0 / static_cast<double>(k);
  const double variance = std::max(belief.variance(v), min_variance);
  const double scale = -0.5 / variance;
  shape.look_at(support);
  double sum = 1.0;
  if (shape.even) {
    const double h = shape.spacing;
    const double position = std::clamp((mu - support[0]) / h, 0.0, static_cast<double>(k - 1));
    const auto nearest = static_cast<std::size_t>(std::lround(position));
    // w(j+1) / w(j) = exp(scale ((d + h)^2 - d^2)) with d = s_j - mu, and each ratio is the previous one
    // times exp(2 scale h^2); going outwards from the nearest value every ratio is at most 1.
    const double d = support[nearest] - mu;
    const double step = std::exp(2.0 * scale * h * h);
    double w = 1.0, ratio = std::exp(scale * (2.0 * d * h + h * h));
    for (std::size_t i = nearest + 1; i < k && w > 0.0; ++i) {
      w *= ratio;
      sum += w;
      ratio *= step;
    }
    w = 1.0;
    ratio = std::exp(scale * (h * h - 2.0 * d * h));
    for (std::size_t i = nearest; i-- > 0 && w > 0.0;) {
      w *= ratio;
      sum += w;
      ratio *= step;
    }
    return 1.0 / sum;
  }
  std::size_t nearest = 0;
  double closest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < k; ++i) {
    const double d2 = (support[i] - mu) * (support[i] - mu);
    if (d2 < closest) {
      closest = d2;
      nearest = i;
    }
  }
  for (std::size_t i = 0; i < k; ++i)
    if (i != nearest) sum += std::exp(scale * ((support[i] - mu) * (support[i] - mu) - closest));
  return 1.0 / sum;
}

inline double max_probability(const GcbProblem& problem, const FieldBelief& belief, int v, SupportShape& shape) {
  const std::span<const double> p = belief.probabilities(v);
  if (p.empty()) return gaussian_max_probability(problem, belief, v, shape);
  return *std::max_element(p.begin(), p.end());
}
inline double max_probability(const GcbProblem& problem, const FieldBelief& belief, int v) {
  SupportShape shape;
  return max_probability(problem, belief, v, shape);
}

// True if every location has a per-location distribution (a discrete belief).
inline bool has_probabilities(const FieldBelief& belief, int locations) {
  for (int v = 0; v < locations; ++v)
    if (belief.probabilities(v).empty()) return false;
  return true;
}

// avg_v maxprob(b, v) over all locations.
inline double average_max_probability(const GcbProblem& problem, const FieldBelief& belief) {
  const int n = problem.field.graph().size();
  SupportShape shape;
  double sum = 0.0;
  for (int v = 0; v < n; ++v) sum += max_probability(problem, belief, v, shape);
  return n > 0 ? sum / n : 0.0;
}

// What one call computes once and every action's gain reuses.
struct BeliefSummary {
  bool discrete = false;       // the belief has probabilities: sum over the observed locations only
  double average_max = 0.0;    // avg maxprob(b), for a belief without probabilities
};

inline BeliefSummary summarise(const GcbProblem& problem, const FieldBelief& belief) {
  BeliefSummary s;
  s.discrete = has_probabilities(belief, problem.field.graph().size());
  if (!s.discrete) s.average_max = average_max_probability(problem, belief);
  return s;
}

// The expected information gain of `action` from one observation simulated from the belief.
inline double information_gain(const GcbProblem& problem, const FieldBelief& belief, Action action, Rng& rng,
                               const BeliefSummary& summary) {
  struct Scratch {
    std::vector<int> locations;
    std::vector<int> distinct;
    std::vector<double> values;
    FieldState state;
    FieldObservation observation;
  };
  thread_local Scratch scratch;
  const int n = problem.field.graph().size();
  if (n == 0) return 0.0;
  const AgentState& agent = belief.agent();
  problem.mdp.observed_locations(agent, action, scratch.locations);
  // An action that reads no hidden value yields no measurement: the belief cannot change.
  if (scratch.locations.empty()) return 0.0;

  const std::size_t k = scratch.locations.size();
  scratch.values.resize(k);
  belief.sample_field(scratch.locations, rng, scratch.values);
  problem.field.field_from_sample(scratch.locations, scratch.values);
  FieldState& state = scratch.state;
  state.agent = agent;  // copy-assignment reuses `collected`'s storage
  state.field.assign(static_cast<std::size_t>(n), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < k; ++i) state.field[static_cast<std::size_t>(scratch.locations[i])] = scratch.values[i];
  problem.field.step(state, action, rng, scratch.observation);
  const std::shared_ptr<const Belief> next_pointer = belief.update(action, scratch.observation, rng);
  const FieldBelief& next = as_field_belief(*next_pointer);

  if (!summary.discrete) return average_max_probability(problem, next) - summary.average_max;
  // Per-location distributions: only the observed locations changed (each counted once).
  scratch.distinct.assign(scratch.locations.begin(), scratch.locations.end());
  if (k > 1) {
    std::sort(scratch.distinct.begin(), scratch.distinct.end());
    scratch.distinct.erase(std::unique(scratch.distinct.begin(), scratch.distinct.end()), scratch.distinct.end());
  }
  double change = 0.0;
  for (int v : scratch.distinct) change += max_probability(problem, next, v) - max_probability(problem, belief, v);
  return change / n;
}

// utility(a) / cost(a) for one action.
inline double exponent(const GcbProblem& problem, const FieldBelief& belief, Action action, double lambda, Rng& rng,
                       const BeliefSummary& summary) {
  double cost = problem.field.action_cost(belief.agent(), action);
  if (!(cost >= min_cost)) cost = min_cost;  // also catches NaN
  const std::optional<double> reward = problem.mdp.expected_reward(belief, action);
  const double utility = reward ? lambda * *reward : information_gain(problem, belief, action, rng, summary);
  return utility / cost;
}

// The exponents of every feasible action (`actions` gets the feasible actions, `exponents` one per action).
inline void exponents(const GcbProblem& problem, const FieldBelief& belief, double lambda, Rng& rng,
                      std::vector<Action>& actions, std::vector<double>& out) {
  problem.field.feasible_actions(belief.agent(), actions);
  out.resize(actions.size());
  if (actions.empty()) return;
  const BeliefSummary summary = summarise(problem, belief);
  for (std::size_t i = 0; i < actions.size(); ++i) out[i] = exponent(problem, belief, actions[i], lambda, rng, summary);
}

// Turns exponents into weights exp(e - max e) in place. A NaN exponent gets weight 0; if some exponent is
// +inf, those share the whole weight; if every one is -inf or NaN, all weigh the same.
inline void softmax_weights(std::span<double> values) {
  double top = -std::numeric_limits<double>::infinity();
  for (double e : values)
    if (e > top) top = e;  // NaN never compares greater
  if (top == -std::numeric_limits<double>::infinity()) {
    std::fill(values.begin(), values.end(), 1.0);
    return;
  }
  if (top == std::numeric_limits<double>::infinity()) {
    for (double& e : values) e = e == top ? 1.0 : 0.0;
    return;
  }
  for (double& e : values) e = std::isnan(e) ? 0.0 : std::exp(e - top);
}

class GcbPolicy final : public RolloutPolicy {
 public:
  explicit GcbPolicy(double lambda) : lambda_(lambda) {}
  double lambda() const { return lambda_; }

  Action action(const RolloutInput& input, Rng& rng) const override {
    const auto* problem = dynamic_cast<const FieldProblem*>(&input.problem);
    const auto* belief = input.belief ? dynamic_cast<const FieldBelief*>(input.belief) : nullptr;
    if (!problem || !belief) throw UsageError("gcb needs a field problem and a belief carried along the rollout");
    thread_local std::vector<Action> actions;
    thread_local std::vector<double> weights;
    exponents(*problem, *belief, lambda_, rng, actions, weights);
    if (actions.empty()) return no_action;
    softmax_weights(weights);
    const int chosen = rng.categorical(weights);
    return actions[static_cast<std::size_t>(std::max(chosen, 0))];
  }
  bool needs_belief() const override { return true; }

 private:
  double lambda_;
};

}  // namespace aippms::gcb
