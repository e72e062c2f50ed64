// The generic suite every solver passes, over both beliefs where compatible and both problems: plan,
// plan again, a tiny budget, a terminal belief, reproducibility, and only feasible actions.
#include <gtest/gtest.h>

#include <algorithm>

#include "aippms/error.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

struct Combination {
  std::string problem, belief, solver;
  std::vector<std::string> settings;  // small instances so the suite stays fast
};

std::string name_of(const testing::TestParamInfo<Combination>& info) {
  return info.param.problem + "_" + info.param.belief + "_" + info.param.solver;
}

class SolverConformance : public testing::TestWithParam<Combination> {
 protected:
  struct Run {
    RunConfiguration config;
    std::shared_ptr<const Problem> problem;
    std::unique_ptr<Planner> planner;
    std::shared_ptr<const Belief> belief;
  };
  Run make(std::uint64_t seed, const std::vector<std::string>& extra = {}) {
    auto texts = GetParam().settings;
    texts.insert(texts.end(), extra.begin(), extra.end());
    RunConfiguration config = test::configure(GetParam().problem, GetParam().belief, GetParam().solver, texts);
    auto problem = make_problem(config.problem, 5);
    auto model = make_belief_model(config.belief);
    std::shared_ptr<const RolloutPolicy> rollout = config.rollout ? make_rollout(*config.rollout) : nullptr;
    auto planner = make_solver(config.solver)->planner({problem, model, rollout, seed});
    auto belief = model->initial_belief(problem);
    return Run{std::move(config), std::move(problem), std::move(planner), std::move(belief)};
  }
};

TEST_P(SolverConformance, PlansFeasibleActionsReproduciblyOverAnEpisode) {
  Run a = make(11), b = make(11);
  Rng world_rng(3);
  auto world = a.problem->initial_state(world_rng);
  auto observation = a.problem->make_observation();
  std::vector<Action> feasible;
  for (int step = 0; step < 12 && !a.problem->is_terminal(*world); ++step) {
    const Plan plan = a.planner->plan(*a.belief, nullptr);
    ASSERT_EQ(plan.status, PlanStatus::ok);
    EXPECT_GE(plan.statistics.iterations, 1);
    EXPECT_EQ(b.planner->plan(*a.belief, nullptr).action, plan.action) << "step " << step << ": same seed, same action";
    a.problem->actions(*world, feasible);
    ASSERT_NE(std::find(feasible.begin(), feasible.end(), plan.action), feasible.end()) << "step " << step;
    a.problem->step(*world, plan.action, world_rng, *observation);
    a.belief = a.belief->update(plan.action, *observation);
  }
  // Planning again from the same belief works (the tree is rebuilt, nothing left over breaks it).
  if (!a.belief->is_terminal()) {
    EXPECT_NO_THROW(a.planner->plan(*a.belief, nullptr));
  }
}

TEST_P(SolverConformance, ATerminalBeliefIsAClearErrorNotACrash) {
  Run run = make(2);
  auto field = std::dynamic_pointer_cast<const FieldProblem>(run.problem);
  ASSERT_NE(field, nullptr);
  // At the goal with the whole budget spent nothing is feasible.
  AgentState agent = field->initial_agent();
  agent.location = field->goal();
  agent.spent = field->budget();
  agent.left_start = true;
  auto terminal = as_field_belief(*run.belief).conditioned(agent, {});
  ASSERT_TRUE(terminal->is_terminal());
  EXPECT_THROW(run.planner->plan(*terminal, nullptr), Error);
}

TEST_P(SolverConformance, ATinyBudgetStillEndsAtTheGoal) {
  const bool rover = GetParam().problem == "rover";
  Run run = make(4, {rover ? "budget=5" : "budget=2"});
  Rng world_rng(9);
  auto world = run.problem->initial_state(world_rng);
  auto observation = run.problem->make_observation();
  int steps = 0;
  while (!run.problem->is_terminal(*world) && steps++ < 50) {
    const Plan plan = run.planner->plan(*run.belief, nullptr);
    run.problem->step(*world, plan.action, world_rng, *observation);
    run.belief = run.belief->update(plan.action, *observation);
  }
  const auto& state = as_field_state(*world);
  auto field = std::dynamic_pointer_cast<const FieldProblem>(run.problem);
  EXPECT_EQ(state.agent.location, field->goal());
  EXPECT_LE(state.agent.spent, field->budget() + 1e-9);
}


std::vector<Combination> combinations() {
  std::vector<Combination> out;
  for (const std::string belief : {"gp", "discrete"}) {
    out.push_back({"rover", belief, "mcts_dpw", {"size=4", "budget=12", "iterations=30"}});
    out.push_back({"rover", belief, "pomcp", {"size=4", "budget=12", "tree_queries=30"}});
    out.push_back({"rover", belief, "pomcpow", {"size=4", "budget=12", "tree_queries=30"}});
    out.push_back({"isrs", belief, "mcts_dpw", {"size=5", "rocks=4", "beacons=3", "budget=20", "iterations=30"}});
    out.push_back({"isrs", belief, "pomcp", {"size=5", "rocks=4", "beacons=3", "budget=20", "tree_queries=30"}});
    out.push_back({"isrs", belief, "pomcpow", {"size=5", "rocks=4", "beacons=3", "budget=20", "tree_queries=30"}});
  }
  return out;
}

INSTANTIATE_TEST_SUITE_P(AllSolvers, SolverConformance, testing::ValuesIn(combinations()), name_of);

// The raster is a fixed sweep: it only runs where the problem has one, and says why elsewhere.
TEST(SolverConformanceRaster, RunsOnTheRoverAndIsRefusedOnIsrs) {
  EXPECT_NO_THROW(test::configure("rover", "gp", "raster"));
  try {
    test::configure("isrs", "discrete", "raster");
    FAIL() << "raster on isrs must be refused";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("solver 'raster' cannot run on problem 'isrs'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aippms
