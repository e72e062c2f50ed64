#pragma once
// POMCPOW: POMCP with observation widening and weighted particles (Sunberg and Kochenderfer, 2018), as
// this header says and POMCPOW.jl does. Header-only so that the plugin and the tests
// compile the same code. Generic over aippms::Problem; needs its observation_likelihood.
//
// One query samples a root state from the belief (terminal samples skipped; 1000 in a row is an error)
// and calls simulate(root, s, max_depth). At a history node h with state s and d steps left:
//   1. d = 0 or s terminal: 0. On the first visit the node's feasible actions are problem.actions(s)
//      (the root: belief.actions()).
//   2. Action widening, as in DPW: while children < k_action * N(h)^alpha_action (<=, checked once per
//      visit), add one feasible action not yet a child, uniformly at random.
//   3. MaxUCB: V + c sqrt(ln N(h) / n); an untried action scores +inf (the first untried in the order
//      added); exact ties between tried actions at random.
//   4. Generate (s', o, r) by stepping a clone of s (s is kept for the weight).
//   5. If children(ha) <= k_observation * n(ha)^alpha_observation: look up o among the children of ha
//      (check_repeat_obs; hash first, then Observation::equals). A new o becomes a child whose particle set
//      is {(s', r)} with weight observation_likelihood(s, a, s', o), and the step returns
//      r + discount * rollout(s', d - 1). An o equal to an existing child only records one more generation
//      of that child (POMCPOW.jl's `generated` list) and goes on as in 6.
//   6. Otherwise pick a child uniformly among the generated ones (each generation counts once), add (s', r)
//      to its particle set with weight observation_likelihood(s, a, s', o_child), draw one (s'', r'') from
//      the set by weight (uniformly if every weight is 0) and return
//      r'' + discount * simulate(child, s'', d - 1).
//   7. Update N(h), n(ha) and the running mean V(ha).
// The planning step returns the root action with the highest V (ties: the first added).
//
// simulate() never modifies its state, so the particles are passed down by reference; the only copies
// are the clone that becomes s' and, when a rollout starts, the clone the rollout steps in place.
//
// Written on the framework's tree-search scaffold (aippms/search/tree_search.hpp: the budget, the root sampling
// loop, the history tree with action widening and UCB, the statistics and the export); what is POMCPOW's
// own is simulate(), observation widening and the particle sets. The tree: the scaffold's flat vectors of
// history nodes and action entries (one block of the feasible actions per expanded node, the widened ones
// first) and the particles, indexed by number; the children of an action
// entry are a singly linked list in creation order (there are few: about k_o * n^alpha_o). Each node's
// particle set is a bucket of particle indices with the running sums of their weights, so the weighted
// draw is a binary search rather than a scan (a node visited n times holds about n particles, and a
// scan per visit would make large budgets quadratic). Buckets keep their capacity between calls.
// After a planning call the tree is kept (without beliefs) until the next call, for inspection.
//
// Rollouts and beliefs as in POMCP: a belief-reading rollout policy gets the root belief updated along
// the tree path (each node's belief computed only when a rollout starts from it, then cached) and along
// the rollout; any other policy gets belief = nullptr.
//
// Statistics: `iterations` queries; `nodes` history nodes (root included); `max_depth` the deepest history
// node (root = 0); `wall_ms`; keyed values `cpu_ms` (the call's thread CPU time) and, per root action in
// use, `N:<name>` and `Q:<name>`.
#include <algorithm>
#include <cmath>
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

namespace aippms::pomcpow {

inline constexpr const char* solver_name = "pomcpow";

struct Settings : HistorySearchSettings {
  double k_action = 10.0;
  double alpha_action = 0.5;
  double k_observation = 0.5;
  double alpha_observation = 0.5;
  bool check_repeat_obs = true;
};

// The parameters, each bound to its field of Settings (core/settings_schema.hpp).
inline void bind_parameters(SettingsSchema<Settings>& s) {
  bind_history_search(s, "UCB constant c in V + c * sqrt(ln N / n) (MaxUCB; an untried action scores +inf)", "gcb",
                      "the rollout policy plugin that values a new tree node");
  bind_widening(s, "action", &Settings::k_action, &Settings::alpha_action,
                "add an action while children <= k_action * N(h)^alpha_action");
  bind_widening(s, "observation", &Settings::k_observation, &Settings::alpha_observation,
                "generate a new observation while children(ha) <= k_observation * n(ha)^alpha_observation");
  s.bind("check_repeat_obs", &Settings::check_repeat_obs,
         "a generated observation equal to an existing child reuses that child (off: every generated observation "
         "is a new child)");
}

// The weight of particle (s', r) in the child for observation o of action a taken in s.
inline double particle_weight(const Problem& problem, const State& s, Action a, const State& next,
                              const Observation& o) {
  return problem.observation_likelihood(s, a, next, o);
}

// A history node of POMCPOW: its observation children of one action entry form a linked list.
struct Node : HistoryNode {
  std::size_t hash = 0;   // observation->hash()
  int next_sibling = -1;  // the next child of the same action entry
  long generated = 0;     // generations of this observation (entries in POMCPOW.jl's `generated`)
  int bucket = -1;        // its particle set in buckets_ (-1 at the root)
};
// An action entry of POMCPOW, with its observation children.
struct Entry : ActionEntry {
  int first_child = -1, last_child = -1;
  int child_count = 0;  // children(ha)
  long generated = 0;   // sum of the children's generations
};

class PomcpowPlanner final : public HistorySearchPlanner<PomcpowPlanner, Settings, Node, Entry> {
 public:
  // Read-only views of the last tree, for tests and diagnostics.
  struct ParticleView {
    int node;                        // the history node holding the particle
    Action action;                   // the action that led to it
    const Observation& observation;  // the node's observation
    const State& state;              // s'
    double reward;                   // r
    double weight;
  };
  struct RootAction {
    Action action = no_action;
    long visits = 0;
    double value = 0.0;
    int children = 0;  // observation children
  };

  using HistorySearchPlanner::HistorySearchPlanner;
  static constexpr const char* name = solver_name;
  static constexpr bool widened = true;

  // Every particle of the last tree, node by node, in creation order.
  template <class Visit>
  void for_each_particle(Visit&& visit) const {
    for (std::size_t n = 1; n < tree_.nodes.size(); ++n) {
      const Node& node = tree_.nodes[n];
      if (node.bucket < 0) continue;
      for (int p : buckets_[node.bucket].particles)
        visit(ParticleView{static_cast<int>(n), tree_.entries[node.parent_action].action, *node.observation,
                           *particles_[p].state, particles_[p].reward, particles_[p].weight});
    }
  }

  // The root's widened actions after the last planning call, in the order added.
  std::vector<RootAction> root_actions() const {
    std::vector<RootAction> out;
    for (const Entry& a : tree_.root_entries()) out.push_back({a.action, a.visits, a.value, a.child_count});
    return out;
  }

 private:
  friend HistorySearchPlanner;
  void forget_tree() {
    particles_.clear();
    buckets_used_ = 0;  // the buckets keep their capacity for the next call
  }
  struct Particle {
    std::unique_ptr<State> state;
    double reward = 0.0;
    double weight = 0.0;
  };
  // The particle set of one history node: indices into particles_ and the running sums of their weights,
  // so that a weighted draw is a binary search (a node visited n times holds about n particles).
  struct Bucket {
    std::vector<int> particles;
    std::vector<double> cumulative;
  };

  void add_particle(int node, std::unique_ptr<State> state, double reward, double weight) {
    const int index = static_cast<int>(particles_.size());
    particles_.push_back(Particle{std::move(state), reward, weight});
    Bucket& b = buckets_[tree_.nodes[node].bucket];
    b.cumulative.push_back((b.cumulative.empty() ? 0.0 : b.cumulative.back()) + weight);
    b.particles.push_back(index);
  }

  // One particle of `node` drawn with probability proportional to its weight (uniformly if every weight is
  // 0): the first whose running weight sum exceeds uniform * total, as Rng::categorical's linear scan.
  int resample(int node) {
    const Bucket& b = buckets_[tree_.nodes[node].bucket];
    const int count = static_cast<int>(b.particles.size());
    if (count == 1) return b.particles[0];
    const double total = b.cumulative.back();
    if (!(total > 0.0)) return b.particles[rng_.uniform_int(count)];
    const double target = rng_.uniform() * total;
    int k = static_cast<int>(std::upper_bound(b.cumulative.begin(), b.cumulative.end(), target) - b.cumulative.begin());
    if (k >= count) {  // rounding: the last particle with a positive weight
      k = count - 1;
      while (k > 0 && b.cumulative[k] == b.cumulative[k - 1]) --k;
    }
    return b.particles[k];
  }

  // The child of action entry `a` whose observation equals `o`, or -1.
  int find_child(const Entry& a, const Observation& o) const {
    const std::size_t hash = o.hash();
    for (int c = a.first_child; c >= 0; c = tree_.nodes[c].next_sibling)
      if (tree_.nodes[c].hash == hash && tree_.nodes[c].observation->equals(o)) return c;
    return -1;
  }

  // A child of action entry `a` drawn uniformly among the generated observations.
  int pick_generated(const Entry& a) {
    long k = a.generated == 1 ? 0 : static_cast<long>(rng_.below(static_cast<std::uint64_t>(a.generated)));
    int c = a.first_child;
    for (; tree_.nodes[c].next_sibling >= 0; c = tree_.nodes[c].next_sibling) {
      k -= tree_.nodes[c].generated;
      if (k < 0) break;
    }
    return c;
  }

  double simulate(int node, const State& state, int d) {
    if (d == 0 || problem_->is_terminal(state)) return 0.0;
    if (!tree_.expand(node, *problem_, state, settings_, true)) return 0.0;
    tree_.widen(node, settings_.k_action, settings_.alpha_action, rng_, false);
    const int chosen = tree_.select_ucb(node, settings_.exploration, UntriedChoice::first, TieChoice::random, rng_);
    const Action action = tree_.entries[chosen].action;
    const int depth = tree_.nodes[node].depth;
    Observation& observation = *observations_[depth];
    std::unique_ptr<State> next = state.clone();
    const double r = problem_->step(*next, action, rng_, observation);

    double q = 0.0;
    bool done = false;
    {
      Entry& a = tree_.entries[chosen];
      const double allowed = settings_.k_observation * std::pow(static_cast<double>(a.visits), settings_.alpha_observation);
      if (a.child_count <= allowed) {
        const int existing = settings_.check_repeat_obs ? find_child(a, observation) : -1;
        if (existing >= 0) {
          ++tree_.nodes[existing].generated;
          ++a.generated;
        } else {
          const double weight = particle_weight(*problem_, state, action, *next, observation);
          const int child = new_child(node, chosen, observation.clone());
          if (d > 1) {
            add_particle(child, next->clone(), r, weight);
            q = r + discount_ * rollout(child, *next, needs_belief_ ? tree_.belief_of(child, rng_) : nullptr, d - 1);
          } else {
            add_particle(child, std::move(next), r, weight);  // no rollout step left
            q = r;
          }
          done = true;
        }
      }
    }
    if (!done) {
      const int child = pick_generated(tree_.entries[chosen]);
      const double weight = particle_weight(*problem_, state, action, *next, *tree_.nodes[child].observation);
      add_particle(child, std::move(next), r, weight);
      const int p = resample(child);
      const Particle& particle = particles_[p];
      // The particle's state lives on the heap: growing particles_ during the recursion does not move it.
      const State& resampled = *particle.state;
      const double reward = particle.reward;
      q = reward + (d > 1 ? discount_ * simulate(child, resampled, d - 1) : 0.0);
    }
    tree_.record(node, chosen, q);
    return q;
  }

  int new_child(int parent, int entry, std::unique_ptr<Observation> observation) {
    const int child = tree_.add_child(parent, entry, std::move(observation));
    Node& c = tree_.nodes[child];
    c.hash = c.observation->hash();
    c.generated = 1;
    if (buckets_used_ == static_cast<int>(buckets_.size())) buckets_.emplace_back();
    c.bucket = buckets_used_++;
    buckets_[c.bucket].particles.clear();
    buckets_[c.bucket].cumulative.clear();
    Entry& a = tree_.entries[entry];
    if (a.last_child >= 0) tree_.nodes[a.last_child].next_sibling = child;
    else a.first_child = child;
    a.last_child = child;
    ++a.child_count;
    ++a.generated;
    return child;
  }


  std::vector<Particle> particles_;
  std::vector<Bucket> buckets_;  // buckets_used_ of them belong to the current tree
  int buckets_used_ = 0;
};

}  // namespace aippms::pomcpow
