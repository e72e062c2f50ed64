#pragma once
// POMCP: Partially Observable Monte Carlo Planning (Silver and Veness, 2010), exactly as this header
// ("pomcp") says. Header-only so that the plugin and the tests compile the same code. Generic over
// aippms::Problem: nothing here knows about fields, grids or rocks.
//
// One query: sample a root state from the belief (terminal samples are skipped; 1000 in a row is an
// error), then simulate(root, state, max_depth). The sampled state is the query's own copy, so it is
// stepped in place down the tree and through the rollout (no clone per step). At a history node with
// `d` steps left:
//   - d = 0 or the state is terminal: 0;
//   - on the first visit the node's actions are problem.actions(state) (the root: belief.actions());
//     for AIPPMS problems the fully observed agent part is the same in every particle of a node;
//   - pick an untried action uniformly at random, else the one maximising V + c sqrt(ln N / n) (exact ties
//     at random);
//   - step the state; if the observation is new under that action, create the child and return
//     r + discount * rollout(d - 1), else return r + discount * simulate(child, d - 1);
//   - update N, n and the running mean V.
// The planning step returns the root action with the highest V (ties: the first in the feasible order).
//
// The tree is three flat vectors indexed by number, reused (capacity kept) from one planning call to the
// next: history nodes, action entries (one contiguous block of the feasible actions per expanded node)
// and an open-addressing table from (action entry, observation hash) to the child, whose equality test is
// Observation::equals on the clone stored in the child. Clearing the table is O(1) (a generation stamp).
//
// Rollouts: until the depth is used up, the state is terminal or the policy returns no_action. A policy
// that reads the belief (needs_belief(), e.g. GCB) gets the root belief updated along the tree path and
// then along the rollout; the belief of a history node is computed only when a rollout starts from it
// (and cached in the node for its later children). Other policies get belief = nullptr and no belief is
// ever updated.
//
// Statistics: `iterations` queries run; `nodes` history nodes (root included); `max_depth` the deepest
// history node (root = 0; rollout steps are not tree nodes); `wall_ms` the call's wall time.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/error.hpp"
#include "aippms/parameters.hpp"
#include "aippms/pomdp.hpp"
#include "aippms/stop.hpp"
#include "aippms/rollout.hpp"
#include "aippms/random.hpp"

namespace aippms::pomcp {

inline constexpr const char* solver_name = "pomcp";
// Terminal root samples in a row before a planning call gives up.
inline constexpr int max_terminal_samples = 1000;

struct Settings {
  long tree_queries = 100;
  int max_depth = 5;  // depth of tree plus rollout
  double exploration = 1.0;
  double max_time_ms = 0.0;  // 0: no time limit
  PreferredActionPrior preferred;
};

inline std::vector<ParamSpec> parameters() {
  std::vector<ParamSpec> p;
  p.push_back(ParamSpec::integer("tree_queries", 100, "simulations (queries) per planning step (the primary budget)")
                  .at_least(1));
  p.push_back(ParamSpec::integer("max_depth", 5,
                                 "depth of tree plus rollout: the problem steps one query may take from the root, "
                                 "the rollout from a new node included")
                  .at_least(1));
  p.push_back(ParamSpec::real("exploration", 1.0, "UCB constant c in V + c * sqrt(ln N / n)").at_least(0));
  p.push_back(ParamSpec::text("rollout", "random",
                              "the rollout policy plugin that values a new tree node (random = POMCP, gcb = "
                              "POMCP-GCB)"));
  p.push_back(ParamSpec::real("max_time_ms", 0.0,
                              "wall-clock limit per planning step in milliseconds, checked after each query (at "
                              "least one runs); 0 = off")
                  .at_least(0));
  for (auto& spec : preferred_action_parameters()) p.push_back(std::move(spec));
  return p;
}

inline Settings settings_from(const ParamValues& values) {
  Settings s;
  s.tree_queries = static_cast<long>(values.integer("tree_queries"));
  s.max_depth = static_cast<int>(values.integer("max_depth"));
  s.exploration = values.real("exploration");
  s.max_time_ms = values.real("max_time_ms");
  s.preferred = preferred_action_prior(values);
  return s;
}

class PomcpPlanner final : public Planner {
 public:
  // What the last planning call left at the root, for tests and diagnostics.
  struct RootAction {
    Action action = no_action;
    long visits = 0;
    double value = 0.0;
  };

  PomcpPlanner(Settings settings, std::shared_ptr<const Problem> problem, std::shared_ptr<const RolloutPolicy> rollout,
               std::uint64_t seed)
      : settings_(settings), problem_(std::move(problem)), rollout_(std::move(rollout)), rng_(seed) {
    if (!problem_) throw UsageError(fmt::format("{}: no problem given", solver_name));
    if (!rollout_) throw UsageError(fmt::format("{} needs a rollout policy (parameter 'rollout')", solver_name));
    discount_ = problem_->discount();
    needs_belief_ = rollout_->needs_belief();
    // One observation per tree depth plus one for rollouts, made once and reused by every query.
    observations_.reserve(static_cast<std::size_t>(settings_.max_depth) + 1);
    for (int i = 0; i <= settings_.max_depth; ++i) observations_.push_back(problem_->make_observation());
  }

  Plan plan(const Belief& belief, const State* world) override {
    const auto start = std::chrono::steady_clock::now();
    if (belief.is_terminal())
      throw Error(fmt::format("{}: cannot plan from a terminal belief (the episode is over)", solver_name));
    clear_tree();
    // The root refers to the caller's belief, which outlives this call (aliasing pointer, no ownership).
    HistoryNode& root = nodes_.emplace_back();
    root.belief = std::shared_ptr<const Belief>(std::shared_ptr<const Belief>(), &belief);
    belief.actions(feasible_);
    if (feasible_.empty())
      throw Error(fmt::format("{}: no feasible action at the root belief of '{}'", solver_name, problem_->name()));
    add_actions(0);

    long iterations = 0;
    int terminal_in_a_row = 0;
    while (iterations < settings_.tree_queries) {
      // `world` (planner_model = oracle): every query starts from the true state, as the reference does.
      std::unique_ptr<State> state = world ? world->clone() : belief.sample(rng_);
      if (problem_->is_terminal(*state)) {
        if (++terminal_in_a_row >= max_terminal_samples) {
          release_beliefs();
          throw Error(fmt::format("{}: {} root samples in a row were terminal states of '{}' although the belief "
                                  "is not terminal",
                                  solver_name, max_terminal_samples, problem_->name()));
        }
        continue;
      }
      terminal_in_a_row = 0;
      // The root's actions came from the belief; the first query's state gives them their prior.
      if (iterations == 0) apply_preferences(0, *state);
      simulate(0, *state, settings_.max_depth);
      ++iterations;
      if (settings_.max_time_ms > 0.0 && elapsed_ms(start) >= settings_.max_time_ms) break;
      if (stop_requested()) break;  // the simulator ends the trial as interrupted
    }

    Plan result;
    result.action = best_root_action();
    result.status = PlanStatus::ok;
    result.statistics.iterations = iterations;
    result.statistics.nodes = static_cast<long>(nodes_.size());
    result.statistics.max_depth = max_depth_;
    // The tree stays (for root_actions()) but lets go of every belief: the root's is the caller's.
    release_beliefs();
    result.statistics.wall_ms = elapsed_ms(start);
    return result;
  }

  // The root's action entries after the last planning call (feasible order).
  std::vector<RootAction> root_actions() const {
    std::vector<RootAction> out;
    if (nodes_.empty()) return out;
    const HistoryNode& root = nodes_[0];
    for (int i = 0; i < root.action_count; ++i) {
      const ActionNode& a = actions_[root.first_action + i];
      out.push_back({a.action, a.visits, a.value});
    }
    return out;
  }

  const Settings& settings() const { return settings_; }

 private:
  struct HistoryNode {
    std::unique_ptr<Observation> observation;  // the observation that led here (null at the root)
    std::shared_ptr<const Belief> belief;      // belief-reading rollouts only, computed lazily
    int parent = -1;                           // parent history node
    int parent_action = -1;                    // index into actions_
    int depth = 0;                             // root = 0
    int first_action = -1;                     // block in actions_, -1 until first visited
    int action_count = 0;
    long visits = 0;  // N
  };
  struct ActionNode {
    Action action = no_action;
    long visits = 0;     // n
    double value = 0.0;  // V, the running mean of the returns
  };

  // (action entry, observation) -> child history node. Open addressing with linear probing; a slot is in
  // use when its stamp equals the current generation, so clearing is one increment.
  class ChildTable {
   public:
    void clear() {
      used_ = 0;
      if (++generation_ == 0) {  // wrapped: forget every stamp for real
        for (auto& s : slots_) s.generation = 0;
        generation_ = 1;
      }
    }
    template <class Equal>
    int find(int action, std::uint64_t hash, Equal&& equal) const {
      if (slots_.empty()) return -1;
      const std::size_t mask = slots_.size() - 1;
      for (std::size_t i = position(action, hash) & mask;; i = (i + 1) & mask) {
        const Slot& s = slots_[i];
        if (s.generation != generation_) return -1;
        if (s.hash == hash && s.action == action && equal(s.child)) return s.child;
      }
    }
    void insert(int action, std::uint64_t hash, int child) {
      if ((used_ + 1) * 2 > slots_.size()) grow();
      place(Slot{hash, action, child, generation_});
      ++used_;
    }

   private:
    struct Slot {
      std::uint64_t hash = 0;
      int action = -1;
      int child = -1;
      std::uint32_t generation = 0;
    };
    static std::uint64_t position(int action, std::uint64_t hash) {
      return splitmix64(hash ^ (static_cast<std::uint64_t>(action) * 0x9E3779B97F4A7C15ULL));
    }
    void place(const Slot& slot) {
      const std::size_t mask = slots_.size() - 1;
      std::size_t i = position(slot.action, slot.hash) & mask;
      while (slots_[i].generation == generation_) i = (i + 1) & mask;
      slots_[i] = slot;
    }
    void grow() {
      std::vector<Slot> old;
      old.swap(slots_);
      slots_.assign(old.empty() ? 256 : old.size() * 2, Slot{});
      for (const Slot& s : old)
        if (s.generation == generation_) place(s);
    }
    std::vector<Slot> slots_;
    std::size_t used_ = 0;
    std::uint32_t generation_ = 1;
  };

  static double elapsed_ms(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }

  void clear_tree() {
    nodes_.clear();
    actions_.clear();
    children_.clear();
    max_depth_ = 0;
  }

  void release_beliefs() {
    if (!needs_belief_) {
      if (!nodes_.empty()) nodes_[0].belief.reset();
      return;
    }
    for (auto& n : nodes_) n.belief.reset();
  }

  // Appends the actions in feasible_ as the block of `node`.
  void add_actions(int node) {
    HistoryNode& n = nodes_[node];
    n.first_action = static_cast<int>(actions_.size());
    n.action_count = static_cast<int>(feasible_.size());
    for (Action a : feasible_) actions_.push_back(ActionNode{a});
  }

  // The preferred-action prior for the block of `node`, first expanded with `state` (a no-op when off).
  void apply_preferences(int node, const State& state) {
    if (!settings_.preferred.enabled) return;
    HistoryNode& n = nodes_[node];
    block_.clear();
    for (int i = 0; i < n.action_count; ++i) block_.push_back(actions_[n.first_action + i].action);
    mark_preferred(*problem_, state, block_, preferred_scratch_, preferred_);
    for (int i = 0; i < n.action_count; ++i) {
      if (!preferred_[static_cast<std::size_t>(i)]) continue;
      ActionNode& a = actions_[n.first_action + i];
      a.visits = settings_.preferred.count;
      a.value = settings_.preferred.value;
      n.visits += settings_.preferred.count;
    }
  }

  // The root belief updated with the actions and observations from the root to `node` (cached).
  const Belief* belief_of(int node) {
    if (!nodes_[node].belief) {
      const int parent = nodes_[node].parent;
      const Belief* before = belief_of(parent);
      const HistoryNode& n = nodes_[node];
      auto after = before->update(actions_[n.parent_action].action, *n.observation, rng_);
      nodes_[node].belief = std::move(after);
    }
    return nodes_[node].belief.get();
  }

  // An untried action uniformly at random, else the UCB maximiser (exact ties at random).
  int select(const HistoryNode& n) {
    const int first = n.first_action, count = n.action_count;
    int untried = 0;
    for (int i = 0; i < count; ++i) untried += actions_[first + i].visits == 0;
    if (untried > 0) {
      int k = untried == 1 ? 0 : rng_.uniform_int(untried);
      for (int i = 0; i < count; ++i)
        if (actions_[first + i].visits == 0 && k-- == 0) return first + i;
    }
    const double log_n = std::log(static_cast<double>(n.visits));
    double best = -std::numeric_limits<double>::infinity();
    int chosen = first, ties = 0;
    for (int i = 0; i < count; ++i) {
      const ActionNode& a = actions_[first + i];
      const double score = a.value + settings_.exploration * std::sqrt(log_n / static_cast<double>(a.visits));
      if (score > best) {
        best = score;
        chosen = first + i;
        ties = 1;
      } else if (score == best && rng_.uniform_int(++ties) == 0) {
        chosen = first + i;
      }
    }
    return chosen;
  }

  double simulate(int node, State& state, int d) {
    if (d == 0 || problem_->is_terminal(state)) return 0.0;
    if (nodes_[node].first_action < 0) {
      problem_->actions(state, feasible_);
      add_actions(node);
      apply_preferences(node, state);
    }
    if (nodes_[node].action_count == 0) return 0.0;
    const int chosen = select(nodes_[node]);
    const Action action = actions_[chosen].action;
    const int depth = nodes_[node].depth;
    Observation& observation = *observations_[depth];
    const double r = problem_->step(state, action, rng_, observation);
    const std::uint64_t hash = observation.hash();
    int child = children_.find(chosen, hash,
                               [&](int c) { return nodes_[c].observation->equals(observation); });
    double q;
    if (child < 0) {
      child = static_cast<int>(nodes_.size());
      HistoryNode& c = nodes_.emplace_back();  // may reallocate nodes_
      c.observation = observation.clone();
      c.parent = node;
      c.parent_action = chosen;
      c.depth = depth + 1;
      if (c.depth > max_depth_) max_depth_ = c.depth;
      children_.insert(chosen, hash, child);
      q = r + discount_ * rollout(state, needs_belief_ && d > 1 ? belief_of(child) : nullptr, d - 1);
    } else {
      q = r + discount_ * simulate(child, state, d - 1);  // may reallocate nodes_ and actions_
    }
    ++nodes_[node].visits;
    ActionNode& a = actions_[chosen];
    ++a.visits;
    a.value += (q - a.value) / static_cast<double>(a.visits);
    return q;
  }

  // The discounted return of the rollout policy from `state` (stepped in place) for at most `steps` steps.
  // `belief` is null unless the policy reads it; it is then updated along the rollout.
  double rollout(State& state, const Belief* belief, int steps) {
    return rollout_return(*problem_, *rollout_, state, belief, steps, rng_, *observations_[settings_.max_depth]);
  }

  Action best_root_action() const {
    const HistoryNode& root = nodes_[0];
    Action best_action = no_action;
    double best = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < root.action_count; ++i) {
      const ActionNode& a = actions_[root.first_action + i];
      if (a.visits == 0) continue;
      if (best_action == no_action || a.value > best) {
        best = a.value;
        best_action = a.action;
      }
    }
    // At least one query always runs, so some root action was tried; stay defined anyway.
    if (best_action == no_action) best_action = actions_[root.first_action].action;
    return best_action;
  }

  Settings settings_;
  std::shared_ptr<const Problem> problem_;
  std::shared_ptr<const RolloutPolicy> rollout_;
  Rng rng_;
  double discount_ = 1.0;
  bool needs_belief_ = false;

  std::vector<HistoryNode> nodes_;
  std::vector<ActionNode> actions_;
  ChildTable children_;
  std::vector<std::unique_ptr<Observation>> observations_;
  std::vector<Action> feasible_;
  std::vector<Action> block_, preferred_scratch_;
  std::vector<char> preferred_;
  int max_depth_ = 0;
};

}  // namespace aippms::pomcp
