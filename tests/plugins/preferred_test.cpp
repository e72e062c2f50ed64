// The `preferred` rollout policy: it follows the problem's preferred actions in the given state (Tiger:
// always listen; RockSample: uniformly among the moves towards the nearest good rocks), falls back to a
// uniform feasible action when a problem prefers nothing (or only infeasible actions), and refuses to run
// without a state.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "../../problems/rocksample/rocksample_state.hpp"
#include "../../problems/tiger/tiger_state.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/plugin.hpp"
#include "support/plugins.hpp"
#include "support/usage_error.hpp"

namespace aippms {
namespace {

std::shared_ptr<RolloutPolicy> preferred_rollout() { return make_rollout(test::component("preferred")); }

// How often each action is chosen in `draws` calls.
std::map<Action, int> choices(const RolloutPolicy& policy, const Problem& problem, const State& state, int draws,
                              std::uint64_t seed = 1) {
  Rng rng(seed);
  std::map<Action, int> counts;
  for (int i = 0; i < draws; ++i) ++counts[policy.action(RolloutInput{problem, &state, nullptr}, rng)];
  return counts;
}

// A problem with fixed feasible and preferred actions, whatever the state.
struct EmptyState final : State {
  std::unique_ptr<State> clone() const override { return std::make_unique<EmptyState>(*this); }
};
struct EmptyObservation final : Observation {
  std::unique_ptr<Observation> clone() const override { return std::make_unique<EmptyObservation>(*this); }
  std::size_t hash() const override { return 0; }
  bool equals(const Observation& other) const override { return dynamic_cast<const EmptyObservation*>(&other); }
};
class ScriptedProblem final : public Problem {
 public:
  ScriptedProblem(std::vector<Action> feasible, std::vector<Action> preferred)
      : feasible_(std::move(feasible)), preferred_(std::move(preferred)) {}
  std::unique_ptr<State> initial_state(Rng&) const override { return std::make_unique<EmptyState>(); }
  void actions(const State&, std::vector<Action>& out) const override { out = feasible_; }
  double step(State&, Action, Rng&, Observation&) const override { return 0.0; }
  std::unique_ptr<Observation> make_observation() const override { return std::make_unique<EmptyObservation>(); }
  bool is_terminal(const State&) const override { return feasible_.empty(); }
  int action_count() const override { return 6; }
  std::string action_name(Action a) const override { return "a" + std::to_string(a); }
  void preferred_actions(const State&, std::vector<Action>& out) const override { out = preferred_; }
  std::string name() const override { return "scripted"; }

 private:
  std::vector<Action> feasible_, preferred_;
};

// A problem that keeps the default preferred_actions (none).
class PlainProblem final : public Problem {
 public:
  std::unique_ptr<State> initial_state(Rng&) const override { return std::make_unique<EmptyState>(); }
  void actions(const State&, std::vector<Action>& out) const override { out = {0, 2, 3}; }
  double step(State&, Action, Rng&, Observation&) const override { return 0.0; }
  std::unique_ptr<Observation> make_observation() const override { return std::make_unique<EmptyObservation>(); }
  bool is_terminal(const State&) const override { return false; }
  int action_count() const override { return 4; }
  std::string action_name(Action a) const override { return "a" + std::to_string(a); }
  std::string name() const override { return "plain"; }
};

TEST(PreferredRollout, DescriptorIsARolloutWithoutRequirements) {
  const auto& d = test::plugins().require("preferred", PluginKind::rollout).descriptor;
  EXPECT_EQ(d.name, "preferred");
  EXPECT_FALSE(d.summary.empty());
  EXPECT_TRUE(d.parameters.empty());
  EXPECT_FALSE(d.requirements.field_problem);
  EXPECT_FALSE(d.requirements.field_belief);
  EXPECT_FALSE(d.requirements.belief_mdp);
  EXPECT_FALSE(d.requirements.observation_likelihood);
  EXPECT_FALSE(d.requirements.observation_model);
  EXPECT_FALSE(d.requirements.sweep);
  EXPECT_FALSE(d.requirements.rollout);
  EXPECT_FALSE(preferred_rollout()->needs_belief());
}

TEST(PreferredRollout, RefusesToRunWithoutAState) {
  const auto problem = test::make_problem("tiger");
  Rng rng(1);
  EXPECT_EQ(test::usage_error_of([&] { preferred_rollout()->action(RolloutInput{*problem, nullptr, nullptr}, rng); }),
            "preferred: the rollout reads the problem's preferred actions in a sampled state, and the solver gave it "
            "none (only a belief); use it with a solver that simulates states, such as pomcp or pomcpow");
}

TEST(PreferredRollout, AlwaysListensOnTiger) {
  const auto policy = preferred_rollout();
  const auto problem = test::make_problem("tiger");
  tiger::TigerState state;
  state.tiger_left = false;
  state.steps = 3;
  EXPECT_EQ(choices(*policy, *problem, state, 500), (std::map<Action, int>{{0, 500}}));
  state.steps = 10;  // the default horizon: terminal, nothing feasible
  Rng rng(2);
  EXPECT_EQ(policy->action(RolloutInput{*problem, &state, nullptr}, rng), no_action);
}

TEST(PreferredRollout, ChoosesUniformlyAmongRockSamplesPreferredMoves) {
  const auto policy = preferred_rollout();
  const auto problem = test::make_problem("rocksample", {"size=7", "rocks=8"});
  // At (2,2) with rocks 3 at (3,1) and 5 at (2,4) good, both 2 away: north, south and east are preferred.
  rocksample::RockSampleState state;
  state.x = 2;
  state.y = 2;
  state.good = (std::uint64_t{1} << 2) | (std::uint64_t{1} << 4);
  const int draws = 30000;
  const auto counts = choices(*policy, *problem, state, draws);
  ASSERT_EQ(counts.size(), 3u);
  // 1/3 each, within 4 standard deviations: 4 * sqrt(2/9 / 30000) = 0.011.
  for (Action move : {0, 1, 2}) EXPECT_NEAR(counts.at(move) / double(draws), 1.0 / 3.0, 0.011) << move;
  // On a good rock (rock 1 at (2,0)): always sample.
  state.x = 2;
  state.y = 0;
  state.good = 1;
  EXPECT_EQ(choices(*policy, *problem, state, 200), (std::map<Action, int>{{4, 200}}));
}

TEST(PreferredRollout, FallsBackToAUniformFeasibleAction) {
  const auto policy = preferred_rollout();
  const EmptyState state;
  const int draws = 30000;
  // No preferred actions at all (the Problem default): 1/3 each of 0, 2, 3.
  const auto plain = choices(*policy, PlainProblem(), state, draws);
  ASSERT_EQ(plain.size(), 3u);
  for (Action a : {0, 2, 3}) EXPECT_NEAR(plain.at(a) / double(draws), 1.0 / 3.0, 0.011) << a;
  // Preferred actions that are not feasible are ignored: {2, 5} with 0..2 feasible leaves 2 ...
  EXPECT_EQ(choices(*policy, ScriptedProblem({0, 1, 2}, {2, 5}), state, 200), (std::map<Action, int>{{2, 200}}));
  // ... and {5} alone leaves nothing, so any feasible action: 1/2 each of 0 and 1.
  const auto fallback = choices(*policy, ScriptedProblem({0, 1}, {5}), state, draws);
  ASSERT_EQ(fallback.size(), 2u);
  EXPECT_NEAR(fallback.at(0) / double(draws), 0.5, 0.012);  // 4 * sqrt(0.25 / 30000) = 0.0115
  // Two feasible preferred actions of three: 1/2 each, never the third.
  const auto pair = choices(*policy, ScriptedProblem({0, 1, 3}, {1, 3}), state, draws);
  ASSERT_EQ(pair.size(), 2u);
  EXPECT_NEAR(pair.at(1) / double(draws), 0.5, 0.012);
  // Nothing feasible: no action.
  Rng rng(3);
  const ScriptedProblem stuck({}, {1});
  EXPECT_EQ(policy->action(RolloutInput{stuck, &state, nullptr}, rng), no_action);
}

}  // namespace
}  // namespace aippms
