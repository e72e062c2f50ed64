// `cheapest`: a rollout policy that picks uniformly among the feasible actions of least cost, which
// stretches a rollout over as many steps as the budget allows. Works with any field problem.
#include <limits>
#include <vector>

#include <aippms/core/descriptors.hpp>
#include <aippms/core/error.hpp>
#include <aippms/core/field.hpp>
#include <aippms/core/plugin.hpp>

namespace {

class CheapestRollout final : public aippms::RolloutPolicy {
 public:
  explicit CheapestRollout(double tolerance) : tolerance_(tolerance) {}

  aippms::Action action(const aippms::RolloutInput& input, aippms::Rng& rng) const override {
    const auto* problem = dynamic_cast<const aippms::FieldProblem*>(&input.problem);
    if (!problem) throw aippms::UsageError("cheapest: needs a field problem");
    const aippms::AgentState& agent = input.belief ? aippms::as_field_belief(*input.belief).agent()
                                                   : aippms::as_field_state(*input.state).agent;
    std::vector<aippms::Action> feasible, cheapest;
    problem->feasible_actions(agent, feasible);
    double best = std::numeric_limits<double>::infinity();
    for (aippms::Action a : feasible) best = std::min(best, problem->action_cost(agent, a));
    for (aippms::Action a : feasible)
      if (problem->action_cost(agent, a) <= best + tolerance_) cheapest.push_back(a);
    if (cheapest.empty()) return aippms::no_action;
    return cheapest[rng.uniform_int(static_cast<int>(cheapest.size()))];
  }

 private:
  double tolerance_;
};

aippms::PluginDescriptor describe() {
  return aippms::rollout_descriptor(
      "cheapest", "rollout policy: a random feasible action among the cheapest (out-of-tree example)",
      {aippms::ParamSpec::real("tolerance", 1e-9, "actions within this of the least cost count as cheapest").at_least(0.0)},
      {}, [](const aippms::ParamValues& p) { return std::make_shared<CheapestRollout>(p.real("tolerance")); });
}

}  // namespace

AIPPMS_PLUGIN(describe)
