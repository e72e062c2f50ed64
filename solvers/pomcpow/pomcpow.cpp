// `pomcpow`: POMCP with observation widening and weighted particles (Sunberg and Kochenderfer, 2018) on any
// generative problem with an observation likelihood (the algorithm is in pomcpow_planner.hpp).
#include <memory>

#include "aippms/plugin.hpp"
#include "aippms/tree_search.hpp"
#include "pomcpow_planner.hpp"

namespace {

using namespace aippms;

PluginDescriptor describe() {
  PluginDescriptor d = tree_search_descriptor(
      pomcpow::solver_name, "POMCPOW: POMCP with action and observation widening and likelihood-weighted particles",
      pomcpow::parameters(), pomcpow::settings_from,
      [](const pomcpow::Settings& settings, const PlanningContext& context) {
        return std::make_unique<pomcpow::PomcpowPlanner>(settings, context.problem, context.rollout, context.seed);
      });
  d.requirements.observation_likelihood = true;
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
