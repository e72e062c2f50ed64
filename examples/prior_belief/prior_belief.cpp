// `prior`: the belief that never learns. An out-of-tree belief-model plugin, written against the installed
// aippms headers only (it links libaippms, the SDK, and nothing of the host).
//
// What it is: after the actions a_1..a_t, the distribution of the state given those actions alone,
//   P(s_t | a_1..a_t) = the initial-state distribution pushed through the transitions of a_1..a_t,
// every observation ignored. It keeps no particles, only the problem and the actions taken so far:
//   sample(rng)       a fresh Problem::initial_state(rng), then every action taken so far stepped on it with
//                     the same rng (the simulated observations and rewards are thrown away). Each sample is an
//                     independent draw; nothing is reused between calls.
//   update(a, o, rng) the same belief with a appended to the actions; o is not read.
//   actions()         the feasible actions of a sampled state. They are fixed when the belief is made
//                     (initial_belief, update) from `checks` states drawn with the Rng given there (Belief's
//                     actions() and is_terminal() take none), and those states must agree on them (below).
//   is_terminal()     true only if every one of those `checks` sampled states is terminal.
//
// Why the actions are replayed rather than the initial distribution kept as it is: a state also holds what
// follows from the actions alone, which the agent knows. Tiger's and the baby's states count the steps
// taken (the episode ends at the horizon), and feeding the baby makes it full. A belief that kept the
// initial states would forget them: it would never be terminal, a planner would plan every step as if it
// were the first, and it would believe a baby just fed as likely hungry as at the start. Replaying keeps
// exactly what the actions decide and nothing the observations would tell. On tiger the result is the
// initial distribution indeed (listening does not move the tiger and opening a door places it afresh, so
// its side stays 50/50) with the step count advanced.
//
// Why it is a useful baseline: a planner that plans from this belief decides from the actions it has taken,
// never from what it has observed: the open-loop planner. (A tree search on it still plans to use the
// observations it simulates, but forgets each real one once received.) The same solver run with `particles`
// and with `prior` measures what closing the loop is worth. On tiger the best open-loop policy listens
// forever (-1 a step; opening a door at 50/50 is worth -45).
//
// For which problems: those whose feasible actions and termination follow from the actions taken alone,
// never from the hidden state or a random outcome, such as tiger and the baby (examples/baby_problem). There
// the belief is exact. It checks what it can: the `checks` states drawn for a new belief must agree on the
// feasible actions, and every action replayed in sample() must be feasible in the state it is replayed on;
// otherwise it throws a UsageError (a necessary condition, not a proof: few samples can miss a disagreement).
// Field problems (rover, ISRS, ...) are refused with a UsageError: their agent part (location, cost spent)
// is observed and their solvers and rollouts read it from a FieldBelief, which this is not; a sample here
// would also draw a whole hidden field. Their beliefs are gp and discrete.
//
// Cost: after t actions a sample is one initial_state and t steps, and an update copies the t actions and
// draws `checks` samples. Beliefs are immutable and hold no mutable state, so threads may share them; their
// randomness comes only from the Rng they are given.
//
// Build it against an installed aippms (CMakeLists.txt next to this file):
//   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=/path/to/aippms/prefix && cmake --build build
// then run, for instance,
//   aippms run --plugin-path build/plugins --problem tiger --belief prior --solver pomcp
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <aippms/core/descriptors.hpp>
#include <aippms/core/error.hpp>
#include <aippms/core/field.hpp>
#include <aippms/core/plugin.hpp>

namespace {

using aippms::Action;
using aippms::Problem;
using aippms::Rng;
using aippms::State;

constexpr const char* plugin_name = "prior";

// What every belief derived from one initial belief shares.
struct Model {
  std::shared_ptr<const Problem> problem;
  int checks = 8;  // states drawn to decide actions() and is_terminal()
};

std::string action_text(const Problem& problem, Action action) {
  return action >= 0 && action < problem.action_count() ? "'" + problem.action_name(action) + "'"
                                                        : std::to_string(action);
}

std::string actions_text(const Problem& problem, const std::vector<Action>& actions) {
  if (actions.empty()) return "none";
  std::string text;
  for (Action a : actions) text += (text.empty() ? "" : ", ") + action_text(problem, a);
  return text;
}

class PriorBelief final : public aippms::Belief {
 public:
  // `rng` draws the states that decide actions() and is_terminal(); it is the Rng of initial_belief or update.
  PriorBelief(std::shared_ptr<const Model> model, std::vector<Action> history, Rng& rng)
      : model_(std::move(model)), history_(std::move(history)) {
    const Problem& problem = *model_->problem;
    std::vector<Action> feasible, first_sorted, sorted;
    for (int k = 0; k < model_->checks; ++k) {
      const std::unique_ptr<State> state = sample(rng);
      terminal_ = terminal_ && problem.is_terminal(*state);
      problem.actions(*state, feasible);
      sorted = feasible;
      std::sort(sorted.begin(), sorted.end());
      if (k == 0) {
        actions_ = feasible;  // in the problem's order
        first_sorted = sorted;
      } else if (sorted != first_sorted) {
        // Which actions are feasible depends on what the observations would tell: this belief cannot know.
        throw aippms::UsageError(
            std::string(plugin_name) + ": states drawn after " + std::to_string(history_.size()) +
            " actions disagree on the feasible actions of problem '" + problem.name() + "' (" +
            actions_text(problem, actions_) + " in one, " + actions_text(problem, feasible) +
            " in another): they depend on more than the actions taken, so a belief that ignores the "
            "observations cannot say which are feasible; use the particles belief");
      }
    }
  }

  std::unique_ptr<State> sample(Rng& rng) const override {
    const Problem& problem = *model_->problem;
    std::unique_ptr<State> state = problem.initial_state(rng);
    if (history_.empty()) return state;
    const auto observation = problem.make_observation();  // simulated, then thrown away
    std::vector<Action> feasible;
    for (std::size_t t = 0; t < history_.size(); ++t) {
      // Stepping an infeasible action would be the problem's undefined case; say why instead.
      problem.actions(*state, feasible);
      if (std::find(feasible.begin(), feasible.end(), history_[t]) == feasible.end())
        throw aippms::UsageError(std::string(plugin_name) + ": action " + action_text(problem, history_[t]) +
                                 " (step " + std::to_string(t + 1) +
                                 " of the episode) is not feasible in a state drawn from the prior of problem '" +
                                 problem.name() +
                                 "': its feasible actions depend on more than the actions taken; use the "
                                 "particles belief");
      problem.step(*state, history_[t], rng, *observation);
    }
    return state;
  }

  // The observation is not read: that is the point of this belief.
  std::shared_ptr<const aippms::Belief> update(Action action, const aippms::Observation& /*observation*/,
                                               Rng& rng) const override {
    if (std::find(actions_.begin(), actions_.end(), action) == actions_.end())
      throw aippms::Error(std::string(plugin_name) + ": update with action " +
                          action_text(*model_->problem, action) + ", which is not feasible at this belief (feasible: " +
                          actions_text(*model_->problem, actions_) + ")");
    std::vector<Action> history = history_;
    history.push_back(action);
    return std::make_shared<PriorBelief>(model_, std::move(history), rng);
  }

  void actions(std::vector<Action>& out) const override { out = actions_; }

  bool is_terminal() const override { return terminal_; }

 private:
  std::shared_ptr<const Model> model_;
  std::vector<Action> history_;  // the actions taken, in order
  std::vector<Action> actions_;  // of the first state drawn when the belief was made
  bool terminal_ = true;         // every state drawn then was terminal
};

class PriorBeliefModel final : public aippms::BeliefModel {
 public:
  explicit PriorBeliefModel(int checks) : checks_(checks) {}

  std::shared_ptr<const aippms::Belief> initial_belief(std::shared_ptr<const Problem> problem,
                                                       Rng& rng) const override {
    if (!problem) throw aippms::UsageError(std::string(plugin_name) + ": no problem given");
    // See the top of this file: the agent part of a field problem is observed and read from a FieldBelief.
    if (dynamic_cast<const aippms::FieldProblem*>(problem.get()))
      throw aippms::UsageError(std::string(plugin_name) + ": problem '" + problem->name() +
                               "' is a field problem, whose observed agent part this belief would not keep as a "
                               "FieldBelief; use the gp or discrete belief");
    auto model = std::make_shared<const Model>(Model{std::move(problem), checks_});
    return std::make_shared<PriorBelief>(std::move(model), std::vector<Action>{}, rng);
  }

 private:
  int checks_;
};

aippms::PluginDescriptor describe() {
  using aippms::ParamSpec;
  return aippms::belief_descriptor(
      plugin_name,
      "belief that never learns: the initial states pushed through the actions taken, observations ignored "
      "(the open-loop baseline; not for field problems; out-of-tree example)",
      {ParamSpec::integer("checks", 8,
                          "states drawn for each new belief to decide its feasible actions (they must agree) and "
                          "whether it is terminal (all of them are)")
           .at_least(1)
           .at_most(10000)},
      {}, /*field_belief=*/false,
      [](const aippms::ParamValues& values) {
        return std::make_shared<PriorBeliefModel>(static_cast<int>(values.integer("checks")));
      });
}

}  // namespace

AIPPMS_PLUGIN(describe)
