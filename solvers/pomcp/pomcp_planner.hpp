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
// Written on the framework's tree-search scaffold (aippms/search/tree_search.hpp: the budget, the root sampling
// loop, the history tree, UCB, the statistics and the export); what is POMCP's own is simulate() and the
// child lookup. The tree is the scaffold's flat vectors indexed by number, reused (capacity kept) from one
// planning call to the next: history nodes, action entries (one contiguous block of the feasible actions
// per expanded node), plus an open-addressing table from (action entry, observation hash) to the child,
// whose equality test is Observation::equals on the clone stored in the child. Clearing the table is O(1)
// (a generation stamp). After a call the tree is kept without beliefs, for root_actions() and the export.
//
// Rollouts: until the depth is used up, the state is terminal or the policy returns no_action. A policy
// that reads the belief (needs_belief(), e.g. GCB) gets the root belief updated along the tree path and
// then along the rollout; the belief of a history node is computed only when a rollout starts from it
// (and cached in the node for its later children). Other policies get belief = nullptr and no belief is
// ever updated.
//
// Statistics: `iterations` queries run; `nodes` history nodes (root included); `max_depth` the deepest
// history node (root = 0; rollout steps are not tree nodes); `wall_ms` the call's wall time; keyed values
// `cpu_ms` (the call's thread CPU time) and, per root action, `N:<name>` and `Q:<name>`.
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/core/parameters.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/core/random.hpp"
#include "aippms/search/rollout.hpp"
#include "aippms/search/tree_search.hpp"

namespace aippms::pomcp {

inline constexpr const char* solver_name = "pomcp";

// tree_queries, max_depth, exploration, max_time_ms and the preferred-action prior (all POMCP has).
struct Settings : HistorySearchSettings {};

// The parameters, each bound to its field of Settings (core/settings_schema.hpp).
inline void bind_parameters(SettingsSchema<Settings>& s) {
  bind_history_search(s, "UCB constant c in V + c * sqrt(ln N / n)", "random",
                      "the rollout policy plugin that values a new tree node (random = POMCP, gcb = POMCP-GCB)");
}

class PomcpPlanner final : public HistorySearchPlanner<PomcpPlanner, Settings, HistoryNode, ActionEntry> {
 public:
  // What the last planning call left at the root, for tests and diagnostics.
  struct RootAction {
    Action action = no_action;
    long visits = 0;
    double value = 0.0;
  };

  using HistorySearchPlanner::HistorySearchPlanner;
  static constexpr const char* name = solver_name;
  static constexpr bool widened = false;

  // The root's action entries after the last planning call (feasible order).
  std::vector<RootAction> root_actions() const {
    std::vector<RootAction> out;
    for (const ActionEntry& a : tree_.root_entries()) out.push_back({a.action, a.visits, a.value});
    return out;
  }

 private:
  friend HistorySearchPlanner;
  void forget_tree() {
    children_.clear();
  }
  using Node = HistoryNode;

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

  double simulate(int node, State& state, int d) {
    if (d == 0 || problem_->is_terminal(state)) return 0.0;
    if (!tree_.expand(node, *problem_, state, settings_, false)) return 0.0;
    const int chosen = tree_.select_ucb(node, settings_.exploration, UntriedChoice::random, TieChoice::random, rng_);
    const Action action = tree_.entries[chosen].action;
    const int depth = tree_.nodes[node].depth;
    Observation& observation = *observations_[depth];
    const double r = problem_->step(state, action, rng_, observation);
    const std::uint64_t hash = observation.hash();
    int child = children_.find(chosen, hash,
                               [&](int c) { return tree_.nodes[c].observation->equals(observation); });
    double q;
    if (child < 0) {
      child = tree_.add_child(node, chosen, observation.clone());  // may reallocate the nodes
      children_.insert(chosen, hash, child);
      q = r + discount_ * rollout(child, state, needs_belief_ && d > 1 ? tree_.belief_of(child, rng_) : nullptr, d - 1);
    } else {
      q = r + discount_ * simulate(child, state, d - 1);  // may reallocate the nodes and entries
    }
    tree_.record(node, chosen, q);
    return q;
  }


  ChildTable children_;
};

}  // namespace aippms::pomcp
