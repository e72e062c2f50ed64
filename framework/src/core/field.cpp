#include "aippms/core/field.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/core/latent_field.hpp"

namespace aippms {

double Problem::observation_likelihood(const State&, Action, const State&, const Observation&) const {
  throw Error(fmt::format("problem '{}' does not define an observation likelihood", name()));
}

void require_feasible(const Problem& problem, Action action, const std::vector<Action>& feasible) {
  if (std::find(feasible.begin(), feasible.end(), action) != feasible.end()) return;
  std::string names;
  for (Action a : feasible) names += (names.empty() ? "" : ", ") + problem.action_name(a);
  const std::string what = action >= 0 && action < problem.action_count()
                               ? fmt::format("'{}'", problem.action_name(action))
                               : std::to_string(action);
  throw UsageError(fmt::format("action {} is not feasible here (feasible: {})", what, names.empty() ? "none" : names));
}

// ---- LatentFieldModel ----

// Defined here so that its type information lives in the framework library and a dynamic_cast in one
// plugin recognises the model of a problem from another.
LatentFieldModel::~LatentFieldModel() = default;

const LatentFieldModel* latent_field_model(const FieldProblem& problem) {
  return dynamic_cast<const LatentFieldModel*>(&problem);
}

// ---- MeasurementTerms ----

bool MeasurementTerms::operator==(const MeasurementTerms& other) const {
  return size_ == other.size_ && std::equal(begin(), end(), other.begin());
}

// ---- Measurements ----

double SensorNoise::gaussian_variance() const {
  switch (kind) {
    case NoiseKind::exact: return exact_noise_variance;
    case NoiseKind::gaussian: return variance;
    case NoiseKind::problem: return std::max(variance, exact_noise_variance);
  }
  return exact_noise_variance;
}

double Measurement::value_of(std::span<const double> field) const {
  double value = 0.0;
  for (const auto& t : terms) value += t.weight * field[static_cast<std::size_t>(t.location)];
  return value;
}

void check_measurement(const Measurement& m, int location_count, const std::string& plugin) {
  if (m.terms.empty()) throw Error(fmt::format("{}: a measurement must have at least one (location, weight) term", plugin));
  for (const auto& t : m.terms) {
    if (t.location < 0 || t.location >= location_count)
      throw Error(fmt::format("{}: a measurement term reads location {}, outside [0, {})", plugin, t.location,
                              location_count));
    if (!std::isfinite(t.weight))
      throw Error(fmt::format("{}: a measurement term at location {} has a weight that is not finite", plugin, t.location));
  }
  if (!std::isfinite(m.reading)) throw Error(fmt::format("{}: a measurement reading is not finite", plugin));
  if (!(m.noise.variance >= 0.0) || !std::isfinite(m.noise.variance))
    throw Error(fmt::format("{}: a measurement's noise variance must be a finite number >= 0, got {}", plugin,
                            m.noise.variance));
}

std::size_t FieldObservation::hash() const {
  std::size_t h = std::hash<int>{}(location);
  auto mix = [&h](std::size_t v) { h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2); };
  for (const auto& m : measurements) {
    mix(std::hash<int>{}(m.location()));
    mix(std::hash<double>{}(m.reading));
  }
  return h;
}

bool FieldObservation::equals(const Observation& other) const {
  const auto* o = dynamic_cast<const FieldObservation*>(&other);
  return o && o->location == location && o->measurements == measurements;
}

FieldProblem::FieldProblem(LocationGraph graph, int start, int goal, double budget, BudgetRule rule)
    : graph_(std::move(graph)), start_(start), goal_(goal), budget_(budget), rule_(rule) {
  if (start < 0 || start >= graph_.size() || goal < 0 || goal >= graph_.size())
    throw UsageError("the start and goal must be locations of the graph");
  goal_distances_ = graph_.distances_to(goal_);
}

double FieldProblem::sensor_likelihood(const Measurement& measurement, double) const {
  throw Error(fmt::format("problem '{}' has a measurement of its own noise model (sensor {}) but defines no "
                          "sensor_likelihood", name(), measurement.sensor));
}

double FieldProblem::reading_likelihood(const Measurement& m, double value) const {
  switch (m.noise.kind) {
    case NoiseKind::exact: return std::abs(m.reading - value) <= 1e-9 ? 1.0 : 0.0;
    case NoiseKind::gaussian: {
      const double d = m.reading - value;
      if (!(m.noise.variance > 0.0)) return std::abs(d) <= 1e-9 ? 1.0 : 0.0;
      return std::exp(-0.5 * d * d / m.noise.variance) / std::sqrt(2.0 * M_PI * m.noise.variance);
    }
    case NoiseKind::problem: return sensor_likelihood(m, value);
  }
  return 0.0;
}

double FieldProblem::measurements_likelihood(std::span<const Measurement> measurements,
                                             std::span<const double> field) const {
  double likelihood = 1.0;
  for (const auto& m : measurements) likelihood *= reading_likelihood(m, m.value_of(field));
  return likelihood;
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

std::shared_ptr<const Belief> FieldBelief::update(Action action, const Observation& observation, Rng&) const {
  const auto& field_observation = as_field_observation(observation);
  AgentState next = agent_;
  problem_->advance(next, action, field_observation);
  return conditioned(std::move(next), field_observation.measurements);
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
