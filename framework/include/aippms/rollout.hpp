#pragma once
// The rollout loop that particle-based tree searches (POMCP, POMCPOW) share.
#include "aippms/pomdp.hpp"

namespace aippms {

// The discounted return of `policy` from `state` (stepped in place) for at most `steps` steps, ending
// early at a terminal state or when the policy has no action. `belief` is null unless the policy reads
// it (RolloutPolicy::needs_belief); it is then updated along the rollout. `observation` is scratch.
AIPPMS_API double rollout_return(const Problem& problem, const RolloutPolicy& policy, State& state,
                                 const Belief* belief, int steps, Rng& rng, Observation& observation);

}  // namespace aippms
