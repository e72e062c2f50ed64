#include "aippms/field.hpp"

#include <cmath>
#include <fmt/format.h>

#include "aippms/error.hpp"

namespace aippms {

double Problem::observation_likelihood(const State&, Action, const State&, const Observation&) const {
  throw Error(fmt::format("problem '{}' does not define an observation likelihood", name()));
}

ParamSpec planner_model_parameter() {
  return ParamSpec::choice("planner_model", "belief", {"belief", "oracle"},
                           "where the planner's simulated observations come from: belief = sampled from the belief "
                           "(honest); oracle = the true world, as the reference code does (for comparison only)");
}

std::string Planner::tree_json() const {
  throw Error("this solver does not export its search tree");
}

double measurement_likelihood(const Measurement& m, double value) {
  switch (m.model) {
    case SensorModel::exact: return std::abs(m.reading - value) <= 1e-9 ? 1.0 : 0.0;
    case SensorModel::gaussian: {
      const double d = m.reading - value;
      return std::exp(-0.5 * d * d / m.parameter) / std::sqrt(2.0 * M_PI * m.parameter);
    }
    case SensorModel::binary_flip: return (m.reading > 0.5) == (value > 0.5) ? m.parameter : 1.0 - m.parameter;
  }
  return 0.0;
}

double gaussian_noise_variance(const Measurement& m) {
  switch (m.model) {
    case SensorModel::exact: return exact_noise_variance;
    case SensorModel::gaussian: return m.parameter;
    case SensorModel::binary_flip: return std::max(1.0 - m.parameter, exact_noise_variance);
  }
  return exact_noise_variance;
}

std::size_t FieldObservation::hash() const {
  std::size_t h = std::hash<int>{}(location);
  auto mix = [&h](std::size_t v) { h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2); };
  for (const auto& m : measurements) {
    mix(std::hash<int>{}(m.location));
    mix(std::hash<double>{}(m.reading));
  }
  return h;
}

bool FieldObservation::equals(const Observation& other) const {
  const auto* o = dynamic_cast<const FieldObservation*>(&other);
  if (!o || o->location != location || o->measurements.size() != measurements.size()) return false;
  for (std::size_t i = 0; i < measurements.size(); ++i) {
    const auto& a = measurements[i];
    const auto& b = o->measurements[i];
    if (a.location != b.location || a.reading != b.reading || a.model != b.model || a.parameter != b.parameter)
      return false;
  }
  return true;
}

FieldProblem::FieldProblem(LocationGraph graph, int start, int goal, double budget, BudgetRule rule)
    : graph_(std::move(graph)), start_(start), goal_(goal), budget_(budget), rule_(rule) {
  if (start < 0 || start >= graph_.size() || goal < 0 || goal >= graph_.size())
    throw UsageError("the start and goal must be locations of the graph");
  goal_distances_ = graph_.distances_to(goal_);
}

AgentState FieldProblem::initial_agent() const {
  AgentState agent;
  agent.location = start_;
  return agent;
}

bool FieldProblem::is_terminal(const AgentState& agent) const {
  thread_local std::vector<Action> scratch;
  feasible_actions(agent, scratch);
  return scratch.empty();
}

void FieldProblem::actions(const State& state, std::vector<Action>& out) const {
  feasible_actions(as_field_state(state).agent, out);
}

bool FieldProblem::is_terminal(const State& state) const { return is_terminal(as_field_state(state).agent); }

const FieldState& as_field_state(const State& state) {
  // static_cast on the hot path: every state a field problem sees was made by a field problem or belief.
  return static_cast<const FieldState&>(state);
}
FieldState& as_field_state(State& state) { return static_cast<FieldState&>(state); }
const FieldObservation& as_field_observation(const Observation& observation) {
  return static_cast<const FieldObservation&>(observation);
}
FieldObservation& as_field_observation(Observation& observation) {
  return static_cast<FieldObservation&>(observation);
}
const FieldBelief& as_field_belief(const Belief& belief) {
  const auto* field = dynamic_cast<const FieldBelief*>(&belief);
  if (!field) throw UsageError("this solver needs a field belief (a belief over a location graph's field)");
  return *field;
}

std::unique_ptr<State> FieldBelief::sample(Rng& rng) const {
  auto state = std::make_unique<FieldState>();
  state->agent = agent_;
  const int n = problem_->graph().size();
  state->field.resize(n);
  thread_local std::vector<int> all;
  all.resize(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  sample_field(all, rng, state->field);
  problem_->field_from_sample(all, state->field);
  return state;
}

std::shared_ptr<const Belief> FieldBelief::update(Action action, const Observation& observation) const {
  const auto& field_observation = as_field_observation(observation);
  return conditioned(problem_->next_agent(agent_, action, field_observation), field_observation.measurements);
}

std::shared_ptr<const FieldProblem> require_field_problem(const std::shared_ptr<const Problem>& problem,
                                                          const std::string& belief_name) {
  auto field = std::dynamic_pointer_cast<const FieldProblem>(problem);
  if (!field)
    throw UsageError(fmt::format("belief '{}' needs a field problem (location graph + hidden field); '{}' is not one",
                                 belief_name, problem->name()));
  return field;
}

}  // namespace aippms
