#pragma once
// Particle tree search over action-observation histories, written once for POMCP and POMCPOW: their
// settings and parameters, the history tree, and the planner base HistorySearchPlanner.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/core/export.hpp"
#include "aippms/core/parameters.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/random.hpp"
#include "aippms/core/settings_schema.hpp"
#include "aippms/search/planning_budget.hpp"
#include "aippms/search/rollout.hpp"
#include "aippms/search/search_tree.hpp"
#include "aippms/search/tree_store.hpp"

namespace aippms {

// The parameter `max_time_ms` of a tree search (PlanningBudget::max_wall_ms), with `iteration_word` the
// name its help gives one iteration ("query", "iteration").
AIPPMS_API ParamSpec max_time_parameter(std::string_view iteration_word);
// The parameter `max_cpu_ms` (PlanningBudget::max_cpu_ms): the same limit in the planning thread's CPU time.
AIPPMS_API ParamSpec max_cpu_parameter(std::string_view iteration_word);

// The settings every particle tree search over histories (POMCP, POMCPOW) has.
struct HistorySearchSettings {
  long tree_queries = 100;
  int max_depth = 5;  // depth of tree plus rollout
  double exploration = 1.0;
  double max_time_ms = 0.0;  // wall time; 0: no limit
  double max_cpu_ms = 0.0;   // the planning thread's CPU time; 0: no limit
  PreferredActionPrior preferred;
  PlanningBudget budget() const { return {tree_queries, max_time_ms, max_cpu_ms}; }
  SearchEffort effort() const { return {static_cast<double>(tree_queries), static_cast<double>(max_depth)}; }
};
// Their parameters, bound to those settings: tree_queries, max_depth, exploration (with `exploration_help`),
// rollout (default and help given; the framework reads it), max_time_ms and the preferred-action prior's.
template <std::derived_from<HistorySearchSettings> Settings>
void bind_history_search(SettingsSchema<Settings>& schema, const std::string& exploration_help,
                         const std::string& rollout_default, const std::string& rollout_help) {
  schema.bind("tree_queries", &HistorySearchSettings::tree_queries,
              "simulations (queries) per planning step (the primary budget)")
      .at_least(1);
  schema.bind("max_depth", &HistorySearchSettings::max_depth,
              "depth of tree plus rollout: the problem steps one query may take from the root, the rollout from a "
              "new node included")
      .at_least(1);
  schema.bind("exploration", &HistorySearchSettings::exploration, exploration_help).at_least(0);
  schema.add(ParamSpec::text("rollout", rollout_default, rollout_help));
  schema.add(max_time_parameter("query"), &HistorySearchSettings::max_time_ms);
  schema.add(max_cpu_parameter("query"), &HistorySearchSettings::max_cpu_ms);
  // The prior's three parameters are read together (rollout.hpp).
  const std::vector<ParamSpec> prior = preferred_action_parameters();
  for (std::size_t i = 0; i + 1 < prior.size(); ++i) schema.add(prior[i]);
  schema.add(prior.back(), [](const ParamValues& values, Settings& s) { s.preferred = preferred_action_prior(values); });
}

// One scratch observation per tree depth 0..max_depth (the last one for rollouts), made once per planner.
AIPPMS_API std::vector<std::unique_ptr<Observation>> make_observations(const Problem& problem, int max_depth);

// ---- History trees (POMCP, POMCPOW: nodes are action-observation histories) ----

struct HistoryNode : TreeNode {
  std::unique_ptr<Observation> observation;  // the observation that led here (null at the root)
  std::shared_ptr<const Belief> belief;      // the root's, or computed on demand by belief_of
};

template <std::derived_from<HistoryNode> Node, std::derived_from<ActionEntry> Entry>
class HistoryTree : public SearchTreeStore<Node, Entry> {
 public:
  using SearchTreeStore<Node, Entry>::nodes;
  using SearchTreeStore<Node, Entry>::entries;

  // Releases the tree's beliefs when it goes out of scope (also when a query throws): the root's is the
  // caller's, which may die after the planning call.
  class BeliefLease {
   public:
    explicit BeliefLease(HistoryTree& tree) : tree_(tree) {}
    ~BeliefLease() {
      for (auto& n : tree_.nodes) n.belief.reset();
    }
    BeliefLease(const BeliefLease&) = delete;
    BeliefLease& operator=(const BeliefLease&) = delete;

   private:
    HistoryTree& tree_;
  };

  // Empties the tree and adds a root that refers to `belief` (no ownership) until the lease ends.
  [[nodiscard]] BeliefLease restart(const Belief& belief) {
    Node& root = SearchTreeStore<Node, Entry>::restart();
    root.belief = std::shared_ptr<const Belief>(std::shared_ptr<const Belief>(), &belief);
    return BeliefLease(*this);
  }
  // A new child through entry `entry` holding `observation`.
  int add_child(int parent, int entry, std::unique_ptr<Observation> observation) {
    const int child = SearchTreeStore<Node, Entry>::add_child(parent, entry);
    nodes[child].observation = std::move(observation);
    return child;
  }
  // The root belief updated with the actions and observations from the root to `node` (cached in the
  // nodes on the way; only belief-reading rollouts ask).
  const Belief* belief_of(int node, Rng& rng) {
    if (!nodes[node].belief) {
      const Belief* before = belief_of(nodes[node].parent, rng);
      const Node& n = nodes[node];
      auto after = before->update(entries[n.parent_action].action, *n.observation, rng);
      nodes[node].belief = std::move(after);
    }
    return nodes[node].belief.get();
  }
  // Exports the tree with each node labelled by its observation; false if nothing was planned yet.
  bool export_histories(SearchTree& out, const Problem& problem, std::string_view solver, int depth_limit) const {
    if (nodes.empty()) return false;
    this->export_to(out, problem, solver, depth_limit, [&](int node, SearchTreeNode& e) {
      if (nodes[node].observation) e.label = observation_label(*nodes[node].observation);
    });
    return true;
  }

  // One planning call of a particle tree search from `belief`: the root's actions from the belief (all in
  // use, or widened later), then run_root_queries with simulate(state) per query. The tree is kept after the call without beliefs.
  // `real` is the episode's history before the root (HistoryListener), read by a HistoryKnowledge.
  template <class Simulate>
  Plan plan(std::string_view solver, const Problem& problem, const Belief& belief, const State* world, Rng& rng,
            const HistorySearchSettings& settings, bool widened, std::span<const HistoryStep> real,
            Simulate&& simulate) {
    const PlanningClock clock;
    if (belief.is_terminal())
      throw Error(fmt::format("{}: cannot plan from a terminal belief (the episode is over)", solver));
    const BeliefLease lease = restart(belief);
    belief.actions(feasible_);
    if (feasible_.empty())
      throw Error(fmt::format("{}: no feasible action at the root belief of '{}'", solver, problem.name()));
    this->add_actions(0, feasible_, widened);
    // The state-based prior stays off at the root: its preferred actions would be those of the first
    // query's state alone, one draw from the belief, and its phantom visits would weigh on the action
    // chosen (RockSample(4,4), 1000 queries, 100 trials: random rollout with the prior 11.4 at the root,
    // 12.8 without; preferred rollout 16.1 and 17.4). History knowledge is the same for every state of
    // the root, so it applies there too, on the first query (which brings the state's observed part).
    // Below the root it applies only where the knowledge names a single action (preferred_below_root):
    // a broad set given `value` above the returns makes a new node follow those actions nearly
    // uniformly for its first tens of visits instead of valuing them by rollouts, and those nodes' means
    // feed the decision (RockSample(7,8), 16384 queries, preferred rollout, 50 trials: 16.77 with the
    // broad set at every depth, 18.82 with the single actions only, 18.82 without any prior).
    knowledge_ = settings.preferred.enabled && !settings.preferred.from_state
                     ? problem_interface<HistoryKnowledge>(problem)
                     : nullptr;
    real_ = real;
    root_prior_pending_ = knowledge_ != nullptr;
    const long done = run_root_queries(solver, problem, belief, world, rng, settings.budget(), clock,
                                       [&](State& state, long /*query*/) { simulate(state); });
    return this->plan_result(problem, done, clock);
  }
  // On a query's first visit of `node` with `state`: its block of actions (from problem.actions) and their
  // prior (the root's block comes from plan(), its history prior from the first query). False if the node
  // has no feasible action.
  bool expand(int node, const Problem& problem, const State& state, const HistorySearchSettings& settings,
              bool widened) {
    if (nodes[node].first_action < 0) {
      problem.actions(state, feasible_);
      this->add_actions(node, feasible_, widened);
      if (knowledge_)
        apply_history_prior(node, state, settings.preferred, widened);
      else
        preferred_.apply(*this, node, problem, state, settings.preferred, widened);
    } else if (node == 0 && root_prior_pending_) {
      root_prior_pending_ = false;
      apply_history_prior(0, state, settings.preferred, widened);
    }
    return nodes[node].action_count > 0;
  }

  // The history of `node`: the real steps before the root (`real`), then the tree path's (action,
  // observation); valid until the next call.
  std::span<const HistoryStep> history_of(int node, std::span<const HistoryStep> real) {
    history_.assign(real.begin(), real.end());
    const std::size_t before = history_.size();
    for (int n = node; nodes[n].parent >= 0; n = nodes[n].parent)
      history_.push_back({entries[nodes[n].parent_action].action, nodes[n].observation.get()});
    std::reverse(history_.begin() + static_cast<std::ptrdiff_t>(before), history_.end());
    return history_;
  }

 private:
  std::span<const HistoryStep> history_of(int node) { return history_of(node, real_); }
  void apply_history_prior(int node, const State& state, const PreferredActionPrior& prior, bool widened) {
    preferred_.apply_with(*this, node, prior, widened, [&](std::vector<Action>& out) {
      knowledge_->history_preferred_actions(state, history_of(node), out);
      if (node != 0 && !prior.every_depth && out.size() != 1) out.clear();
    });
  }

  std::vector<Action> feasible_;
  PreferredPriorScratch preferred_;
  const HistoryKnowledge* knowledge_ = nullptr;  // set per plan(): the history prior is on
  std::span<const HistoryStep> real_;
  bool root_prior_pending_ = false;
  std::vector<HistoryStep> history_;  // history_of's storage
};

// The Planner of a particle tree search over histories (POMCP, POMCPOW), written once: it holds the
// settings, the problem, the rollout policy, the generator, the tree and one scratch observation per tree
// depth (the last for rollouts), plans (HistoryTree::plan), exports the tree and runs rollouts. `Derived`
// (CRTP) gives its own algorithm: `static constexpr const char* name`, `static constexpr bool widened`
// (whether its actions are progressively widened), `void forget_tree()` (clears what it keeps beside the
// tree, at the start of each planning call) and `double simulate(int node, State& state, int steps_left)`.
template <class Derived, class Settings, class Node, class Entry>
class HistorySearchPlanner : public Planner, public HistoryListener {
 public:
  HistorySearchPlanner(Settings settings, std::shared_ptr<const Problem> problem,
                       std::shared_ptr<const RolloutPolicy> rollout, std::uint64_t seed)
      : settings_(std::move(settings)), problem_(std::move(problem)), rollout_(std::move(rollout)), rng_(seed) {
    require_problem_and_rollout(Derived::name, problem_.get(), rollout_.get());
    discount_ = problem_->discount();
    needs_belief_ = rollout_->needs_belief();
    observations_ = make_observations(*problem_, settings_.max_depth);
  }

  Plan plan(const Belief& belief, const State* world) override {
    auto& self = static_cast<Derived&>(*this);
    self.forget_tree();
    return tree_.plan(Derived::name, *problem_, belief, world, rng_, settings_, Derived::widened, real_steps_,
                      [&](State& state) { self.simulate(0, state, settings_.max_depth); });
  }
  // The session's real steps, for a HistoryKnowledge prior and a rollout policy that reads the history.
  void observed(Action action, const Observation& observation) override {
    real_observations_.push_back(observation.clone());
    real_steps_.push_back({action, real_observations_.back().get()});
  }
  bool search_tree(SearchTree& out, int depth_limit) const override {
    return tree_.export_histories(out, *problem_, Derived::name, depth_limit);
  }
  const Settings& settings() const { return settings_; }

 protected:
  // The discounted return of the rollout policy from `state` (stepped in place, at tree node `node`) for
  // at most `steps` steps; `belief` is null unless the policy reads it, and is then updated along the
  // rollout. A policy that reads the history gets its memory of the node's (the first rollout asks, and
  // a policy that keeps none is not asked again).
  double rollout(int node, State& state, const Belief* belief, int steps) {
    std::unique_ptr<RolloutMemory> memory;
    if (steps > 0 && !rollout_keeps_no_memory_ && !problem_->is_terminal(state)) {
      memory = rollout_->remember(*problem_, state, tree_.history_of(node, real_steps_));
      rollout_keeps_no_memory_ = memory == nullptr;
    }
    return rollout_return(*problem_, *rollout_, state, belief, memory.get(), steps, rng_, *observations_.back());
  }

  Settings settings_;
  std::shared_ptr<const Problem> problem_;
  std::shared_ptr<const RolloutPolicy> rollout_;
  Rng rng_;
  double discount_ = 1.0;
  bool needs_belief_ = false;
  bool rollout_keeps_no_memory_ = false;  // the rollout policy's remember() said null
  std::vector<std::unique_ptr<Observation>> observations_;
  HistoryTree<Node, Entry> tree_;
  std::vector<std::unique_ptr<Observation>> real_observations_;  // what real_steps_ point to
  std::vector<HistoryStep> real_steps_;
};

}  // namespace aippms
