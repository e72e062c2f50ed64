// The `tiger` problem plugin, through the registry and the public interfaces: rewards, transitions, the
// horizon, the observation model, the preferred actions, the suggestions, and exact values by value
// iteration over the belief, which the plugin's own dynamics must reproduce when played. Numbers worked out
// by hand are in the comments.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../../problems/tiger/tiger_state.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/plugin.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

using tiger::TigerObservation;
using tiger::TigerState;

constexpr Action listen = 0, open_left = 1, open_right = 2;

TigerState tiger_at(bool left, int steps = 0) {
  TigerState s;
  s.tiger_left = left;
  s.steps = steps;
  return s;
}

TigerObservation heard(bool left) {
  TigerObservation o;
  o.heard_left = left;
  return o;
}

std::string usage_error_of_creation(const std::vector<std::string>& settings) { return test::problem_creation_error("tiger", settings); }

const PluginDescriptor& descriptor() { return test::plugins().require("tiger", PluginKind::problem).descriptor; }

ProblemSuggestions suggestions_for(const std::vector<std::pair<std::string, ParamValue>>& values) {
  ParamValues p(descriptor().parameters);
  for (const auto& [key, value] : values) p.set(key, value);
  return descriptor().suggest(p);
}

TEST(TigerProblem, SuggestsTheHorizonAsDepthAndEpisodeCap) {
  ASSERT_TRUE(descriptor().suggest);
  using Settings = std::vector<std::pair<std::string, ParamValue>>;
  const ProblemSuggestions with_horizon = suggestions_for({});
  EXPECT_EQ(with_horizon.settings,
            (Settings{{"max_depth", std::int64_t{10}}, {"rollout", std::string("preferred")}, {"exploration", 50.0}}));
  EXPECT_EQ(with_horizon.max_steps, 10);
  const ProblemSuggestions short_horizon = suggestions_for({{"horizon", std::int64_t{3}}});
  EXPECT_EQ(short_horizon.settings, (Settings{{"max_depth", std::int64_t{3}}, {"rollout", std::string("preferred")}, {"exploration", 50.0}}));
  EXPECT_EQ(short_horizon.max_steps, 3);
  // Without a horizon there is no depth or episode length to suggest.
  const ProblemSuggestions endless = suggestions_for({{"horizon", std::int64_t{0}}});
  EXPECT_EQ(endless.settings, (Settings{{"rollout", std::string("preferred")}, {"exploration", 50.0}}));
  EXPECT_FALSE(endless.max_steps.has_value());
}

TEST(TigerProblem, InstanceShape) {
  const auto problem = test::make_problem("tiger");
  ASSERT_TRUE(problem);
  EXPECT_EQ(problem->name(), "tiger");
  EXPECT_DOUBLE_EQ(problem->discount(), 0.95);
  EXPECT_DOUBLE_EQ(test::make_problem("tiger", {"discount=0.5"})->discount(), 0.5);
  test::expect_action_names(*problem, {"listen", "open_left", "open_right"});
  std::vector<Action> actions;
  problem->actions(tiger_at(true), actions);
  EXPECT_EQ(actions, (std::vector<Action>{listen, open_left, open_right}));
  // The initial state: no step taken, the tiger behind either door with probability 1/2.
  Rng rng(5);
  int left = 0;
  const int count = 20000;
  for (int i = 0; i < count; ++i) {
    const auto state = problem->initial_state(rng);
    const auto& s = static_cast<const TigerState&>(*state);
    ASSERT_EQ(s.steps, 0);
    left += s.tiger_left;
  }
  EXPECT_NEAR(left / double(count), 0.5, 0.015);  // 4 standard deviations: 4 * sqrt(0.25 / 20000) = 0.014
}

TEST(TigerProblem, RewardsAndTransitions) {
  const auto problem = test::make_problem("tiger");
  Rng rng(1);
  auto observation = problem->make_observation();
  // Listening costs 1 and leaves the tiger where it is.
  TigerState s = tiger_at(true);
  EXPECT_EQ(problem->step(s, listen, rng, *observation), -1.0);
  EXPECT_TRUE(s.tiger_left);
  EXPECT_EQ(s.steps, 1);
  s = tiger_at(false, 4);
  EXPECT_EQ(problem->step(s, listen, rng, *observation), -1.0);
  EXPECT_FALSE(s.tiger_left);
  EXPECT_EQ(s.steps, 5);
  // Opening the tiger's door costs 100; the other door pays 10.
  s = tiger_at(true);
  EXPECT_EQ(problem->step(s, open_left, rng, *observation), -100.0);
  EXPECT_EQ(s.steps, 1);
  s = tiger_at(true);
  EXPECT_EQ(problem->step(s, open_right, rng, *observation), 10.0);
  s = tiger_at(false);
  EXPECT_EQ(problem->step(s, open_left, rng, *observation), 10.0);
  s = tiger_at(false);
  EXPECT_EQ(problem->step(s, open_right, rng, *observation), -100.0);
  s = tiger_at(false);
  EXPECT_THROW(problem->step(s, 3, rng, *observation), Error);
}

TEST(TigerProblem, OpeningResetsUniformlyWithAnUninformativeObservation) {
  const auto problem = test::make_problem("tiger", {"horizon=0"});
  Rng rng(2);
  auto observation = problem->make_observation();
  const int count = 20000;
  int tiger_left = 0, heard_left = 0, both = 0;
  for (int i = 0; i < count; ++i) {
    TigerState s = tiger_at(i % 2 == 0);
    problem->step(s, i % 4 < 2 ? open_left : open_right, rng, *observation);
    const bool heard = static_cast<const TigerObservation&>(*observation).heard_left;
    tiger_left += s.tiger_left;
    heard_left += heard;
    both += s.tiger_left && heard;
  }
  // 1/2, 1/2, and 1/4 for both (independent): within 4 standard deviations (0.014, 0.012).
  EXPECT_NEAR(tiger_left / double(count), 0.5, 0.015);
  EXPECT_NEAR(heard_left / double(count), 0.5, 0.015);
  EXPECT_NEAR(both / double(count), 0.25, 0.013);
}

TEST(TigerProblem, ListeningHearsTheCorrectSideWithTheAccuracy) {
  auto frequency_right = [](const std::vector<std::string>& settings, bool tiger_left) {
    const auto problem = test::make_problem("tiger", settings);
    Rng rng(3);
    auto observation = problem->make_observation();
    const int count = 20000;
    int right = 0;
    for (int i = 0; i < count; ++i) {
      TigerState s = tiger_at(tiger_left);
      problem->step(s, listen, rng, *observation);
      right += static_cast<const TigerObservation&>(*observation).heard_left == tiger_left;
    }
    return right / double(count);
  };
  // 4 standard deviations: 4 * sqrt(0.85 * 0.15 / 20000) = 0.010; 4 * sqrt(0.7 * 0.3 / 20000) = 0.013.
  EXPECT_NEAR(frequency_right({}, true), 0.85, 0.011);
  EXPECT_NEAR(frequency_right({}, false), 0.85, 0.011);
  EXPECT_NEAR(frequency_right({"listen_accuracy=0.7"}, false), 0.7, 0.014);
  EXPECT_EQ(frequency_right({"listen_accuracy=1"}, true), 1.0);
}

TEST(TigerProblem, TerminalOnceTheStepsReachTheHorizon) {
  const auto problem = test::make_problem("tiger");
  Rng rng(4);
  auto state = problem->initial_state(rng);
  auto observation = problem->make_observation();
  std::vector<Action> actions;
  for (int step = 0; step < 10; ++step) {
    ASSERT_FALSE(problem->is_terminal(*state)) << step;
    problem->step(*state, step % 3, rng, *observation);  // any action counts as a step
  }
  EXPECT_EQ(static_cast<const TigerState&>(*state).steps, 10);
  EXPECT_TRUE(problem->is_terminal(*state));
  problem->actions(*state, actions);
  EXPECT_TRUE(actions.empty());
  EXPECT_THROW(problem->step(*state, listen, rng, *observation), Error);

  EXPECT_FALSE(problem->is_terminal(tiger_at(true, 9)));
  EXPECT_TRUE(problem->is_terminal(tiger_at(true, 10)));
  EXPECT_TRUE(test::make_problem("tiger", {"horizon=1"})->is_terminal(tiger_at(false, 1)));
  EXPECT_FALSE(test::make_problem("tiger", {"horizon=1"})->is_terminal(tiger_at(false, 0)));
  // Horizon 0: never terminal.
  const auto endless = test::make_problem("tiger", {"horizon=0"});
  auto long_state = endless->initial_state(rng);
  for (int step = 0; step < 1000; ++step) endless->step(*long_state, step % 3, rng, *observation);
  EXPECT_FALSE(endless->is_terminal(*long_state));
  endless->actions(*long_state, actions);
  EXPECT_EQ(actions.size(), 3u);
}

TEST(TigerProblem, ObservationLikelihoodsSumToOne) {
  for (const std::string accuracy : {"0.85", "0.7", "0.5", "1"}) {
    const auto problem = test::make_problem("tiger", {"listen_accuracy=" + accuracy});
    const double a = std::stod(accuracy);
    for (bool left : {true, false}) {
      const TigerState s = tiger_at(left);
      for (Action action : {listen, open_left, open_right}) {
        // After opening, the next state may have either side; the observation says nothing about it.
        for (bool next_left : {true, false}) {
          const TigerState next = action == listen ? s : tiger_at(next_left, 1);
          const double p_left = problem->observation_likelihood(s, action, next, heard(true));
          const double p_right = problem->observation_likelihood(s, action, next, heard(false));
          EXPECT_DOUBLE_EQ(p_left + p_right, 1.0) << accuracy << " " << action;
          if (action == listen) {
            EXPECT_DOUBLE_EQ(left ? p_left : p_right, a);
            EXPECT_DOUBLE_EQ(left ? p_right : p_left, 1.0 - a);
          } else {
            EXPECT_DOUBLE_EQ(p_left, 0.5);
          }
        }
      }
    }
  }
}

TEST(TigerProblem, ObservationsCompareByWhatWasHeard) {
  const auto problem = test::make_problem("tiger");
  auto a = problem->make_observation();
  auto b = problem->make_observation();
  static_cast<TigerObservation&>(*a).heard_left = true;
  static_cast<TigerObservation&>(*b).heard_left = false;
  EXPECT_FALSE(a->equals(*b));
  EXPECT_NE(a->hash(), b->hash());
  const auto copy = a->clone();
  EXPECT_TRUE(copy->equals(*a));
  EXPECT_EQ(copy->hash(), a->hash());
  static_cast<TigerObservation&>(*b).heard_left = true;
  EXPECT_TRUE(a->equals(*b));
}

TEST(TigerProblem, PrefersListeningInEveryStateThatIsNotTerminal) {
  const auto problem = test::make_problem("tiger");
  std::vector<Action> preferred;
  for (bool left : {true, false})
    for (int steps : {0, 5, 9}) {
      problem->preferred_actions(tiger_at(left, steps), preferred);
      EXPECT_EQ(preferred, (std::vector<Action>{listen}));
    }
  problem->preferred_actions(tiger_at(true, 10), preferred);
  EXPECT_TRUE(preferred.empty());
}

TEST(TigerProblem, RefusesImpossibleParametersNamingThePlugin) {
  for (const auto& bad : std::vector<std::vector<std::string>>{
           {"listen_accuracy=0.4"}, {"listen_accuracy=1.1"}, {"discount=0"}, {"discount=1.5"}, {"horizon=-1"}}) {
    const std::string message = usage_error_of_creation(bad);
    EXPECT_NE(message.find("tiger"), std::string::npos) << bad[0] << ": " << message;
  }
  const std::string endless = usage_error_of_creation({"discount=1", "horizon=0"});
  EXPECT_NE(endless.find("tiger"), std::string::npos) << endless;
  EXPECT_NE(endless.find("horizon"), std::string::npos) << endless;
  EXPECT_EQ(usage_error_of_creation({"discount=1", "horizon=5"}), "");
}

// ---- Exact values ----

// The model as the plugin states it: rewards from its step(), the accuracy from its likelihood.
struct TigerModel {
  double listen_reward, tiger_reward, treasure_reward, accuracy, discount;
};

TigerModel model_of(const Problem& problem) {
  Rng rng(0);
  auto observation = problem.make_observation();
  TigerModel m{};
  TigerState s = tiger_at(true);
  m.listen_reward = problem.step(s, listen, rng, *observation);
  s = tiger_at(true);
  m.tiger_reward = problem.step(s, open_left, rng, *observation);
  s = tiger_at(true);
  m.treasure_reward = problem.step(s, open_right, rng, *observation);
  m.accuracy = problem.observation_likelihood(tiger_at(true), listen, tiger_at(true), heard(true));
  m.discount = problem.discount();
  return m;
}

// Finite-horizon value iteration over the belief p = P(tiger left): V_0 = 0 and
//   Q_h(p, listen)     = r_listen + discount (P(hear left) V_{h-1}(p | left) + P(hear right) V_{h-1}(p | right))
//   Q_h(p, open_left)  = p r_tiger + (1 - p) r_treasure + discount V_{h-1}(1/2)   (opening resets the belief)
//   Q_h(p, open_right) = (1 - p) r_tiger + p r_treasure + discount V_{h-1}(1/2)
// Memoised on (h, p); the same belief reached by listening in another order can differ in the last bits, so
// the key rounds p to 1e-12 (the value moves by far less than the tolerances).
class TigerValues {
 public:
  explicit TigerValues(TigerModel model) : m_(model) {}

  double q(int h, double p, Action action) {
    if (action == listen) {
      const double hear_left = p * m_.accuracy + (1.0 - p) * (1.0 - m_.accuracy);
      double future = 0.0;
      if (hear_left > 0.0) future += hear_left * value(h - 1, p * m_.accuracy / hear_left);
      if (hear_left < 1.0) future += (1.0 - hear_left) * value(h - 1, p * (1.0 - m_.accuracy) / (1.0 - hear_left));
      return m_.listen_reward + m_.discount * future;
    }
    const double tiger_behind = action == open_left ? p : 1.0 - p;
    return tiger_behind * m_.tiger_reward + (1.0 - tiger_behind) * m_.treasure_reward +
           m_.discount * value(h - 1, 0.5);
  }

  double value(int h, double p) {
    if (h == 0) return 0.0;
    const std::pair<int, long long> key{h, std::llround(p * 1e12)};
    if (const auto it = memo_.find(key); it != memo_.end()) return it->second;
    const double v = q(h, p, best(h, p));
    memo_.emplace(key, v);
    return v;
  }

  // The optimal action with h steps to go; ties go to the first of listen, open_left, open_right.
  Action best(int h, double p) {
    Action choice = listen;
    double best_value = q(h, p, listen);
    for (Action a : {open_left, open_right}) {
      const double v = q(h, p, a);
      if (v > best_value) {
        best_value = v;
        choice = a;
      }
    }
    return choice;
  }

 private:
  TigerModel m_;
  std::map<std::pair<int, long long>, double> memo_;
};

TEST(TigerProblem, ExactValuesByValueIterationOverTheBelief) {
  const auto problem = test::make_problem("tiger");
  const TigerModel model = model_of(*problem);
  EXPECT_EQ(model.listen_reward, -1.0);
  EXPECT_EQ(model.tiger_reward, -100.0);
  EXPECT_EQ(model.treasure_reward, 10.0);
  EXPECT_DOUBLE_EQ(model.accuracy, 0.85);
  EXPECT_DOUBLE_EQ(model.discount, 0.95);
  TigerValues values(model);

  // Horizon 1 at 1/2: listen -1, either door 0.5 (-100) + 0.5 (10) = -45.
  EXPECT_DOUBLE_EQ(values.value(1, 0.5), -1.0);
  EXPECT_DOUBLE_EQ(values.q(1, 0.5, open_left), -45.0);
  // Horizon 1 at 0.97: open right 0.97 * 10 - 0.03 * 100 = 6.7.
  EXPECT_NEAR(values.q(1, 0.97, open_right), 6.7, 1e-12);
  EXPECT_EQ(values.best(1, 0.97), open_right);
  // Horizon 2 at 0.97: P(hear left) = 0.829, P(left | left) = 0.99457 (open right: 9.4029),
  // P(left | right) = 0.85088 (listen: -1), so listen = -1 + 0.95 (0.829 * 9.4029 - 0.171) = 6.2428;
  // open right = 6.7 + 0.95 * (-1) = 5.75.
  EXPECT_NEAR(values.q(2, 0.97, listen), 6.2428, 1e-4);
  EXPECT_NEAR(values.q(2, 0.97, open_right), 5.75, 1e-12);
  EXPECT_EQ(values.best(2, 0.97), listen);
  // Horizon 10 at 0.97: open right 12.80, listen 11.71.
  EXPECT_NEAR(values.q(10, 0.97, open_right), 12.80, 0.005);
  EXPECT_NEAR(values.q(10, 0.97, listen), 11.71, 0.005);
  // The value of the plugin's default episode (horizon 10, from 1/2), which listens first.
  EXPECT_NEAR(values.value(10, 0.5), 6.6934, 1e-4);
  EXPECT_EQ(values.best(10, 0.5), listen);
  // Without a horizon: V_h differs from the infinite-horizon V by at most 0.95^h sup |V|, and |V| <= 200 (no
  // step pays more than 10, and listening forever earns -20): below 1e-4 at h = 300. V(1/2) = 19.37; at 0.97,
  // open right 25.10 and listen 24.38.
  EXPECT_NEAR(values.value(300, 0.5), 19.37, 0.005);
  EXPECT_NEAR(values.q(300, 0.97, open_right), 25.10, 0.005);
  EXPECT_NEAR(values.q(300, 0.97, listen), 24.38, 0.005);
}

// The plugin's dynamics (resets, horizon, observations) under the optimal policy earn V_10(1/2) on average.
TEST(TigerProblem, TheOptimalPolicyEarnsTheExactValueWhenPlayed) {
  const auto problem = test::make_problem("tiger");
  const TigerModel model = model_of(*problem);
  TigerValues values(model);
  const int horizon = 10, episodes = 20000;
  auto observation = problem->make_observation();
  double sum = 0.0, sum_of_squares = 0.0;
  for (int episode = 0; episode < episodes; ++episode) {
    Rng rng(derive_seed(7, static_cast<std::uint64_t>(episode)));
    auto state = problem->initial_state(rng);
    double p = 0.5, weight = 1.0, discounted_return = 0.0;
    int steps = 0;
    while (!problem->is_terminal(*state)) {
      const Action action = values.best(horizon - steps, p);
      discounted_return += weight * problem->step(*state, action, rng, *observation);
      weight *= problem->discount();
      ++steps;
      if (action == listen) {
        const bool left = static_cast<const TigerObservation&>(*observation).heard_left;
        const double like_left = left ? model.accuracy : 1.0 - model.accuracy;
        p = like_left * p / (like_left * p + (1.0 - like_left) * (1.0 - p));
      } else {
        p = 0.5;
      }
    }
    ASSERT_EQ(steps, horizon);
    sum += discounted_return;
    sum_of_squares += discounted_return * discounted_return;
  }
  const double mean = sum / episodes;
  const double standard_error = std::sqrt((sum_of_squares / episodes - mean * mean) / episodes);
  EXPECT_NEAR(mean, values.value(horizon, 0.5), 4.0 * standard_error) << "standard error " << standard_error;
}

}  // namespace
}  // namespace aippms
