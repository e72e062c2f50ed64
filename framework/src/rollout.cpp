#include "aippms/rollout.hpp"

namespace aippms {

double rollout_return(const Problem& problem, const RolloutPolicy& policy, State& state, const Belief* belief,
                      int steps, Rng& rng, Observation& observation) {
  const double discount = problem.discount();
  double value = 0.0, weight = 1.0;
  std::shared_ptr<const Belief> current;
  for (int i = 0; i < steps; ++i) {
    if (problem.is_terminal(state)) break;
    const Action action = policy.action(RolloutInput{problem, &state, belief}, rng);
    if (action == no_action) break;
    value += weight * problem.step(state, action, rng, observation);
    weight *= discount;
    if (belief && i + 1 < steps) {  // the last step's belief would never be read
      current = belief->update(action, observation, rng);
      belief = current.get();
    }
  }
  return value;
}

}  // namespace aippms
