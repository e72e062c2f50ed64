#pragma once
// What particle-based tree searches (POMCP, POMCPOW) share: the rollout loop, and the prior that a
// problem's preferred actions give new tree nodes.
#include <vector>

#include "aippms/core/parameters.hpp"
#include "aippms/core/pomdp.hpp"

namespace aippms {

// Silver and Veness (2010)'s domain knowledge: when a history node is first expanded, its preferred
// actions start with `count` visits of mean return `value`; the others start empty, as without knowledge.
// The preferred actions are the problem's HistoryKnowledge (core/problem_interfaces.hpp) of the node's
// history when it has one and `from_state` is false (at the root; below it only where it names a single
// action, unless `every_depth`); otherwise
// Problem::preferred_actions(s) of the state s that first reaches the node, below the root only (at the
// root that would be one draw from the belief deciding for all). Off by default.
struct PreferredActionPrior {
  bool enabled = false;
  long count = 10;
  double value = 0.0;
  bool from_state = false;   // preferred_from = state: the state's knowledge even with a HistoryKnowledge
  bool every_depth = false;  // preferred_below_root = all: a HistoryKnowledge's whole set below the root too,
                             // not only where it names a single action
};
// The parameters preferred_actions, preferred_count, preferred_value, preferred_from,
// preferred_below_root (each solver that uses the prior declares these).
AIPPMS_API std::vector<ParamSpec> preferred_action_parameters();
AIPPMS_API PreferredActionPrior preferred_action_prior(const ParamValues& values);
// Which of `actions` (a node's block, in order) the problem prefers in `state`: out[i] is true for a
// preferred one. `scratch` is reused storage.
AIPPMS_API void mark_preferred(const Problem& problem, const State& state, const std::vector<Action>& actions,
                               std::vector<Action>& scratch, std::vector<char>& out);

// The discounted return of `policy` from `state` (stepped in place) for at most `steps` steps, ending
// early at a terminal state or when the policy has no action. `belief` is null unless the policy reads
// it (RolloutPolicy::needs_belief); it is then updated along the rollout. `memory` is null unless the
// policy reads the history (RolloutPolicy::remember); it is then told each step. `observation` is scratch.
AIPPMS_API double rollout_return(const Problem& problem, const RolloutPolicy& policy, State& state,
                                 const Belief* belief, RolloutMemory* memory, int steps, Rng& rng,
                                 Observation& observation);

}  // namespace aippms
