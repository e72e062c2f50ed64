// `pomcpow`: POMCP with observation widening and weighted particles (Sunberg and Kochenderfer, 2018) on any
// generative problem with an observation likelihood (the algorithm is in pomcpow_planner.hpp).
#include <memory>

#include <fmt/format.h>

#include "aippms/error.hpp"
#include "aippms/plugin.hpp"
#include "pomcpow_planner.hpp"

namespace {

using namespace aippms;

class PomcpowSolver final : public Solver {
 public:
  explicit PomcpowSolver(pomcpow::Settings settings) : settings_(settings) {}

  std::unique_ptr<Planner> planner(const PlanningContext& context) const override {
    if (!context.problem) throw UsageError(fmt::format("{}: no problem given", pomcpow::solver_name));
    if (!context.rollout)
      throw UsageError(fmt::format("{} needs a rollout policy (parameter 'rollout')", pomcpow::solver_name));
    return std::make_unique<pomcpow::PomcpowPlanner>(settings_, context.problem, context.rollout, context.seed);
  }

 private:
  pomcpow::Settings settings_;
};

PluginDescriptor describe() {
  PluginDescriptor d;
  d.kind = PluginKind::solver;
  d.name = pomcpow::solver_name;
  d.summary = "POMCPOW: POMCP with action and observation widening and likelihood-weighted particles";
  d.parameters = pomcpow::parameters();
  d.requirements.rollout = true;
  d.requirements.observation_likelihood = true;
  d.create_solver = [](const ParamValues& values) {
    return std::make_shared<PomcpowSolver>(pomcpow::settings_from(values));
  };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
