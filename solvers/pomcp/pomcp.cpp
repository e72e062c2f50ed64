// `pomcp`: Partially Observable Monte Carlo Planning (Silver and Veness, 2010) on any generative problem
// (the algorithm and its exact semantics are in pomcp_planner.hpp). With the `gcb` rollout this is POMCP-GCB.
#include <memory>

#include <fmt/format.h>

#include "aippms/error.hpp"
#include "aippms/plugin.hpp"
#include "pomcp_planner.hpp"

namespace {

using namespace aippms;

class PomcpSolver final : public Solver {
 public:
  explicit PomcpSolver(pomcp::Settings settings) : settings_(settings) {}

  std::unique_ptr<Planner> planner(const PlanningContext& context) const override {
    if (!context.problem) throw UsageError(fmt::format("{}: no problem given", pomcp::solver_name));
    if (!context.rollout)
      throw UsageError(fmt::format("{} needs a rollout policy (parameter 'rollout')", pomcp::solver_name));
    return std::make_unique<pomcp::PomcpPlanner>(settings_, context.problem, context.rollout, context.seed);
  }

 private:
  pomcp::Settings settings_;
};

PluginDescriptor describe() {
  PluginDescriptor d;
  d.kind = PluginKind::solver;
  d.name = pomcp::solver_name;
  d.summary = "POMCP: UCT over action-observation histories with root state sampling (POMCP-GCB with rollout=gcb)";
  d.parameters = pomcp::parameters();
  d.requirements.rollout = true;
  d.create_solver = [](const ParamValues& values) {
    return std::make_shared<PomcpSolver>(pomcp::settings_from(values));
  };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
