// The `problem` rollout policy (plugins/problem_policy): without a state it refuses to run.
#include <gtest/gtest.h>

#include "aippms/core/random.hpp"
#include "aippms/host/configuration.hpp"
#include "support/plugins.hpp"
#include "support/usage_error.hpp"

namespace aippms {
namespace {

TEST(ProblemRollout, RefusesToRunWithoutAState) {
  const auto policy = make_rollout(test::component("problem"));
  const auto problem = test::make_problem("tiger");
  Rng rng(1);
  EXPECT_EQ(test::usage_error_of([&] { policy->action(RolloutInput{*problem, nullptr, nullptr}, rng); }),
            "problem: the rollout asks the problem's default policy in a sampled state, and the solver gave it none "
            "(only a belief); use it with a solver that simulates states (pomcp, pomcpow, despot)");
}

}  // namespace
}  // namespace aippms
