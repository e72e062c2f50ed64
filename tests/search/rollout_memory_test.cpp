// A rollout policy's memory of the history (RolloutPolicy::remember and observe, core/pomdp.hpp), as the
// solvers that simulate states hand it over: made from the episode's real steps (HistoryListener) and the
// tree path, told every step after that, and passed to every action of a rollout. A policy that keeps no
// memory is asked once and then never again.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "aippms/core/pomdp.hpp"
#include "support/history_search.hpp"
#include "support/tiger.hpp"

namespace aippms {
namespace {

using test::TigerBelief;
using test::TigerObservation;
using test::TigerProblem;

// The steps a memory has heard: those of the history it was made from, then one per observe().
struct StepCount final : RolloutMemory {
  std::size_t steps = 0;
  std::unique_ptr<RolloutMemory> clone() const override { return std::make_unique<StepCount>(*this); }
};

// Listens, and records what the solver handed it.
class CountingRollout final : public RolloutPolicy {
 public:
  explicit CountingRollout(bool keeps_memory) : keeps_memory_(keeps_memory) {}
  Action action(const RolloutInput& input, Rng& /*rng*/) const override {
    if (!input.memory) {
      ++actions_without_memory;
    } else {
      const std::size_t steps = static_cast<const StepCount&>(*input.memory).steps;
      fewest_steps = std::min(fewest_steps, steps);
      most_steps = std::max(most_steps, steps);
    }
    return TigerProblem::listen;
  }
  std::unique_ptr<RolloutMemory> remember(const Problem& /*problem*/, const State& /*state*/,
                                          std::span<const HistoryStep> history) const override {
    ++remembered;
    if (real && !starts_with_real_steps(history)) ++histories_without_the_real_steps;
    if (!keeps_memory_) return nullptr;
    auto memory = std::make_unique<StepCount>();
    memory->steps = history.size();
    return memory;
  }
  void observe(const Problem& /*problem*/, RolloutMemory& memory, const State& /*state*/, Action /*action*/,
               const Observation& /*observation*/) const override {
    ++static_cast<StepCount&>(memory).steps;
  }

  bool starts_with_real_steps(std::span<const HistoryStep> history) const {
    if (history.size() < real->size()) return false;
    for (std::size_t k = 0; k < real->size(); ++k)
      if (history[k].action != (*real)[k].action || !history[k].observation ||
          !history[k].observation->equals(*(*real)[k].observation))
        return false;
    return true;
  }

  const std::vector<HistoryStep>* real = nullptr;
  mutable long actions_without_memory = 0, remembered = 0, histories_without_the_real_steps = 0;
  mutable std::size_t fewest_steps = static_cast<std::size_t>(-1), most_steps = 0;

 private:
  bool keeps_memory_;
};

class RolloutMemoryTest : public ::testing::TestWithParam<std::string> {};

// Trials or queries only, so that the search does not depend on the clock.
std::vector<std::string> budget(const std::string& solver) {
  if (solver == "despot") return {"iterations=200", "max_depth=6", "max_time_ms=0"};
  return {"tree_queries=200", "max_depth=6"};
}

// Two real listens, heard left, then one planning call.
TEST_P(RolloutMemoryTest, IsMadeFromTheRealStepsAndToldEveryStepAfter) {
  auto rollout = std::make_shared<CountingRollout>(true);
  TigerObservation heard_left;
  const std::vector<HistoryStep> real{{TigerProblem::listen, &heard_left}, {TigerProblem::listen, &heard_left}};
  rollout->real = &real;
  auto planner = test::make_planner(GetParam(), test::make_tiger(), budget(GetParam()), 1, rollout);
  auto* listener = dynamic_cast<HistoryListener*>(planner.get());
  ASSERT_NE(listener, nullptr) << GetParam() << " does not hear the real steps";
  for (const HistoryStep& step : real) listener->observed(step.action, *step.observation);
  planner->plan(TigerBelief(0.97), nullptr);
  EXPECT_GT(rollout->remembered, 0);
  EXPECT_EQ(rollout->histories_without_the_real_steps, 0);
  EXPECT_EQ(rollout->actions_without_memory, 0);
  // Every rollout starts after the two real steps: DESPOT's at the root too (its default value), POMCP's
  // and POMCPOW's only below it (at least one step of the tree). Some hear further steps of their own.
  EXPECT_GE(rollout->fewest_steps, GetParam() == "despot" ? 2u : 3u);
  EXPECT_GE(rollout->most_steps, 4u);
}

TEST_P(RolloutMemoryTest, APolicyWithoutMemoryIsAskedOnce) {
  auto rollout = std::make_shared<CountingRollout>(false);
  auto planner = test::make_planner(GetParam(), test::make_tiger(), budget(GetParam()), 1, rollout);
  planner->plan(TigerBelief(0.5), nullptr);
  planner->plan(TigerBelief(0.5), nullptr);
  EXPECT_EQ(rollout->remembered, GetParam() == "despot" ? 2 : 1);  // DESPOT asks once per planning call
  EXPECT_GT(rollout->actions_without_memory, 0);
}

INSTANTIATE_TEST_SUITE_P(SolversThatSimulateStates, RolloutMemoryTest, ::testing::Values("pomcp", "pomcpow", "despot"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace aippms
