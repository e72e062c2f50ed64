// The `pomcpow` solver plugin, through the registry and the public interfaces, on the Tiger POMDP of
// tests/support/tiger.hpp (and on rover + discrete when those plugins are built). The particle-weight
// and widening checks build the planner class directly (pomcpow_planner.hpp is header-only), since
// they read the tree.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../../solvers/pomcpow/pomcpow_planner.hpp"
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
  auto solver = make_solver(test::component("pomcpow", texts));
  return solver->planner(PlanningContext{std::move(problem), nullptr, rollout ? rollout : random_rollout(), seed});
}

using test::contains;
using test::Episode;
using test::mean_wall_ms;
using test::run_episode;

// Tiger whose likelihood also checks its arguments: `state` must be the state the step started from
// (one step before `next_state`; listening leaves the tiger where it is). Counts the calls.
class CheckedTiger final : public TigerProblem {
 public:
  double observation_likelihood(const State& state, Action action, const State& next_state,
                                const Observation& observation) const override {
    ++calls;
    const auto& s = test::as_tiger(state);
    const auto& next = test::as_tiger(next_state);
    if (s.steps + 1 != next.steps) ++wrong_state;
    if (action == listen && s.tiger_left != next.tiger_left) ++wrong_state;
    return TigerProblem::observation_likelihood(state, action, next_state, observation);
  }
  mutable long calls = 0, wrong_state = 0;
};

// How many children progressive widening allows after `visits` visits: one check per visit, before the
// visit is counted (children <= k * N^alpha), capped by `available`.
long widened_children(long visits, double k, double alpha, long available) {
  long children = 0;
  for (long n = 0; n < visits; ++n)
    if (children < available && static_cast<double>(children) <= k * std::pow(static_cast<double>(n), alpha))
      ++children;
  return children;
}

// Tiger's rewards span 110 (-100 to +10) and the UCB constant must be of that order (Silver and Veness
// use R_hi - R_lo). The default 1.0 (the paper's, for AIPPMS rewards) makes the search on Tiger nearly
// greedy: one unlucky -100 among an action's first tries hides it for good.
constexpr const char* tiger_exploration = "exploration=110";

// Always listens: a rollout that never opens a door, so leaf values do not drown the tree's -45 vs -1.
class ListenRollout final : public RolloutPolicy {
 public:
  Action action(const RolloutInput&, Rng&) const override { return TigerProblem::listen; }
};

TEST(PomcpowTiger, ListensFromTheUniformBelief) {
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

TEST(PomcpowTiger, OpensTheOtherDoorWhenAlmostSure) {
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
  pomcpow::Settings settings;
  settings.tree_queries = 5000;
  settings.max_depth = 1;
  settings.exploration = 110;
  pomcpow::PomcpowPlanner planner(settings, problem, random_rollout(), 9);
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

TEST(Pomcpow, ParticleWeightsAreTheObservationLikelihood) {
  // Every particle (s', r) of a child with observation o under action a must weigh
  // observation_likelihood(s, a, s', o), o being the child's observation (not necessarily the one the
  // step generated). Tiger's likelihood reads only (a, s', o), so the expected weight can be recomputed
  // from the tree; CheckedTiger verifies that the `s` passed is the state the step started from, and that
  // each particle's weight was computed exactly once.
  auto problem = std::make_shared<CheckedTiger>();
  for (bool repeat : {true, false}) {
    SCOPED_TRACE(repeat ? "check_repeat_obs" : "no check_repeat_obs");
    problem->calls = problem->wrong_state = 0;
    pomcpow::Settings settings;
    settings.tree_queries = 2000;
    settings.max_depth = 6;
    settings.check_repeat_obs = repeat;
    pomcpow::PomcpowPlanner planner(settings, problem, random_rollout(), 17);
    planner.plan(TigerBelief(0.7), nullptr);
    long particles = 0, listen_agree = 0, listen_disagree = 0, open = 0;
    planner.for_each_particle([&](const pomcpow::PomcpowPlanner::ParticleView& p) {
      ++particles;
      const double expected = problem->TigerProblem::observation_likelihood(p.state, p.action, p.state, p.observation);
      EXPECT_DOUBLE_EQ(p.weight, expected) << "node " << p.node;
      if (p.action != TigerProblem::listen) {
        ++open;
        EXPECT_DOUBLE_EQ(p.weight, 0.5);
      } else if (test::as_tiger(p.observation).heard_left == test::as_tiger(p.state).tiger_left) {
        ++listen_agree;
        EXPECT_DOUBLE_EQ(p.weight, 0.85);
      } else {
        ++listen_disagree;
        EXPECT_DOUBLE_EQ(p.weight, 0.15);
      }
      if (p.action == TigerProblem::listen) {
        EXPECT_EQ(p.reward, -1.0);
      } else {
        EXPECT_TRUE(p.reward == -100.0 || p.reward == 10.0) << p.reward;
      }
    });
    EXPECT_GT(particles, 100);
    EXPECT_GT(listen_agree, 0);
    EXPECT_GT(listen_disagree, 0);  // particles added to a child whose observation they did not generate
    EXPECT_GT(open, 0);
    EXPECT_EQ(problem->calls, particles);
    EXPECT_EQ(problem->wrong_state, 0);
  }
}

TEST(Pomcpow, WideningFollowsTheSpec) {
  auto problem = test::make_tiger();
  struct Case {
    long queries;
    double k_action, alpha_action, k_observation, alpha_observation;
  };
  for (const Case& c : {Case{3, 1, 0.5, 0.5, 0.5}, Case{5, 1, 0.5, 0.5, 0.5}, Case{200, 10, 0.5, 0.5, 0.5},
                        Case{300, 1, 0.2, 2, 0.3}, Case{50, 1, 0, 1, 0}}) {
    SCOPED_TRACE("queries " + std::to_string(c.queries) + ", k_action " + std::to_string(c.k_action));
    pomcpow::Settings settings;
    settings.tree_queries = c.queries;
    settings.k_action = c.k_action;
    settings.alpha_action = c.alpha_action;
    settings.k_observation = c.k_observation;
    settings.alpha_observation = c.alpha_observation;
    settings.check_repeat_obs = false;  // every widening step is a new child, so the count is exact
    pomcpow::PomcpowPlanner planner(settings, problem, random_rollout(), 2);
    planner.plan(TigerBelief(0.5), nullptr);
    const auto root = planner.root_actions();
    EXPECT_EQ(static_cast<long>(root.size()), widened_children(c.queries, c.k_action, c.alpha_action, 3));
    long visits = 0;
    for (const auto& a : root) {
      visits += a.visits;
      EXPECT_EQ(a.children, widened_children(a.visits, c.k_observation, c.alpha_observation, 1L << 40))
          << problem->action_name(a.action);
    }
    EXPECT_EQ(visits, c.queries);
  }
  // With check_repeat_obs, Tiger's two observations make at most two children per action.
  pomcpow::Settings settings;
  settings.tree_queries = 500;
  pomcpow::PomcpowPlanner planner(settings, problem, random_rollout(), 2);
  planner.plan(TigerBelief(0.5), nullptr);
  for (const auto& a : planner.root_actions()) EXPECT_LE(a.children, 2) << problem->action_name(a.action);
}

TEST(Pomcpow, NeverReturnsAnInfeasibleActionOnTiger) {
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

TEST(Pomcpow, NeverReturnsAnInfeasibleActionOnFieldProblems) {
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
          std::vector<std::string>{"tree_queries=100", "k_action=1", "check_repeat_obs=false"},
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

TEST(Pomcpow, SameSeedGivesTheSameActions) {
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

TEST(Pomcpow, TerminalBeliefIsAnError) {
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
  TigerBeliefOptions no_actions;
  no_actions.no_actions = true;
  try {
    planner->plan(TigerBelief(0.5, no_actions), nullptr);
    FAIL() << "planning without a feasible action did not throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no feasible action"), std::string::npos) << e.what();
  }
  TigerBeliefOptions samples;
  samples.terminal_samples = true;
  try {
    planner->plan(TigerBelief(0.5, samples), nullptr);
    FAIL() << "planning with only terminal samples did not throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("1000"), std::string::npos) << e.what();
  }
  EXPECT_EQ(planner->plan(TigerBelief(0.5), nullptr).status, PlanStatus::ok);
}

TEST(Pomcpow, Statistics) {
  auto problem = test::make_tiger();
  {
    auto planner = make_planner(problem, {"tree_queries=500", "max_depth=4"}, 1);
    const Plan plan = planner->plan(TigerBelief(0.5), nullptr);
    EXPECT_EQ(plan.statistics.iterations, 500);
    EXPECT_GE(plan.statistics.nodes, 2);
    EXPECT_LE(plan.statistics.nodes, 1 + 500);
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
    auto planner = make_planner(problem, {"tree_queries=1"}, 3);
    const Plan plan = planner->plan(TigerBelief(0.5), nullptr);
    EXPECT_EQ(plan.statistics.iterations, 1);
    EXPECT_EQ(plan.statistics.nodes, 2);
    EXPECT_EQ(plan.statistics.max_depth, 1);
  }
}

// A uniformly random rollout through the state that checks the belief it is handed (see pomcp_test.cpp).
class CheckingRollout final : public RolloutPolicy {
 public:
  explicit CheckingRollout(bool needs_belief) : needs_belief_(needs_belief) {}
  Action action(const RolloutInput& input, Rng& rng) const override {
    ++calls;
    if (input.belief) {
      ++with_belief;
      const auto& belief = dynamic_cast<const TigerBelief&>(*input.belief);
      if (belief.updates() != test::as_tiger(*input.state).steps) ++out_of_step;
    }
    std::vector<Action> feasible;
    input.problem.actions(*input.state, feasible);
    if (feasible.empty()) return no_action;
    return feasible[rng.uniform_int(static_cast<int>(feasible.size()))];
  }
  bool needs_belief() const override { return needs_belief_; }
  mutable long calls = 0, with_belief = 0, out_of_step = 0;

 private:
  bool needs_belief_;
};

TEST(Pomcpow, BeliefIsCarriedOnlyForPoliciesThatReadIt) {
  auto problem = test::make_tiger();
  for (bool needs : {false, true}) {
    SCOPED_TRACE(needs ? "belief rollout" : "state rollout");
    auto counter = std::make_shared<long>(0);
    TigerBeliefOptions options;
    options.update_counter = counter;
    auto rollout = std::make_shared<CheckingRollout>(needs);
    auto planner = make_planner(problem, {"tree_queries=300", "max_depth=6"}, 4, rollout);
    const Plan plan = planner->plan(TigerBelief(0.5, options), nullptr);
    EXPECT_GT(rollout->calls, 0);
    EXPECT_EQ(rollout->out_of_step, 0);
    if (needs) {
      EXPECT_EQ(rollout->with_belief, rollout->calls);
      EXPECT_GT(*counter, 0);
      EXPECT_LE(*counter, plan.statistics.nodes - 1 + rollout->calls);
    } else {
      EXPECT_EQ(rollout->with_belief, 0);
      EXPECT_EQ(*counter, 0);
    }
  }
}

TEST(Pomcpow, ParametersAndRequirements) {
  const PluginRecord* record = test::plugins().find("pomcpow");
  ASSERT_NE(record, nullptr);
  EXPECT_EQ(record->descriptor.kind, PluginKind::solver);
  EXPECT_TRUE(record->descriptor.requirements.rollout);
  EXPECT_TRUE(record->descriptor.requirements.observation_likelihood);
  EXPECT_FALSE(record->descriptor.requirements.field_problem);
  const ParamValues defaults(record->descriptor.parameters);
  EXPECT_EQ(defaults.integer("tree_queries"), 100);
  EXPECT_EQ(defaults.integer("max_depth"), 5);
  EXPECT_EQ(defaults.real("exploration"), 1.0);
  EXPECT_EQ(defaults.real("k_action"), 10.0);
  EXPECT_EQ(defaults.real("alpha_action"), 0.5);
  EXPECT_EQ(defaults.real("k_observation"), 0.5);
  EXPECT_EQ(defaults.real("alpha_observation"), 0.5);
  EXPECT_TRUE(defaults.boolean("check_repeat_obs"));
  EXPECT_EQ(defaults.text("rollout"), "gcb");
  EXPECT_EQ(defaults.real("max_time_ms"), 0.0);
  for (const char* bad : {"tree_queries=0", "max_depth=0", "exploration=-1", "k_action=0", "alpha_action=1.5",
                          "k_observation=0", "alpha_observation=-0.1", "max_time_ms=-1", "check_repeat_obs=maybe"})
    EXPECT_THROW(test::component("pomcpow", {bad}), UsageError) << bad;

  auto solver = make_solver(test::component("pomcpow"));
  PlanningContext context;
  context.problem = test::make_tiger();
  EXPECT_THROW(solver->planner(context), UsageError);  // no rollout policy
}

TEST(Pomcpow, Timing) {
  auto problem = test::make_tiger();
  auto planner = make_planner(problem, {}, 11);
  const Episode tiger = run_episode(*problem, std::make_shared<TigerBelief>(0.5), *planner, 5, 200);
  std::cout << "[ timing   ] pomcpow on tiger, 100 queries, depth 5, random rollout: " << mean_wall_ms(tiger)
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
      std::cout << "[ timing   ] pomcpow on " << name << " 10x10 + discrete, 100 queries, depth 5, " << rollout_name
                << " rollout: " << mean_wall_ms(e) << " ms per planning step (" << e.actions.size() << " steps)\n";
    }
  }
}

}  // namespace
