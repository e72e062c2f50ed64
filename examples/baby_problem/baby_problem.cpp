// `baby`: the crying baby POMDP (Kochenderfer, "Decision Making Under Uncertainty", 2015; the BabyPOMDP
// of POMDPModels.jl), as an out-of-tree problem plugin written against the installed aippms headers only.
//
// A baby is hungry or full; the carer cannot see which, only hear whether it cries.
//   states        hungry, full. The episode starts with the baby full (no random draw).
//   actions       feed (0), ignore (1), and with `sing` on, sing (2) (the three-action variant of
//                 "Algorithms for Decision Making", Kochenderfer, Wheeler and Wray, 2022).
//   reward        r(s, a), of the state before the step: r_hungry (-10) if s is hungry, plus r_feed (-5)
//                 for feeding, plus r_sing (-0.5) for singing.
//   transition    feed: full. ignore or sing: a hungry baby stays hungry, a full one becomes hungry with
//                 probability p_become_hungry (0.1).
//   observation   of the next state s': crying with probability p_cry_hungry (0.8) if s' is hungry and
//                 p_cry_full (0.1) if it is full; after singing, p_cry_hungry_sing (0.9) if hungry and 0 if
//                 full (a baby that is sung to cries only from hunger).
//   discount      `discount` (0.9).
//   horizon       the state counts its steps; it is terminal (no action feasible) once `horizon` (20) steps
//                 have been taken, so an episode is exactly `horizon` steps long.
//
// Random draws in step(), in order: one Bernoulli(p_become_hungry) when a full baby is not fed (no draw
// otherwise), then one Bernoulli(crying probability) for the observation.
//
// What the framework is told (the descriptor): the observations are discrete, so a simulated observation
// can equal the real one (capability observation_equality: particle filters can reject), and the problem
// defines observation_likelihood (capability observation_likelihood: POMCPOW, likelihood-weighted
// particles). It suggests the `random` rollout, a search depth max_depth = horizon, an exploration
// constant on the scale of its returns (return_spread below: 131.8 at the defaults) and an episode cap
// max_steps = horizon, so `aippms run --problem baby --solver pomcp` (or pomcpow) needs no other flag.
//
// For reference: the optimal expected discounted return from the start, at the defaults, is -14.00
// (exact value iteration over the belief P(hungry), horizon 20; the same with sing on).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <aippms/core/descriptors.hpp>
#include <aippms/core/error.hpp>
#include <aippms/core/plugin.hpp>

namespace {

using aippms::Action;

enum BabyAction : Action { feed, ignore, sing };

// The problem's own state type: the framework and the solvers only clone it and hand it back.
struct BabyState final : aippms::State {
  bool hungry = false;
  int steps = 0;  // steps taken so far
  std::unique_ptr<aippms::State> clone() const override { return std::make_unique<BabyState>(*this); }
};

// The problem's own observation type. POMCP keys its tree by observations, and a rejection particle filter
// compares them, hence hash() and equals().
struct BabyObservation final : aippms::Observation {
  bool crying = false;
  std::unique_ptr<aippms::Observation> clone() const override { return std::make_unique<BabyObservation>(*this); }
  std::size_t hash() const override { return crying ? 1u : 0u; }
  bool equals(const aippms::Observation& other) const override {
    const auto* o = dynamic_cast<const BabyObservation*>(&other);
    return o != nullptr && o->crying == crying;
  }
};

// Every state and observation this problem sees was made by itself (initial_state, make_observation,
// clone), so a static_cast is safe.
const BabyState& as_baby(const aippms::State& state) { return static_cast<const BabyState&>(state); }
BabyState& as_baby(aippms::State& state) { return static_cast<BabyState&>(state); }
const BabyObservation& as_baby(const aippms::Observation& o) { return static_cast<const BabyObservation&>(o); }
BabyObservation& as_baby(aippms::Observation& o) { return static_cast<BabyObservation&>(o); }

struct BabySettings {
  int horizon = 20;
  double discount = 0.9;
  double r_hungry = -10.0;
  double r_feed = -5.0;
  bool sing = false;
  double r_sing = -0.5;
  double p_become_hungry = 0.1;
  double p_cry_hungry = 0.8;
  double p_cry_full = 0.1;
  double p_cry_hungry_sing = 0.9;
};

class BabyProblem final : public aippms::Problem {
 public:
  explicit BabyProblem(const BabySettings& settings) : s_(settings) {}

  std::unique_ptr<aippms::State> initial_state(aippms::Rng& /*rng*/) const override {
    return std::make_unique<BabyState>();  // full, no step taken
  }

  void actions(const aippms::State& state, std::vector<Action>& out) const override {
    out.clear();
    if (is_terminal(state)) return;
    out.push_back(feed);
    out.push_back(ignore);
    if (s_.sing) out.push_back(sing);
  }

  double step(aippms::State& state, Action action, aippms::Rng& rng, aippms::Observation& observation) const override {
    check_action(action);
    BabyState& s = as_baby(state);
    if (is_terminal(s)) throw aippms::Error("baby: step from a terminal state");
    // The reward is of the state before the step.
    double reward = s.hungry ? s_.r_hungry : 0.0;
    if (action == feed) reward += s_.r_feed;
    if (action == sing) reward += s_.r_sing;
    if (action == feed) s.hungry = false;
    else if (!s.hungry) s.hungry = rng.bernoulli(s_.p_become_hungry);
    s.steps += 1;
    as_baby(observation).crying = rng.bernoulli(cry_probability(action, s.hungry));
    return reward;
  }

  std::unique_ptr<aippms::Observation> make_observation() const override { return std::make_unique<BabyObservation>(); }

  bool is_terminal(const aippms::State& state) const override { return as_baby(state).steps >= s_.horizon; }

  double discount() const override { return s_.discount; }

  // p(o | s, a, s'): the crying probability of the next state under the action, or its complement.
  double observation_likelihood(const aippms::State& /*state*/, Action action, const aippms::State& next_state,
                                const aippms::Observation& observation) const override {
    check_action(action);
    const double p = cry_probability(action, as_baby(next_state).hungry);
    return as_baby(observation).crying ? p : 1.0 - p;
  }

  int action_count() const override { return s_.sing ? 3 : 2; }

  std::string action_name(Action action) const override {
    check_action(action);
    return action == feed ? "feed" : action == ignore ? "ignore" : "sing";
  }

  std::string name() const override { return "baby"; }

 private:
  double cry_probability(Action action, bool hungry) const {
    if (action == sing) return hungry ? s_.p_cry_hungry_sing : 0.0;
    return hungry ? s_.p_cry_hungry : s_.p_cry_full;
  }

  void check_action(Action action) const {
    if (action < 0 || action >= action_count())
      throw aippms::Error("baby: no action " + std::to_string(action) + (s_.sing ? "" : " (sing is off)"));
  }

  BabySettings s_;
};

BabySettings settings_from(const aippms::ParamValues& values) {
  BabySettings s;
  s.horizon = static_cast<int>(values.integer("horizon"));
  s.discount = values.real("discount");
  s.r_hungry = values.real("r_hungry");
  s.r_feed = values.real("r_feed");
  s.sing = values.boolean("sing");
  s.r_sing = values.real("r_sing");
  s.p_become_hungry = values.real("p_become_hungry");
  s.p_cry_hungry = values.real("p_cry_hungry");
  s.p_cry_full = values.real("p_cry_full");
  s.p_cry_hungry_sing = values.real("p_cry_hungry_sing");
  return s;
}

// The widest possible spread of discounted returns over an episode: (largest - smallest reward of one step)
// x (1 + discount + ... + discount^(horizon-1)). POMCP's exploration constant is meant to be the range of
// the returns it compares (Silver and Veness 2010, R_hi - R_lo); the solvers' default of 1 is far below it
// here, and their search then hardly explores (about -23 instead of about -14 at 100 queries).
double return_spread(const BabySettings& s) {
  std::vector<double> rewards{0.0, s.r_hungry, s.r_feed, s.r_hungry + s.r_feed};
  if (s.sing) rewards.insert(rewards.end(), {s.r_sing, s.r_hungry + s.r_sing});
  const auto [low, high] = std::minmax_element(rewards.begin(), rewards.end());
  double steps = 0.0, weight = 1.0;
  for (int t = 0; t < s.horizon; ++t, weight *= s.discount) steps += weight;
  return (*high - *low) * steps;
}

// An episode cap is an int; a longer episode means little at a discount below 1.
constexpr std::int64_t max_horizon = 1000000;

// A real parameter in [0, 1].
aippms::ParamSpec probability(std::string name, double value, std::string help) {
  return aippms::ParamSpec::real(std::move(name), value, std::move(help)).at_least(0.0).at_most(1.0);
}

aippms::PluginDescriptor describe() {
  using aippms::ParamSpec;
  // The capabilities follow from what BabyProblem overrides (observation_likelihood); that its
  // observations are discrete is ours to say.
  auto d = aippms::problem_descriptor(
      "baby",
      "the crying baby POMDP: feed (-5) or ignore a baby that may be hungry (-10), hearing only whether it cries "
      "(out-of-tree example)",
      {
          ParamSpec::integer("horizon", 20, "steps per episode: the state is terminal once this many are taken")
              .at_least(1)
              .at_most(static_cast<double>(max_horizon)),
          ParamSpec::real("discount", 0.9, "discount factor").above(0.0).at_most(1.0),
          ParamSpec::real("r_hungry", -10.0, "reward of a step that starts with the baby hungry"),
          ParamSpec::real("r_feed", -5.0, "reward of feeding, added to r_hungry if hungry"),
          ParamSpec::boolean("sing", false, "offer a third action, sing: a full baby that is sung to never cries"),
          ParamSpec::real("r_sing", -0.5, "reward of singing, added to r_hungry if hungry"),
          probability("p_become_hungry", 0.1, "probability that a full baby that is not fed becomes hungry"),
          probability("p_cry_hungry", 0.8, "probability that a hungry baby cries (after feed or ignore)"),
          probability("p_cry_full", 0.1, "probability that a full baby cries (after feed or ignore)"),
          probability("p_cry_hungry_sing", 0.9, "probability that a hungry baby cries while sung to"),
      },
      [](const aippms::ParamValues& values, std::uint64_t /*instance_seed*/) {
        return std::make_shared<BabyProblem>(settings_from(values));
      },
      aippms::ProblemTraits{.observation_equality = true});
  // Settings for the other selected components, applied to keys nobody set: every solver that declares
  // max_depth gets the horizon, a solver's rollout parameter gets `random` (pomcpow's default, gcb, needs a
  // field problem), and the run stops after `horizon` steps, when the episode is over anyway.
  d.suggest = [](const aippms::ParamValues& values) {
    const std::int64_t horizon = values.integer("horizon");
    return aippms::tree_search_suggestions(horizon, "random", return_spread(settings_from(values)),
                                           static_cast<int>(horizon));
  };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
