// `tiger`: the Tiger POMDP of Kaelbling, Littman and Cassandra (1998), with an optional horizon.
//
// A tiger hides behind one of two doors, left or right, the other door hides a treasure. The agent does
// not see which; each step it either listens or opens a door.
//   listen:               reward -1; nothing moves; the agent hears the tiger behind the correct door with
//                         probability `listen_accuracy` (0.85), behind the other door otherwise;
//   open_left/open_right: reward -100 if the tiger is behind the opened door, +10 otherwise; then the game
//                         starts over: the tiger is placed behind either door with probability 1/2, and the
//                         observation is left or right with probability 1/2 whatever the new side (so it
//                         says nothing).
// The initial state has the tiger behind either door with probability 1/2. Discount `discount` (0.95).
// The state counts the steps taken; with `horizon` H > 0 it is terminal once H steps have been taken (no
// action is feasible there), with H = 0 never.
//
// Observation likelihood, p(o | s, a, s'): after listening, listen_accuracy if o names the side of the
// tiger in s' (listening does not move it, so s' and s agree), 1 - listen_accuracy otherwise; after
// opening a door, 1/2 for either observation.
//
// Reinvigoration (ParticleReinvigoration, for a particle filter whose every particle contradicts an
// observation, which only an exact listen can do): the particle with the tiger behind the door heard.
//
// Random draws, in order: initial_state one Bernoulli(1/2) (tiger left); listen one
// Bernoulli(listen_accuracy) (heard correctly); open one Bernoulli(1/2) (new tiger left), then one
// Bernoulli(1/2) (heard left).
//
// Preferred actions (domain knowledge for POMCP's prior and the `preferred` rollout): listen, in every
// non-terminal state. A planner hands preferred_actions a state sampled from its belief, and opening the
// door that is safe in that one sample would push the search towards a door that, under the belief,
// may well hide the tiger; listening costs 1 and never risks -100. It is a hint only: the search still
// tries both doors.
//
// Upper bound (ValueBound, DESPOT's): the perfect-information value, exact: knowing the tiger's side, the
// agent opens the other door every step, 10 (1 - gamma^h) / (1 - gamma) with h the steps left (10 h at
// gamma = 1; without a horizon 10 / (1 - gamma)).
//
// Enumerable (EnumerableModel: the `exact` belief, value iteration): index 0 is the tiger behind the left door,
// 1 behind the right (the step counter is the clock, steps_left = horizon - steps); observation 0 is heard
// left, 1 heard right; the lists are the laws above, with the reward of the step.
//
// Default policy (DefaultPolicy, the `problem` rollout): listen. It reads nothing of the state (as the
// preferred actions, and for the same reason), so its return is a value the agent can collect.
//
// Suggested settings: with a horizon H > 0, max_depth = H (no simulation needs to look further than the
// episode lasts) and an episode cap max_steps = H (the episode is over then anyway); the `preferred`
// rollout (listen: a random rollout opens a door two times in three, and its -100s swamp the value
// estimates, which a UCB constant of the paper's 1 then never revisits) and exploration = 50, the
// scale of Tiger's returns. Measured (docs/results.md): POMCP at these settings with 20000 queries is
// within two standard errors of V_10(1/2) = 6.69; with the random rollout it rarely opens a door.
//
// Exact values for the default parameters (value iteration over the belief P(tiger left), computed in
// tests/problems/tiger_test.cpp): with H = 1 at P = 1/2, listen -1 and open -45; with H = 10, V(1/2) = 6.69
// (listen first), and at P = 0.97 open right 12.80 and listen 11.71; without a horizon, V(1/2) = 19.37.
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/observation_text.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/settings_descriptors.hpp"
#include "tiger_state.hpp"

namespace {

using aippms::Action;
using aippms::tiger::TigerObservation;
using aippms::tiger::TigerState;

enum TigerAction : Action { listen, open_left, open_right };
constexpr int tiger_action_count = 3;
constexpr double listen_reward = -1.0;
constexpr double tiger_reward = -100.0;
constexpr double treasure_reward = 10.0;

const TigerState& as_tiger(const aippms::State& state) { return static_cast<const TigerState&>(state); }
const TigerObservation& as_tiger(const aippms::Observation& observation) {
  return static_cast<const TigerObservation&>(observation);
}

struct TigerSettings {
  double listen_accuracy = 0.85;
  double discount = 0.95;
  int horizon = 10;  // 0: never terminal
};

class TigerProblem final : public aippms::Problem,
                          public aippms::ObservationText,
                          public aippms::ParticleReinvigoration,
                          public aippms::ValueBound,
                          public aippms::DefaultPolicy,
                          public aippms::EnumerableModel {
 public:
  explicit TigerProblem(const TigerSettings& settings) : settings_(settings) {}

  // See the top of this file.
  double upper_bound(const aippms::State& state) const override {
    if (is_terminal(state)) return 0.0;
    const double gamma = settings_.discount;
    if (settings_.horizon == 0) return treasure_reward / (1.0 - gamma);
    const int steps_left = settings_.horizon - as_tiger(state).steps;
    if (gamma == 1.0) return treasure_reward * steps_left;
    return treasure_reward * (1.0 - std::pow(gamma, steps_left)) / (1.0 - gamma);
  }
  aippms::Action default_action(const aippms::State& /*state*/, const aippms::RolloutMemory* /*memory*/,
                                aippms::Rng& /*rng*/) const override {
    return listen;
  }

  // ---- EnumerableModel (see the top of this file) ----
  int state_count() const override { return 2; }
  int state_index(const aippms::State& state) const override { return as_tiger(state).tiger_left ? 0 : 1; }
  std::unique_ptr<aippms::State> state_of_index(int index, const aippms::State& like) const override {
    auto state = std::make_unique<TigerState>(as_tiger(like));
    state->tiger_left = index == 0;
    return state;
  }
  void initial_distribution(std::vector<double>& out) const override { out.assign({0.5, 0.5}); }
  void transitions(int state, Action action, std::vector<aippms::EnumeratedTransition>& out) const override {
    out.clear();
    if (action == listen) {
      out.push_back({state, 1.0, listen_reward});
      return;
    }
    if (action != open_left && action != open_right) throw aippms::Error(fmt::format("tiger: no action {}", action));
    const bool tiger_left = state == 0;
    const double reward = (action == open_left) == tiger_left ? tiger_reward : treasure_reward;
    out.push_back({0, 0.5, reward});
    out.push_back({1, 0.5, reward});
  }
  void observations(Action action, int next, std::vector<aippms::EnumeratedObservation>& out) const override {
    out.clear();
    if (action != listen) {
      out.push_back({0, 0.5});
      out.push_back({1, 0.5});
      return;
    }
    // Heard behind the right door: the observation's index is the state's.
    for (int o : {0, 1}) {
      const double p = o == next ? settings_.listen_accuracy : 1.0 - settings_.listen_accuracy;
      if (p > 0.0) out.push_back({o, p});
    }
  }
  int observation_index(const aippms::Observation& observation) const override {
    return as_tiger(observation).heard_left ? 0 : 1;
  }
  std::optional<int> steps_left(const aippms::State& state) const override {
    if (settings_.horizon == 0) return std::nullopt;
    return settings_.horizon - as_tiger(state).steps;
  }

  std::unique_ptr<aippms::State> initial_state(aippms::Rng& rng) const override {
    auto state = std::make_unique<TigerState>();
    state->tiger_left = rng.bernoulli(0.5);
    return state;
  }

  void actions(const aippms::State& state, std::vector<Action>& out) const override {
    out.clear();
    if (is_terminal(state)) return;
    out.insert(out.end(), {listen, open_left, open_right});
  }

  double step(aippms::State& state, Action action, aippms::Rng& rng, aippms::Observation& observation) const override {
    auto& s = static_cast<TigerState&>(state);
    auto& o = static_cast<TigerObservation&>(observation);
    if (is_terminal(s)) throw aippms::Error("tiger: step from a terminal state");
    if (action == listen) {
      s.steps += 1;
      o.heard_left = rng.bernoulli(settings_.listen_accuracy) ? s.tiger_left : !s.tiger_left;
      return listen_reward;
    }
    if (action != open_left && action != open_right) throw aippms::Error(fmt::format("tiger: no action {}", action));
    s.steps += 1;
    const bool opened_left = action == open_left;
    const double reward = opened_left == s.tiger_left ? tiger_reward : treasure_reward;
    s.tiger_left = rng.bernoulli(0.5);
    o.heard_left = rng.bernoulli(0.5);
    return reward;
  }

  std::unique_ptr<aippms::Observation> make_observation() const override {
    return std::make_unique<TigerObservation>();
  }

  bool is_terminal(const aippms::State& state) const override {
    return settings_.horizon > 0 && as_tiger(state).steps >= settings_.horizon;
  }

  double discount() const override { return settings_.discount; }

  double observation_likelihood(const aippms::State& /*state*/, Action action, const aippms::State& next_state,
                                const aippms::Observation& observation) const override {
    if (action == open_left || action == open_right) return 0.5;
    if (action != listen) throw aippms::Error(fmt::format("tiger: no action {}", action));
    const bool correct = as_tiger(observation).heard_left == as_tiger(next_state).tiger_left;
    return correct ? settings_.listen_accuracy : 1.0 - settings_.listen_accuracy;
  }

  int action_count() const override { return tiger_action_count; }

  // As JSON: an observation is "left" or "right" (where the tiger was heard); a state
  // {"tiger": "left" | "right", "steps": n}.
  nlohmann::json observation_to_json(const aippms::Observation& observation) const override {
    return static_cast<const TigerObservation&>(observation).heard_left ? "left" : "right";
  }
  void observation_from_json(const nlohmann::json& text, const aippms::State& /*state*/, Action /*action*/,
                             aippms::Observation& out) const override {
    if (text != "left" && text != "right")
      throw aippms::UsageError(fmt::format("a tiger observation is \"left\" or \"right\", not {}", text.dump()));
    static_cast<TigerObservation&>(out).heard_left = text == "left";
  }
  nlohmann::json state_to_json(const aippms::State& state) const override {
    const TigerState& s = as_tiger(state);
    return {{"tiger", s.tiger_left ? "left" : "right"}, {"steps", s.steps}};
  }

  std::string action_name(Action action) const override {
    switch (action) {
      case listen: return "listen";
      case open_left: return "open_left";
      case open_right: return "open_right";
    }
    throw aippms::Error(fmt::format("tiger: no action {}", action));
  }

  // Reinvigoration: the tiger behind the door heard (only a listen can contradict a particle, and only
  // with listen_accuracy 1; an opened door's observation is a coin flip).
  std::unique_ptr<aippms::State> consistent_state(const aippms::State& particle, Action action,
                                                  const aippms::Observation& observation,
                                                  aippms::Rng& /*rng*/) const override {
    if (action != listen) return nullptr;
    auto state = std::make_unique<TigerState>(as_tiger(particle));
    state->tiger_left = as_tiger(observation).heard_left;
    return state;
  }

  // See the top of this file for why listening.
  void preferred_actions(const aippms::State& state, std::vector<Action>& out) const override {
    out.clear();
    if (!is_terminal(state)) out.push_back(listen);
  }

  std::string name() const override { return "tiger"; }

 private:
  TigerSettings settings_;
};

// The largest horizon: an episode cap is an int, and a longer Tiger episode means nothing at discount < 1.
constexpr std::int64_t max_horizon = 1000000;

// The parameters, each bound to its field of TigerSettings (core/settings_schema.hpp).
void bind_parameters(aippms::SettingsSchema<TigerSettings>& s) {
  s.bind("listen_accuracy", &TigerSettings::listen_accuracy,
         "probability that listening hears the tiger behind the correct door")
      .at_least(0.5)
      .at_most(1.0);
  s.bind("discount", &TigerSettings::discount, "discount factor").above(0.0).at_most(1.0);
  s.bind("horizon", &TigerSettings::horizon,
         "steps per episode: the state is terminal once this many steps are taken; 0 = never terminal")
      .at_least(0)
      .at_most(static_cast<double>(max_horizon));
}

aippms::PluginDescriptor describe() {
  auto d = aippms::problem_descriptor(
      "tiger",
      "the Tiger POMDP (Kaelbling, Littman, Cassandra 1998): listen (-1) or open one of two doors (-100 tiger, "
      "+10 treasure, then reset)",
      bind_parameters,
      [](const TigerSettings& s, std::uint64_t /*instance_seed*/) {
        if (s.discount == 1.0 && s.horizon == 0)
          throw aippms::UsageError(
              "tiger: discount = 1 needs a horizon > 0 (an endless undiscounted episode has no finite return)");
        return std::make_shared<TigerProblem>(s);
      }, aippms::ProblemTraits{.observation_equality = true});
  d.suggest = [](const aippms::ParamValues& values) {
    // The horizon is the search depth and the episode cap; horizon 0 (never terminal) suggests neither.
    const std::int64_t horizon = values.integer("horizon");
    if (horizon == 0) return aippms::tree_search_suggestions(std::nullopt, "preferred", 50.0, std::nullopt);
    return aippms::tree_search_suggestions(horizon, "preferred", 50.0, static_cast<int>(horizon));
  };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
