#pragma once
// The AIPPMS layer: what both problems share, so that any belief model works with any problem.
// A state is the fully observed agent part plus the hidden field (one value per location); an
// observation is the new location plus measurements (location, reading, sensor model).
#include <cmath>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "aippms/location_graph.hpp"
#include "aippms/parameters.hpp"
#include "aippms/pomdp.hpp"

namespace aippms {

// The fully observed part of a state.
struct AgentState {
  int location = 0;
  double spent = 0.0;
  int steps = 0;
  bool left_start = false;
  std::vector<double> collected;  // problem bookkeeping: the rover's drilled sample values, in order
};

class AIPPMS_API FieldState final : public State {
 public:
  AgentState agent;
  // One value per location. A belief-MDP transition fills only the locations the action reads (see
  // FieldProblem::observed_locations); the rest hold NaN.
  std::vector<double> field;
  std::unique_ptr<State> clone() const override { return std::make_unique<FieldState>(*this); }
};

enum class SensorModel : unsigned char {
  exact,        // the true value (a GP treats it as noise variance 1e-9, a jitter)
  gaussian,     // true value + noise of variance `parameter`
  binary_flip,  // a 0/1 reading, correct with probability `parameter`
};
struct Measurement {
  int location = 0;
  double reading = 0.0;
  SensorModel model = SensorModel::exact;
  double parameter = 0.0;  // gaussian: variance; binary_flip: probability of a correct reading
};
// Noise variance used when exact measurements enter a Gaussian process.
constexpr double exact_noise_variance = 1e-9;
// p(reading | true value) for one measurement; exact readings match within 1e-9.
AIPPMS_API double measurement_likelihood(const Measurement& measurement, double value);
// How a measurement enters a Gaussian process: Gaussian noise as is, exact as 1e-9, a binary flip with
// probability p of being right as noise variance 1 - p (the paper's mapping for ISRS).
AIPPMS_API double gaussian_noise_variance(const Measurement& measurement);

class AIPPMS_API FieldObservation final : public Observation {
 public:
  int location = -1;
  std::vector<Measurement> measurements;
  std::unique_ptr<Observation> clone() const override { return std::make_unique<FieldObservation>(*this); }
  std::size_t hash() const override;
  bool equals(const Observation& other) const override;
};

// The GP prior a problem suggests (the `gp` belief uses it unless its own parameters override it).
struct GaussianProcessSuggestion {
  std::string kernel = "squared_exponential";  // or "matern52"
  double length_scale = 1.0;
  double prior_mean = 0.0;
};

class FieldBelief;

// The `planner_model` parameter every field problem declares (belief | oracle); the simulator reads it
// and hands the planner the true world only when it says oracle.
AIPPMS_API ParamSpec planner_model_parameter();

// A multimodal informative path planning problem on a location graph.
class AIPPMS_API FieldProblem : public Problem {
 public:
  FieldProblem(LocationGraph graph, int start, int goal, double budget, BudgetRule rule);

  const LocationGraph& graph() const { return graph_; }
  int start() const { return start_; }
  int goal() const { return goal_; }
  double budget() const { return budget_; }
  BudgetRule budget_rule() const { return rule_; }
  double distance_to_goal(int location) const { return goal_distances_[location]; }
  // The feasibility test: spent + cost + dist(next, goal) against the budget, with this problem's rule.
  bool feasible(const AgentState& agent, double cost, int next_location) const {
    return within_budget(agent.spent, cost, goal_distances_[next_location], budget_, rule_);
  }

  virtual AgentState initial_agent() const;
  virtual void feasible_actions(const AgentState& agent, std::vector<Action>& out) const = 0;
  // Default: no feasible action remains.
  virtual bool is_terminal(const AgentState& agent) const;
  virtual double action_cost(const AgentState& agent, Action action) const = 0;
  // The agent part after `action` produced `observation` (beliefs call this in update()).
  virtual AgentState next_agent(const AgentState& agent, Action action, const FieldObservation& observation) const = 0;
  // The locations whose hidden value step() reads for this action; the belief MDP samples only those.
  virtual void observed_locations(const AgentState& agent, Action action, std::vector<int>& out) const = 0;
  // Maps values sampled from a belief at `locations` onto this problem's field values (ISRS thresholds
  // goodness). Default: the identity.
  virtual void field_from_sample(std::span<const int> /*locations*/, std::span<double> /*values*/) const {}
  // The values a location can hold, for discrete beliefs.
  virtual std::span<const double> value_support(int location) const = 0;
  virtual GaussianProcessSuggestion suggested_gp_prior() const = 0;
  // The belief-dependent reward that MCTS-DPW maximises on the belief MDP.
  virtual double belief_reward(const FieldBelief& before, Action action, const FieldBelief& after) const = 0;
  // The expected true reward of `action` under the belief, for actions that collect reward (drilling,
  // entering a rock cell); nullopt for the others (moves, sensing), whose value is information. GCB
  // rollouts weigh actions by it.
  virtual std::optional<double> expected_reward(const FieldBelief& /*belief*/, Action /*action*/) const {
    return std::nullopt;
  }
  // The field a trial is scored against (its true value per location) for the evaluation GP's RMSE.
  virtual double evaluation_value(const FieldState& world, int location) const { return world.field[location]; }
  // Locations worth marking on a figure of `world`, each with a label ("good rock", "beacon"); the same
  // label for every landmark of one kind. Default: none.
  virtual std::vector<std::pair<int, std::string>> landmarks(const FieldState& /*world*/) const { return {}; }

  // Problem, through the agent part.
  void actions(const State& state, std::vector<Action>& out) const final;
  bool is_terminal(const State& state) const final;
  std::unique_ptr<Observation> make_observation() const final { return std::make_unique<FieldObservation>(); }

 private:
  LocationGraph graph_;
  int start_, goal_;
  double budget_;
  BudgetRule rule_;
  std::vector<double> goal_distances_;
};

AIPPMS_API const FieldState& as_field_state(const State& state);
AIPPMS_API FieldState& as_field_state(State& state);
AIPPMS_API const FieldObservation& as_field_observation(const Observation& observation);
AIPPMS_API FieldObservation& as_field_observation(Observation& observation);

// What a belief model plugin implements for field problems: a belief over the hidden field plus the
// known agent part.
class AIPPMS_API FieldBelief : public Belief {
 public:
  FieldBelief(std::shared_ptr<const FieldProblem> problem, AgentState agent)
      : problem_(std::move(problem)), agent_(std::move(agent)) {}
  const FieldProblem& problem() const { return *problem_; }
  const std::shared_ptr<const FieldProblem>& problem_pointer() const { return problem_; }
  const AgentState& agent() const { return agent_; }

  virtual double mean(int location) const = 0;
  virtual double variance(int location) const = 0;
  // TrSigma: the sum of the marginal variances over all locations.
  virtual double total_variance() const = 0;
  // A joint sample of the field at `locations` (out has the same length), in the belief's own values.
  virtual void sample_field(std::span<const int> locations, Rng& rng, std::span<double> out) const = 0;
  // A new belief with the agent part replaced and the measurements conditioned on; this one is unchanged.
  virtual std::shared_ptr<const FieldBelief> conditioned(AgentState next_agent,
                                                         std::span<const Measurement> measurements) const = 0;
  // For beliefs with a per-location distribution over problem().value_support(location); empty otherwise.
  virtual std::span<const double> probabilities(int /*location*/) const { return {}; }

  // Belief, implemented once for every field belief.
  std::unique_ptr<State> sample(Rng& rng) const override;
  std::shared_ptr<const Belief> update(Action action, const Observation& observation) const override;
  void actions(std::vector<Action>& out) const override { problem_->feasible_actions(agent_, out); }
  bool is_terminal() const override { return problem_->is_terminal(agent_); }

 private:
  std::shared_ptr<const FieldProblem> problem_;
  AgentState agent_;
};

AIPPMS_API const FieldBelief& as_field_belief(const Belief& belief);
// For belief models: the problem as a FieldProblem, or a UsageError naming the belief model.
AIPPMS_API std::shared_ptr<const FieldProblem> require_field_problem(const std::shared_ptr<const Problem>& problem,
                                                                    const std::string& belief_name);

}  // namespace aippms
