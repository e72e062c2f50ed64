// The `pomcp` solver plugin, through the registry and the public interfaces, on the Tiger POMDP of
// tests/support/tiger.hpp (and on rover + discrete when those plugins are built).
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../../solvers/pomcp/pomcp_planner.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "support/episode.hpp"
#include "support/plugins.hpp"
#include "support/tiger.hpp"

namespace {

using namespace aippms;
using test::TigerBelief;
using test::TigerBeliefOptions;
using test::TigerProblem;

std::shared_ptr<const RolloutPolicy> random_rollout() {
  static const std::shared_ptr<const RolloutPolicy> rollout = make_rollout(test::component("random"));
  return rollout;
}

std::unique_ptr<Planner> make_planner(std::shared_ptr<const Problem> problem, const std::vector<std::string>& texts,
                                      std::uint64_t seed, std::shared_ptr<const RolloutPolicy> rollout = nullptr) {
  auto solver = make_solver(test::component("pomcp", texts));
  return solver->planner(PlanningContext{std::move(problem), nullptr, rollout ? rollout : random_rollout(), seed});
}

using test::contains;
using test::Episode;
using test::mean_wall_ms;
using test::run_episode;

// A rollout policy for the tests: uniformly random through the state, and it checks what it is given.
class CheckingRollout final : public RolloutPolicy {
 public:
  explicit CheckingRollout(bool needs_belief) : needs_belief_(needs_belief) {}
  Action action(const RolloutInput& input, Rng& rng) const override {
    ++calls;
    if (!input.state) ++without_state;
    if (input.belief) {
      ++with_belief;
      // The belief followed the state down the tree and the rollout: as many updates as problem steps.
      const auto& belief = dynamic_cast<const TigerBelief&>(*input.belief);
      if (input.state && belief.updates() != test::as_tiger(*input.state).steps) ++out_of_step;
    }
    std::vector<Action> feasible;
    input.problem.actions(*input.state, feasible);
    if (feasible.empty()) return no_action;
    return feasible[rng.uniform_int(static_cast<int>(feasible.size()))];
  }
  bool needs_belief() const override { return needs_belief_; }

  mutable long calls = 0, without_state = 0, with_belief = 0, out_of_step = 0;

 private:
  bool needs_belief_;
};

// Tiger's rewards span 110 (-100 to +10) and the UCB constant must be of that order (Silver and Veness
// use R_hi - R_lo). The default 1.0 (the paper's, for AIPPMS rewards) makes the search on Tiger nearly
// greedy: one unlucky -100 among an action's first tries hides it for good.
constexpr const char* tiger_exploration = "exploration=110";

// Always listens: a rollout that never opens a door, so leaf values do not drown the tree's -45 vs -1.
class ListenRollout final : public RolloutPolicy {
 public:
  Action action(const RolloutInput&, Rng&) const override { return TigerProblem::listen; }
};

TEST(PomcpTiger, ListensFromTheUniformBelief) {
  // At P(left) = 0.5 opening a door is worth 0.5 * 10 + 0.5 * (-100) = -45 now, listening -1, and
  // listening stays best at every horizon. Random rollouts (about -30 per step on Tiger) swamp deep trees
  // with noise, so the random-rollout check uses 4 steps; the listening rollout looks 10 steps ahead.
  auto problem = test::make_tiger();
  const TigerBelief uniform(0.5);
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    auto planner = make_planner(problem, {"tree_queries=5000", "max_depth=4", tiger_exploration}, seed);
    EXPECT_EQ(planner->plan(uniform, nullptr).action, TigerProblem::listen) << "random rollout, seed " << seed;
    auto deep = make_planner(problem, {"tree_queries=5000", "max_depth=10", tiger_exploration}, seed,
                             std::make_shared<ListenRollout>());
    EXPECT_EQ(deep->plan(uniform, nullptr).action, TigerProblem::listen) << "listen rollout, seed " << seed;
  }
}

TEST(PomcpTiger, OpensTheOtherDoorWhenAlmostSure) {
  // One step at P(left) = 0.97: open right 0.97 * 10 + 0.03 * (-100) = 6.7, listen -1, open left
  // 0.97 * (-100) + 0.03 * 10 = -96.7. (Over longer horizons opening right stays best, but only by about
  // one unit, 12.80 vs 11.71 at 10 steps, which tree search with random rollouts cannot resolve reliably.)
  auto problem = test::make_tiger();
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    auto planner = make_planner(problem, {"tree_queries=5000", "max_depth=1", tiger_exploration}, seed);
    EXPECT_EQ(planner->plan(TigerBelief(0.97), nullptr).action, TigerProblem::open_right) << "seed " << seed;
    EXPECT_EQ(planner->plan(TigerBelief(0.03), nullptr).action, TigerProblem::open_left) << "seed " << seed;
  }
  // The root values are the sample means of the immediate rewards.
  pomcp::Settings settings;
  settings.tree_queries = 5000;
  settings.max_depth = 1;
  settings.exploration = 110;
  pomcp::PomcpPlanner planner(settings, problem, random_rollout(), 9);
  planner.plan(TigerBelief(0.97), nullptr);
  for (const auto& a : planner.root_actions()) {
    if (a.action == TigerProblem::listen) {
      EXPECT_EQ(a.value, -1.0);
    }
    if (a.action == TigerProblem::open_right) {
      EXPECT_NEAR(a.value, 6.7, 1.5);  // reward sd 18.8, thousands of visits
      EXPECT_GT(a.visits, 2500);
    }
  }
}

TEST(PomcpTiger, LooksTwoStepsAhead) {
  // With two steps at P(left) = 0.97 (value iteration by hand): opening right now earns 6.7 and then at
  // best -1 (listening from the reset belief), 6.7 - 0.95 = 5.75; listening first earns -1, then with
  // probability 0.829 the tiger is heard left (P(left) = 0.9946, open right: 9.40) and otherwise heard right
  // (P(left) = 0.851, listen again: -1), so -1 + 0.95 * (0.829 * 9.40 - 0.171) = 6.24. Listening wins.
  auto problem = test::make_tiger();
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    auto planner = make_planner(problem, {"tree_queries=5000", "max_depth=2", tiger_exploration}, seed);
    EXPECT_EQ(planner->plan(TigerBelief(0.97), nullptr).action, TigerProblem::listen) << "seed " << seed;
  }
}

TEST(Pomcp, NeverReturnsAnInfeasibleActionOnTiger) {
  auto problem = test::make_tiger();
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    for (const char* queries : {"tree_queries=1", "tree_queries=3", "tree_queries=200"}) {
      SCOPED_TRACE(std::string(queries) + ", seed " + std::to_string(seed));
      auto planner = make_planner(problem, {queries}, seed);
      const Episode e = run_episode(*problem, std::make_shared<TigerBelief>(0.5), *planner, 10 + seed, 15);
      EXPECT_EQ(e.actions.size(), 15u);
    }
  }
}

// The rollout policies to try on field problems: random, and gcb when that plugin is built.
std::vector<std::pair<std::string, std::shared_ptr<const RolloutPolicy>>> field_rollouts() {
  std::vector<std::pair<std::string, std::shared_ptr<const RolloutPolicy>>> out{{"random", random_rollout()}};
  if (test::plugins().find("gcb")) out.emplace_back("gcb", make_rollout(test::component("gcb")));
  return out;
}

TEST(Pomcp, NeverReturnsAnInfeasibleActionOnFieldProblems) {
  // Small grids and tight budgets, so that the feasible set shrinks and every episode ends.
  const std::vector<std::pair<std::string, std::vector<std::string>>> problems = {
      {"rover", {"size=4", "budget=9"}}, {"isrs", {"size=4", "rocks=3", "beacons=2", "budget=10"}}};
  if (!test::plugins().find("discrete")) GTEST_SKIP() << "the discrete belief plugin is not built";
  int ran = 0;
  for (const auto& [name, texts] : problems) {
    if (!test::plugins().find(name)) continue;
    auto problem = test::make_problem(name, texts);
    Rng belief_rng(1);  // the belief draws nothing from it
    auto belief = make_belief_model(test::component("discrete"))->initial_belief(problem, belief_rng);
    for (const auto& [rollout_name, rollout] : field_rollouts()) {
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        for (const std::vector<std::string>& solver_texts :
             {std::vector<std::string>{"tree_queries=2"}, std::vector<std::string>{"tree_queries=100"},
              std::vector<std::string>{"tree_queries=50", "max_depth=12"}}) {
          SCOPED_TRACE(name + " with " + rollout_name + ", " + solver_texts.front() + ", seed " + std::to_string(seed));
          auto planner = make_planner(problem, solver_texts, seed, rollout);
          const Episode e = run_episode(*problem, belief, *planner, 20 + seed, 200);
          EXPECT_TRUE(e.terminal);
          ++ran;
        }
      }
    }
  }
  if (ran == 0) GTEST_SKIP() << "neither the rover nor the isrs problem plugin is built";
}

TEST(Pomcp, SameSeedGivesTheSameActions) {
  auto problem = test::make_tiger();
  for (std::uint64_t seed : {7, 8}) {
    auto first = make_planner(problem, {"tree_queries=300"}, seed);
    auto second = make_planner(problem, {"tree_queries=300"}, seed);
    const Episode a = run_episode(*problem, std::make_shared<TigerBelief>(0.5), *first, 3, 12);
    const Episode b = run_episode(*problem, std::make_shared<TigerBelief>(0.5), *second, 3, 12);
    EXPECT_EQ(a.actions, b.actions) << "seed " << seed;
    ASSERT_EQ(a.statistics.size(), b.statistics.size());
    for (std::size_t i = 0; i < a.statistics.size(); ++i) {
      EXPECT_EQ(a.statistics[i].nodes, b.statistics[i].nodes) << "seed " << seed << " step " << i;
      EXPECT_EQ(a.statistics[i].max_depth, b.statistics[i].max_depth) << "seed " << seed << " step " << i;
    }
  }
}

TEST(Pomcp, TerminalBeliefIsAnError) {
  auto problem = test::make_tiger();
  auto planner = make_planner(problem, {}, 1);
  TigerBeliefOptions terminal;
  terminal.terminal = true;
  try {
    planner->plan(TigerBelief(0.5, terminal), nullptr);
    FAIL() << "planning on a terminal belief did not throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("terminal"), std::string::npos) << e.what();
  }
  // Samples that are all terminal although the belief is not: an error after 1000 in a row.
  TigerBeliefOptions samples;
  samples.terminal_samples = true;
  try {
    planner->plan(TigerBelief(0.5, samples), nullptr);
    FAIL() << "planning with only terminal samples did not throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("1000"), std::string::npos) << e.what();
  }
  // The planner stays usable.
  EXPECT_EQ(planner->plan(TigerBelief(0.5), nullptr).status, PlanStatus::ok);
}

TEST(Pomcp, NoFeasibleActionIsAnError) {
  {
    TigerBeliefOptions options;
    options.no_actions = true;
    auto planner = make_planner(test::make_tiger(), {}, 1);
    try {
      planner->plan(TigerBelief(0.5, options), nullptr);
      FAIL() << "planning without a feasible action did not throw";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("no feasible action"), std::string::npos) << e.what();
    }
  }
  if (!test::plugins().find("rover") || !test::plugins().find("discrete"))
    GTEST_SKIP() << "the rover problem or the discrete belief plugin is not built";
  // A rover belief at the goal with the budget spent: terminal, so an error rather than a crash.
  auto problem = test::make_field_problem("rover", {"size=3", "budget=5"});
  Rng belief_rng(1);  // the belief draws nothing from it
  auto belief = make_belief_model(test::component("discrete"))->initial_belief(problem, belief_rng);
  const auto& field = as_field_belief(*belief);
  AgentState done = field.agent();
  done.location = problem->goal();
  done.spent = problem->budget();
  auto stuck = field.conditioned(done, {});
  ASSERT_TRUE(stuck->is_terminal());
  auto planner = make_planner(problem, {}, 1);
  EXPECT_THROW(planner->plan(*stuck, nullptr), Error);
}

TEST(Pomcp, Statistics) {
  auto problem = test::make_tiger();
  {
    auto planner = make_planner(problem, {"tree_queries=500", "max_depth=4"}, 1);
    const Plan plan = planner->plan(TigerBelief(0.5), nullptr);
    EXPECT_EQ(plan.statistics.iterations, 500);
    EXPECT_GE(plan.statistics.nodes, 2);
    EXPECT_LE(plan.statistics.nodes, 1 + 500);  // the root plus at most one new node per query
    EXPECT_GE(plan.statistics.max_depth, 1);
    EXPECT_LE(plan.statistics.max_depth, 4);
    EXPECT_GE(plan.statistics.wall_ms, 0.0);
  }
  {
    auto planner = make_planner(problem, {"tree_queries=100000000", "max_time_ms=0.000001"}, 1);
    const Plan plan = planner->plan(TigerBelief(0.5), nullptr);
    EXPECT_GE(plan.statistics.iterations, 1);
    EXPECT_LT(plan.statistics.iterations, 100000000);
    EXPECT_TRUE(contains({TigerProblem::listen, TigerProblem::open_left, TigerProblem::open_right}, plan.action));
  }
  {
    // One query: the root's one tried action is the answer, and the tree is the root and one child.
    auto planner = make_planner(problem, {"tree_queries=1"}, 3);
    const Plan plan = planner->plan(TigerBelief(0.5), nullptr);
    EXPECT_EQ(plan.statistics.iterations, 1);
    EXPECT_EQ(plan.statistics.nodes, 2);
    EXPECT_EQ(plan.statistics.max_depth, 1);
  }
}

TEST(Pomcp, RootVisitsAddUpAndUntriedActionsComeFirst) {
  auto problem = test::make_tiger();
  pomcp::Settings settings;
  settings.tree_queries = 3;
  pomcp::PomcpPlanner planner(settings, problem, random_rollout(), 5);
  planner.plan(TigerBelief(0.5), nullptr);
  for (const auto& a : planner.root_actions()) EXPECT_EQ(a.visits, 1) << problem->action_name(a.action);
  settings.tree_queries = 400;
  pomcp::PomcpPlanner bigger(settings, problem, random_rollout(), 5);
  bigger.plan(TigerBelief(0.5), nullptr);
  long sum = 0;
  for (const auto& a : bigger.root_actions()) sum += a.visits;
  EXPECT_EQ(sum, 400);
}

TEST(Pomcp, BeliefIsCarriedOnlyForPoliciesThatReadIt) {
  auto problem = test::make_tiger();
  for (bool needs : {false, true}) {
    SCOPED_TRACE(needs ? "belief rollout" : "state rollout");
    auto counter = std::make_shared<long>(0);
    TigerBeliefOptions options;
    options.update_counter = counter;
    const TigerBelief root(0.5, options);
    auto rollout = std::make_shared<CheckingRollout>(needs);
    auto planner = make_planner(problem, {"tree_queries=300", "max_depth=6"}, 4, rollout);
    const Plan plan = planner->plan(root, nullptr);
    EXPECT_GT(rollout->calls, 0);
    EXPECT_EQ(rollout->without_state, 0);
    EXPECT_EQ(rollout->out_of_step, 0);
    if (needs) {
      EXPECT_EQ(rollout->with_belief, rollout->calls);
      // Lazily: at most one update per tree node (its belief, cached) plus the rollouts' own steps.
      EXPECT_GT(*counter, 0);
      EXPECT_LE(*counter, plan.statistics.nodes - 1 + rollout->calls);
    } else {
      EXPECT_EQ(rollout->with_belief, 0);
      EXPECT_EQ(*counter, 0);  // no belief was ever updated
    }
  }
}

TEST(Pomcp, ParametersAndRequirements) {
  const PluginRecord* record = test::plugins().find("pomcp");
  ASSERT_NE(record, nullptr);
  EXPECT_EQ(record->descriptor.kind, PluginKind::solver);
  EXPECT_TRUE(record->descriptor.requirements.rollout);
  EXPECT_FALSE(record->descriptor.requirements.field_problem);
  EXPECT_FALSE(record->descriptor.requirements.observation_likelihood);
  const ParamValues defaults(record->descriptor.parameters);
  EXPECT_EQ(defaults.integer("tree_queries"), 100);
  EXPECT_EQ(defaults.integer("max_depth"), 5);
  EXPECT_EQ(defaults.real("exploration"), 1.0);
  EXPECT_EQ(defaults.text("rollout"), "random");
  EXPECT_EQ(defaults.real("max_time_ms"), 0.0);
  EXPECT_THROW(test::component("pomcp", {"tree_queries=0"}), UsageError);
  EXPECT_THROW(test::component("pomcp", {"max_depth=0"}), UsageError);
  EXPECT_THROW(test::component("pomcp", {"exploration=-1"}), UsageError);
  EXPECT_THROW(test::component("pomcp", {"max_time_ms=-1"}), UsageError);
  EXPECT_NO_THROW(test::component("pomcp", {"tree_queries=1", "max_depth=1", "exploration=0"}));

  auto solver = make_solver(test::component("pomcp"));
  PlanningContext context;
  context.problem = test::make_tiger();
  EXPECT_THROW(solver->planner(context), UsageError);  // no rollout policy
}

TEST(Pomcp, Timing) {
  auto problem = test::make_tiger();
  auto planner = make_planner(problem, {}, 11);  // 100 queries, depth 5
  const Episode tiger = run_episode(*problem, std::make_shared<TigerBelief>(0.5), *planner, 5, 200);
  std::cout << "[ timing   ] pomcp on tiger, 100 queries, depth 5, random rollout: " << mean_wall_ms(tiger)
            << " ms per planning step\n";
  if (!test::plugins().find("discrete")) return;
  for (const char* name : {"rover", "isrs"}) {
    if (!test::plugins().find(name)) continue;
    auto field = test::make_problem(name);
    Rng belief_rng(1);  // the belief draws nothing from it
    auto belief = make_belief_model(test::component("discrete"))->initial_belief(field, belief_rng);
    for (const auto& [rollout_name, rollout] : field_rollouts()) {
      auto p = make_planner(field, {}, 11, rollout);
      const Episode e = run_episode(*field, belief, *p, 5, 30);
      for (const auto& s : e.statistics) EXPECT_EQ(s.iterations, 100);
      std::cout << "[ timing   ] pomcp on " << name << " 10x10 + discrete, 100 queries, depth 5, " << rollout_name
                << " rollout: " << mean_wall_ms(e) << " ms per planning step (" << e.actions.size() << " steps)\n";
    }
  }
}

}  // namespace
