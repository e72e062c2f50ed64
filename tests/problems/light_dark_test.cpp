// The `light_dark` problem plugin, through the registry and the public interfaces: rewards, walls,
// terminal states, the reading's noise and its density at known points, the observations' equality, the
// upper bound against policies played on the plugin's own dynamics, the default policy, the preferred
// actions, reinvigoration, the JSON form and the suggestions. Numbers worked out by hand are in the comments.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "../../problems/light_dark/light_dark_state.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/observation_text.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

using light_dark::LightDarkObservation;
using light_dark::LightDarkState;

constexpr Action left10 = 0, left1 = 1, declare = 2, right1 = 3, right10 = 4;

LightDarkState at(int position, int low = -30, int high = 30) {
  LightDarkState s;
  s.position = position;
  s.low = low;
  s.high = high;
  return s;
}

LightDarkObservation reading(double value) {
  LightDarkObservation o;
  o.reading = value;
  return o;
}

LightDarkObservation ended() {
  LightDarkObservation o;
  o.ended = true;
  return o;
}

const PluginDescriptor& descriptor() { return test::plugins().require("light_dark", PluginKind::problem).descriptor; }

// The discounted return of playing `policy` from `state` until it declares (at most 200 steps).
template <class Policy>
double play(const Problem& problem, LightDarkState state, Policy policy, int* steps = nullptr) {
  Rng rng(11);
  auto observation = problem.make_observation();
  double total = 0.0, weight = 1.0;
  int taken = 0;
  while (!problem.is_terminal(state) && taken < 200) {
    total += weight * problem.step(state, policy(state, rng), rng, *observation);
    weight *= problem.discount();
    ++taken;
  }
  if (steps) *steps = taken;
  return total;
}

TEST(LightDarkProblem, InstanceShape) {
  const auto problem = test::make_problem("light_dark");
  ASSERT_TRUE(problem);
  EXPECT_EQ(problem->name(), "light_dark");
  EXPECT_DOUBLE_EQ(problem->discount(), 0.95);
  test::expect_action_names(*problem, {"left10", "left1", "declare", "right1", "right10"});
  std::vector<Action> actions;
  problem->actions(at(0), actions);
  EXPECT_EQ(actions, (std::vector<Action>{left10, left1, declare, right1, right10}));
  // Moving into a wall stays feasible: it is how an agent localises without the light.
  problem->actions(at(60, 60, 60), actions);
  EXPECT_EQ(actions.size(), 5u);
  // The start: uniform over the 61 integers of [-30, 30], with that interval as the known part.
  Rng rng(5);
  const int count = 61000;
  std::vector<int> histogram(61, 0);
  for (int i = 0; i < count; ++i) {
    const auto state = problem->initial_state(rng);
    const auto& s = static_cast<const LightDarkState&>(*state);
    ASSERT_GE(s.position, -30);
    ASSERT_LE(s.position, 30);
    ASSERT_EQ(s.low, -30);
    ASSERT_EQ(s.high, 30);
    ASSERT_FALSE(s.declared);
    histogram[static_cast<std::size_t>(s.position + 30)] += 1;
  }
  // 1000 expected per position, standard deviation sqrt(1000 (60 / 61)) = 31.4: within 5 of them.
  for (int count_at : histogram) EXPECT_NEAR(count_at, 1000, 157);
  const auto pinned = test::make_problem("light_dark", {"initial_halfwidth=0"})->initial_state(rng);
  EXPECT_EQ(static_cast<const LightDarkState&>(*pinned).position, 0);
}

TEST(LightDarkProblem, RewardsWallsAndTheTerminalState) {
  const auto problem = test::make_problem("light_dark");
  Rng rng(1);
  auto observation = problem->make_observation();
  // Declaring at the origin pays 100 and ends the episode; anywhere else costs 100.
  LightDarkState s = at(0);
  EXPECT_EQ(problem->step(s, declare, rng, *observation), 100.0);
  EXPECT_TRUE(problem->is_terminal(s));
  EXPECT_TRUE(static_cast<const LightDarkObservation&>(*observation).ended);
  std::vector<Action> actions;
  problem->actions(s, actions);
  EXPECT_TRUE(actions.empty());
  EXPECT_THROW(problem->step(s, left1, rng, *observation), Error);
  for (int x : {1, -1, 10, -30}) {
    s = at(x);
    EXPECT_EQ(problem->step(s, declare, rng, *observation), -100.0) << x;
    EXPECT_TRUE(problem->is_terminal(s));
  }
  // Every move costs 1 and moves the position and its interval, clamped at the walls.
  s = at(3, -30, 30);
  EXPECT_EQ(problem->step(s, right10, rng, *observation), -1.0);
  EXPECT_EQ(s.position, 13);
  EXPECT_EQ(s.low, -20);
  EXPECT_EQ(s.high, 40);
  EXPECT_FALSE(problem->is_terminal(s));
  EXPECT_FALSE(static_cast<const LightDarkObservation&>(*observation).ended);
  s = at(-55, -58, -50);
  EXPECT_EQ(problem->step(s, left10, rng, *observation), -1.0);
  EXPECT_EQ(s.position, -60);
  EXPECT_EQ(s.low, -60);
  EXPECT_EQ(s.high, -60);
  s = at(60, 55, 60);
  problem->step(s, right1, rng, *observation);
  EXPECT_EQ(s.position, 60);
  EXPECT_EQ(s.low, 56);
  EXPECT_EQ(s.high, 60);
  problem->step(s, left1, rng, *observation);
  EXPECT_EQ(s.position, 59);
  s = at(0);
  EXPECT_THROW(problem->step(s, 5, rng, *observation), Error);
  EXPECT_THROW(problem->step(s, -1, rng, *observation), Error);
}

TEST(LightDarkProblem, TheReadingsDensityAtKnownPoints) {
  const auto problem = test::make_problem("light_dark");
  // Normal(o; x', sigma(x')) with sigma(x') = |x' - 10| + 1e-4, computed by hand:
  //   x' = 10, o = 10:   1 / (1e-4 sqrt(2 pi)) = 3989.4228;
  //   x' = 0, o = 5:     exp(-0.5 (5 / 10.0001)^2) / (10.0001 sqrt(2 pi)) = 0.0352063;
  //   x' = 11, o = 10:   exp(-0.5 (1 / 1.0001)^2) / (1.0001 sqrt(2 pi)) = 0.2419707;
  //   x' = -60, o = 0:   exp(-0.5 (60 / 70.0001)^2) / (70.0001 sqrt(2 pi)) = 0.00394707.
  const struct {
    int position;
    double observed, density;
  } cases[] = {{10, 10.0, 3989.4228040143275},
               {0, 5.0, 0.035206268628865146},
               {11, 10.0, 0.24197072209983939},
               {-60, 0.0, 0.003947072583084132}};
  for (const auto& c : cases) {
    const LightDarkState before = at(c.position), after = at(c.position);
    for (Action move : {left10, left1, right1, right10})
      EXPECT_NEAR(problem->observation_likelihood(before, move, after, reading(c.observed)), c.density,
                  1e-9 * c.density)
          << c.position << " " << c.observed;
  }
  // The density is of the next state: the same reading is likely from a particle at the light, unlikely
  // (but possible, sigma = 1.0001) from one a step away.
  EXPECT_GT(problem->observation_likelihood(at(0), right10, at(10), reading(10.0)),
            1000.0 * problem->observation_likelihood(at(1), right10, at(11), reading(10.0)));
  // After declaring the observation is `end`, surely; a move never gives it.
  EXPECT_EQ(problem->observation_likelihood(at(0), declare, at(0), ended()), 1.0);
  EXPECT_EQ(problem->observation_likelihood(at(0), declare, at(0), reading(0.0)), 0.0);
  EXPECT_EQ(problem->observation_likelihood(at(0), left1, at(-1), ended()), 0.0);
  // It integrates to 1 over the readings (a Riemann sum over +-8 sigma at x' = 3, sigma = 7.0001).
  double integral = 0.0;
  const double h = 0.01;
  for (double o = 3.0 - 56.0; o <= 3.0 + 56.0; o += h)
    integral += h * problem->observation_likelihood(at(2), right1, at(3), reading(o));
  EXPECT_NEAR(integral, 1.0, 1e-6);
}

TEST(LightDarkProblem, TheNoiseGrowsWithTheDistanceToTheLight) {
  const auto problem = test::make_problem("light_dark");
  // sigma from the density's peak, 1 / (sigma sqrt(2 pi)).
  auto sigma_at = [&](int x) {
    return 1.0 / (std::sqrt(2.0 * std::numbers::pi) * problem->observation_likelihood(at(x), left1, at(x), reading(x)));
  };
  EXPECT_NEAR(sigma_at(10), 1e-4, 1e-12);
  EXPECT_NEAR(sigma_at(0), 10.0001, 1e-9);
  EXPECT_NEAR(sigma_at(15), 5.0001, 1e-9);
  EXPECT_NEAR(sigma_at(-60), 70.0001, 1e-9);
  EXPECT_NEAR(sigma_at(60), 50.0001, 1e-9);
  EXPECT_NEAR(1.0 / (std::sqrt(2.0 * std::numbers::pi) *
                     test::make_problem("light_dark", {"light=-5", "min_noise=0.5"})
                         ->observation_likelihood(at(0), left1, at(0), reading(0.0))),
              5.5, 1e-9);
  // step() draws the readings with that spread: 20000 readings at x' = 0 (from -1, right1) and at x' = 10.
  Rng rng(3);
  auto observation = problem->make_observation();
  for (const auto& [from, expected_sigma] : {std::pair{-1, 10.0001}, std::pair{9, 1e-4}}) {
    const int count = 20000;
    double sum = 0.0, squares = 0.0;
    for (int i = 0; i < count; ++i) {
      LightDarkState s = at(from);
      problem->step(s, right1, rng, *observation);
      const double o = static_cast<const LightDarkObservation&>(*observation).reading - s.position;
      sum += o;
      squares += o * o;
    }
    const double mean = sum / count, sd = std::sqrt(squares / count - mean * mean);
    // 4 standard errors: of the mean sigma / sqrt(n), of the standard deviation sigma / sqrt(2 n).
    EXPECT_NEAR(mean, 0.0, 4.0 * expected_sigma / std::sqrt(count)) << from;
    EXPECT_NEAR(sd, expected_sigma, 4.0 * expected_sigma / std::sqrt(2.0 * count)) << from;
  }
}

TEST(LightDarkProblem, ObservationsCompareByTheirReading) {
  const auto a = reading(1.25), b = reading(1.25), c = reading(1.2500000001);
  EXPECT_TRUE(a.equals(b));
  EXPECT_EQ(a.hash(), b.hash());
  EXPECT_FALSE(a.equals(c));
  const auto plus = reading(0.0), minus = reading(-0.0);
  EXPECT_TRUE(plus.equals(minus));
  EXPECT_EQ(plus.hash(), minus.hash());
  EXPECT_FALSE(plus.equals(ended()));
  EXPECT_TRUE(ended().equals(ended()));
  EXPECT_EQ(ended().hash(), ended().hash());
  const auto copy = c.clone();
  EXPECT_TRUE(copy->equals(c));
  EXPECT_EQ(copy->hash(), c.hash());
}

TEST(LightDarkProblem, TheUpperBoundIsThePerfectInformationValue) {
  const auto problem = test::make_problem("light_dark");
  const auto* bound = problem_interface<ValueBound>(*problem);
  ASSERT_NE(bound, nullptr);
  // n moves to the origin, then declare: -(1 - 0.95^n) / 0.05 + 100 * 0.95^n.
  EXPECT_DOUBLE_EQ(bound->upper_bound(at(0)), 100.0);
  EXPECT_NEAR(bound->upper_bound(at(9)), 88.3, 1e-9);                 // n = 2: -10, +1
  EXPECT_NEAR(bound->upper_bound(at(5)), 72.85371249999997, 1e-9);    // n = 5
  EXPECT_NEAR(bound->upper_bound(at(55)), 63.80047553124997, 1e-9);   // n = 7: +10 into the wall, -10 six times
  EXPECT_NEAR(bound->upper_bound(at(30)), 82.88499999999998, 1e-9);   // n = 3
  LightDarkState declared = at(0);
  declared.declared = true;
  EXPECT_EQ(bound->upper_bound(declared), 0.0);
  // The fully observed shortest-path policy (the preferred actions) collects exactly the bound, and the
  // default policy (which does not read the position) no more, from every position of the line.
  const auto* policy = problem_interface<DefaultPolicy>(*problem);
  ASSERT_NE(policy, nullptr);
  auto preferred = [&](const State& s, Rng&) {
    std::vector<Action> out;
    problem->preferred_actions(s, out);
    return out.front();
  };
  auto default_policy = [&](const State& s, Rng& rng) { return policy->default_action(s, rng); };
  for (int x = -60; x <= 60; ++x) {
    const LightDarkState s = at(x, x, x);
    EXPECT_NEAR(play(*problem, s, preferred), bound->upper_bound(s), 1e-9) << x;
    EXPECT_LE(play(*problem, at(x, -60, 60), default_policy), bound->upper_bound(s) + 1e-9) << x;
    EXPECT_LE(play(*problem, at(x, -60, 60), [](const State&, Rng&) { return declare; }), bound->upper_bound(s)) << x;
  }
  // With a discount where the origin is not worth reaching from afar, the bound is the best of the rest.
  // Radius 3000, discount 0.999: n(3000) = 300, and 100 * 0.999^300 - 1000 (1 - 0.999^300) = -185.2, below
  // declaring at once (-100), which is above never declaring (-1000); n(2000) = 200 gives -99.5, above -100.
  const auto far = test::make_problem("light_dark", {"radius=3000", "discount=0.999"});
  const auto* far_bound = problem_interface<ValueBound>(*far);
  EXPECT_DOUBLE_EQ(far_bound->upper_bound(at(3000, 3000, 3000)), -100.0);
  const double g = std::pow(0.999, 200);
  EXPECT_NEAR(far_bound->upper_bound(at(2000, 2000, 2000)), 100.0 * g - 1000.0 * (1.0 - g), 1e-9);
  EXPECT_NEAR(100.0 * g - 1000.0 * (1.0 - g), -99.5, 0.05);
}

TEST(LightDarkProblem, TheDefaultPolicyLocalisesAgainstAWall) {
  const auto problem = test::make_problem("light_dark");
  const auto* policy = problem_interface<DefaultPolicy>(*problem);
  ASSERT_NE(policy, nullptr);
  Rng rng(2);
  // From the start's interval [-30, 30]: 9 moves of -10 gather it at -60 (from 30: 30 - 90 clamps to -60),
  // 6 of +10 reach 0, then declare: -(1 - 0.95^15) / 0.05 + 100 * 0.95^15 = 35.5949, whatever the position.
  auto default_policy = [&](const State& s, Rng& r) { return policy->default_action(s, r); };
  for (int x = -30; x <= 30; ++x) {
    int steps = 0;
    EXPECT_NEAR(play(*problem, at(x), default_policy, &steps), 35.59494761917038, 1e-9) << x;
    EXPECT_EQ(steps, 16) << x;
  }
  EXPECT_EQ(policy->default_action(at(7), rng), left10);
  // An interval nearer the right wall goes right: [-5, 20] takes 7 + 6 moves to the right, 8 + 6 to the left.
  EXPECT_EQ(policy->default_action(at(3, -5, 20), rng), right10);
  // A known position: the shortest path, then declare.
  EXPECT_EQ(policy->default_action(at(9, 9, 9), rng), left10);
  EXPECT_EQ(policy->default_action(at(5, 5, 5), rng), left1);
  EXPECT_EQ(policy->default_action(at(0, 0, 0), rng), declare);
  // It reads the interval only, never the position.
  EXPECT_EQ(policy->default_action(at(0, -30, 30), rng), policy->default_action(at(25, -30, 30), rng));
}

TEST(LightDarkProblem, PrefersTheFirstMovesOfTheShortestPaths) {
  const auto problem = test::make_problem("light_dark");
  const std::vector<std::pair<int, std::vector<Action>>> expected{
      {0, {declare}},       {1, {left1}},           {-1, {right1}},          {5, {left1}},
      {9, {left10, right1}}, {6, {left10, right1}}, {15, {left10, left1}},   {-15, {right1, right10}},
      {55, {right10}},      {-55, {left10}},        {60, {left10}},          {-60, {right10}}};
  std::vector<Action> preferred;
  for (const auto& [x, actions] : expected) {
    problem->preferred_actions(at(x), preferred);
    EXPECT_EQ(preferred, actions) << x;
  }
  LightDarkState declared = at(0);
  declared.declared = true;
  problem->preferred_actions(declared, preferred);
  EXPECT_TRUE(preferred.empty());
}

TEST(LightDarkProblem, ReinvigorationPutsTheParticleAtTheReadingInsideItsInterval) {
  const auto problem = test::make_problem("light_dark");
  const auto* hook = problem_interface<ParticleReinvigoration>(*problem);
  ASSERT_NE(hook, nullptr);
  Rng rng(1);
  auto made = hook->consistent_state(at(3, -5, 20), right10, reading(10.4), rng);
  ASSERT_TRUE(made);
  EXPECT_EQ(static_cast<const LightDarkState&>(*made).position, 10);
  EXPECT_EQ(static_cast<const LightDarkState&>(*made).low, -5);
  made = hook->consistent_state(at(3, -5, 20), right10, reading(40.0), rng);
  EXPECT_EQ(static_cast<const LightDarkState&>(*made).position, 20);
  made = hook->consistent_state(at(3, -5, 20), right10, reading(-9.6), rng);
  EXPECT_EQ(static_cast<const LightDarkState&>(*made).position, -5);
  EXPECT_FALSE(hook->consistent_state(at(0), declare, ended(), rng));
}

TEST(LightDarkProblem, ObservationsAndStatesAsJson) {
  const auto problem = test::make_problem("light_dark");
  const auto* text = dynamic_cast<const ObservationText*>(problem.get());
  ASSERT_NE(text, nullptr);
  EXPECT_EQ(text->observation_to_json(reading(2.5)), nlohmann::json(2.5));
  EXPECT_EQ(text->observation_to_json(ended()), nlohmann::json("end"));
  auto read = problem->make_observation();
  text->observation_from_json(nlohmann::json(-3.75), at(0), left1, *read);
  EXPECT_TRUE(read->equals(reading(-3.75)));
  text->observation_from_json(nlohmann::json("end"), at(0), declare, *read);
  EXPECT_TRUE(read->equals(ended()));
  EXPECT_THROW(text->observation_from_json(nlohmann::json("end"), at(0), left1, *read), UsageError);
  EXPECT_THROW(text->observation_from_json(nlohmann::json(1.0), at(0), declare, *read), UsageError);
  EXPECT_EQ(text->state_to_json(at(4, -2, 7)),
            (nlohmann::json{{"position", 4}, {"low", -2}, {"high", 7}, {"declared", false}}));
}

TEST(LightDarkProblem, SuggestionsAndTheSolversTheyReach) {
  ASSERT_TRUE(descriptor().suggest);
  using Settings = std::vector<std::pair<std::string, ParamValue>>;
  const ProblemSuggestions suggested = descriptor().suggest(ParamValues(descriptor().parameters));
  EXPECT_EQ(suggested.settings, (Settings{{"max_depth", std::int64_t{30}},
                                          {"rollout", std::string("problem")},
                                          {"exploration", 40.0}}));
  EXPECT_EQ(suggested.max_steps, 100);
  // Every suggested key is declared, and the three classic solvers run with the particle filter.
  for (const char* solver : {"pomcp", "pomcpow", "despot"})
    EXPECT_NO_THROW(test::configure("light_dark", "particles", solver)) << solver;
}

TEST(LightDarkProblem, RefusesImpossibleParametersNamingThePlugin) {
  for (const auto& bad : std::vector<std::vector<std::string>>{
           {"initial_halfwidth=61"}, {"radius=0"}, {"min_noise=0"}, {"discount=1"}, {"discount=0"}}) {
    const std::string message = test::problem_creation_error("light_dark", bad);
    EXPECT_NE(message.find("light_dark"), std::string::npos) << bad[0] << ": " << message;
  }
  EXPECT_EQ(test::problem_creation_error("light_dark", {"radius=30", "initial_halfwidth=30"}), "");
}

}  // namespace
}  // namespace aippms
