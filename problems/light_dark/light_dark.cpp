// `light_dark`: the one-dimensional Light Dark POMDP as Sunberg and Kochenderfer use it to test POMCPOW
// ("Online algorithms for POMDPs with continuous state, action, and observation spaces", ICAPS 2018,
// section 5.2; the model is `SimpleLightDark` of their experiment code and of POMDPModels.jl).
//
// The model, exactly (defaults in brackets, every one a parameter):
//   state        an integer position x in [-radius, radius] [60], hidden, and whether the agent has declared;
//   actions      by id: 0 left10 (-10), 1 left1 (-1), 2 declare (0), 3 right1 (+1), 4 right10 (+10), all
//                feasible until the agent declares, none after. A move sets x' = clamp(x + a, -radius,
//                radius): moving into a wall is allowed and leaves the agent at the wall;
//   reward       declare: +100 if x = 0 ("within 1 of the origin": x is an integer, so |x| < 1 means x = 0),
//                -100 otherwise, and the state is terminal; every move: -1;
//   observation  after a move, a real reading o ~ Normal(x', sigma(x')), sigma(x') = |x' - light| + min_noise
//                (light [10], min_noise [1e-4]): almost exact at the light, worse by 1 per unit of distance;
//                after declaring, no reading (the observation `end`);
//   initial      x uniform over the integers in [-initial_halfwidth, initial_halfwidth] [30];
//   discount     0.95.
// Where the published versions differ, and what we follow: the paper and its code (SimpleLightDark) have
// exactly the model above, with the terminal state after a declaration as an extra state radius + 1
// whose reading is noise; we give it the reading `end` instead (it tells nothing either way). POMDPModels.jl
// also has an older, different problem named LightDark1D (continuous position, start ~ Normal(2, 3), light
// at 5 with sigma = |y - 5| / sqrt(2) + 0.01, moves -1, +1 and stop, +10 / -10 for stopping within 1 of the
// origin or not, no move cost, discount 0.9): not this one; its Gaussian start is not the paper's. Earlier
// versions of the paper's code had radius 30 with the start uniform over all of [-30, 30], and rewards of
// +-10 at first; the last one, above, has radius 60, the start uniform over [-30, 30] and +-100. Which of
// them made the published table (below) the code does not say.
//
// Readings pin the position down only near the light; the good policies go to the light (x' = 10,
// sigma = 1e-4), read the position there, then move to 0 and declare.
//
// Observable part: the actions alone confine x to an interval [low, high]: the initial support, moved
// and clamped with every move like x itself (clamp is monotone, so x stays inside). The state carries it
// so that the default policy (below) can read what the agent knows from its actions without reading x.
//
// Observation likelihood, p(o | s, a, s'): after a move, the Normal density of o at mean x', standard
// deviation sigma(x') (0 for `end`); after declare, 1 for `end` and 0 for a reading.
//
// Random draws, in order: initial_state one below(2 initial_halfwidth + 1) (the offset from
// -initial_halfwidth); a move one standard normal (the reading's noise); declare none.
//
// Upper bound (ValueBound, DESPOT's): the perfect-information value, exact. With x known, the best policy
// takes the fewest moves n(x) from x to 0 (moves are deterministic; n is the shortest path under the four
// moves with clamping, tabulated once: n(9) = 2 by +10 then -1, n(55) = 7 by +10 into the wall, then -10
// six times; at most 8 for radius 60) and declares: D(x) = -(1 - gamma^n) / (1 - gamma) + 100 gamma^n.
// The bound is max(D(x), -100, -1 / (1 - gamma)), which is D(x) at the defaults (D >= 59.6 for radius 60),
// and 0 once declared. Why no policy collects more, even knowing x: the only positive reward is the +100 of
// declaring at 0, which needs at least n(x) moves first, each -1, and declaring at 0 after t >= n moves
// collects -(1 - gamma^t) / (1 - gamma) + 100 gamma^t, which falls as t grows; a policy that declares
// elsewhere after t moves collects -(1 - gamma^t) / (1 - gamma) - 100 gamma^t, between -100 (t = 0) and
// -1 / (1 - gamma) (t to infinity), and one that never declares collects -1 / (1 - gamma). A policy that
// does not know x does no better than one that does.
//
// Default policy (DefaultPolicy, the `problem` rollout; DESPOT's lower bound): localise against a wall
// without reading x. If the interval [low, high] is one position, take the first move of a shortest path
// from it to 0 (declare at 0); otherwise move 10 towards the wall (left, or right if that is fewer moves
// in all) until the wall has gathered the whole interval into one position. It reads only the interval,
// a function of the actions, so its return is one the agent can collect: from the start, 9 moves of -10
// (x = -60 whatever it was), 6 of +10, declare: -(1 - 0.95^15) / 0.05 + 100 * 0.95^15 = 35.59, far above
// stopping at once (-100 unless x = 0) and above the QMDP values the paper reports (below).
//
// Preferred actions (domain knowledge for POMCP's prior and the `preferred` rollout): the first moves of
// the shortest paths from x to 0, and declare at 0. They read x, the hidden state: as a rollout this is the
// fully observed policy in the sampled state, the paper's leaf estimate for POMCP (a rollout of the value
// iteration policy) and POMCPOW (its value), an optimistic one.
//
// Reinvigoration (ParticleReinvigoration): after a move, the particle moved to the integer nearest the
// reading, inside its interval [low, high]; a filter needs it when every particle is far from a reading
// taken near the light, where sigma is 1e-4.
//
// Suggested settings: exploration = 40 (the constant of the paper's code at 0.1 s per step; measured,
// POMCPOW with the `preferred` rollout, 50 episodes, 20 and 100 ms per step: 55.7 and 58.0 with 40, 51.9 and
// 43.2 with 100, which explores the root's near-equal moves so much that the agent dithers by +-1);
// max_depth = 30 (the default policy needs up to 19 steps from any interval, 0.95^30 = 0.21; the paper
// searched 20 deep); rollout `problem` (the default policy above: a value the agent can collect, the lower
// bound DESPOT needs; `random` declares within a few steps, one time in five at each, and values every
// node near -100); max_steps = 100 (the paper's episode cap).
//
// Published results (the paper's table 1, column Light Dark: mean discounted return +- standard error,
// 1000 episodes capped at 100 steps, 1 s of planning per step, depth 20, a 10000-particle filter for the
// real belief; the numbers as the authors' experiment code, ContinuousPOMDPTreeSearchExperiments.jl, holds
// them for that table): POMCPOW 62.2 +- 0.5, PFT-DPW 57.1 +- 0.4, QMDP 5.3 +- 1.2, POMCP-DPW 5.3 +- 1.3,
// DESPOT 6.7 +- 1.3, and with the readings discretised POMCP^D 64.5 +- 0.4 and DESPOT^D 52.2 +- 1.3. The
// same code lists plain POMCP (no observation widening) at 4.5 +- 1.2. Their POMCP, POMCP-DPW and POMCPOW
// value leaves by the fully observed optimal value (our `preferred` rollout); DESPOT has the constant
// upper bound 100 and the QMDP policy as its lower bound, and lambda = 0.01.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/observation_text.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/settings_descriptors.hpp"
#include "light_dark_state.hpp"

namespace {

using aippms::Action;
using aippms::light_dark::LightDarkObservation;
using aippms::light_dark::LightDarkState;

enum LightDarkAction : Action { left10, left1, declare, right1, right10 };
constexpr int light_dark_action_count = 5;
constexpr int moves[light_dark_action_count] = {-10, -1, 0, 1, 10};
constexpr int big_step = 10;
constexpr double correct_reward = 100.0;
constexpr double incorrect_reward = -100.0;
constexpr double move_reward = -1.0;
constexpr std::int64_t max_radius = 100000;  // the shortest-path table has 2 radius + 1 entries
constexpr int suggested_depth = 30;
constexpr int suggested_max_steps = 100;
constexpr double suggested_exploration = 40.0;

const LightDarkState& as_light_dark(const aippms::State& state) { return static_cast<const LightDarkState&>(state); }
LightDarkState& as_light_dark(aippms::State& state) { return static_cast<LightDarkState&>(state); }
const LightDarkObservation& as_light_dark(const aippms::Observation& observation) {
  return static_cast<const LightDarkObservation&>(observation);
}

struct LightDarkSettings {
  int radius = 60;
  double light = 10.0;
  double min_noise = 1e-4;
  int initial_halfwidth = 30;
  double discount = 0.95;
};

class LightDarkProblem final : public aippms::Problem,
                               public aippms::ObservationText,
                               public aippms::ParticleReinvigoration,
                               public aippms::ValueBound,
                               public aippms::DefaultPolicy {
 public:
  explicit LightDarkProblem(const LightDarkSettings& settings) : s_(settings) { tabulate_distances(); }

  // ---- Problem ----
  std::unique_ptr<aippms::State> initial_state(aippms::Rng& rng) const override {
    auto state = std::make_unique<LightDarkState>();
    const int h = s_.initial_halfwidth;
    state->position = -h + static_cast<int>(rng.below(static_cast<std::uint64_t>(2 * h + 1)));
    state->low = -h;
    state->high = h;
    return state;
  }

  void actions(const aippms::State& state, std::vector<Action>& out) const override {
    out.clear();
    if (is_terminal(state)) return;
    out.insert(out.end(), {left10, left1, declare, right1, right10});
  }

  double step(aippms::State& state, Action action, aippms::Rng& rng, aippms::Observation& observation) const override {
    check_action(action);
    LightDarkState& s = as_light_dark(state);
    auto& o = static_cast<LightDarkObservation&>(observation);
    if (s.declared) throw aippms::Error("light_dark: step from a terminal state");
    if (action == declare) {
      s.declared = true;
      o.ended = true;
      o.reading = 0.0;
      return s.position == 0 ? correct_reward : incorrect_reward;
    }
    const int move = moves[action];
    s.position = clamp(s.position + move);
    s.low = clamp(s.low + move);
    s.high = clamp(s.high + move);
    o.ended = false;
    o.reading = s.position + noise(s.position) * rng.normal();
    return move_reward;
  }

  std::unique_ptr<aippms::Observation> make_observation() const override {
    return std::make_unique<LightDarkObservation>();
  }

  bool is_terminal(const aippms::State& state) const override { return as_light_dark(state).declared; }

  double discount() const override { return s_.discount; }

  double observation_likelihood(const aippms::State& /*state*/, Action action, const aippms::State& next_state,
                                const aippms::Observation& observation) const override {
    check_action(action);
    const LightDarkObservation& o = as_light_dark(observation);
    if (action == declare) return o.ended ? 1.0 : 0.0;
    if (o.ended) return 0.0;
    const int x = as_light_dark(next_state).position;
    const double sigma = noise(x);
    const double z = (o.reading - x) / sigma;
    return std::exp(-0.5 * z * z) / (sigma * std::sqrt(2.0 * std::numbers::pi));
  }

  int action_count() const override { return light_dark_action_count; }

  std::string action_name(Action action) const override {
    switch (action) {
      case left10: return "left10";
      case left1: return "left1";
      case declare: return "declare";
      case right1: return "right1";
      case right10: return "right10";
    }
    throw aippms::Error(fmt::format("light_dark: no action {}", action));
  }

  // See the top of this file: the first moves of the shortest paths to 0 (they read the hidden position).
  void preferred_actions(const aippms::State& state, std::vector<Action>& out) const override {
    out.clear();
    if (is_terminal(state)) return;
    const int x = as_light_dark(state).position;
    if (x == 0) {
      out.push_back(declare);
      return;
    }
    for (Action a : {left10, left1, right1, right10})
      if (distance(clamp(x + moves[a])) == distance(x) - 1) out.push_back(a);
  }

  std::string name() const override { return "light_dark"; }

  // ---- ValueBound ----
  double upper_bound(const aippms::State& state) const override {
    const LightDarkState& s = as_light_dark(state);
    if (s.declared) return 0.0;
    return std::max({known_position_value(s.position), incorrect_reward, move_reward / (1.0 - s_.discount)});
  }

  // ---- DefaultPolicy ----
  Action default_action(const aippms::State& state, const aippms::RolloutMemory* /*memory*/,
                        aippms::Rng& /*rng*/) const override {
    const LightDarkState& s = as_light_dark(state);
    if (s.low == s.high) {
      if (s.low == 0) return declare;
      for (Action a : {left10, left1, right1, right10})
        if (distance(clamp(s.low + moves[a])) == distance(s.low) - 1) return a;
      throw aippms::Error(fmt::format("light_dark: no shortest move from {}", s.low));
    }
    return gathering_moves(s.low, s.high, -1) <= gathering_moves(s.low, s.high, +1) ? left10 : right10;
  }

  // ---- ParticleReinvigoration ----
  std::unique_ptr<aippms::State> consistent_state(const aippms::State& particle, Action action,
                                                  const aippms::Observation& observation,
                                                  aippms::Rng& /*rng*/) const override {
    const LightDarkState& p = as_light_dark(particle);
    const LightDarkObservation& o = as_light_dark(observation);
    if (action == declare || o.ended || p.declared) return nullptr;  // `end` contradicts no declared particle
    if (!std::isfinite(o.reading)) return nullptr;
    auto state = std::make_unique<LightDarkState>(p);
    const double nearest = std::clamp(std::round(o.reading), static_cast<double>(p.low), static_cast<double>(p.high));
    state->position = static_cast<int>(nearest);
    return state;
  }

  // ---- ObservationText ----
  // A reading is a number; after declare the observation is "end". A state is
  // {"position": x, "low": l, "high": h, "declared": b}.
  nlohmann::json observation_to_json(const aippms::Observation& observation) const override {
    const LightDarkObservation& o = as_light_dark(observation);
    if (o.ended) return "end";
    return o.reading;
  }
  void observation_from_json(const nlohmann::json& text, const aippms::State& /*state*/, Action action,
                             aippms::Observation& out) const override {
    auto& o = static_cast<LightDarkObservation&>(out);
    if (action == declare) {
      if (text != "end")
        throw aippms::UsageError(fmt::format("a light_dark observation after declare is \"end\", not {}", text.dump()));
      o.ended = true;
      o.reading = 0.0;
      return;
    }
    if (!text.is_number() || !std::isfinite(text.get<double>()))
      throw aippms::UsageError(
          fmt::format("a light_dark observation after a move is a finite number (the reading), not {}", text.dump()));
    o.ended = false;
    o.reading = text.get<double>();
  }
  nlohmann::json state_to_json(const aippms::State& state) const override {
    const LightDarkState& s = as_light_dark(state);
    return {{"position", s.position}, {"low", s.low}, {"high", s.high}, {"declared", s.declared}};
  }

  // ---- For tests and the descriptor ----
  // sigma(x): the reading's standard deviation at position x.
  double noise(int x) const { return std::abs(x - s_.light) + s_.min_noise; }
  // n(x): the fewest moves from x to 0.
  int distance(int x) const { return distances_[static_cast<std::size_t>(x + s_.radius)]; }
  // D(x) of the top of this file: the value of the shortest path to 0, then declaring.
  double known_position_value(int x) const {
    const double g = std::pow(s_.discount, distance(x));
    return -(1.0 - g) / (1.0 - s_.discount) + correct_reward * g;
  }

 private:
  int clamp(int x) const { return std::clamp(x, -s_.radius, s_.radius); }

  static void check_action(Action action) {
    if (action < 0 || action >= light_dark_action_count)
      throw aippms::Error(fmt::format("light_dark: no action {}", action));
  }

  // Moves of 10 towards the wall in `direction` until [low, high] is one position there, plus the path
  // from that wall to 0.
  int gathering_moves(int low, int high, int direction) const {
    const int span = direction < 0 ? high + s_.radius : s_.radius - low;
    return (span + big_step - 1) / big_step + distance(direction < 0 ? -s_.radius : s_.radius);
  }

  // Shortest paths to 0 under the four moves with clamping: breadth-first from 0 over the reversed moves
  // (every move costs 1; the graph has 2 radius + 1 positions and 4 moves from each).
  void tabulate_distances() {
    const int count = 2 * s_.radius + 1;
    std::vector<int> first(static_cast<std::size_t>(count) + 1, 0), sources(4 * static_cast<std::size_t>(count));
    auto index = [&](int x) { return static_cast<std::size_t>(x + s_.radius); };
    for (int x = -s_.radius; x <= s_.radius; ++x)
      for (Action a : {left10, left1, right1, right10}) first[index(clamp(x + moves[a])) + 1] += 1;
    for (std::size_t i = 1; i < first.size(); ++i) first[i] += first[i - 1];
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (int x = -s_.radius; x <= s_.radius; ++x)
      for (Action a : {left10, left1, right1, right10})
        sources[static_cast<std::size_t>(fill[index(clamp(x + moves[a]))]++)] = x;
    distances_.assign(static_cast<std::size_t>(count), -1);
    std::vector<int> queue{0};
    distances_[index(0)] = 0;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const int y = queue[head];
      for (int k = first[index(y)]; k < first[index(y) + 1]; ++k) {
        const int x = sources[static_cast<std::size_t>(k)];
        if (distances_[index(x)] >= 0) continue;
        distances_[index(x)] = distances_[index(y)] + 1;
        queue.push_back(x);
      }
    }
  }

  LightDarkSettings s_;
  std::vector<int> distances_;  // n(x) at index x + radius
};

// The parameters, each bound to its field of LightDarkSettings (core/settings_schema.hpp).
void bind_parameters(aippms::SettingsSchema<LightDarkSettings>& s) {
  s.bind("radius", &LightDarkSettings::radius,
         "positions are the integers in [-radius, radius]; moves clamp at the walls")
      .at_least(1)
      .at_most(static_cast<double>(max_radius));
  s.bind("light", &LightDarkSettings::light,
         "position of the light: a reading's standard deviation is |x - light| + min_noise");
  s.bind("min_noise", &LightDarkSettings::min_noise, "standard deviation of a reading taken at the light").above(0.0);
  s.bind("initial_halfwidth", &LightDarkSettings::initial_halfwidth,
         "the start is uniform over the integers in [-initial_halfwidth, initial_halfwidth] (at most radius)")
      .at_least(0);
  s.bind("discount", &LightDarkSettings::discount, "discount factor (below 1: an episode need not end)")
      .above(0.0)
      .at_most(0.999);
}

aippms::PluginDescriptor describe() {
  auto d = aippms::problem_descriptor(
      "light_dark",
      "the 1-D Light Dark POMDP of the POMCPOW paper (Sunberg and Kochenderfer 2018): move by -10, -1, +1, +10 "
      "(-1 each) and declare at the origin (+100, else -100); readings are exact only near the light at 10",
      bind_parameters,
      [](const LightDarkSettings& s, std::uint64_t /*instance_seed*/) {
        if (s.initial_halfwidth > s.radius)
          throw aippms::UsageError(fmt::format(
              "light_dark: initial_halfwidth {} is larger than the radius {} (the start must lie on the line)",
              s.initial_halfwidth, s.radius));
        return std::make_shared<LightDarkProblem>(s);
      });
  d.suggest = [](const aippms::ParamValues& /*values*/) {
    return aippms::tree_search_suggestions(suggested_depth, "problem", suggested_exploration, suggested_max_steps);
  };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
