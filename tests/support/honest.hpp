#pragma once
// The check that an honest solver never reads the true world: one plan with the world and one without,
// from planners made with the same seed, must agree. Header-only.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "aippms/host/configuration.hpp"
#include "aippms/core/field.hpp"
#include "support/plugins.hpp"

namespace aippms::test {

// The first plan of `solver` on `problem` with `belief` and `texts`, with and without the world drawn
// from Rng(3): the same action and the same iterations (`iterations`, the solver's budget).
inline void expect_ignores_the_world(const std::string& problem_name, const std::string& belief_name,
                                     const std::string& solver, const std::vector<std::string>& texts,
                                     long iterations) {
  const RunConfiguration config = configure(problem_name, belief_name, solver, texts);
  const auto problem = make_problem(config.problem, 0);
  const auto model = make_belief_model(config.belief);
  Rng belief_rng(2);
  const auto belief = model->initial_belief(problem, belief_rng);
  Rng world_rng(3);
  const auto world = problem->initial_state(world_rng);
  auto a = make_solver(config.solver)->planner({problem, model, nullptr, 9});
  auto b = make_solver(config.solver)->planner({problem, model, nullptr, 9});
  const Plan with_world = a->plan(*belief, world.get());
  const Plan without = b->plan(*belief, nullptr);
  EXPECT_EQ(with_world.action, without.action);
  EXPECT_EQ(with_world.statistics.iterations, iterations);
  EXPECT_EQ(without.statistics.iterations, iterations);
}

}  // namespace aippms::test
