#pragma once
// What tree-search solvers share, so that a new one writes only its own algorithm (its node types, how it
// selects, expands and backs up): the planning budget and clock, the root sampling loop, a flat tree of
// nodes and action entries with the UCB choice, progressive widening, the best root action, the
// statistics, the export of the tree for users (`aippms run --tree-out`) and the plugin's descriptor
// (its Solver is solver_support.hpp's, which the other solvers use too).
// MCTS-DPW, POMCP and POMCPOW are written on it (solvers/*/..._planner.hpp); docs/plugins.md shows how.
//
// The tree is indices into two vectors (nodes and action entries), never pointers, since both grow during
// a query. A node's actions are one contiguous block of entries, appended when the node is first
// expanded; the first `children` entries of the block are the ones in use (all of them without
// progressive widening; the widened prefix with it).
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

#include "aippms/error.hpp"
#include "aippms/export.hpp"
#include "aippms/parameters.hpp"
#include "aippms/plugin.hpp"
#include "aippms/pomdp.hpp"
#include "aippms/random.hpp"
#include "aippms/rollout.hpp"
#include "aippms/solver_support.hpp"
#include "aippms/stop.hpp"

namespace aippms {

// ---- Budget and clock ----

// How long one planning call may search: at most `iterations` iterations (queries), and fewer when a
// time limit is reached or a stop is requested. Limits are checked after each iteration, so at least one
// always runs.
struct PlanningBudget {
  long iterations = 100;
  double max_wall_ms = 0.0;  // 0: no limit
  double max_cpu_ms = 0.0;   // this thread's CPU time; 0: no limit
};

// The wall and CPU time of one planning call, from construction.
class AIPPMS_API PlanningClock {
 public:
  PlanningClock();
  double wall_ms() const;
  double cpu_ms() const;
  // After an iteration: whether the call must stop (a time limit reached, or a stop request).
  bool must_stop(const PlanningBudget& budget) const;

 private:
  std::chrono::steady_clock::time_point wall_start_;
  double cpu_start_ms_ = 0.0;
};

// Runs iteration(i) for i = 0, 1, ... within the budget; returns how many ran.
template <class Iteration>
long run_iterations(const PlanningBudget& budget, const PlanningClock& clock, Iteration&& iteration) {
  long done = 0;
  while (done < budget.iterations) {
    iteration(done);
    ++done;
    if (clock.must_stop(budget)) break;
  }
  return done;
}

// Terminal root samples in a row before a planning call gives up.
inline constexpr int max_terminal_samples = 1000;

// The root sampling loop of a particle tree search: each query starts from its own state, drawn from
// `belief`, or a copy of the true `world` when the run plans with it (planner_model = oracle). Terminal
// samples are skipped; max_terminal_samples of them in a row is an Error naming `solver`. query(state, i)
// runs query i and may step `state` in place. Returns the number of queries run.
template <class Query>
long run_root_queries(std::string_view solver, const Problem& problem, const Belief& belief, const State* world,
                      Rng& rng, const PlanningBudget& budget, const PlanningClock& clock, Query&& query) {
  long done = 0;
  int terminal_in_a_row = 0;
  while (done < budget.iterations) {
    std::unique_ptr<State> state = world ? world->clone() : belief.sample(rng);
    if (problem.is_terminal(*state)) {
      if (++terminal_in_a_row >= max_terminal_samples)
        throw Error(fmt::format("{}: {} root samples in a row were terminal states of '{}' although the belief is "
                                "not terminal",
                                solver, max_terminal_samples, problem.name()));
      continue;
    }
    terminal_in_a_row = 0;
    query(*state, done);
    ++done;
    if (clock.must_stop(budget)) break;
  }
  return done;
}

// ---- The exported tree (what users see) ----

struct SearchTreeAction {
  std::string name;
  long visits = 0;              // N(h, a)
  double value = 0.0;           // Q(h, a), the mean return
  std::vector<int> children;    // ids of the nodes it led to (within the export's depth limit)
};
struct SearchTreeNode {
  int id = 0;
  int parent = -1;
  int depth = 0;               // root = 0
  std::string action;          // the action from the parent (empty at the root)
  std::string label;           // how the node was reached (an observation, a transition); empty at the root
  long visits = 0;             // N(h)
  int feasible = 0;            // feasible actions (0 until the node is first expanded)
  std::vector<std::pair<std::string, double>> values;  // the solver's own per-node numbers
  std::vector<SearchTreeAction> actions;               // the entries in use, in the solver's order
  bool cut = false;            // it has children deeper than the depth limit, which are not listed
};
struct SearchTree {
  std::string solver;
  long iterations = 0;
  int depth_limit = 0;    // nodes deeper than this are left out
  long tree_nodes = 0;    // nodes in the whole tree (the export may hold fewer)
  std::vector<SearchTreeNode> nodes;  // creation order, the root first (id = index)
};

// {"solver", "iterations", "depth_limit", "tree_nodes", "nodes": [{"id", "parent", "depth", "action",
// "label", "N", "feasible", "values": {...}, "actions": [{"action", "N", "Q", "children"}], "cut"}]}.
AIPPMS_API std::string search_tree_json(const SearchTree& tree);
// A Graphviz digraph: a box per node (label, N), an edge per (action, child) labelled "action N Q".
AIPPMS_API std::string search_tree_dot(const SearchTree& tree);
// A short text for an observation in the export: a field observation's readings ("12: 0.5"), otherwise
// its hash (observations have no names).
AIPPMS_API std::string observation_label(const Observation& observation);

// ---- The tree ----

// The fields every tree node has; a solver's node type derives from it.
struct TreeNode {
  int parent = -1;         // -1 at the root
  int parent_action = -1;  // the parent's action entry that led here (-1 at the root)
  int depth = 0;           // root = 0
  int first_action = -1;   // the node's block of action entries; -1 until first expanded
  int action_count = 0;    // feasible actions (the block's size)
  int children = 0;        // entries in use: the block's prefix (all of it without widening)
  long visits = 0;         // N(h)
};
// The fields every action entry has; a solver's entry type may derive from it.
struct ActionEntry {
  Action action = no_action;
  long visits = 0;     // N(h, a)
  double value = 0.0;  // Q(h, a): the running mean of the returns
};

// How select_ucb treats untried entries and exact ties of the score.
enum class UntriedChoice { first, random };  // the first untried in order, or one uniformly at random
enum class TieChoice { first, random };      // the earliest entry, or one of the tied uniformly at random

template <std::derived_from<TreeNode> Node, std::derived_from<ActionEntry> Entry>
class SearchTreeStore {
 public:
  std::vector<Node> nodes;
  std::vector<Entry> entries;
  int max_depth = 0;    // the deepest node (root = 0)
  long iterations = 0;  // of the last planning call (set by plan_result)

  // Empties the tree (the vectors keep their capacity) and adds the root.
  Node& restart() {
    nodes.clear();
    entries.clear();
    max_depth = 0;
    return nodes.emplace_back();
  }
  // A new child of `parent` through its entry `entry`; its index. May reallocate `nodes`.
  int add_child(int parent, int entry) {
    const int child = static_cast<int>(nodes.size());
    const int depth = nodes[parent].depth + 1;
    Node& c = nodes.emplace_back();
    c.parent = parent;
    c.parent_action = entry;
    c.depth = depth;
    if (depth > max_depth) max_depth = depth;
    return child;
  }
  // Appends the block of `node`: one entry per action of `feasible`, all in use unless `widened` (then
  // none is until widen() adds them).
  void add_actions(int node, std::span<const Action> feasible, bool widened) {
    Node& n = nodes[node];
    n.first_action = static_cast<int>(entries.size());
    n.action_count = static_cast<int>(feasible.size());
    n.children = widened ? 0 : n.action_count;
    for (Action a : feasible) {
      Entry& e = entries.emplace_back();
      e.action = a;
    }
  }
  // Progressive widening: if children < feasible and children <= k * N(h)^alpha (checked once per visit),
  // one more feasible action, drawn uniformly among the unused ones, comes into use (a partial
  // Fisher-Yates shuffle of the block). `draw_for_last`: draw from the generator even when one is left.
  void widen(int node, double k, double alpha, Rng& rng, bool draw_for_last) {
    Node& n = nodes[node];
    if (n.children >= n.action_count || n.children > k * std::pow(static_cast<double>(n.visits), alpha)) return;
    const int unused = n.action_count - n.children;
    const int j = n.children + (unused == 1 && !draw_for_last ? 0 : rng.uniform_int(unused));
    std::swap(entries[n.first_action + n.children].action, entries[n.first_action + j].action);
    ++n.children;
  }
  // The UCB choice among the node's entries in use: the maximiser of Q + c sqrt(ln N(h) / N(h, a)), an
  // untried entry first. Returns the entry's index in `entries`.
  int select_ucb(int node, double exploration, UntriedChoice untried, TieChoice ties, Rng& rng) const {
    const Node& n = nodes[node];
    const int first = n.first_action;
    if (untried == UntriedChoice::random) {
      int count = 0;
      for (int i = 0; i < n.children; ++i) count += entries[first + i].visits == 0;
      if (count > 0) {
        int k = count == 1 ? 0 : rng.uniform_int(count);
        for (int i = 0; i < n.children; ++i)
          if (entries[first + i].visits == 0 && k-- == 0) return first + i;
      }
    }
    const double log_n = n.visits > 0 ? std::log(static_cast<double>(n.visits)) : 0.0;
    double best = -std::numeric_limits<double>::infinity();
    int chosen = first, tied = 0;
    for (int i = 0; i < n.children; ++i) {
      const Entry& a = entries[first + i];
      if (a.visits == 0) return first + i;
      const double score = a.value + exploration * std::sqrt(log_n / static_cast<double>(a.visits));
      if (score > best) {
        best = score;
        chosen = first + i;
        tied = 1;
      } else if (score == best && ties == TieChoice::random && rng.uniform_int(++tied) == 0) {
        chosen = first + i;
      }
    }
    return chosen;
  }
  // Backs up the return `q` of a query that took entry `entry` at `node`.
  void record(int node, int entry, double q) {
    ++nodes[node].visits;
    Entry& a = entries[entry];
    ++a.visits;
    a.value += (q - a.value) / static_cast<double>(a.visits);
  }
  // The root's entries in use after the last planning call (none before the first).
  std::span<const Entry> root_entries() const {
    if (nodes.empty() || nodes[0].first_action < 0) return {};
    return {entries.data() + nodes[0].first_action, static_cast<std::size_t>(nodes[0].children)};
  }
  // The root entry in use with the highest Q among the tried ones (ties: the first); the first entry if
  // none was tried (at least one iteration runs, so only a defensive fallback).
  Action best_root_action() const {
    const Node& root = nodes[0];
    Action best_action = no_action;
    double best = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < root.children; ++i) {
      const Entry& a = entries[root.first_action + i];
      if (a.visits == 0) continue;
      if (best_action == no_action || a.value > best) {
        best = a.value;
        best_action = a.action;
      }
    }
    if (best_action == no_action && root.action_count > 0) best_action = entries[root.first_action].action;
    return best_action;
  }
  // The plan of the call that ran `iterations`: the best root action and the statistics (iterations,
  // nodes, max_depth, the clock's wall time and CPU time as `cpu_ms`, and each root action's N and Q as
  // `N:<name>` and `Q:<name>`).
  Plan plan_result(const Problem& problem, long iterations_run, const PlanningClock& clock) {
    iterations = iterations_run;
    Plan plan;
    plan.action = best_root_action();
    plan.status = PlanStatus::ok;
    PlanStatistics& s = plan.statistics;
    s.iterations = iterations;
    s.nodes = static_cast<long>(nodes.size());
    s.max_depth = max_depth;
    const Node& root = nodes[0];
    s.values.reserve(2 * static_cast<std::size_t>(root.children) + 1);
    for (int i = 0; i < root.children; ++i) {
      const Entry& a = entries[root.first_action + i];
      const std::string name = problem.action_name(a.action);
      s.values.emplace_back("N:" + name, static_cast<double>(a.visits));
      s.values.emplace_back("Q:" + name, a.value);
    }
    s.values.emplace_back("cpu_ms", clock.cpu_ms());
    s.wall_ms = clock.wall_ms();
    return plan;
  }
  // The tree as users see it, nodes deeper than `depth_limit` left out. describe(node, out) fills the
  // solver's label and values of one exported node.
  template <class Describe>
  void export_to(SearchTree& out, const Problem& problem, std::string_view solver, int depth_limit,
                 Describe&& describe) const {
    out.solver = std::string(solver);
    out.iterations = iterations;
    out.depth_limit = depth_limit;
    out.tree_nodes = static_cast<long>(nodes.size());
    out.nodes.clear();
    std::vector<int> id(nodes.size(), -1);
    std::vector<std::vector<int>> children_of(entries.size());
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const Node& n = nodes[i];
      if (n.depth > depth_limit) {
        if (n.depth == depth_limit + 1) out.nodes[static_cast<std::size_t>(id[static_cast<std::size_t>(n.parent)])].cut = true;
        continue;
      }
      id[i] = static_cast<int>(out.nodes.size());
      SearchTreeNode& e = out.nodes.emplace_back();
      e.id = id[i];
      e.depth = n.depth;
      e.visits = n.visits;
      e.feasible = n.action_count;
      if (n.parent >= 0) {
        e.parent = id[static_cast<std::size_t>(n.parent)];
        e.action = problem.action_name(entries[n.parent_action].action);
        children_of[static_cast<std::size_t>(n.parent_action)].push_back(e.id);
      }
      describe(static_cast<int>(i), e);
    }
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (id[i] < 0) continue;
      const Node& n = nodes[i];
      SearchTreeNode& e = out.nodes[static_cast<std::size_t>(id[i])];
      for (int k = 0; k < n.children; ++k) {
        const int entry = n.first_action + k;
        const Entry& a = entries[entry];
        e.actions.push_back({problem.action_name(a.action), a.visits, a.value,
                             std::move(children_of[static_cast<std::size_t>(entry)])});
      }
    }
  }
};

// The settings every particle tree search over histories (POMCP, POMCPOW) has.
struct HistorySearchSettings {
  long tree_queries = 100;
  int max_depth = 5;  // depth of tree plus rollout
  double exploration = 1.0;
  double max_time_ms = 0.0;  // 0: no time limit
  PreferredActionPrior preferred;
  PlanningBudget budget() const { return {tree_queries, max_time_ms, 0.0}; }
};
// Their parameters: tree_queries, max_depth, exploration (with `exploration_help`), rollout (default and
// help given), max_time_ms and the preferred-action prior's.
AIPPMS_API std::vector<ParamSpec> history_search_parameters(const std::string& exploration_help,
                                                            const std::string& rollout_default,
                                                            const std::string& rollout_help);
AIPPMS_API void read_history_search_settings(const ParamValues& values, HistorySearchSettings& out);

// The two parameters of one progressive widening, children <= k * N^alpha, for `what` ("action",
// "state", "observation"): k_<what> (above 0; `rule` says what is added when, for the help) and
// alpha_<what> (in [0, 1]).
AIPPMS_API void add_widening_parameters(std::vector<ParamSpec>& out, const std::string& what, double k, double alpha,
                                        const std::string& rule);
AIPPMS_API void read_widening(const ParamValues& values, const std::string& what, double& k, double& alpha);

// One scratch observation per tree depth 0..max_depth (the last one for rollouts), made once per planner.
AIPPMS_API std::vector<std::unique_ptr<Observation>> make_observations(const Problem& problem, int max_depth);
// The context checks every tree search makes: a problem, and a rollout policy (UsageError naming `solver`).
AIPPMS_API void require_problem_and_rollout(std::string_view solver, const Problem* problem,
                                            const RolloutPolicy* rollout);

// Silver and Veness's prior for the block of `node`, first expanded with `state` (a no-op when off): the
// problem's preferred actions get `prior.count` visits of mean `prior.value`. In a widened tree they also
// come into use first (moved to the front of the unused part); otherwise they stay where they are.
class PreferredPriorScratch {
 public:
  template <class Node, class Entry>
  void apply(SearchTreeStore<Node, Entry>& tree, int node, const Problem& problem, const State& state,
             const PreferredActionPrior& prior, bool widened) {
    if (!prior.enabled) return;
    Node& n = tree.nodes[node];
    block_.clear();
    for (int i = 0; i < n.action_count; ++i) block_.push_back(tree.entries[n.first_action + i].action);
    mark_preferred(problem, state, block_, scratch_, preferred_);
    int front = n.children;
    for (int i = widened ? n.children : 0; i < n.action_count; ++i) {
      if (!preferred_[static_cast<std::size_t>(i)]) continue;
      int at = i;
      if (widened) {
        std::swap(tree.entries[n.first_action + front], tree.entries[n.first_action + i]);
        at = front++;
      }
      Entry& a = tree.entries[n.first_action + at];
      a.visits = prior.count;
      a.value = prior.value;
      n.visits += prior.count;
    }
    if (widened) n.children = front;
  }

 private:
  std::vector<Action> block_, scratch_;
  std::vector<char> preferred_;
};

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
  // use, or widened later), the prior of the preferred actions from the first query's state, then
  // run_root_queries with simulate(state) per query. The tree is kept after the call without beliefs.
  template <class Simulate>
  Plan plan(std::string_view solver, const Problem& problem, const Belief& belief, const State* world, Rng& rng,
            const HistorySearchSettings& settings, bool widened, Simulate&& simulate) {
    const PlanningClock clock;
    if (belief.is_terminal())
      throw Error(fmt::format("{}: cannot plan from a terminal belief (the episode is over)", solver));
    const BeliefLease lease = restart(belief);
    belief.actions(feasible_);
    if (feasible_.empty())
      throw Error(fmt::format("{}: no feasible action at the root belief of '{}'", solver, problem.name()));
    this->add_actions(0, feasible_, widened);
    const long done = run_root_queries(solver, problem, belief, world, rng, settings.budget(), clock,
                                   [&](State& state, long query) {
                                     if (query == 0) preferred_.apply(*this, 0, problem, state, settings.preferred, widened);
                                     simulate(state);
                                   });
    return this->plan_result(problem, done, clock);
  }
  // On a query's first visit of `node` with `state`: its block of actions (from problem.actions) and their
  // prior. False if the node has no feasible action.
  bool expand(int node, const Problem& problem, const State& state, const HistorySearchSettings& settings,
              bool widened) {
    if (nodes[node].first_action < 0) {
      problem.actions(state, feasible_);
      this->add_actions(node, feasible_, widened);
      preferred_.apply(*this, node, problem, state, settings.preferred, widened);
    }
    return nodes[node].action_count > 0;
  }

 private:
  std::vector<Action> feasible_;
  PreferredPriorScratch preferred_;
};

// The Planner of a particle tree search over histories (POMCP, POMCPOW), written once: it holds the
// settings, the problem, the rollout policy, the generator, the tree and one scratch observation per tree
// depth (the last for rollouts), plans (HistoryTree::plan), exports the tree and runs rollouts. `Derived`
// (CRTP) gives its own algorithm: `static constexpr const char* name`, `static constexpr bool widened`
// (whether its actions are progressively widened), `void forget_tree()` (clears what it keeps beside the
// tree, at the start of each planning call) and `double simulate(int node, State& state, int steps_left)`.
template <class Derived, class Settings, class Node, class Entry>
class HistorySearchPlanner : public Planner {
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
    return tree_.plan(Derived::name, *problem_, belief, world, rng_, settings_, Derived::widened,
                      [&](State& state) { self.simulate(0, state, settings_.max_depth); });
  }
  bool search_tree(SearchTree& out, int depth_limit) const override {
    return tree_.export_histories(out, *problem_, Derived::name, depth_limit);
  }
  const Settings& settings() const { return settings_; }

 protected:
  // The discounted return of the rollout policy from `state` (stepped in place) for at most `steps`
  // steps; `belief` is null unless the policy reads it, and is then updated along the rollout.
  double rollout(State& state, const Belief* belief, int steps) {
    return rollout_return(*problem_, *rollout_, state, belief, steps, rng_, *observations_.back());
  }

  Settings settings_;
  std::shared_ptr<const Problem> problem_;
  std::shared_ptr<const RolloutPolicy> rollout_;
  Rng rng_;
  double discount_ = 1.0;
  bool needs_belief_ = false;
  std::vector<std::unique_ptr<Observation>> observations_;
  HistoryTree<Node, Entry> tree_;
};

// ---- Parameters and the descriptor ----

// The parameter `max_time_ms` of a tree search (PlanningBudget::max_wall_ms), with `iteration_word` the
// name its help gives one iteration ("query", "iteration").
AIPPMS_API ParamSpec max_time_parameter(std::string_view iteration_word);

// The descriptor of a tree-search solver plugin that takes a rollout policy (and has `requirements`):
// `settings_from` reads the resolved parameters into PlannerType's settings, and each trial's planner is
// PlannerType(settings, problem, rollout, seed) from the context, after require_problem_and_rollout.
template <class PlannerType, class SettingsFrom>
PluginDescriptor tree_search_descriptor(std::string name, std::string summary, std::vector<ParamSpec> parameters,
                                        SettingsFrom settings_from, Requirements requirements = {}) {
  requirements.rollout = true;
  auto make = [name](const auto& settings, const PlanningContext& context) {
    require_problem_and_rollout(name, context.problem.get(), context.rollout.get());
    return std::make_unique<PlannerType>(settings, context.problem, context.rollout, context.seed);
  };
  return solver_descriptor(std::move(name), std::move(summary), std::move(parameters), requirements, settings_from,
                           std::move(make));
}

}  // namespace aippms
