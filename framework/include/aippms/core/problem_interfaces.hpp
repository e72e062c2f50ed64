#pragma once
// What a problem may offer beyond the minimum, one small interface each. A problem opts in by also
// deriving from the interface; its capabilities follow from that (core/descriptors.hpp), and a component
// that needs one asks for it here (problem_interface, require_problem_interface) instead of reading a
// flag. Every interface has its type information in the framework library (an out-of-line destructor),
// so a dynamic_cast in one plugin recognises the interface of a problem from another.
//
//   PerfectInformation  the best plan when the state is known (clairvoyant, hindsight, posterior_rollout)
//   BeliefMdpModel      a field problem's belief reward and the locations a step reads (the belief MDP)
//   DiscreteField       the values each location can hold (discrete beliefs, max-probability rollouts)
//   GridSweep           raster's sweep of a grid
//   FigureHints         what a figure of the problem marks (landmarks, action marks, whether to show the mean)
//   ParticleReinvigoration  states consistent with an observation that every particle contradicted
//   ValueBound          an upper bound on the value of a state (DESPOT's upper bound)
//   DefaultPolicy       the problem's own rollout policy (the `problem` rollout: POMCP, POMCPOW, DESPOT)
//   EnumerableModel     the states, transitions and observations as lists (the `exact` belief, value iteration)
//   HistoryKnowledge    preferred actions read from the history of actions and observations (POMCP's prior)
// and LatentFieldModel (core/latent_field.hpp), the discrete generator of a field.
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"

namespace aippms {

// ---- PerfectInformation ----

// What the agent can collect from a state when it knows that state: an open-loop action sequence (every
// problem that provides one has deterministic transitions and rewards given the state; only observations
// are random), the total reward it collects, and the most any policy could collect from that state.
// value == upper_bound means the plan is optimal.
struct PerfectInformationPlan {
  std::vector<Action> actions;  // from the state to the end of the episode
  double value = 0.0;           // the sum of the rewards of `actions`, executed from the state
  double upper_bound = 0.0;     // no action sequence from the state collects more
  bool exact() const { return value >= upper_bound - 1e-9; }
};

// How much work perfect_information_plan may do. `best`: the best plan the problem can find and its
// tightest bound (the clairvoyant asks once per step). `fast`: a good plan quickly, for planners that ask
// in many sampled states per step (posterior_rollout); its upper_bound may be loose.
enum class PlanEffort { best, fast };

// One action's worth under perfect information (PerfectInformation::action_values).
struct PerfectInformationValue {
  double value = 0.0;  // the action's reward plus the perfect-information value of the state it leads to
  double slack = 0.0;  // the budget (or other resource) the best continuation leaves unused; a tie-breaker
};

// A problem that can solve its fully observed problem well.
class AIPPMS_API PerfectInformation {
 public:
  static constexpr const char* capability = "perfect_information";
  virtual ~PerfectInformation();
  // The perfect-information plan from `state`, with the work `effort` allows; nullopt if there is none
  // from this state.
  virtual std::optional<PerfectInformationPlan> perfect_information_plan(const State& state,
                                                                         PlanEffort effort) const = 0;
  std::optional<PerfectInformationPlan> perfect_information_plan(const State& state) const {
    return perfect_information_plan(state, PlanEffort::best);
  }
  // For each of `actions` (feasible in `state`): its reward plus the perfect-information value of the
  // state it leads to, in `out` (one per action); false if a plan is missing. Hindsight planners call it
  // on many sampled states, so a problem may override it with something faster. Default: step a copy of
  // `state` with each action (the problem must also be a Problem) and ask perfect_information_plan.
  virtual bool perfect_information_action_values(const State& state, std::span<const Action> actions,
                                                 std::vector<PerfectInformationValue>& out) const;
};

// ---- Field problems ----

// What a field problem writes to be planned on its belief MDP (MCTS-DPW, GCB rollouts, the lookahead
// planners), where a transition samples the field from the belief and a reward may depend on the belief.
class AIPPMS_API BeliefMdpModel {
 public:
  static constexpr const char* capability = "belief_mdp";
  virtual ~BeliefMdpModel();
  // The locations whose hidden value step() reads for this action (every term of every measurement it
  // takes, and any value its reward reads); the belief MDP samples only those.
  virtual void observed_locations(const AgentState& agent, Action action, std::vector<int>& out) const = 0;
  // The belief-dependent reward that MCTS-DPW maximises on the belief MDP.
  virtual double belief_reward(const FieldBelief& before, Action action, const FieldBelief& after) const = 0;
  // The expected true reward of `action` under the belief, for actions that collect reward (drilling,
  // entering a rock cell); nullopt for the others (moves, sensing), whose value is information. GCB
  // rollouts weigh actions by it. Default: nullopt for every action.
  virtual std::optional<double> expected_reward(const FieldBelief& /*belief*/, Action /*action*/) const {
    return std::nullopt;
  }
};

// A field whose locations hold one of finitely many values.
class AIPPMS_API DiscreteField {
 public:
  static constexpr const char* capability = "discrete_field";
  virtual ~DiscreteField();
  // The values a location can hold.
  virtual std::span<const double> value_support(int location) const = 0;
  // The prior probability of each value of value_support(location) (same length, summing to 1), for a
  // discrete belief that starts from the problem's own prior. Default: empty (the problem states none).
  virtual std::span<const double> value_prior(int /*location*/) const { return {}; }
};

// Raster's sweep: the problem's grid can be swept from the bottom-left (1,1) to the goal at the top-right
// (n,n) with these actions.
struct SweepActions {
  Action up = no_action, down = no_action, right = no_action;
  Action sample = no_action;  // the sampling action a sweep takes at regular spent cost (the rover's drill)
  Action wait = no_action;    // optional: an action that stays put (no_action if there is none)
};

class AIPPMS_API GridSweep {
 public:
  static constexpr const char* capability = "sweep";
  virtual ~GridSweep();
  virtual SweepActions sweep_actions() const = 0;
};

// What figures of the problem mark. The labels are the problem's words; a figure gives each distinct label
// its own marker style.
class AIPPMS_API FigureHints {
 public:
  virtual ~FigureHints();
  // Locations worth marking on a figure of `world`, each with a label ("good rock", "beacon"); the same
  // label for every landmark of one kind. Default: none.
  virtual std::vector<std::pair<int, std::string>> landmarks(const FieldState& /*world*/) const { return {}; }
  // A label for the place where `action` was taken, if figures should mark it ("drill site"); the same
  // label for every mark of one kind. Default: none.
  virtual std::optional<std::string> action_mark(Action /*action*/) const { return std::nullopt; }
  // Whether figures should show the posterior mean beside its variance (false for a field of labels,
  // such as ISRS's rock goodness, whose mean says little). Default: true.
  virtual bool figure_shows_mean() const { return true; }
};

// ---- Particle filters ----

// A problem that can propose a state consistent with an observation, for a particle filter whose every
// particle contradicted it (the `particles` belief, depletion = auto or problem): Tag moves the
// opponent to where it was seen, Tiger puts the tiger behind the door heard, RockSample makes a rock
// checked on its cell what the reading says.
class AIPPMS_API ParticleReinvigoration {
 public:
  static constexpr const char* capability = "reinvigoration";
  virtual ~ParticleReinvigoration();
  // A state that could have produced `observation` after `action`, made from `particle`, a belief state
  // after the action was stepped on it (its fully observed part is right); null if there is none.
  virtual std::unique_ptr<State> consistent_state(const State& particle, Action action,
                                                  const Observation& observation, Rng& rng) const = 0;
};

// ---- Classic POMDPs: bounds and a default policy ----

// An upper bound on what any policy collects from a state: upper_bound(s) >= the expected discounted return
// of every policy started in s with s known (the perfect-information value bounds it, so a bound on that
// will do). DESPOT averages it over a node's scenarios for the node's upper bound; a bound that is too
// small (inadmissible) makes DESPOT stop exploring actions that are in fact better.
class AIPPMS_API ValueBound {
 public:
  static constexpr const char* capability = "value_bound";
  virtual ~ValueBound();
  // At a terminal state, 0.
  virtual double upper_bound(const State& state) const = 0;
};

// The problem's own rollout policy, for the `problem` rollout plugin. It may read only what the agent
// observes of `state` (its position, the steps taken) and of the history, never the hidden part: then its
// return is the value of a policy the agent could run, which DESPOT counts on for its lower bound, and a
// rollout with it does not value a node as if the hidden state were known (which the `preferred` rollout
// does). A policy that reads the history keeps a memory of it (RolloutPolicy::remember says when the
// solvers make it and tell it a step); RockSample's holds each rock's reading odds.
class AIPPMS_API DefaultPolicy {
 public:
  static constexpr const char* capability = "default_policy";
  virtual ~DefaultPolicy();
  // A feasible action in `state` (non-terminal) after the history `memory` holds; null where the policy
  // keeps no memory (remember() returned null) or a caller has none, and the policy then acts on the
  // state alone (RockSample's `checks`: east); `rng` for a policy that draws.
  virtual Action default_action(const State& state, const RolloutMemory* memory, Rng& rng) const = 0;
  Action default_action(const State& state, Rng& rng) const { return default_action(state, nullptr, rng); }
  // For a policy that reads the history: its memory of `history`, and a step added to it (`state` after
  // the step). Default: none (null), for a policy that reads the state alone.
  virtual std::unique_ptr<RolloutMemory> remember(const State& /*state*/,
                                                  std::span<const HistoryStep> /*history*/) const {
    return nullptr;
  }
  virtual void observe(RolloutMemory& /*memory*/, const State& /*state*/, Action /*action*/,
                       const Observation& /*observation*/) const {}
};

// ---- Enumerable models ----

// A problem whose hidden state, transitions and observations can be listed: a discrete POMDP
// (S, A, O, T, Z, R) over state indices 0 .. state_count() - 1, for the exact Bayes filter (the `exact`
// belief) and value iteration (search/value_iteration.hpp: the MDP and QMDP values, DESPOT's upper bound,
// `aippms check`). The index covers what is hidden; what the agent sees without noise (a step counter)
// stays in the State and is carried from a template (state_of_index) and counted by steps_left. The
// lists must be the laws step() draws from: T and Z for a non-terminal state, whatever its clock says.
struct EnumeratedTransition {
  int next = 0;              // the next state's index
  double probability = 0.0;  // T(next | state, action)
  double reward = 0.0;       // the step's expected reward given state, action and next (over observations)
};
struct EnumeratedObservation {
  int observation = 0;       // the observation's index (observation_index)
  double probability = 0.0;  // Z(observation | action, next)
};

class AIPPMS_API EnumerableModel {
 public:
  static constexpr const char* capability = "enumerable";
  virtual ~EnumerableModel();
  virtual int state_count() const = 0;
  // The index of `state`'s hidden part, in [0, state_count()).
  virtual int state_index(const State& state) const = 0;
  // A state with hidden part `index` and everything else (the clock) as in `like`.
  virtual std::unique_ptr<State> state_of_index(int index, const State& like) const = 0;
  // The initial distribution over indices, state_count() probabilities summing to 1.
  virtual void initial_distribution(std::vector<double>& out) const = 0;
  // T(. | state, action) with its rewards; outcomes of probability 0 may be left out, each next at most once.
  virtual void transitions(int state, Action action, std::vector<EnumeratedTransition>& out) const = 0;
  // Z(. | action, next); outcomes of probability 0 may be left out, each observation at most once.
  virtual void observations(Action action, int next, std::vector<EnumeratedObservation>& out) const = 0;
  // The index of an observation step() produces.
  virtual int observation_index(const Observation& observation) const = 0;
  // Steps before the clock ends the episode at `state` (a horizon), or nullopt when no clock does.
  // Default: nullopt.
  virtual std::optional<int> steps_left(const State& /*state*/) const { return std::nullopt; }
};

// ---- HistoryKnowledge: preferred actions from the history ----

// Domain knowledge that reads the history of actions and observations, as Silver and Veness's (2010)
// does, rather than a sampled state (Problem::preferred_actions): a tree node is reached by many states,
// and the preferred actions of the first one's hidden part are that one sample's guess. With it POMCP and
// POMCPOW give their preferred-action prior (parameter preferred_actions) from the history, the root
// included. Capability `history_knowledge`.
class AIPPMS_API HistoryKnowledge {
 public:
  static constexpr const char* capability = "history_knowledge";
  virtual ~HistoryKnowledge();
  // The actions worth trying first (a subset of actions(state)) after `history`: the episode's real steps
  // from its start, then the steps of the tree path. `state` is one state that history leads to; read
  // only its fully observed part (the agent's position, what it has used up), never the hidden part.
  virtual void history_preferred_actions(const State& state, std::span<const HistoryStep> history,
                                         std::vector<Action>& out) const = 0;
};

// ---- Asking a problem for an interface ----

// The problem's `Interface`, or null when it does not implement it.
template <class Interface>
const Interface* problem_interface(const Problem& problem) {
  return dynamic_cast<const Interface*>(&problem);
}

// The problem's `Interface`, or a UsageError saying that `component` needs its capability. For
// components made without a checked configuration (a run's configuration refuses such a combination first).
template <class Interface>
const Interface& require_problem_interface(const Problem& problem, const std::string& component) {
  if (const Interface* found = problem_interface<Interface>(problem)) return *found;
  throw UsageError("'" + component + "' needs the problem's capability " + Interface::capability + ", and problem '" +
                   problem.name() + "' does not provide it");
}

}  // namespace aippms
