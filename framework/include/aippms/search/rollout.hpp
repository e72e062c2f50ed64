#pragma once
// What particle-based tree searches (POMCP, POMCPOW) share: the rollout loop, and the prior that a
// problem's preferred actions give new tree nodes.
#include <vector>

#include "aippms/core/parameters.hpp"
#include "aippms/core/pomdp.hpp"

namespace aippms {

// Silver and Veness (2010)'s domain knowledge: when a history node is first expanded with a state s,
// the actions in Problem::preferred_actions(s) start with `count` visits of mean return `value`; the
// others start empty, as without knowledge. Off by default.
struct PreferredActionPrior {
  bool enabled = false;
  long count = 10;
  double value = 0.0;
};
// The parameters preferred_actions, preferred_count, preferred_value (each solver that uses the prior
// declares these).
AIPPMS_API std::vector<ParamSpec> preferred_action_parameters();
AIPPMS_API PreferredActionPrior preferred_action_prior(const ParamValues& values);
// Which of `actions` (a node's block, in order) the problem prefers in `state`: out[i] is true for a
// preferred one. `scratch` is reused storage.
AIPPMS_API void mark_preferred(const Problem& problem, const State& state, const std::vector<Action>& actions,
                               std::vector<Action>& scratch, std::vector<char>& out);

// The discounted return of `policy` from `state` (stepped in place) for at most `steps` steps, ending
// early at a terminal state or when the policy has no action. `belief` is null unless the policy reads
// it (RolloutPolicy::needs_belief); it is then updated along the rollout. `observation` is scratch.
AIPPMS_API double rollout_return(const Problem& problem, const RolloutPolicy& policy, State& state,
                                 const Belief* belief, int steps, Rng& rng, Observation& observation);

}  // namespace aippms
