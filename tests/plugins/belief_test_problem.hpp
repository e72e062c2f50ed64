#pragma once
// Small problems for the belief plugin tests (gp, discrete, belief conformance), so that those tests do not
// depend on the problem plugins.
//
// GridTestProblem: a 3 x 3 four-connected grid (LocationGraph::grid; cell (x, y) is vertex (y-1)*3 + (x-1)),
// start (1,1), goal (3,3), inclusive budget 100. One action, `stay` (cost 1), which reads the current cell
// with Gaussian noise of variance 0.25. Value support {0, 0.5, 1} everywhere unless the options say
// otherwise; suggested GP prior: squared exponential, length scale 1, mean 0. Its own sensor (for tests that
// take ISRS-like readings, NoiseKind::problem): the old binary flip, a 0/1 reading that is right with
// probability noise.parameter (binary_flip(p) below builds one, with the GP approximation 1 - p).
//
// NotAFieldProblem: a Problem that is not a FieldProblem, for the "belief needs a field problem" errors.
#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/location_graph.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/core/random.hpp"

namespace aippms::test {

struct GridTestOptions {
  // One support per location (9); empty: {0, 0.5, 1} everywhere.
  std::vector<std::vector<double>> supports;
  GaussianProcessSuggestion prior{"squared_exponential", 1.0, 0.0};
  double reading_variance = 0.25;
};

class GridTestProblem final : public FieldProblem, public BeliefMdpModel, public DiscreteField {
 public:
  static constexpr int side = 3;
  enum : Action { stay = 0 };

  explicit GridTestProblem(GridTestOptions options = {})
      : FieldProblem(LocationGraph::grid(side, GridConnectivity::four), 0, side * side - 1, 100.0,
                     BudgetRule::inclusive),
        options_(std::move(options)) {
    if (options_.supports.empty()) options_.supports.assign(side * side, {0.0, 0.5, 1.0});
  }

  std::unique_ptr<State> initial_state(Rng& rng) const override {
    auto state = std::make_unique<FieldState>();
    state->agent = initial_agent();
    for (const auto& s : options_.supports) state->field.push_back(s[rng.uniform_int(static_cast<int>(s.size()))]);
    return state;
  }
  double step(State& state, Action action, Rng& rng, Observation& observation) const override {
    auto& s = as_field_state(state);
    auto& o = static_cast<FieldObservation&>(observation);
    const int here = s.agent.location;
    o.location = here;
    o.measurements = {Measurement::point(here, s.field[here] + rng.normal(0.0, std::sqrt(options_.reading_variance)),
                                         SensorNoise::gaussian(options_.reading_variance))};
    advance(s.agent, action, o);
    return 0.0;
  }
  int action_count() const override { return 1; }
  std::string action_name(Action) const override { return "stay"; }
  std::string name() const override { return "grid3"; }

  void feasible_actions(const AgentState& agent, std::vector<Action>& out) const override {
    out.clear();
    if (feasible(agent, 1.0, agent.location)) out.push_back(stay);
  }
  double action_cost(const AgentState&, Action) const override { return 1.0; }
  void advance(AgentState& agent, Action, const FieldObservation&) const override {
    agent.spent += 1.0;
    agent.steps += 1;
  }
  void observed_locations(const AgentState& agent, Action, std::vector<int>& out) const override {
    out.assign(1, agent.location);
  }
  std::span<const double> value_support(int location) const override { return options_.supports.at(location); }
  GaussianProcessSuggestion suggested_gp_prior() const override { return options_.prior; }
  double belief_reward(const FieldBelief& before, Action, const FieldBelief& after) const override {
    return before.total_variance() - after.total_variance();
  }
  // The binary flip: right with probability m.noise.parameter.
  double sensor_likelihood(const Measurement& m, double value) const override {
    return (m.reading > 0.5) == (value > 0.5) ? m.noise.parameter : 1.0 - m.noise.parameter;
  }

 private:
  GridTestOptions options_;
};

// The noise of a binary reading that is right with probability p (GridTestProblem::sensor_likelihood);
// a GP sees it as Gaussian noise of variance 1 - p, the paper's mapping for ISRS.
inline SensorNoise binary_flip(double p) { return SensorNoise::problem_defined(p, 1.0 - p); }

class NotAFieldProblem final : public Problem {
 public:
  std::unique_ptr<State> initial_state(Rng&) const override { return std::make_unique<FieldState>(); }
  void actions(const State&, std::vector<Action>& out) const override { out.clear(); }
  double step(State&, Action, Rng&, Observation&) const override { return 0.0; }
  std::unique_ptr<Observation> make_observation() const override { return std::make_unique<FieldObservation>(); }
  bool is_terminal(const State&) const override { return true; }
  int action_count() const override { return 0; }
  std::string action_name(Action) const override { return "?"; }
  std::string name() const override { return "not_a_field"; }
};

}  // namespace aippms::test
