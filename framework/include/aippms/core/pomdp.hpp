#pragma once
// The POMDP layer: small abstract interfaces in the spirit of POMDPs.jl (gen, actions, isterminal,
// discount, update, solve, action). States, observations and beliefs are opaque to solvers.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "aippms/core/error.hpp"
#include "aippms/core/export.hpp"
#include "aippms/core/random.hpp"

namespace aippms {

// Actions are small integer ids; a problem names them.
using Action = int;
constexpr Action no_action = -1;

class AIPPMS_API State {
 public:
  virtual ~State() = default;
  virtual std::unique_ptr<State> clone() const = 0;
};

// Observations key the children of POMCP's observation nodes, so they provide hash and equality.
class AIPPMS_API Observation {
 public:
  virtual ~Observation() = default;
  virtual std::unique_ptr<Observation> clone() const = 0;
  virtual std::size_t hash() const = 0;
  virtual bool equals(const Observation& other) const = 0;
};

// What a problem can do beyond the minimum, so that an impossible solver combination is refused before a
// run starts. Derived from the interfaces the problem's type implements (core/descriptors.hpp's
// problem_descriptor), not kept by hand.
struct ProblemCapabilities {
  bool field = false;                   // an AIPPMS FieldProblem (location graph + hidden field)
  bool belief_mdp = false;              // a BeliefMdpModel: the belief-dependent reward and the locations a step
                                        // reads (MCTS-DPW on the belief MDP, GCB rollouts, the lookahead planners)
  bool discrete_field = false;          // a DiscreteField: the values each location can hold (the discrete belief,
                                        // GCB's max-probability, the lookahead planners)
  bool observation_likelihood = false;  // defines observation_likelihood (POMCPOW's and the particle filter's weights)
  bool observation_equality = false;    // observations are discrete: a simulated observation can equal the real one
                                        // (a particle filter without a likelihood keeps the particles that match)
  bool preferred_actions = false;       // defines preferred_actions (domain knowledge for POMCP and POMCPOW)
  bool perfect_information = false;     // a PerfectInformation: the best plan when the state is known (clairvoyant,
                                        // hindsight, posterior_rollout)
  bool sweep = false;                   // a GridSweep: a grid sweep from the bottom-left to the top-right with
                                        // up/down/right moves and a sampling action (raster)
  bool latent_field = false;            // a LatentFieldModel: the field's generator as discrete latents (the
                                        // `latent` belief)
  bool value_bound = false;             // a ValueBound: an upper bound on a state's value (DESPOT's upper bound)
  bool default_policy = false;          // a DefaultPolicy: the problem's own rollout policy (the `problem` rollout)
  bool observation_text = false;        // observations cross as JSON (a field problem, or an ObservationText):
                                        // a session driven from outside (`aippms serve`)
  bool reinvigoration = false;          // a ParticleReinvigoration: states consistent with an observation that
                                        // every particle contradicted (the `particles` belief recovers)
  bool enumerable = false;              // an EnumerableModel: states, transitions and observations as lists (the
                                        // `exact` belief, MDP and QMDP values, DESPOT's MDP upper bound)
  bool history_knowledge = false;       // a HistoryKnowledge: preferred actions read from the history of actions and
                                        // observations (POMCP's and POMCPOW's preferred-action prior)
};

// A generative POMDP.
class AIPPMS_API Problem {
 public:
  virtual ~Problem() = default;
  virtual std::unique_ptr<State> initial_state(Rng& rng) const = 0;
  // Feasible actions only ("action pruning"); empty at a terminal state.
  virtual void actions(const State& state, std::vector<Action>& out) const = 0;
  // Moves `state` to the next state in place, writes the observation and returns the reward. In place,
  // because tree search steps particles millions of times.
  virtual double step(State& state, Action action, Rng& rng, Observation& observation) const = 0;
  virtual std::unique_ptr<Observation> make_observation() const = 0;
  virtual bool is_terminal(const State& state) const = 0;
  virtual double discount() const { return 1.0; }
  // p(observation | state, action, next_state). Needed by POMCPOW; the default throws Error.
  virtual double observation_likelihood(const State& state, Action action, const State& next_state,
                                        const Observation& observation) const;
  virtual int action_count() const = 0;
  virtual std::string action_name(Action action) const = 0;
  // Domain knowledge in the manner of Silver and Veness (2010): the actions worth trying first in
  // `state` (a subset of actions(state)). POMCP and POMCPOW give them a prior count and value when their
  // `preferred_actions` parameter is on; the `preferred` rollout follows them. Default: none.
  virtual void preferred_actions(const State& /*state*/, std::vector<Action>& out) const { out.clear(); }
  // A short name used in messages (the plugin's name).
  virtual std::string name() const = 0;
};

// Throws UsageError "action 'name' is not feasible here (feasible: ...)" unless `action` is among
// `feasible`: the one refusal of an action the state does not allow (a session's, a world's).
AIPPMS_API void require_feasible(const Problem& problem, Action action, const std::vector<Action>& feasible);

// An immutable belief. update() returns a new belief and leaves this one valid (tree search keeps both).
// Randomness reaches a belief only through the Rng it is given (a particle filter propagates and
// resamples with it; the GP and discrete beliefs ignore it).
class AIPPMS_API Belief {
 public:
  virtual ~Belief() = default;
  virtual std::unique_ptr<State> sample(Rng& rng) const = 0;
  virtual std::shared_ptr<const Belief> update(Action action, const Observation& observation, Rng& rng) const = 0;
  // The feasible actions, through the fully observed part of the state.
  virtual void actions(std::vector<Action>& out) const = 0;
  virtual bool is_terminal() const = 0;
};

// Plugin kind `belief`: builds the initial belief for a problem instance.
class AIPPMS_API BeliefModel {
 public:
  virtual ~BeliefModel() = default;
  // Throws UsageError if the model cannot represent this problem's beliefs. `rng` is the trial's belief
  // stream (derive_seed(seed, trial, SeedStream::belief)), so results do not depend on --jobs.
  virtual std::shared_ptr<const Belief> initial_belief(std::shared_ptr<const Problem> problem, Rng& rng) const = 0;
};

// One step of a history: an action and the observation that followed it.
struct HistoryStep {
  Action action = no_action;
  const Observation* observation = nullptr;
};

// What a rollout policy that reads the history keeps of it (RolloutPolicy::remember): the policy's own
// summary (RockSample's: each rock's reading odds), opaque to the solver, which copies it per rollout.
class RolloutMemory {
 public:
  virtual ~RolloutMemory() = default;
  virtual std::unique_ptr<RolloutMemory> clone() const = 0;
};

// Plugin kind `rollout`: estimates leaf values. A rollout is given the sampled state (POMCP) or the
// belief (MCTS-DPW on the belief MDP), or both (POMCP-GCB carries a belief along the path), and the
// memory of a policy that reads the history.
struct RolloutInput {
  const Problem& problem;
  const State* state = nullptr;
  const Belief* belief = nullptr;
  const RolloutMemory* memory = nullptr;  // null: the solver keeps none (the policy acts on the state alone)
};
class AIPPMS_API RolloutPolicy {
 public:
  virtual ~RolloutPolicy() = default;
  // no_action if nothing is feasible.
  virtual Action action(const RolloutInput& input, Rng& rng) const = 0;
  // True if the policy reads the belief (the solver must then carry one along the tree path).
  virtual bool needs_belief() const { return false; }
  // A policy that reads the history of actions and observations returns its memory of `history` (the
  // episode's real steps, then the tree path; `state` is one state it leads to, of which only the observed
  // part may be read), for every history, an empty one included; others return null, and the solver then
  // keeps no history for it (POMCP and POMCPOW stop asking after the first null). A solver that
  // simulates states (DESPOT, POMCP, POMCPOW) makes the memory where a rollout starts, passes it in
  // RolloutInput::memory and tells it each step of the rollout with observe (`state` after the step).
  virtual std::unique_ptr<RolloutMemory> remember(const Problem& /*problem*/, const State& /*state*/,
                                                  std::span<const HistoryStep> /*history*/) const {
    return nullptr;
  }
  virtual void observe(const Problem& /*problem*/, RolloutMemory& /*memory*/, const State& /*state*/,
                       Action /*action*/, const Observation& /*observation*/) const {}
};

// The sampled state a rollout policy that reads one is given, else UsageError "<rollout>: the rollout <reads> in a
// sampled state, and the solver gave it none (only a belief); use it with a solver that simulates states<solvers>".
// Inline: a plugin that calls it needs no newer framework library than its ABI tag promises.
inline const State& require_sampled_state(const RolloutInput& input, std::string_view rollout, std::string_view reads,
                                          std::string_view solvers) {
  if (input.state) return *input.state;
  throw UsageError(std::string(rollout) + ": the rollout " + std::string(reads) +
                   " in a sampled state, and the solver gave it none (only a belief); use it with a solver that "
                   "simulates states" + std::string(solvers));
}

// What one planning call did.
struct PlanStatistics {
  long iterations = 0;
  long nodes = 0;
  int max_depth = 0;
  double wall_ms = 0.0;
  // Solver-specific keyed values (the clairvoyant solver's bound and whether it is exact, a planner's CPU
  // time, a tree search's root action values `N:<action>` and `Q:<action>`); written to trials.jsonl per
  // step as `planner_values` when any step has some.
  std::vector<std::pair<std::string, double>> values;
};
enum class PlanStatus {
  ok,               // `action` is a feasible action
  mission_failure,  // a policy that ignores feasibility (raster) cannot reach the goal within the budget
};
struct Plan {
  Action action = no_action;
  PlanStatus status = PlanStatus::ok;
  PlanStatistics statistics;
};

struct SearchTree;  // search/search_tree.hpp

class AIPPMS_API Planner {
 public:
  virtual ~Planner() = default;
  // `world` is the true state when the run says planner_model = oracle (reproducing the reference code,
  // whose planner simulates with the real world); otherwise null and the planner must only use `belief`.
  virtual Plan plan(const Belief& belief, const State* world) = 0;
  // The search tree of the last plan(), nodes deeper than `depth_limit` left out (tree_search.hpp), for
  // `aippms run --tree-out`. False: this planner keeps no tree (the default).
  virtual bool search_tree(SearchTree& out, int depth_limit) const;
};

// A planner that wants the episode's real history opts in by also deriving from this: the session
// (run/session.hpp: `aippms run`, `aippms serve`, Python) calls observed() once per real step, in order,
// after the belief took it; a new planner's history is empty. Knowledge that reads the history
// (HistoryKnowledge, core/problem_interfaces.hpp) needs the steps before the root, which no belief
// carries. Type information in the framework library, so a plugin's planner is recognised.
class AIPPMS_API HistoryListener {
 public:
  virtual ~HistoryListener();
  virtual void observed(Action action, const Observation& observation) = 0;
};

struct PlanningContext {
  std::shared_ptr<const Problem> problem;
  std::shared_ptr<const BeliefModel> belief_model;
  std::shared_ptr<const RolloutPolicy> rollout;  // null if the solver takes none
  std::uint64_t seed = 0;  // the planner's stream; it also seeds the beliefs the planner updates
};

// Plugin kind `solver`: configured by its parameters, makes one planner per trial.
class AIPPMS_API Solver {
 public:
  virtual ~Solver() = default;
  virtual std::unique_ptr<Planner> planner(const PlanningContext& context) const = 0;
};

}  // namespace aippms
