// `pomcp`: Partially Observable Monte Carlo Planning (Silver and Veness, 2010) on any generative problem
// (the algorithm and its exact semantics are in pomcp_planner.hpp). With the `gcb` rollout this is POMCP-GCB.
#include <memory>

#include "aippms/plugin.hpp"
#include "aippms/tree_search.hpp"
#include "pomcp_planner.hpp"

namespace {

using namespace aippms;

PluginDescriptor describe() {
  return tree_search_descriptor(
      pomcp::solver_name,
      "POMCP: UCT over action-observation histories with root state sampling (POMCP-GCB with rollout=gcb)",
      pomcp::parameters(), pomcp::settings_from, [](const pomcp::Settings& settings, const PlanningContext& context) {
        return std::make_unique<pomcp::PomcpPlanner>(settings, context.problem, context.rollout, context.seed);
      });
}

}  // namespace

AIPPMS_PLUGIN(describe)
