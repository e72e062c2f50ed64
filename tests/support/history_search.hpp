#pragma once
// Planners of the tree searches over histories (pomcp, pomcpow) for their tests: made through the
// registry, with the random rollout policy unless another is given.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "aippms/core/pomdp.hpp"
#include "aippms/run/component.hpp"
#include "support/plugins.hpp"

namespace aippms::test {

// The `random` rollout plugin (made once).
inline std::shared_ptr<const RolloutPolicy> random_rollout() {
  static const std::shared_ptr<const RolloutPolicy> rollout = make_rollout(component("random"));
  return rollout;
}

// A planner of the solver plugin `solver` with `key=value` settings, the given seed and rollout policy
// (random if none).
inline std::unique_ptr<Planner> make_planner(const std::string& solver, std::shared_ptr<const Problem> problem,
                                             const std::vector<std::string>& texts, std::uint64_t seed,
                                             std::shared_ptr<const RolloutPolicy> rollout = nullptr) {
  auto made = make_solver(component(solver, texts));
  return made->planner(PlanningContext{std::move(problem), nullptr, rollout ? rollout : random_rollout(), seed});
}

// Tiger's rewards span 110 (-100 to +10) and the UCB constant must be of that order (Silver and Veness
// use R_hi - R_lo). The default 1.0 (the paper's, for AIPPMS rewards) makes the search on Tiger nearly
// greedy: one unlucky -100 among an action's first tries hides it for good.
inline constexpr const char* tiger_exploration = "exploration=110";

}  // namespace aippms::test
