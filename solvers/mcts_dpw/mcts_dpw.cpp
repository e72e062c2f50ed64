// `mcts_dpw`: MCTS with double progressive widening on the belief MDP, the paper's method
// (the algorithm and its exact semantics are in dpw_planner.hpp).
#include <memory>

#include <fmt/format.h>

#include "aippms/error.hpp"
#include "aippms/plugin.hpp"
#include "dpw_planner.hpp"

namespace {

using namespace aippms;

class DpwSolver final : public Solver {
 public:
  explicit DpwSolver(mcts_dpw::Settings settings) : settings_(settings) {}

  std::unique_ptr<Planner> planner(const PlanningContext& context) const override {
    if (!context.problem) throw UsageError(fmt::format("{}: no problem given", mcts_dpw::solver_name));
    auto field = std::dynamic_pointer_cast<const FieldProblem>(context.problem);
    if (!field)
      throw UsageError(fmt::format("{} plans on the belief MDP of a field problem (location graph + hidden field); "
                                   "'{}' is not one",
                                   mcts_dpw::solver_name, context.problem->name()));
    if (!context.rollout)
      throw UsageError(fmt::format("{} needs a rollout policy (parameter 'rollout')", mcts_dpw::solver_name));
    return std::make_unique<mcts_dpw::DpwPlanner>(settings_, std::move(field), context.rollout, context.seed);
  }

 private:
  mcts_dpw::Settings settings_;
};

PluginDescriptor describe() {
  PluginDescriptor d;
  d.kind = PluginKind::solver;
  d.name = mcts_dpw::solver_name;
  d.summary = "MCTS with double progressive widening on the belief MDP (the paper's method)";
  d.parameters = mcts_dpw::parameters();
  d.requirements.field_problem = true;
  d.requirements.belief_reward = true;
  d.requirements.field_belief = true;
  d.requirements.rollout = true;
  d.create_solver = [](const ParamValues& values) {
    return std::make_shared<DpwSolver>(mcts_dpw::settings_from(values));
  };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
