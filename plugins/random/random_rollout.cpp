// `random`: the rollout policy that picks a uniformly random feasible action.
#include <vector>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/plugin.hpp"

namespace {

class RandomRollout final : public aippms::RolloutPolicy {
 public:
  aippms::Action action(const aippms::RolloutInput& input, aippms::Rng& rng) const override {
    thread_local std::vector<aippms::Action> feasible;
    if (input.belief) input.belief->actions(feasible);
    else input.problem.actions(*input.state, feasible);
    if (feasible.empty()) return aippms::no_action;
    return feasible[rng.uniform_int(static_cast<int>(feasible.size()))];
  }
};

aippms::PluginDescriptor describe() {
  return aippms::rollout_descriptor("random", "rollout policy: a uniformly random feasible action", {}, {},
                                    [](const aippms::ParamValues&) { return std::make_shared<RandomRollout>(); });
}

}  // namespace

AIPPMS_PLUGIN(describe)
