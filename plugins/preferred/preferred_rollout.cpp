// `preferred`: the rollout policy that follows the problem's domain knowledge. In the given state it picks
// uniformly among the problem's preferred actions (Problem::preferred_actions) that are feasible, and
// uniformly among all feasible actions (Problem::actions) when there are none, so on a problem without
// preferred actions it is the `random` rollout. It reads the sampled state, never the belief, so it needs
// a solver that hands it one (POMCP, POMCPOW); given only a belief it refuses with a UsageError.
#include <algorithm>
#include <memory>
#include <vector>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/plugin.hpp"

namespace {

class PreferredRollout final : public aippms::RolloutPolicy {
 public:
  aippms::Action action(const aippms::RolloutInput& input, aippms::Rng& rng) const override {
    const aippms::State& state = aippms::require_sampled_state(
        input, "preferred", "reads the problem's preferred actions", ", such as pomcp or pomcpow");
    // Rollouts run millions of times: reuse the buffers (one pair per thread, as trials run in parallel).
    thread_local std::vector<aippms::Action> feasible, preferred;
    input.problem.actions(state, feasible);
    if (feasible.empty()) return aippms::no_action;
    input.problem.preferred_actions(state, preferred);
    // Preferred actions are a subset of the feasible ones by contract; keep a problem's slip harmless.
    std::erase_if(preferred, [&](aippms::Action a) {
      return std::find(feasible.begin(), feasible.end(), a) == feasible.end();
    });
    const auto& choices = preferred.empty() ? feasible : preferred;
    return choices[rng.uniform_int(static_cast<int>(choices.size()))];
  }
};

aippms::PluginDescriptor describe() {
  return aippms::rollout_descriptor(
      "preferred",
      "rollout policy: a uniformly random preferred action of the problem (its domain knowledge), else a "
      "uniformly random feasible action; needs a sampled state (pomcp, pomcpow)",
      {}, {}, [](const aippms::ParamValues&) { return std::make_shared<PreferredRollout>(); });
}

}  // namespace

AIPPMS_PLUGIN(describe)
