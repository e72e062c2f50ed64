// The `rover` problem plugin, through the registry and the public interfaces (the semantics in the
// header of problems/rover/rover.cpp). Numbers are worked out by hand in the comments.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "support/interfaces.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/latent_field.hpp"
#include "aippms/core/random.hpp"
#include "support/plugins.hpp"
#include "support/rover.hpp"

namespace aippms {
namespace {

constexpr double sqrt2 = std::numbers::sqrt2;

int cell(int x, int y, int n = 10) { return (y - 1) * n + (x - 1); }

using test::action_named;
using test::feasible_names;

AgentState agent_at(int x, int y, double spent = 0.0, int n = 10) {
  AgentState agent;
  agent.location = cell(x, y, n);
  agent.spent = spent;
  return agent;
}

// A world with every cell at `value`.
FieldState uniform_world(const FieldProblem& problem, AgentState agent, double value) {
  FieldState state;
  state.agent = std::move(agent);
  state.field.assign(problem.graph().size(), value);
  return state;
}

// A belief with a fixed mean and variance everywhere (no learning), for the belief reward.
class FixedBelief final : public FieldBelief {
 public:
  FixedBelief(std::shared_ptr<const FieldProblem> problem, AgentState agent, double mean, double variance)
      : FieldBelief(std::move(problem), std::move(agent)), mean_(mean), variance_(variance) {}
  double mean(int) const override { return mean_; }
  double variance(int) const override { return variance_; }
  double total_variance() const override { return variance_ * problem().graph().size(); }
  void sample_field(std::span<const int>, Rng&, std::span<double> out) const override {
    std::fill(out.begin(), out.end(), mean_);
  }
  std::shared_ptr<const FieldBelief> conditioned(AgentState next_agent, std::span<const Measurement>) const override {
    return std::make_shared<FixedBelief>(problem_pointer(), std::move(next_agent), mean_, variance_);
  }

 private:
  double mean_, variance_;
};

using test::drilled_values;
using test::with_drilled;

// A run-level parameter (planner_model and max_steps belong to the run, not to a problem).
std::string usage_error_of_creation(const std::vector<std::string>& settings) { return test::problem_creation_error("rover", settings); }

TEST(RoverProblem, InstanceShape) {
  const auto problem = test::make_field_problem("rover");
  ASSERT_TRUE(problem);
  EXPECT_EQ(problem->name(), "rover");
  EXPECT_EQ(problem->graph().size(), 100);
  EXPECT_EQ(problem->graph().grid_size(), 10);
  test::expect_route_and_budget(*problem, cell(1, 1), cell(10, 10), BudgetRule::strict, 100.0);
  EXPECT_DOUBLE_EQ(problem->distance_to_goal(cell(1, 1)), 9 * sqrt2);  // octile distance
  EXPECT_DOUBLE_EQ(problem->discount(), 1.0);
  test::expect_action_names(*problem, {"up", "down", "left", "right", "NE", "NW", "SE", "SW", "wait", "drill"});
  test::expect_suggested_gp_prior(*problem, "squared_exponential", 1.0, 0.0);
  const auto support = discrete_field(*problem).value_support(cell(4, 7));
  ASSERT_EQ(support.size(), 10u);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(support[k], k / 10.0);
  EXPECT_EQ(problem->initial_agent().location, cell(1, 1));
  EXPECT_EQ(problem->initial_agent().spent, 0.0);
}

TEST(RoverProblem, ActionSetsAtCornersEdgesAndInterior) {
  const auto problem = test::make_field_problem("rover", {"budget=1000"});
  using V = std::vector<std::string>;
  EXPECT_EQ(feasible_names(*problem, agent_at(1, 1)), (V{"up", "right", "NE", "wait", "drill"}));
  EXPECT_EQ(feasible_names(*problem, agent_at(10, 1)), (V{"up", "left", "NW", "wait", "drill"}));
  EXPECT_EQ(feasible_names(*problem, agent_at(1, 10)), (V{"down", "right", "SE", "wait", "drill"}));
  EXPECT_EQ(feasible_names(*problem, agent_at(10, 10)), (V{"down", "left", "SW", "wait", "drill"}));
  // Bottom edge, left edge.
  EXPECT_EQ(feasible_names(*problem, agent_at(5, 1)), (V{"up", "left", "right", "NE", "NW", "wait", "drill"}));
  EXPECT_EQ(feasible_names(*problem, agent_at(1, 5)), (V{"up", "down", "right", "NE", "SE", "wait", "drill"}));
  EXPECT_EQ(feasible_names(*problem, agent_at(5, 5)),
            (V{"up", "down", "left", "right", "NE", "NW", "SE", "SW", "wait", "drill"}));
}

TEST(RoverProblem, CostsAndTheirEffectOnSpent) {
  const auto problem = test::make_field_problem("rover", {"budget=1000"});
  const AgentState a = agent_at(5, 5);
  EXPECT_DOUBLE_EQ(problem->action_cost(a, action_named(*problem, "up")), 1.0);
  EXPECT_DOUBLE_EQ(problem->action_cost(a, action_named(*problem, "left")), 1.0);
  EXPECT_DOUBLE_EQ(problem->action_cost(a, action_named(*problem, "NE")), sqrt2);
  EXPECT_DOUBLE_EQ(problem->action_cost(a, action_named(*problem, "SW")), sqrt2);
  EXPECT_DOUBLE_EQ(problem->action_cost(a, action_named(*problem, "wait")), 1.0);
  EXPECT_DOUBLE_EQ(problem->action_cost(a, action_named(*problem, "drill")), 3.0);
  const auto cheap = test::make_field_problem("rover", {"budget=1000", "drill_cost=2.5"});
  EXPECT_DOUBLE_EQ(cheap->action_cost(a, action_named(*cheap, "drill")), 2.5);

  // step() spends the same: NE 1.4142..., wait 1, drill 2.5 -> 4.9142...; 3 steps; NE moved (5,5) -> (6,6).
  FieldState world = uniform_world(*cheap, a, 0.4);
  Rng rng(3);
  auto obs = cheap->make_observation();
  cheap->step(world, action_named(*cheap, "NE"), rng, *obs);
  EXPECT_EQ(world.agent.location, cell(6, 6));
  cheap->step(world, action_named(*cheap, "wait"), rng, *obs);
  EXPECT_EQ(world.agent.location, cell(6, 6));
  cheap->step(world, action_named(*cheap, "drill"), rng, *obs);
  EXPECT_NEAR(world.agent.spent, sqrt2 + 1.0 + 2.5, 1e-12);
  EXPECT_EQ(world.agent.steps, 3);
}

TEST(RoverProblem, FeasibilityIsStrictAtTheBoundary) {
  const auto problem = test::make_field_problem("rover", {"budget=100"});
  // At (9,10), moving right reaches the goal (10,10): total = spent + 1 + 0.
  auto names = feasible_names(*problem, agent_at(9, 10, 99.0));  // 99 + 1 + 0 = 100, not < 100
  EXPECT_EQ(std::count(names.begin(), names.end(), "right"), 0);
  EXPECT_TRUE(names.empty());  // everything else costs more
  EXPECT_TRUE(problem->is_terminal(agent_at(9, 10, 99.0)));
  names = feasible_names(*problem, agent_at(9, 10, 98.5));  // 98.5 + 1 + 0 = 99.5 < 100
  EXPECT_EQ(names, (std::vector<std::string>{"right"}));  // wait: 98.5 + 1 + 1 = 100.5; SE: 98.5 + sqrt2 + 1
  // A sum that equals 99 only up to rounding (ten times 9.9) is still not feasible.
  double spent = 0.0;
  for (int i = 0; i < 10; ++i) spent += 9.9;
  EXPECT_TRUE(feasible_names(*problem, agent_at(9, 10, spent)).empty());
  // At the goal with 99 spent nothing is affordable (wait: 99 + 1 = 100): terminal.
  EXPECT_TRUE(problem->is_terminal(agent_at(10, 10, 99.0)));
  EXPECT_FALSE(problem->is_terminal(agent_at(10, 10, 98.0)));  // wait: 99 < 100
  EXPECT_EQ(feasible_names(*problem, agent_at(10, 10, 98.0)), (std::vector<std::string>{"wait"}));
}

TEST(RoverProblem, SpectrometerNoiseIsRoundedToATenth) {
  const auto problem = test::make_field_problem("rover", {"budget=1000000", "sigma_s=0.5"});
  FieldState world = uniform_world(*problem, agent_at(5, 5), 0.3);
  const Action wait = action_named(*problem, "wait");
  Rng rng(11);
  auto obs = problem->make_observation();
  const int count = 20000;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < count; ++i) {
    EXPECT_EQ(problem->step(world, wait, rng, *obs), 0.0);
    const auto& o = as_field_observation(*obs);
    ASSERT_EQ(o.location, cell(5, 5));
    ASSERT_EQ(o.measurements.size(), 1u);
    const Measurement& m = o.measurements[0];
    ASSERT_EQ(m.location(), cell(5, 5));
    ASSERT_EQ(m.terms.size(), 1u);
    ASSERT_EQ(m.terms[0].weight, 1.0);
    ASSERT_EQ(m.noise.kind, NoiseKind::gaussian);
    ASSERT_DOUBLE_EQ(m.noise.variance, 0.25);
    const double noise = m.reading - 0.3;
    ASSERT_NEAR(10 * noise, std::round(10 * noise), 1e-9) << noise;
    sum += noise;
    sum2 += noise * noise;
  }
  const double mean = sum / count;
  const double sd = std::sqrt(sum2 / count - mean * mean);
  // Rounding adds variance 0.1^2/12: sd ~ sqrt(0.25 + 0.00083) = 0.5008; the estimate's sd is ~0.0025.
  EXPECT_NEAR(mean, 0.0, 0.015);
  EXPECT_NEAR(sd, 0.5, 0.015);
}

TEST(RoverProblem, NoiselessSpectrometerReadsTheValue) {
  const auto problem = test::make_field_problem("rover", {"sigma_s=0"});
  FieldState world = uniform_world(*problem, agent_at(1, 1), 0.7);
  Rng rng(1);
  auto obs = problem->make_observation();
  problem->step(world, action_named(*problem, "up"), rng, *obs);
  const auto& m = as_field_observation(*obs).measurements.at(0);
  EXPECT_EQ(m.reading, 0.7);
  EXPECT_EQ(m.noise.kind, NoiseKind::gaussian);
  EXPECT_DOUBLE_EQ(m.noise.variance, 1e-9);  // the variance floor
}

TEST(RoverProblem, DrillRewardsNewTypesAndPenalisesRepeats) {
  const auto problem = test::make_field_problem("rover", {"budget=1000"});
  FieldState world = uniform_world(*problem, agent_at(1, 1), 0.3);
  world.field[cell(2, 1)] = 0.5;
  world.field[cell(3, 1)] = 0.3;
  const Action drill = action_named(*problem, "drill"), right = action_named(*problem, "right");
  Rng rng(5);
  auto obs = problem->make_observation();
  EXPECT_EQ(problem->step(world, drill, rng, *obs), 1.0);  // 0.3 is new
  const auto& o = as_field_observation(*obs);
  EXPECT_EQ(o.location, cell(1, 1));
  ASSERT_EQ(o.measurements.size(), 1u);
  EXPECT_EQ(o.measurements[0].location(), cell(1, 1));
  EXPECT_EQ(o.measurements[0].reading, 0.3);
  EXPECT_EQ(o.measurements[0].noise.kind, NoiseKind::exact);
  EXPECT_EQ(drilled_values(problem, world.agent), (std::vector<double>{0.3}));
  EXPECT_EQ(problem->step(world, drill, rng, *obs), -1.0);  // 0.3 again
  EXPECT_EQ(drilled_values(problem, world.agent), (std::vector<double>{0.3}));
  EXPECT_EQ(problem->step(world, right, rng, *obs), 0.0);
  EXPECT_EQ(problem->step(world, drill, rng, *obs), 1.0);  // 0.5 at (2,1) is new
  EXPECT_EQ(problem->step(world, right, rng, *obs), 0.0);
  EXPECT_EQ(problem->step(world, drill, rng, *obs), -1.0);  // 0.3 at (3,1) was drilled before
  EXPECT_EQ(drilled_values(problem, world.agent), (std::vector<double>{0.3, 0.5}));
  EXPECT_DOUBLE_EQ(world.agent.spent, 4 * 3.0 + 2 * 1.0);
  EXPECT_EQ(world.agent.steps, 6);
}

TEST(RoverProblem, NextAgentMatchesStepAndObservedLocations) {
  const auto problem = test::make_field_problem("rover", {"budget=1000", "sigma_s=0.5"});
  FieldState world = uniform_world(*problem, agent_at(1, 1), 0.2);
  world.field[cell(2, 2)] = 0.8;
  Rng rng(9);
  auto obs = problem->make_observation();
  std::vector<int> observed;
  for (const char* name : {"NE", "drill", "up", "wait", "drill", "SE", "left", "drill", "down"}) {
    const Action a = action_named(*problem, name);
    belief_mdp(*problem).observed_locations(world.agent, a, observed);
    const AgentState before = world.agent;
    problem->step(world, a, rng, *obs);
    AgentState next = before;
    problem->advance(next, a, as_field_observation(*obs));
    EXPECT_EQ(next.location, world.agent.location) << name;
    EXPECT_DOUBLE_EQ(next.spent, world.agent.spent) << name;
    EXPECT_EQ(next.steps, world.agent.steps) << name;
    EXPECT_EQ(drilled_values(problem, next), drilled_values(problem, world.agent)) << name;
    // The cell step() read: the new cell for a move or wait, the current one for a drill (same here).
    EXPECT_EQ(observed, (std::vector<int>{world.agent.location})) << name;
    EXPECT_EQ(as_field_observation(*obs).measurements.at(0).location(), world.agent.location) << name;
  }
  // (1,1) -NE-> (2,2) drill 0.8 -up-> (2,3) wait drill 0.2 -SE-> (3,2) -left-> (2,2) drill 0.8 -down-> (2,1).
  EXPECT_EQ(drilled_values(problem, world.agent), (std::vector<double>{0.2, 0.8}));
  EXPECT_EQ(world.agent.location, cell(2, 1));
  belief_mdp(*problem).observed_locations(agent_at(4, 4), action_named(*problem, "NW"), observed);
  EXPECT_EQ(observed, (std::vector<int>{cell(3, 5)}));
  belief_mdp(*problem).observed_locations(agent_at(4, 4), action_named(*problem, "drill"), observed);
  EXPECT_EQ(observed, (std::vector<int>{cell(4, 4)}));
}

TEST(RoverProblem, ObservationLikelihood) {
  const auto problem = test::make_field_problem("rover", {"budget=1000", "sigma_s=0.5"});
  FieldState before = uniform_world(*problem, agent_at(5, 5), 0.4);
  FieldState after = before;
  after.agent.location = cell(5, 6);
  FieldObservation o;
  o.location = cell(5, 6);
  o.measurements = {Measurement::point(cell(5, 6), 0.9, SensorNoise::gaussian(0.25))};
  // N(0.9; 0.4, 0.5) = exp(-0.5 * 0.25 / 0.25) / sqrt(2 pi 0.25) = exp(-0.5) / (0.5 sqrt(2 pi)).
  EXPECT_NEAR(problem->observation_likelihood(before, action_named(*problem, "up"), after, o),
              std::exp(-0.5) / (0.5 * std::sqrt(2 * std::numbers::pi)), 1e-12);
  // A drill reads exactly: 1 for the true value, 0 otherwise.
  FieldObservation d;
  d.location = cell(5, 5);
  d.measurements = {Measurement::point(cell(5, 5), 0.4, SensorNoise::exact())};
  EXPECT_EQ(problem->observation_likelihood(before, action_named(*problem, "drill"), before, d), 1.0);
  d.measurements[0].reading = 0.5;
  EXPECT_EQ(problem->observation_likelihood(before, action_named(*problem, "drill"), before, d), 0.0);
  // An observation at another location is impossible.
  o.location = cell(5, 4);
  EXPECT_EQ(problem->observation_likelihood(before, action_named(*problem, "up"), after, o), 0.0);
}

TEST(RoverProblem, FieldGenerationIsDeterministicPerSeedAndOnTheSampleTypes) {
  const auto problem = test::make_field_problem("rover");
  auto field_of = [&](std::uint64_t seed) {
    Rng rng(seed);
    auto state = problem->initial_state(rng);
    const auto& s = as_field_state(*state);
    EXPECT_EQ(s.agent.location, cell(1, 1));
    EXPECT_EQ(s.agent.spent, 0.0);
    EXPECT_TRUE(drilled_values(problem, s.agent).empty());
    return s.field;
  };
  EXPECT_EQ(field_of(42), field_of(42));
  EXPECT_NE(field_of(42), field_of(43));
  const auto support = discrete_field(*problem).value_support(0);
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    const auto field = field_of(seed);
    ASSERT_EQ(field.size(), 100u);
    EXPECT_EQ(field[cell(1, 1)], 0.0);
    for (double v : field) {
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 0.9);
      EXPECT_NEAR(10 * v, std::round(10 * v), 1e-9);
      // Exactly one of the sample type doubles, so equality with drilled values works.
      EXPECT_NE(std::find(support.begin(), support.end(), v), support.end()) << v;
    }
  }
}

TEST(RoverProblem, FieldGenerationFollowsTheDocumentedDrawOrder) {
  // Rebuilt independently: init for every cell in vertex order, then one Bernoulli(0.95) per cell except
  // (1,1), in vertex order; a success gives round(mean of the in-bounds 4-neighbours' init, 1 decimal).
  const auto problem = test::make_field_problem("rover");
  for (std::uint64_t seed : {7u, 8u}) {
    Rng rng(seed);
    const auto state = problem->initial_state(rng);
    const auto& field = as_field_state(*state).field;
    Rng replay(seed);
    std::vector<int> init(100);
    for (int& k : init) k = replay.uniform_int(10);
    for (int y = 1; y <= 10; ++y)
      for (int x = 1; x <= 10; ++x) {
        if (x == 1 && y == 1) continue;
        double expected = 0.0;
        if (replay.bernoulli(0.95)) {
          int sum = 0, count = 0;
          for (auto [dx, dy] : {std::pair{0, 1}, {0, -1}, {-1, 0}, {1, 0}}) {
            const int nx = x + dx, ny = y + dy;
            if (nx < 1 || nx > 10 || ny < 1 || ny > 10) continue;
            sum += init[cell(nx, ny)];
            ++count;
          }
          expected = std::round(static_cast<double>(sum) / count) / 10.0;  // (sum/10/count) to 1 decimal
        }
        EXPECT_EQ(field[cell(x, y)], expected) << "(" << x << "," << y << ") seed " << seed;
      }
  }
}

TEST(RoverProblem, FieldGenerationZeroesAboutFivePercent) {
  // A cell other than (1,1) is 0.0 with probability 0.05 + 0.95 * P(rounded neighbour mean = 0), and that
  // last probability is small (interior: 4 neighbours sum to 0 or 1 of 36: 5e-4; edge 4e-3; corner 1e-2),
  // so the rate is ~0.051; over 200 x 99 cells its sd is ~0.0016.
  const auto problem = test::make_field_problem("rover");
  int zeros = 0, cells = 0;
  for (std::uint64_t seed = 1000; seed < 1200; ++seed) {
    Rng rng(seed);
    auto state = problem->initial_state(rng);
    const auto& field = as_field_state(*state).field;
    for (int v = 1; v < 100; ++v) {
      zeros += field[v] == 0.0;
      ++cells;
    }
  }
  const double rate = static_cast<double>(zeros) / cells;
  EXPECT_GT(rate, 0.042);
  EXPECT_LT(rate, 0.062);
}

TEST(RoverProblem, OtherSampleTypeCountsRoundTheMeansToATenth) {
  const auto problem = test::make_field_problem("rover", {"sample_types=4", "size=6", "budget=50"});
  const auto support = discrete_field(*problem).value_support(3);
  EXPECT_EQ(std::vector<double>(support.begin(), support.end()), (std::vector<double>{0.0, 0.25, 0.5, 0.75}));
  Rng rng(2);
  auto state = problem->initial_state(rng);
  for (double v : as_field_state(*state).field) {
    EXPECT_NEAR(10 * v, std::round(10 * v), 1e-9);
    EXPECT_LE(v, 0.8);  // at most round(0.75, 1) = 0.8
  }
}

TEST(RoverProblem, BadParametersAreRejected) {
  test::expect_refused("rover", {{"budget", "0"},
                                 {"budget", "-5"},
                                 {"size", "0"},
                                 {"size", "1"},
                                 {"sigma_s", "-0.1"},
                                 {"sample_types", "0"},
                                 {"drill_cost", "-1"}});
  test::expect_accepted("rover", {{"sigma_s", "0"}});
  EXPECT_THROW(test::make_problem("rover", {"budget=0"}), UsageError);

  // 10 x 10: the shortest path from (1,1) to (10,10) costs 9 sqrt(2) = 12.73.
  EXPECT_EQ(usage_error_of_creation({"budget=10"}),
            "rover: budget 10 cannot reach the goal (shortest path costs 12.7279)");
  EXPECT_NE(usage_error_of_creation({"budget=12.727922061357855"}), "");  // exactly 9 sqrt(2): strict
  EXPECT_EQ(usage_error_of_creation({"budget=13"}), "");
}

TEST(RoverBelief, DrillRewardFromTheBeliefBeforeDrilling) {
  const auto problem = test::make_field_problem("rover");
  const Action drill = action_named(*problem, "drill");
  auto reward = [&](double mu, double variance, std::vector<double> drilled) {
    const AgentState agent = with_drilled(*problem, agent_at(4, 4, 20.0), drilled);
    const FixedBelief before(problem, agent, mu, variance);
    const FixedBelief after(problem, agent, mu, variance);
    return belief_mdp(*problem).belief_reward(before, drill, after);
  };
  // mu = 0.5, sd = 0.1: the band is [0.36, 0.64].
  EXPECT_EQ(reward(0.5, 0.01, {0.6}), -1.0);
  EXPECT_EQ(reward(0.5, 0.01, {0.7}), 1.0);
  EXPECT_EQ(reward(0.5, 0.01, {0.5}), -1.0);
  EXPECT_EQ(reward(0.5, 0.01, {0.9, 0.1, 0.37}), -1.0);  // any drilled value in the band
  EXPECT_EQ(reward(0.5, 0.01, {}), 1.0);
  // The rounded mean alone: mu = 0.52 with sd 0 has the band [0.52, 0.52], but round(0.52, 1) = 0.5.
  EXPECT_EQ(reward(0.52, 0.0, {0.5}), -1.0);
  EXPECT_EQ(reward(0.52, 0.0, {0.6}), 1.0);
  EXPECT_EQ(reward(0.56, 0.0, {0.6}), -1.0);
}

TEST(RoverBelief, InformationRewardForMovesAndWait) {
  const auto problem = test::make_field_problem("rover");
  const AgentState agent = agent_at(4, 4, 20.0);
  const FixedBelief before(problem, agent, 0.0, 1.0);  // TrSigma = 100
  const FixedBelief after(problem, agent, 0.0, 0.5);   // TrSigma = 50
  EXPECT_NEAR(belief_mdp(*problem).belief_reward(before, action_named(*problem, "up"), after), 0.1 * 50.0, 1e-12);
  EXPECT_NEAR(belief_mdp(*problem).belief_reward(before, action_named(*problem, "wait"), after), 0.1 * 50.0, 1e-12);
  const auto weighted = test::make_field_problem("rover", {"info_weight=0.25"});
  const FixedBelief before2(weighted, agent, 0.0, 1.0);
  const FixedBelief after2(weighted, agent, 0.0, 0.9);  // 100 - 90
  EXPECT_NEAR(belief_mdp(*weighted).belief_reward(before2, action_named(*weighted, "SE"), after2), 0.25 * 10.0, 1e-9);
}

TEST(RoverBelief, UpdateThroughTheFrameworkKeepsTheAgentPart) {
  const auto problem = test::make_field_problem("rover");
  std::shared_ptr<const Belief> belief = std::make_shared<FixedBelief>(problem, problem->initial_agent(), 0.0, 1.0);
  FieldState world = uniform_world(*problem, problem->initial_agent(), 0.6);
  Rng rng(4), belief_rng(5);
  auto obs = problem->make_observation();
  for (const char* name : {"right", "drill", "NE"}) {
    const Action a = action_named(*problem, name);
    problem->step(world, a, rng, *obs);
    belief = belief->update(a, *obs, belief_rng);
  }
  const auto& agent = as_field_belief(*belief).agent();
  EXPECT_EQ(agent.location, world.agent.location);
  EXPECT_DOUBLE_EQ(agent.spent, world.agent.spent);
  EXPECT_EQ(drilled_values(problem, agent), (std::vector<double>{0.6}));
}


// A frequency of `count` in `n` draws against its probability `p`, within 5 standard errors.
void expect_frequency(long count, long n, double p, const std::string& what) {
  const double se = std::sqrt(p * (1.0 - p) / static_cast<double>(n));
  EXPECT_NEAR(static_cast<double>(count) / static_cast<double>(n), p, 5.0 * se + 1e-12) << what;
}

// field = independent: every cell drawn on its own from value_prior, the generator's marginal. Checked
// on 20,000 fields of a 4 x 4 rover against value_prior (cells of the corner, the edge and the interior,
// within 5 standard errors), and against the generator's correlation: cells (2,1) and (1,2) share two of
// their three parents, (1,1) and (2,2), so under the generator they hold equal values far more often
// than independent cells with the same marginals would (sum_v p(v)^2); with field = independent, that often and no more.
TEST(Rover, IndependentFieldKeepsTheMarginalsAndDropsTheCorrelation) {
  const auto independent = test::make_field_problem("rover", {"size=4", "field=independent"});
  const auto generator = test::make_field_problem("rover", {"size=4"});
  constexpr int fields = 20000;
  const int a = cell(2, 1, 4), b = cell(1, 2, 4);
  const std::vector<int> cells{a, cell(4, 4, 4), cell(2, 3, 4), cell(3, 1, 4)};
  std::vector<std::vector<int>> counts(cells.size(), std::vector<int>(10, 0));
  int equal_independent = 0, equal_generator = 0;
  Rng rng(11), generator_rng(11);
  for (int f = 0; f < fields; ++f) {
    const auto world = independent->initial_state(rng);
    const auto& field = as_field_state(*world).field;
    EXPECT_EQ(field[0], 0.0);  // the start's marginal is 0.0 for certain
    for (std::size_t c = 0; c < cells.size(); ++c) ++counts[c][static_cast<int>(std::lround(10.0 * field[cells[c]]))];
    equal_independent += field[a] == field[b];
    const auto correlated = generator->initial_state(generator_rng);
    equal_generator += as_field_state(*correlated).field[a] == as_field_state(*correlated).field[b];
  }
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (int k = 0; k < 10; ++k) {
      const double p = discrete_field(*independent).value_prior(cells[c])[k];
      EXPECT_EQ(p, discrete_field(*generator).value_prior(cells[c])[k]);
      expect_frequency(counts[c][k], fields, p, fmt::format("cell {}, type {}", cells[c], k));
    }
  double same = 0.0;  // P(equal) for independent cells with these marginals
  for (int k = 0; k < 10; ++k) same += discrete_field(*independent).value_prior(a)[k] * discrete_field(*independent).value_prior(b)[k];
  expect_frequency(equal_independent, fields, same, "cells (2,1) and (1,2) equal");
  const double se = std::sqrt(same * (1.0 - same) / fields);
  // Under the generator they share two of their three parents: equal in about 0.25 of the fields, against
  // about 0.15 for independent cells (over 30 standard errors apart).
  EXPECT_GT(equal_generator / static_cast<double>(fields), same + 20.0 * se);
}

TEST(Rover, IndependentFieldNeedsTheGeneratorsMarginals) {
  EXPECT_THROW(test::make_field_problem("rover", {"field=independent", "sample_types=4"}), UsageError);
  const auto independent = test::make_field_problem("rover", {"size=4", "field=independent"});
  const auto* latent = dynamic_cast<const LatentFieldModel*>(independent.get());
  ASSERT_NE(latent, nullptr);
  EXPECT_EQ(latent->latent_count(), 0);  // no latents in common: the latent belief refuses it
}


// noise = discretized: a reading is the value plus k / 10 with P(k) proportional to exp(-k^2 / 2) at
// sigma_s 0.1 (P(0) = 1 / sum_k exp(-k^2 / 2) = 0.3989, P(+-1) = 0.2420, P(+-2) = 0.0540, P(+-3) = 0.0044),
// measured on 40,000 moves into a cell of value 0.5, within 5 standard errors; the default stays the
// rounded Gaussian (P(0) = 0.3829).
TEST(Rover, DiscretizedNoiseHasTheGaussianWeightsInTenths) {
  const auto discretized = test::make_field_problem("rover", {"size=4", "noise=discretized"});
  const auto rounded = test::make_field_problem("rover", {"size=4"});
  double total = 0.0;
  for (int k = -12; k <= 12; ++k) total += std::exp(-0.5 * k * k);
  constexpr int moves = 40000;
  auto frequencies = [&](const FieldProblem& problem) {
    std::vector<int> counts(13, 0);
    Rng rng(5);
    auto observation = problem.make_observation();
    const Action right = test::action_named(problem, "right");
    for (int i = 0; i < moves; ++i) {
      FieldState world = uniform_world(problem, agent_at(1, 1, 0.0, 4), 0.5);
      problem.step(world, right, rng, *observation);
      const double k = std::round(10.0 * (as_field_observation(*observation).measurements.at(0).reading - 0.5));
      if (std::abs(k) <= 6) ++counts[static_cast<std::size_t>(k + 6)];
    }
    return counts;
  };
  const auto counts = frequencies(*discretized);
  for (int k = -6; k <= 6; ++k) {
    expect_frequency(counts[static_cast<std::size_t>(k + 6)], moves, std::exp(-0.5 * k * k) / total,
                     "noise " + std::to_string(k) + " tenths");
  }
  const double rounded_zero = frequencies(*rounded)[6] / static_cast<double>(moves);
  EXPECT_NEAR(rounded_zero, std::erf(0.5 / std::sqrt(2.0)), 0.01);  // P(|N(0, 1)| < 1/2) = 0.3829, 4 s.e.
}

}  // namespace
}  // namespace aippms
