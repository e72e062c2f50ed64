// What only the `pomcp` solver plugin does, on the Tiger POMDP of tests/support/tiger.hpp: the checks it
// shares with pomcpow are in history_search_test.cpp.
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../../solvers/pomcp/pomcp_planner.hpp"
#include "support/history_search.hpp"
#include "support/tiger.hpp"

namespace {

using namespace aippms;
using test::random_rollout;
using test::tiger_exploration;
using test::TigerBelief;
using test::TigerProblem;

std::unique_ptr<Planner> make_planner(std::shared_ptr<const Problem> problem, const std::vector<std::string>& texts,
                                      std::uint64_t seed) {
  return test::make_planner("pomcp", std::move(problem), texts, seed);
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

TEST(Pomcp, ThePreferredActionPriorWeighsOnNodesBelowTheRootOnly) {
  // The root's preferred actions would come from one state of the belief and its phantom visits would
  // weigh on the decision, so the root has none: its visits add up to the queries. Below it, a new node's
  // preferred actions (Tiger's: listen) start with the prior's count and value.
  struct ListeningTiger final : TigerProblem {
    void preferred_actions(const State&, std::vector<Action>& out) const override { out.assign(1, listen); }
  };
  auto problem = std::make_shared<const ListeningTiger>();
  pomcp::Settings settings;
  settings.tree_queries = 400;
  settings.max_depth = 3;
  settings.preferred = {.enabled = true, .count = 10, .value = 100.0};
  pomcp::PomcpPlanner planner(settings, problem, random_rollout(), 5);
  planner.plan(TigerBelief(0.5), nullptr);
  long sum = 0;
  for (const auto& a : planner.root_actions()) sum += a.visits;
  EXPECT_EQ(sum, 400);
  SearchTree tree;
  ASSERT_TRUE(planner.search_tree(tree, 1));
  int primed = 0;
  for (const auto& node : tree.nodes) {
    if (node.depth != 1 || node.actions.empty()) continue;
    for (const auto& a : node.actions)
      if (a.name == "listen") {
        EXPECT_GE(a.visits, 10) << "a depth-1 node's listen lacks the prior's visits";
        ++primed;
      }
  }
  EXPECT_GT(primed, 0);
}

}  // namespace
