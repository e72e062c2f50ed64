#pragma once
// The classic Tiger POMDP (Kaelbling, Littman and Cassandra, 1998) and its exact belief, for solver tests
// that are not about fields. Header-only; reuse it freely.
//
// States: the tiger is behind the left or the right door. Actions: listen (0), open-left (1), open-right (2).
//   listen:      reward -1; the state stays; the agent hears the tiger on the correct side with
//                probability 0.85;
//   open a door: reward -100 if the tiger is behind it, +10 otherwise; then the problem resets (the tiger
//                is placed uniformly at random) and the observation is left or right with probability 0.5.
// Discount 0.95. Never terminal, unless a state is marked `done` (for the solvers' terminal-sample error).
//
// TigerBelief: P(tiger left), exact. listen: Bayes' rule with 0.85 / 0.15; opening a door: back to 0.5.
// Options for tests: a terminal belief (no feasible action), a non-terminal belief without a feasible
// action, a belief whose samples are all terminal states, and an update counter shared by every belief
// derived from one (to see whether a solver updated beliefs at all). A belief counts the updates that led
// to it; its samples carry that count as their step counter, so along any simulated path
// `state.steps == belief.updates()` when the belief has followed the state.
//
// Exact values (value iteration over the belief, discount 0.95), for tests that reason about decisions:
//   horizon 1:  P(left) = 0.5: listen -1, open -45;   P(left) = 0.97: open right 6.7, listen -1
//   horizon 2:  P(left) = 0.97: listen 6.24, open right 5.75 (listening first, then opening, wins)
//   horizon 10: P(left) = 0.97: open right 12.80, listen 11.71;   infinite: 25.10 vs 24.38, V(0.5) = 19.37
#include <cmath>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "aippms/core/error.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/core/random.hpp"

namespace aippms::test {

struct TigerState final : State {
  bool tiger_left = true;
  int steps = 0;      // problem steps since the root belief's history began
  bool done = false;  // terminal (only ever set by TigerBelief's terminal_samples option)
  std::unique_ptr<State> clone() const override { return std::make_unique<TigerState>(*this); }
};

struct TigerObservation final : Observation {
  bool heard_left = true;
  std::unique_ptr<Observation> clone() const override { return std::make_unique<TigerObservation>(*this); }
  std::size_t hash() const override { return heard_left ? 1u : 2u; }
  bool equals(const Observation& other) const override {
    const auto* o = dynamic_cast<const TigerObservation*>(&other);
    return o && o->heard_left == heard_left;
  }
};

inline const TigerState& as_tiger(const State& s) { return static_cast<const TigerState&>(s); }
inline const TigerObservation& as_tiger(const Observation& o) { return static_cast<const TigerObservation&>(o); }

class TigerProblem : public Problem {
 public:
  enum : Action { listen = 0, open_left = 1, open_right = 2 };
  static constexpr double listen_accuracy = 0.85;
  static constexpr double listen_reward = -1.0;
  static constexpr double tiger_reward = -100.0;
  static constexpr double treasure_reward = 10.0;

  std::unique_ptr<State> initial_state(Rng& rng) const override {
    auto s = std::make_unique<TigerState>();
    s->tiger_left = rng.bernoulli(0.5);
    return s;
  }
  void actions(const State& state, std::vector<Action>& out) const override {
    out.clear();
    if (as_tiger(state).done) return;
    out.insert(out.end(), {listen, open_left, open_right});
  }
  double step(State& state, Action action, Rng& rng, Observation& observation) const override {
    auto& s = static_cast<TigerState&>(state);
    auto& o = static_cast<TigerObservation&>(observation);
    s.steps += 1;
    if (action == listen) {
      o.heard_left = rng.bernoulli(listen_accuracy) ? s.tiger_left : !s.tiger_left;
      return listen_reward;
    }
    if (action != open_left && action != open_right) throw Error("tiger: no action " + std::to_string(action));
    const bool opened_left = action == open_left;
    const double reward = opened_left == s.tiger_left ? tiger_reward : treasure_reward;
    s.tiger_left = rng.bernoulli(0.5);
    o.heard_left = rng.bernoulli(0.5);
    return reward;
  }
  std::unique_ptr<Observation> make_observation() const override { return std::make_unique<TigerObservation>(); }
  bool is_terminal(const State& state) const override { return as_tiger(state).done; }
  double discount() const override { return 0.95; }
  double observation_likelihood(const State& /*state*/, Action action, const State& next_state,
                                const Observation& observation) const override {
    if (action != listen) return 0.5;
    return as_tiger(observation).heard_left == as_tiger(next_state).tiger_left ? listen_accuracy
                                                                               : 1.0 - listen_accuracy;
  }
  int action_count() const override { return 3; }
  std::string action_name(Action action) const override {
    switch (action) {
      case listen: return "listen";
      case open_left: return "open-left";
      case open_right: return "open-right";
    }
    throw Error("tiger: no action " + std::to_string(action));
  }
  std::string name() const override { return "tiger"; }
};

struct TigerBeliefOptions {
  bool terminal = false;          // is_terminal() and no feasible action
  bool terminal_samples = false;  // every sample is a terminal state (the belief itself is not terminal)
  bool no_actions = false;        // not terminal, yet no feasible action (a broken belief a solver must refuse)
  std::shared_ptr<long> update_counter;  // if set, every update() of this belief or its descendants adds 1
};

class TigerBelief final : public Belief {
 public:
  explicit TigerBelief(double p_left = 0.5, TigerBeliefOptions options = {}, int updates = 0)
      : p_left_(p_left), options_(std::move(options)), updates_(updates) {}

  double p_left() const { return p_left_; }
  int updates() const { return updates_; }

  std::unique_ptr<State> sample(Rng& rng) const override {
    auto s = std::make_unique<TigerState>();
    s->tiger_left = rng.bernoulli(p_left_);
    s->steps = updates_;
    s->done = options_.terminal_samples;
    return s;
  }
  // Exact: the Rng is not used.
  std::shared_ptr<const Belief> update(Action action, const Observation& observation, Rng& /*rng*/) const override {
    if (options_.update_counter) ++*options_.update_counter;
    double p = 0.5;
    if (action == TigerProblem::listen) {
      const double a = TigerProblem::listen_accuracy;
      const bool left = as_tiger(observation).heard_left;
      const double like_left = left ? a : 1.0 - a, like_right = left ? 1.0 - a : a;
      p = like_left * p_left_ / (like_left * p_left_ + like_right * (1.0 - p_left_));
    }
    TigerBeliefOptions next = options_;
    next.terminal = false;
    next.no_actions = false;
    return std::make_shared<TigerBelief>(p, std::move(next), updates_ + 1);
  }
  void actions(std::vector<Action>& out) const override {
    out.clear();
    if (options_.terminal || options_.no_actions) return;
    out.insert(out.end(), {TigerProblem::listen, TigerProblem::open_left, TigerProblem::open_right});
  }
  bool is_terminal() const override { return options_.terminal; }

 private:
  double p_left_;
  TigerBeliefOptions options_;
  int updates_;
};

inline std::shared_ptr<const TigerProblem> make_tiger() { return std::make_shared<TigerProblem>(); }

}  // namespace aippms::test
