// `mcts_dpw`: MCTS with double progressive widening on the belief MDP, the paper's method
// (the algorithm and its exact semantics are in dpw_planner.hpp).
#include <memory>

#include <fmt/format.h>

#include "aippms/error.hpp"
#include "aippms/plugin.hpp"
#include "aippms/tree_search.hpp"
#include "dpw_planner.hpp"

namespace {

using namespace aippms;

PluginDescriptor describe() {
  PluginDescriptor d = tree_search_descriptor(
      mcts_dpw::solver_name, "MCTS with double progressive widening on the belief MDP (the paper's method)",
      mcts_dpw::parameters(), mcts_dpw::settings_from,
      [](const mcts_dpw::Settings& settings, const PlanningContext& context) {
        auto field = std::dynamic_pointer_cast<const FieldProblem>(context.problem);
        if (!field)
          throw UsageError(fmt::format("{} plans on the belief MDP of a field problem (location graph + hidden "
                                       "field); '{}' is not one",
                                       mcts_dpw::solver_name, context.problem->name()));
        return std::make_unique<mcts_dpw::DpwPlanner>(settings, std::move(field), context.rollout, context.seed);
      });
  d.requirements.field_problem = true;
  d.requirements.belief_reward = true;
  d.requirements.field_belief = true;
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
