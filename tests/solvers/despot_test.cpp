// The `despot` solver plugin (solvers/despot/despot_planner.hpp) and the bounds it reads: known best actions
// on Tiger, the root's bounds in order, the CPU time limit, the regularisation, and the problems'
// ValueBound and DefaultPolicy (RockSample's upper bound against value iteration of the fully observed
// problem, Tiger's in closed form, the `problem` rollout).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../../problems/rocksample/rocksample_state.hpp"
#include "../../solvers/despot/despot_planner.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/observation_text.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/run/component.hpp"
#include "support/history_search.hpp"
#include "support/plugins.hpp"
#include "support/tiger.hpp"

namespace aippms {
namespace {

using test::TigerBelief;
using test::TigerProblem;

std::shared_ptr<const RolloutPolicy> rollout_named(const std::string& name) {
  return make_rollout(test::component(name));
}

despot::DespotPlanner make_despot(std::shared_ptr<const Problem> problem, despot::Settings settings,
                                  std::uint64_t seed, const std::string& rollout = "random") {
  return despot::DespotPlanner(settings, std::move(problem), rollout_named(rollout), seed);
}

// Trials only: a run that depends on the clock is not reproducible.
despot::Settings trials_only(long trials, long scenarios = 500) {
  despot::Settings s;
  s.iterations = trials;
  s.scenarios = scenarios;
  s.max_time_ms = 0.0;
  return s;
}

// After hearing the tiger left twice, P(left) = 0.85^2 / (0.85^2 + 0.15^2) = 0.9698; without a horizon
// opening right is worth 25.10 and listening 24.38 (tests/support/tiger.hpp). The test problem has no
// ValueBound, so this is the generic upper bound with the random rollout.
TEST(DespotTiger, OpensTheSafeDoorAfterHearingTheTigerTwice) {
  auto problem = test::make_tiger();
  const double p_left = 0.85 * 0.85 / (0.85 * 0.85 + 0.15 * 0.15);
  for (std::uint64_t seed : {1, 2, 3}) {
    auto planner = make_despot(problem, trials_only(2000), seed);
    const Plan plan = planner.plan(TigerBelief(p_left), nullptr);
    EXPECT_EQ(plan.action, TigerProblem::open_right) << "seed " << seed;
  }
  // At P(left) = 1/2 opening a door loses 45 on average: listen.
  auto planner = make_despot(problem, trials_only(2000), 4);
  EXPECT_EQ(planner.plan(TigerBelief(0.5), nullptr).action, TigerProblem::listen);
}

// The `tiger` plugin with a horizon of 6 (its ValueBound and its default policy, listening) with the
// particle belief after two "left" readings: with 4 steps left at P(left) = 0.9698, opening right is worth
// 8.87 and listening 5.42 (value iteration over the belief, as in tests/problems/tiger_test.cpp).
TEST(DespotTiger, WithTheTigerPluginsBoundAndParticlesOpensRight) {
  std::shared_ptr<const Problem> problem = test::make_problem("tiger", {"horizon=6"});
  const auto& text = dynamic_cast<const ObservationText&>(*problem);
  auto model = make_belief_model(test::component("particles", {"particles=5000"}));
  Rng rng(7);
  std::shared_ptr<const Belief> belief = model->initial_belief(problem, rng);
  auto heard = problem->make_observation();
  const Action listen = test::action_named(*problem, "listen");
  text.observation_from_json("left", *belief->sample(rng), listen, *heard);
  belief = belief->update(listen, *heard, rng);
  belief = belief->update(listen, *heard, rng);
  for (std::uint64_t seed : {1, 2, 3}) {
    auto planner = make_despot(problem, trials_only(2000), seed, "problem");
    const Plan plan = planner.plan(*belief, nullptr);
    std::string why;
    for (const auto& a : planner.root_actions())
      why += fmt::format(" {} [{:.3f}, {:.3f}] {} trials;", problem->action_name(a.action), a.lower, a.upper, a.trials);
    EXPECT_EQ(problem->action_name(plan.action), "open_right")
        << "seed " << seed << ", " << plan.statistics.iterations << " trials:" << why;
  }
}

TEST(Despot, RootLowerBoundNeverExceedsItsUpperBound) {
  std::vector<std::pair<std::shared_ptr<const Problem>, std::string>> cases{
      {test::make_tiger(), "random"},
      {test::make_problem("tiger"), "problem"},
      {test::make_problem("rocksample", {"size=7", "rocks=8"}), "problem"},
      {test::make_problem("rocksample", {"size=5", "rocks=5"}), "random"}};
  for (const auto& [problem, rollout] : cases) {
    auto model = make_belief_model(test::component("particles"));
    Rng rng(3);
    auto belief = model->initial_belief(problem, rng);
    for (long trials : {1L, 10L, 300L}) {
      auto planner = make_despot(problem, trials_only(trials, 200), 5, rollout);
      const Plan plan = planner.plan(*belief, nullptr);
      const auto bounds = planner.root_bounds();
      EXPECT_LE(bounds.lower, bounds.upper + 1e-9) << problem->name() << " after " << trials << " trials";
      EXPECT_LE(bounds.default_value, bounds.lower + 1e-9) << problem->name();
      for (const auto& a : planner.root_actions())
        EXPECT_LE(a.lower, a.upper + 1e-9) << problem->name() << " " << problem->action_name(a.action);
      EXPECT_LE(plan.statistics.iterations, trials);
    }
  }
}

double planner_value(const Plan& plan, const std::string& key) {
  for (const auto& [name, value] : plan.statistics.values)
    if (name == key) return value;
  ADD_FAILURE() << "no planner value " << key;
  return 0.0;
}

// Anytime: the CPU limit stops the search within about one trial of it, and more time buys more trials.
TEST(Despot, StopsAtItsCpuTimeLimit) {
  std::shared_ptr<const Problem> problem = test::make_problem("rocksample", {"size=7", "rocks=8"});
  auto model = make_belief_model(test::component("particles"));
  Rng rng(1);
  auto belief = model->initial_belief(problem, rng);
  long trials_at[2] = {0, 0};
  const double limits[2] = {20.0, 80.0};
  for (int i = 0; i < 2; ++i) {
    despot::Settings s;
    s.max_time_ms = limits[i];
    auto planner = make_despot(problem, s, 2, "problem");
    const Plan plan = planner.plan(*belief, nullptr);
    const double cpu = planner_value(plan, "cpu_ms");
    EXPECT_GE(cpu, limits[i]) << "the search ends only when the time is up (or the bounds meet)";
    EXPECT_LT(cpu, limits[i] + 15.0) << "a trial of RockSample(7,8) takes well under 15 ms";
    trials_at[i] = plan.statistics.iterations;
  }
  EXPECT_GT(trials_at[1], trials_at[0]);
}

TEST(Despot, SameSeedSameSearch) {
  auto problem = test::make_tiger();
  auto a = make_despot(problem, trials_only(200), 9), b = make_despot(problem, trials_only(200), 9);
  const Plan pa = a.plan(TigerBelief(0.7), nullptr), pb = b.plan(TigerBelief(0.7), nullptr);
  EXPECT_EQ(pa.action, pb.action);
  EXPECT_EQ(pa.statistics.nodes, pb.statistics.nodes);
  EXPECT_EQ(a.root_bounds().lower, b.root_bounds().lower);
}

// With a large lambda every policy node costs more than any gain, so the search prunes at once and the tree
// stays small; the answer is still a feasible action.
TEST(Despot, RegularisationPrunesTheTree) {
  auto problem = test::make_tiger();
  despot::Settings loose = trials_only(300, 100), strict = loose;
  strict.lambda = 1e6;
  auto free_search = make_despot(problem, loose, 3), pruned = make_despot(problem, strict, 3);
  const Plan a = free_search.plan(TigerBelief(0.5), nullptr), b = pruned.plan(TigerBelief(0.5), nullptr);
  EXPECT_LT(b.statistics.nodes, a.statistics.nodes);
  EXPECT_GE(b.action, TigerProblem::listen);
  EXPECT_LE(b.action, TigerProblem::open_right);
}

TEST(Despot, RefusesValuesOutOfRange) {
  for (const char* bad : {"xi=0", "xi=1.5", "scenarios=0", "lambda=-1", "max_time_ms=-1", "max_depth=0"})
    EXPECT_THROW(make_solver(test::component("despot", {bad})), UsageError) << bad;
}

// ---- Bounds and the default policy ----

using rocksample::RockSampleState;

// The fully observed RockSample by value iteration through the plugin's own step(): every cell, and every
// set of good rocks with at most `most_good` rocks in it (sampling only removes rocks, so these sets are
// closed).
struct FullyObservedValues {
  int size = 0;
  std::vector<std::uint64_t> masks;
  std::vector<double> values;  // [mask index][y][x]
  double at(int x, int y, std::size_t mask_index) const {
    return values[(mask_index * static_cast<std::size_t>(size) + static_cast<std::size_t>(y)) * size + x];
  }
};

RockSampleState rover_state(int x, int y, std::uint64_t good) {
  RockSampleState s;
  s.x = x;
  s.y = y;
  s.good = good;
  return s;
}

// f(state, mask index) for every cell and every set of good rocks of `v`.
template <class F>
void for_each_state(const FullyObservedValues& v, F&& f) {
  for (std::size_t mi = 0; mi < v.masks.size(); ++mi)
    for (int y = 0; y < v.size; ++y)
      for (int x = 0; x < v.size; ++x) f(rover_state(x, y, v.masks[mi]), mi);
}

FullyObservedValues value_iteration(const Problem& problem, int size, int rocks, int most_good) {
  FullyObservedValues v;
  v.size = size;
  for (std::uint64_t m = 0; m < (std::uint64_t{1} << rocks); ++m)
    if (std::popcount(m) <= most_good) v.masks.push_back(m);
  auto index_of = [&](std::uint64_t m) {
    return static_cast<std::size_t>(std::lower_bound(v.masks.begin(), v.masks.end(), m) - v.masks.begin());
  };
  v.values.assign(v.masks.size() * size * size, 0.0);
  auto observation = problem.make_observation();
  std::vector<Action> actions;
  Rng rng(1);
  for (int sweep = 0; sweep < 600; ++sweep) {
    for_each_state(v, [&](const RockSampleState& s, std::size_t mi) {
      problem.actions(s, actions);
      double best = -1e300;
      for (Action a : actions) {
        RockSampleState next = s;
        const double r = problem.step(next, a, rng, *observation);
        const double rest = next.exited ? 0.0 : v.at(next.x, next.y, index_of(next.good));
        best = std::max(best, r + problem.discount() * rest);
      }
      v.values[(mi * size + s.y) * size + s.x] = best;
    });
  }
  return v;
}

void expect_admissible(const std::vector<std::string>& settings, int size, int rocks, int most_good, bool exact) {
  std::shared_ptr<const Problem> problem = test::make_problem("rocksample", settings);
  const auto* bound = problem_interface<ValueBound>(*problem);
  ASSERT_NE(bound, nullptr);
  const FullyObservedValues v = value_iteration(*problem, size, rocks, most_good);
  for_each_state(v, [&](const RockSampleState& s, std::size_t mi) {
    const double u = bound->upper_bound(s), truth = v.at(s.x, s.y, mi);
    EXPECT_GE(u, truth - 1e-9) << "(" << s.x << ", " << s.y << ") good " << s.good;
    if (exact) {
      EXPECT_NEAR(u, truth, 1e-9) << "(" << s.x << ", " << s.y << ") good " << s.good;
    }
  });
  RockSampleState gone;
  gone.exited = true;
  EXPECT_EQ(bound->upper_bound(gone), 0.0);
}

TEST(RockSampleBound, IsThePerfectInformationValueOnSmallGrids) {
  expect_admissible({"size=3", "rocks=2"}, 3, 2, 2, true);
  expect_admissible({"size=5", "rocks=4"}, 5, 4, 4, true);
}

// With more than 14 rocks the bound counts every good rock at its distance: looser, never below the truth.
TEST(RockSampleBound, TheLooseBoundOfManyRocksIsStillAdmissible) {
  expect_admissible({"size=4", "rocks=15"}, 4, 15, 2, false);
}

TEST(TigerBound, IsTheValueOfAlwaysOpeningTheSafeDoor) {
  std::shared_ptr<const Problem> problem = test::make_problem("tiger", {"horizon=10"});
  const auto* bound = problem_interface<ValueBound>(*problem);
  ASSERT_NE(bound, nullptr);
  Rng rng(1);
  auto state = problem->initial_state(rng);
  EXPECT_NEAR(bound->upper_bound(*state), 10.0 * (1.0 - std::pow(0.95, 10)) / 0.05, 1e-9);
  std::shared_ptr<const Problem> endless = test::make_problem("tiger", {"horizon=0"});
  EXPECT_NEAR(problem_interface<ValueBound>(*endless)->upper_bound(*state), 200.0, 1e-9);
}

TEST(ProblemRollout, FollowsTheProblemsDefaultPolicyAndIsRefusedWithoutOne) {
  std::shared_ptr<const Problem> problem = test::make_problem("rocksample", {"size=7", "rocks=8"});
  auto rollout = rollout_named("problem");
  Rng rng(1);
  auto state = problem->initial_state(rng);
  EXPECT_EQ(problem->action_name(rollout->action(RolloutInput{*problem, state.get(), nullptr}, rng)), "east");
  const auto& caps = test::plugins().require("rocksample", PluginKind::problem).descriptor.capabilities;
  EXPECT_TRUE(caps.value_bound);
  EXPECT_TRUE(caps.default_policy);
  const auto why = test::refusal("survey", "gp", "pomcp", {"rollout=problem"});
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("default policy"), std::string::npos) << *why;
  EXPECT_FALSE(test::refusal("rocksample", "particles", "despot", {"rollout=problem"}).has_value());
}

}  // namespace
}  // namespace aippms
