#include "aippms/search/rollout.hpp"

#include <algorithm>

namespace aippms {

std::vector<ParamSpec> preferred_action_parameters() {
  return {
      ParamSpec::boolean("preferred_actions", false,
                         "domain knowledge: at a new tree node, the actions the problem prefers start with "
                         "preferred_count visits of mean preferred_value (see preferred_from)"),
      ParamSpec::integer("preferred_count", 10, "prior visit count of a preferred action").at_least(0),
      ParamSpec::real("preferred_value", 0.0,
                      "prior mean return of a preferred action; set it above the returns the search will find "
                      "(below them, the prior holds the preferred actions back instead)"),
      ParamSpec::choice("preferred_from", "auto", {"auto", "state"},
                        "auto = the problem's knowledge of the node's history (capability history_knowledge), the "
                        "root included, else of the state that first reaches the node, below the root only; "
                        "state = always the latter"),
      ParamSpec::choice("preferred_below_root", "single", {"single", "all"},
                        "with the history's knowledge, which nodes below the root get the prior: single = those "
                        "where it names one action (a knowledge that always names one, such as RockSample's default, "
                        "applies everywhere either way), all = every one"),
  };
}

PreferredActionPrior preferred_action_prior(const ParamValues& values) {
  PreferredActionPrior prior;
  prior.enabled = values.boolean("preferred_actions");
  prior.count = static_cast<long>(values.integer("preferred_count"));
  prior.value = values.real("preferred_value");
  prior.from_state = values.text("preferred_from") == "state";
  prior.every_depth = values.text("preferred_below_root") == "all";
  return prior;
}

void mark_preferred(const Problem& problem, const State& state, const std::vector<Action>& actions,
                    std::vector<Action>& scratch, std::vector<char>& out) {
  problem.preferred_actions(state, scratch);
  out.assign(actions.size(), 0);
  for (std::size_t i = 0; i < actions.size(); ++i)
    out[i] = std::find(scratch.begin(), scratch.end(), actions[i]) != scratch.end();
}

double rollout_return(const Problem& problem, const RolloutPolicy& policy, State& state, const Belief* belief,
                      RolloutMemory* memory, int steps, Rng& rng, Observation& observation) {
  const double discount = problem.discount();
  double value = 0.0, weight = 1.0;
  std::shared_ptr<const Belief> current;
  for (int i = 0; i < steps; ++i) {
    if (problem.is_terminal(state)) break;
    const Action action = policy.action(RolloutInput{problem, &state, belief, memory}, rng);
    if (action == no_action) break;
    value += weight * problem.step(state, action, rng, observation);
    weight *= discount;
    if (memory) policy.observe(problem, *memory, state, action, observation);
    if (belief && i + 1 < steps) {  // the last step's belief would never be read
      current = belief->update(action, observation, rng);
      belief = current.get();
    }
  }
  return value;
}

}  // namespace aippms
