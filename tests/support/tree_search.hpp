#pragma once
// Checks shared by the tests of the tree-search solvers (mcts_dpw, pomcp, pomcpow): the progressive
// widening rule, the statistics of a search, reproducible searches, planning errors and the refusal to
// plan without a rollout policy.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "aippms/core/error.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/run/component.hpp"
#include "support/episode.hpp"
#include "support/plugins.hpp"

namespace aippms::test {

// How many children progressive widening allows after `visits` visits: one check per visit, before the
// visit is counted (children <= k * N^alpha), capped by `available`.
inline long widened_children(long visits, double k, double alpha, long available) {
  long children = 0;
  for (long n = 0; n < visits; ++n)
    if (children < available && static_cast<double>(children) <= k * std::pow(static_cast<double>(n), alpha))
      ++children;
  return children;
}

// The statistics of a search that ran exactly its budget of `iterations` iterations (queries) with trees
// at most `max_depth` deep: the root plus at least one and at most one new node per iteration.
inline void expect_budget_statistics(const PlanStatistics& s, long iterations, int max_depth) {
  EXPECT_EQ(s.iterations, iterations);
  EXPECT_GE(s.nodes, 2);
  EXPECT_LE(s.nodes, 1 + iterations);
  EXPECT_GE(s.max_depth, 1);
  EXPECT_LE(s.max_depth, max_depth);
  EXPECT_GE(s.wall_ms, 0.0);
}

// A search that its time limit stopped long before its budget of `iterations`: at least one iteration,
// fewer than the budget, and an answer among `feasible`.
inline void expect_stopped_by_the_clock(const Plan& plan, long iterations, const std::vector<Action>& feasible) {
  EXPECT_GE(plan.statistics.iterations, 1);
  EXPECT_LT(plan.statistics.iterations, iterations);
  EXPECT_TRUE(contains(feasible, plan.action)) << "action " << plan.action;
}

// Two episodes played by planners made with the same seed: the same actions and, step by step, trees of
// the same size and depth.
inline void expect_same_searches(const Episode& a, const Episode& b, std::uint64_t seed) {
  EXPECT_EQ(a.actions, b.actions) << "seed " << seed;
  ASSERT_EQ(a.statistics.size(), b.statistics.size()) << "seed " << seed;
  for (std::size_t i = 0; i < a.statistics.size(); ++i) {
    EXPECT_EQ(a.statistics[i].nodes, b.statistics[i].nodes) << "seed " << seed << " step " << i;
    EXPECT_EQ(a.statistics[i].max_depth, b.statistics[i].max_depth) << "seed " << seed << " step " << i;
  }
}

// Planning from `belief` throws an Error whose message contains `expected` (`when`: the case, for the
// failure message). The planner is left as the error left it, for the caller to try again.
inline void expect_planning_error(Planner& planner, const Belief& belief, const std::string& expected,
                                  const std::string& when) {
  try {
    planner.plan(belief, nullptr);
    ADD_FAILURE() << "planning " << when << " did not throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << "planning " << when << ": " << e.what();
  }
}

// The solver plugin `solver` (at its defaults) refuses to make a planner for `problem` without a rollout policy.
inline void expect_needs_a_rollout_policy(const std::string& solver, std::shared_ptr<const Problem> problem) {
  auto made = make_solver(component(solver));
  PlanningContext context;
  context.problem = std::move(problem);
  EXPECT_THROW(made->planner(context), UsageError) << solver << " without a rollout policy";
}

}  // namespace aippms::test
