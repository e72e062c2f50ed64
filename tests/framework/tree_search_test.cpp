// The tree-search scaffold (aippms/search/tree_search.hpp): a new solver written only with it, on the Tiger
// POMDP, whose one-step values are known by hand; the budget, the root sampling guard, the statistics
// and the exported tree.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "aippms/core/error.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/search/tree_search.hpp"
#include "support/tiger.hpp"

namespace {

using namespace aippms;
using test::TigerBelief;
using test::TigerProblem;

// A minimal UCT over action-observation histories: all of it is the scaffold except simulate().
class TinyUct final : public Planner {
 public:
  struct Settings {
    long iterations = 0;
  };
  TinyUct(std::shared_ptr<const Problem> problem, PlanningBudget budget, int depth, std::uint64_t seed)
      : problem_(std::move(problem)), budget_(budget), depth_(depth), rng_(seed),
        observation_(problem_->make_observation()) {}
  // What a plugin's descriptor (tree_search_descriptor) constructs, after its context checks.
  TinyUct(const Settings& settings, std::shared_ptr<const Problem> problem,
          std::shared_ptr<const RolloutPolicy> /*rollout*/, std::uint64_t seed)
      : TinyUct(std::move(problem), PlanningBudget{settings.iterations, 0.0, 0.0}, 1, seed) {}

  Plan plan(const Belief& belief, const State* world) override {
    const PlanningClock clock;
    const auto lease = tree_.restart(belief);
    belief.actions(feasible_);
    tree_.add_actions(0, feasible_, false);
    const long done = run_root_queries("tiny_uct", *problem_, belief, world, rng_, budget_, clock,
                                       [&](State& state, long) { simulate(0, state, depth_); });
    return tree_.plan_result(*problem_, done, clock);
  }
  bool search_tree(SearchTree& out, int depth_limit) const override {
    return tree_.export_histories(out, *problem_, "tiny_uct", depth_limit);
  }

 private:
  double simulate(int node, State& state, int d) {
    if (d == 0 || problem_->is_terminal(state)) return 0.0;
    if (tree_.nodes[node].first_action < 0) {
      problem_->actions(state, feasible_);
      tree_.add_actions(node, feasible_, false);
    }
    const int entry = tree_.select_ucb(node, 100.0, UntriedChoice::first, TieChoice::first, rng_);
    const double r = problem_->step(state, tree_.entries[entry].action, rng_, *observation_);
    int child = -1;  // a linear search is enough for a tiny tree
    for (std::size_t i = 1; i < tree_.nodes.size() && child < 0; ++i)
      if (tree_.nodes[i].parent_action == entry && tree_.nodes[i].observation->equals(*observation_))
        child = static_cast<int>(i);
    if (child < 0) child = tree_.add_child(node, entry, observation_->clone());
    const double q = r + problem_->discount() * simulate(child, state, d - 1);
    tree_.record(node, entry, q);
    return q;
  }

  std::shared_ptr<const Problem> problem_;
  PlanningBudget budget_;
  int depth_;
  Rng rng_;
  std::unique_ptr<Observation> observation_;
  HistoryTree<HistoryNode, ActionEntry> tree_;
  std::vector<Action> feasible_;
};

std::map<std::string, double> keyed(const Plan& plan) {
  std::map<std::string, double> out;
  for (const auto& [key, value] : plan.statistics.values) out[key] = value;
  return out;
}

// One step: listen is -1 for sure; opening the right door when P(left) = 0.97 is worth
// 0.97 * 10 + 0.03 * (-100) = 6.7 (the left door 0.03 * 10 - 0.97 * 100 = -96.7); at P(left) = 0.5 a door is
// worth -45, so listening is best.
TEST(TreeSearch, ATinyUctOnTheScaffoldFindsTheKnownBestAction) {
  auto tiger = test::make_tiger();
  const long iterations = 4000;
  TinyUct sure(tiger, {iterations, 0.0, 0.0}, 1, 11);
  const Plan plan = sure.plan(TigerBelief(0.97), nullptr);
  EXPECT_EQ(plan.action, TigerProblem::open_right);
  EXPECT_EQ(plan.statistics.iterations, iterations);
  EXPECT_EQ(plan.statistics.max_depth, 1);
  auto v = keyed(plan);
  EXPECT_EQ(v["N:listen"] + v["N:open-left"] + v["N:open-right"], iterations);
  EXPECT_EQ(v["Q:listen"], -1.0);
  // A mean of n draws of {10, -100}: standard error 110 * sqrt(0.97 * 0.03 / n), under 0.5 for n > 1400.
  EXPECT_GT(v["N:open-right"], 1400);
  EXPECT_NEAR(v["Q:open-right"], 6.7, 2.0);
  EXPECT_GE(v["cpu_ms"], 0.0);

  TinyUct unsure(tiger, {iterations, 0.0, 0.0}, 1, 11);
  const Plan listen = unsure.plan(TigerBelief(0.5), nullptr);
  EXPECT_EQ(listen.action, TigerProblem::listen);
  EXPECT_EQ(keyed(listen)["Q:listen"], -1.0);
}

TEST(TreeSearch, TheExportedTreeHasTheVisitsOfTheSearch) {
  auto tiger = test::make_tiger();
  TinyUct planner(tiger, {300, 0.0, 0.0}, 2, 5);
  const Plan plan = planner.plan(TigerBelief(0.5), nullptr);
  SearchTree tree;
  ASSERT_TRUE(planner.search_tree(tree, 10));
  const auto j = nlohmann::json::parse(search_tree_json(tree));
  EXPECT_EQ(j["solver"], "tiny_uct");
  EXPECT_EQ(j["iterations"], 300);
  ASSERT_EQ(j["nodes"].size(), static_cast<std::size_t>(plan.statistics.nodes));
  EXPECT_EQ(j["tree_nodes"], plan.statistics.nodes);
  const auto& root = j["nodes"][0];
  EXPECT_EQ(root["N"], 300);  // every query passes the root
  EXPECT_TRUE(root["action"].is_null());
  ASSERT_EQ(root["actions"].size(), 3u);
  long sum = 0;
  for (const auto& a : root["actions"]) sum += a["N"].get<long>();
  EXPECT_EQ(sum, 300);
  // A node's N is the sum of its actions' N; every query visits one child of the root action it took (a
  // depth-2 search: the nodes at depth 2 are created but never visited, so their N stays 0).
  for (const auto& n : j["nodes"]) {
    long under = 0;
    for (const auto& a : n["actions"]) {
      under += a["N"].get<long>();
      long children = 0;
      for (int c : a["children"]) {
        const auto& child = j["nodes"][static_cast<std::size_t>(c)];
        EXPECT_EQ(child["parent"], n["id"]);
        EXPECT_EQ(child["action"], a["action"]);
        EXPECT_EQ(child["depth"].get<int>(), n["depth"].get<int>() + 1);
        children += child["N"].get<long>();
      }
      if (n["depth"] == 0) {
        EXPECT_EQ(children, a["N"].get<long>()) << a["action"];
      }
    }
    EXPECT_EQ(under, n["N"].get<long>()) << "node " << n["id"];
  }
  // Two observations after listening at the root: "heard left" and "heard right" (labelled by hash).
  for (const auto& a : root["actions"])
    if (a["action"] == "listen") {
      EXPECT_EQ(a["children"].size(), 2u);
    }

  // Depth limit 0: the root alone, cut, with its actions and no children listed.
  SearchTree top;
  ASSERT_TRUE(planner.search_tree(top, 0));
  ASSERT_EQ(top.nodes.size(), 1u);
  EXPECT_TRUE(top.nodes[0].cut);
  for (const auto& a : top.nodes[0].actions) EXPECT_TRUE(a.children.empty());

  const std::string dot = search_tree_dot(tree);
  EXPECT_EQ(dot.rfind("digraph", 0), 0u);
  EXPECT_NE(dot.find("n0 -> n1"), std::string::npos);
}

TEST(TreeSearch, TheBudgetStopsOnCpuTimeAndWallTime) {
  auto tiger = test::make_tiger();
  for (const PlanningBudget budget : {PlanningBudget{1L << 40, 0.0, 5.0}, PlanningBudget{1L << 40, 5.0, 0.0}}) {
    TinyUct planner(tiger, budget, 3, 1);
    const Plan plan = planner.plan(TigerBelief(0.5), nullptr);
    EXPECT_GE(plan.statistics.iterations, 1);
    EXPECT_LT(plan.statistics.iterations, 1L << 40);
    const double used = budget.max_cpu_ms > 0 ? keyed(plan)["cpu_ms"] : plan.statistics.wall_ms;
    EXPECT_GE(used, 5.0);
  }
}

TEST(TreeSearch, RootSamplesThatAreAllTerminalAreAnError) {
  auto tiger = test::make_tiger();
  TinyUct planner(tiger, {10, 0.0, 0.0}, 2, 1);
  test::TigerBeliefOptions options;
  options.terminal_samples = true;
  try {
    planner.plan(TigerBelief(0.5, options), nullptr);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("tiny_uct: 1000 root samples in a row were terminal"), std::string::npos)
        << e.what();
  }
}

// A rollout policy that is never asked (the wrapper only checks that one is given).
struct NoRollout final : RolloutPolicy {
  Action action(const RolloutInput&, Rng&) const override { return no_action; }
};

TEST(TreeSearch, TheSolverWrapperChecksTheContextAndMakesPlanners) {
  PluginDescriptor d = tree_search_descriptor<TinyUct>("tiny_uct", "a test", {},
                                                       [](const ParamValues&) { return TinyUct::Settings{50}; });
  EXPECT_EQ(d.kind, PluginKind::solver);
  EXPECT_TRUE(d.requirements.rollout);
  const auto solver = d.create_solver(ParamValues{});
  PlanningContext context;
  EXPECT_THROW(solver->planner(context), UsageError);  // no problem
  context.problem = test::make_tiger();
  try {
    solver->planner(context);
    FAIL() << "expected a UsageError";
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "tiny_uct needs a rollout policy (parameter 'rollout')");
  }
  context.rollout = std::make_shared<NoRollout>();
  auto planner = solver->planner(context);
  EXPECT_EQ(planner->plan(TigerBelief(0.5), nullptr).statistics.iterations, 50);
}

}  // namespace
