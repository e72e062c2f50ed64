#pragma once
// A tiny hand-written field problem and an "exact" field belief, for solver tests whose right answer can
// be worked out by hand. Header-only; reuse it freely.
//
// FixtureProblem: a path of n locations L0 - L1 - ... - L(n-1), every edge cost 1, start L0, goal L(n-1),
// inclusive budget rule (spent + cost + dist(next, goal) <= budget). Actions:
//   left (0), right (1): move along the path (cost 1); the observation carries no measurement;
//   sense (2): an exact reading of the current location's value (cost `sense_cost`).
// The hidden value of every location is 0 or 1 (uniform, independent). The true reward is 0 for every
// action; the belief reward is `info_weight * (TrSigma(b) - TrSigma(b'))`, so sensing an unknown
// location earns its prior "variance" score and everything else earns 0.
//
// FixtureBelief: per location either known (value, variance 0) or unknown (mean 0.5, a hand-set
// variance score that need not be the variance of a 0/1 value: it only weighs how much sensing there is
// worth). conditioned() marks measured locations known; sample_field draws 0 or 1 uniformly for unknown
// locations and returns the known value otherwise.
//
// With the default options (variances {0.5, 10, 1}, budget 3) the reachable plans from L0 are
//   sense, right, right   -> 0.5
//   right, sense, right   -> 10      <- the optimum: the first action is `right`
//   right, right, sense   -> 1
// (left is never feasible within that budget), so a greedy planner would sense at once, and a planner
// that looks two steps ahead moves right first.
#include <array>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/location_graph.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/core/random.hpp"

namespace aippms::test {

struct FixtureOptions {
  std::vector<double> prior_variance{0.5, 10.0, 1.0};  // one per location; its size is the path length
  double budget = 3.0;
  double sense_cost = 1.0;
  double info_weight = 1.0;
  double discount = 1.0;
};

class FixtureProblem final : public FieldProblem, public BeliefMdpModel, public DiscreteField {
 public:
  enum : Action { left = 0, right = 1, sense = 2 };

  explicit FixtureProblem(FixtureOptions options = {})
      : FieldProblem(path_graph(static_cast<int>(options.prior_variance.size())), 0,
                     static_cast<int>(options.prior_variance.size()) - 1, options.budget, BudgetRule::inclusive),
        options_(std::move(options)) {}

  const FixtureOptions& options() const { return options_; }
  int size() const { return graph().size(); }

  // Problem
  std::unique_ptr<State> initial_state(Rng& rng) const override {
    auto state = std::make_unique<FieldState>();
    state->agent = initial_agent();
    state->field.resize(size());
    for (auto& v : state->field) v = static_cast<double>(rng.uniform_int(2));
    return state;
  }
  double step(State& state, Action action, Rng& /*rng*/, Observation& observation) const override {
    auto& s = as_field_state(state);
    auto& o = static_cast<FieldObservation&>(observation);
    o.measurements.clear();
    if (action == sense)
      o.measurements.push_back(Measurement::point(s.agent.location, s.field[s.agent.location], SensorNoise::exact()));
    o.location = next_location(s.agent, action);
    advance(s.agent, action, o);
    return 0.0;
  }
  double discount() const override { return options_.discount; }
  int action_count() const override { return 3; }
  std::string action_name(Action action) const override {
    switch (action) {
      case left: return "left";
      case right: return "right";
      case sense: return "sense";
    }
    return "?";
  }
  std::string name() const override { return "fixture"; }

  // FieldProblem
  void feasible_actions(const AgentState& agent, std::vector<Action>& out) const override {
    out.clear();
    const int v = agent.location;
    if (v > 0 && feasible(agent, 1.0, v - 1)) out.push_back(left);
    if (v + 1 < size() && feasible(agent, 1.0, v + 1)) out.push_back(right);
    if (feasible(agent, options_.sense_cost, v)) out.push_back(sense);
  }
  double action_cost(const AgentState& /*agent*/, Action action) const override {
    return action == sense ? options_.sense_cost : 1.0;
  }
  void advance(AgentState& agent, Action action, const FieldObservation& /*observation*/) const override {
    agent.spent += action_cost(agent, action);
    agent.location = next_location(agent, action);
    agent.steps += 1;
  }
  void observed_locations(const AgentState& agent, Action action, std::vector<int>& out) const override {
    out.clear();
    if (action == sense) out.push_back(agent.location);
  }
  std::span<const double> value_support(int /*location*/) const override { return support_; }
  GaussianProcessSuggestion suggested_gp_prior() const override { return {}; }
  double belief_reward(const FieldBelief& before, Action /*action*/, const FieldBelief& after) const override {
    return options_.info_weight * (before.total_variance() - after.total_variance());
  }

 private:
  static LocationGraph path_graph(int n) {
    if (n < 2) throw UsageError("fixture: the path needs at least 2 locations");
    LocationGraph g;
    for (int i = 0; i < n; ++i) g.add_location(Point2{static_cast<double>(i + 1), 1.0});
    for (int i = 0; i + 1 < n; ++i) g.add_edge(i, i + 1, 1.0);
    return g;
  }
  int next_location(const AgentState& agent, Action action) const {
    if (action == left) return agent.location - 1;
    if (action == right) return agent.location + 1;
    return agent.location;
  }

  FixtureOptions options_;
  std::array<double, 2> support_{0.0, 1.0};
};

class FixtureBelief final : public FieldBelief {
 public:
  struct Cell {
    bool known = false;
    double value = 0.5;     // the known value, or the mean 0.5
    double variance = 0.0;  // 0 once known
  };

  // The prior: every location unknown with the problem's prior variance score, the agent at the start.
  explicit FixtureBelief(std::shared_ptr<const FixtureProblem> problem)
      : FieldBelief(problem, problem->initial_agent()) {
    cells_.resize(problem->size());
    for (int i = 0; i < problem->size(); ++i) cells_[i].variance = problem->options().prior_variance[i];
  }
  FixtureBelief(std::shared_ptr<const FieldProblem> problem, AgentState agent, std::vector<Cell> cells)
      : FieldBelief(std::move(problem), std::move(agent)), cells_(std::move(cells)) {}

  const std::vector<Cell>& cells() const { return cells_; }

  double mean(int location) const override { return cells_.at(location).value; }
  double variance(int location) const override { return cells_.at(location).variance; }
  double total_variance() const override {
    double sum = 0.0;
    for (const auto& c : cells_) sum += c.variance;
    return sum;
  }
  void sample_field(std::span<const int> locations, Rng& rng, std::span<double> out) const override {
    for (std::size_t i = 0; i < locations.size(); ++i) {
      const Cell& c = cells_.at(locations[i]);
      out[i] = c.known ? c.value : static_cast<double>(rng.uniform_int(2));
    }
  }
  std::shared_ptr<const FieldBelief> conditioned(AgentState next_agent,
                                                 std::span<const Measurement> measurements) const override {
    std::vector<Cell> cells = cells_;
    for (const auto& m : measurements) cells.at(m.location()) = Cell{true, m.reading, 0.0};
    return std::make_shared<FixtureBelief>(problem_pointer(), std::move(next_agent), std::move(cells));
  }
  // The distribution over value_support() = {0, 1}.
  std::span<const double> probabilities(int location) const override {
    static constexpr std::array<double, 2> unknown{0.5, 0.5}, zero{1.0, 0.0}, one{0.0, 1.0};
    const Cell& c = cells_.at(location);
    if (!c.known) return unknown;
    return c.value > 0.5 ? std::span<const double>(one) : std::span<const double>(zero);
  }

 private:
  std::vector<Cell> cells_;
};

// The belief model of the fixture (for code that goes through a BeliefModel).
class FixtureBeliefModel final : public BeliefModel {
 public:
  std::shared_ptr<const Belief> initial_belief(std::shared_ptr<const Problem> problem, Rng& /*rng*/) const override {
    auto fixture = std::dynamic_pointer_cast<const FixtureProblem>(problem);
    if (!fixture) throw UsageError("fixture belief: the problem is not a FixtureProblem");
    return std::make_shared<FixtureBelief>(std::move(fixture));
  }
};

inline std::shared_ptr<const FixtureProblem> make_fixture_problem(FixtureOptions options = {}) {
  return std::make_shared<FixtureProblem>(std::move(options));
}
inline std::shared_ptr<const FixtureBelief> make_fixture_belief(const std::shared_ptr<const FixtureProblem>& problem) {
  return std::make_shared<FixtureBelief>(problem);
}

}  // namespace aippms::test
