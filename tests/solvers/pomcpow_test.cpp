// What only the `pomcpow` solver plugin does, on the Tiger POMDP of tests/support/tiger.hpp: its weighted
// particles, progressive widening and their parameters (the checks it shares with pomcp are in
// history_search_test.cpp). The particle-weight and widening checks build the planner class directly
// (pomcpow_planner.hpp is header-only), since they read the tree.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "../../solvers/pomcpow/pomcpow_planner.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "support/history_search.hpp"
#include "support/plugins.hpp"
#include "support/tiger.hpp"
#include "support/tree_search.hpp"

namespace {

using namespace aippms;
using test::random_rollout;
using test::TigerBelief;
using test::TigerProblem;
using test::widened_children;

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

TEST(Pomcpow, WideningParameters) {
  // The parameters pomcp does not have (the shared ones: HistorySearch.ParametersAndRequirements).
  const PluginRecord* record = test::plugins().find("pomcpow");
  ASSERT_NE(record, nullptr);
  const ParamValues defaults(record->descriptor.parameters);
  EXPECT_EQ(defaults.real("k_action"), 10.0);
  EXPECT_EQ(defaults.real("alpha_action"), 0.5);
  EXPECT_EQ(defaults.real("k_observation"), 0.5);
  EXPECT_EQ(defaults.real("alpha_observation"), 0.5);
  EXPECT_TRUE(defaults.boolean("check_repeat_obs"));
  for (const char* bad :
       {"k_action=0", "alpha_action=1.5", "k_observation=0", "alpha_observation=-0.1", "check_repeat_obs=maybe"})
    EXPECT_THROW(test::component("pomcpow", {bad}), UsageError) << bad;
}

}  // namespace
