#pragma once
// The AIPPMS layer: what both problems share, so that any belief model works with any problem.
// A state is the fully observed agent part plus the hidden field (one value per location); an
// observation is the new location plus measurements, each a linear functional of the field plus noise
// whose model the problem owns (docs/architecture.md, "Sensing").
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "aippms/core/location_graph.hpp"
#include "aippms/core/parameters.hpp"
#include "aippms/core/pomdp.hpp"

namespace aippms {

// The fully observed part of a state.
struct AgentState {
  int location = 0;
  double spent = 0.0;
  int steps = 0;
  // The problem's own bookkeeping (the rover: the values drilled so far; ISRS: whether the agent has left
  // the start). Opaque to the core and to beliefs: only the problem reads it, and only the problem's
  // advance() replaces it. Immutable and shared, so copying an agent state copies a pointer.
  std::shared_ptr<const void> problem_part;
};

class AIPPMS_API FieldState final : public State {
 public:
  AgentState agent;
  // One value per location. A belief-MDP transition fills only the locations the action reads (see
  // BeliefMdpModel::observed_locations); the rest hold NaN.
  std::vector<double> field;
  std::unique_ptr<State> clone() const override { return std::make_unique<FieldState>(*this); }
};

// ---- Sensing: a measurement is a linear functional of the field plus noise ----

// One term of a measurement: `weight` times the field's value at `location`.
struct MeasurementTerm {
  int location = 0;
  double weight = 1.0;
  bool operator==(const MeasurementTerm&) const = default;
};

// The terms of one measurement: a point reading has one, a footprint several. One term lives inline
// (no allocation for point readings, the common case, and a small Measurement: search trees copy
// observations of many readings); more go to the heap.
class AIPPMS_API MeasurementTerms {
 public:
  MeasurementTerms() = default;
  MeasurementTerms(std::initializer_list<MeasurementTerm> terms) {
    for (const auto& t : terms) push_back(t);
  }
  MeasurementTerms(const MeasurementTerms& other) { *this = other; }
  MeasurementTerms& operator=(const MeasurementTerms& other) {
    if (this == &other) return *this;
    first_ = other.first_;
    if (other.heap_) heap_ = std::make_unique<std::vector<MeasurementTerm>>(*other.heap_);
    else heap_.reset();
    size_ = other.size_;
    return *this;
  }
  MeasurementTerms(MeasurementTerms&& other) noexcept { *this = std::move(other); }
  MeasurementTerms& operator=(MeasurementTerms&& other) noexcept {
    if (this == &other) return *this;
    first_ = other.first_;
    heap_ = std::move(other.heap_);
    size_ = other.size_;
    other.size_ = 0;
    return *this;
  }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const MeasurementTerm* begin() const { return data(); }
  const MeasurementTerm* end() const { return data() + size_; }
  const MeasurementTerm& operator[](std::size_t i) const { return data()[i]; }
  void clear() {
    size_ = 0;
    heap_.reset();
  }
  void push_back(MeasurementTerm term) {
    if (size_ == 0) {
      first_ = term;
    } else {
      if (!heap_) heap_ = std::make_unique<std::vector<MeasurementTerm>>(1, first_);
      heap_->push_back(term);
    }
    ++size_;
  }
  bool operator==(const MeasurementTerms& other) const;

 private:
  // One term: first_; more: all of them in *heap_.
  const MeasurementTerm* data() const { return heap_ ? heap_->data() : &first_; }
  MeasurementTerm first_;
  std::unique_ptr<std::vector<MeasurementTerm>> heap_;
  std::uint32_t size_ = 0;
};

// How a reading relates to the functional's value. The core knows two noise models; anything else is the
// problem's own (NoiseKind::problem): the problem's FieldProblem::sensor_likelihood gives p(reading | value)
// and the measurement carries the variance of the Gaussian approximation a GP uses for it.
enum class NoiseKind : unsigned char {
  exact,     // the reading is the value (a GP treats it as noise variance 1e-9, a jitter)
  gaussian,  // value + Gaussian noise of `variance`
  problem,   // p(reading | value) from the problem; `variance` is its Gaussian approximation for a GP
};
// Noise variance used when exact measurements enter a Gaussian process.
constexpr double exact_noise_variance = 1e-9;

struct AIPPMS_API SensorNoise {
  NoiseKind kind = NoiseKind::exact;
  double variance = 0.0;   // gaussian: the noise variance; problem: the GP's Gaussian approximation
  double parameter = 0.0;  // problem: what the problem's likelihood reads (ISRS: P(the reading is right))
  static SensorNoise exact() { return {}; }
  static SensorNoise gaussian(double variance) { return {NoiseKind::gaussian, variance, 0.0}; }
  static SensorNoise problem_defined(double parameter, double gaussian_variance) {
    return {NoiseKind::problem, gaussian_variance, parameter};
  }
  // The variance a GP conditions with: exact -> 1e-9; gaussian and problem -> `variance` (at least 1e-9
  // for problem noise, whose approximation may be 0).
  double gaussian_variance() const;
  bool operator==(const SensorNoise&) const = default;
};

struct AIPPMS_API Measurement {
  MeasurementTerms terms;
  double reading = 0.0;
  SensorNoise noise;
  int sensor = 0;  // the problem's sensor id (its likelihood may depend on it); 0 if it has one sensor

  // A reading of one location with weight 1.
  static Measurement point(int location, double reading, SensorNoise noise, int sensor = 0) {
    Measurement m;
    m.terms.push_back({location, 1.0});
    m.reading = reading;
    m.noise = noise;
    m.sensor = sensor;
    return m;
  }
  // The first term's location (a point reading's location).
  int location() const { return terms.empty() ? -1 : terms[0].location; }
  // sum_i weight_i * field[location_i]: the noiseless reading of `field`.
  double value_of(std::span<const double> field) const;
  bool operator==(const Measurement& other) const {
    return reading == other.reading && sensor == other.sensor && noise == other.noise && terms == other.terms;
  }
};

// Checks what the core can check of a problem's measurement (terms present, locations in [0, n), finite
// weights and reading, a valid noise); throws Error naming `plugin`.
AIPPMS_API void check_measurement(const Measurement& measurement, int location_count, const std::string& plugin);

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

// A multimodal informative path planning problem on a location graph.
//
// What every field problem writes (eight functions): Problem's initial_state, step, action_count,
// action_name and name, plus feasible_actions, action_cost and advance. The agent's transition is
// advance() alone: step() calls it for the true world and FieldBelief::update for beliefs, so the two can
// never disagree. Everything else is opt-in (core/problem_interfaces.hpp): BeliefMdpModel to be planned on
// the belief MDP, DiscreteField for discrete beliefs, PerfectInformation, GridSweep, FigureHints, and
// LatentFieldModel (core/latent_field.hpp).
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
  // The agent's transition, in place: `agent` after `action` produced `observation` (the rover's drill
  // records the drilled value from it). The only place a problem moves its agent.
  virtual void advance(AgentState& agent, Action action, const FieldObservation& observation) const = 0;
  // Maps values sampled from a belief at `locations` onto this problem's field values (ISRS thresholds
  // goodness). Default: the identity.
  virtual void field_from_sample(std::span<const int> /*locations*/, std::span<double> /*values*/) const {}
  // Default: squared exponential, length scale 1, prior mean 0.
  virtual GaussianProcessSuggestion suggested_gp_prior() const { return {}; }
  // p(reading | value) for this problem's own sensors (measurements with NoiseKind::problem), where
  // `value` is the measurement's functional of the field. Default: throws Error (the problem has none).
  virtual double sensor_likelihood(const Measurement& measurement, double value) const;
  // The field a trial is scored against (its true value per location) for the evaluation GP's RMSE.
  virtual double evaluation_value(const FieldState& world, int location) const { return world.field[location]; }

  // p(reading | value) for any measurement: exact (1 within 1e-9 of the value, else 0), Gaussian (the
  // density), or the problem's own sensor_likelihood.
  double reading_likelihood(const Measurement& measurement, double value) const;
  // The product of reading_likelihood over the measurements, each at its functional of `field`: the
  // observation likelihood of a problem whose readings depend on the field alone.
  double measurements_likelihood(std::span<const Measurement> measurements, std::span<const double> field) const;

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
  // For beliefs with a per-location distribution over the problem's DiscreteField::value_support(location);
  // empty otherwise.
  virtual std::span<const double> probabilities(int /*location*/) const { return {}; }

  // Belief, implemented once for every field belief: update() advances the agent part with the
  // problem's advance() and conditions on the observation's measurements.
  std::unique_ptr<State> sample(Rng& rng) const override;
  std::shared_ptr<const Belief> update(Action action, const Observation& observation, Rng& rng) const override;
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
