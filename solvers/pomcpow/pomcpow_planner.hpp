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
// The tree: flat vectors of history nodes, action entries (one block of the feasible actions per
// expanded node, the widened ones first) and particles, indexed by number; the children of an action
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
// node (root = 0); `wall_ms`.
#include <algorithm>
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

namespace aippms::pomcpow {

inline constexpr const char* solver_name = "pomcpow";
inline constexpr int max_terminal_samples = 1000;

struct Settings {
  long tree_queries = 100;
  int max_depth = 5;
  double exploration = 1.0;
  double k_action = 10.0;
  double alpha_action = 0.5;
  double k_observation = 0.5;
  double alpha_observation = 0.5;
  bool check_repeat_obs = true;
  double max_time_ms = 0.0;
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
  p.push_back(ParamSpec::real("exploration", 1.0,
                              "UCB constant c in V + c * sqrt(ln N / n) (MaxUCB; an untried action scores +inf)")
                  .at_least(0));
  p.push_back(ParamSpec::real("k_action", 10.0,
                              "action widening: add an action while children <= k_action * N(h)^alpha_action")
                  .above(0));
  p.push_back(ParamSpec::real("alpha_action", 0.5, "action widening exponent").at_least(0).at_most(1));
  p.push_back(ParamSpec::real("k_observation", 0.5,
                              "observation widening: generate a new observation while children(ha) <= "
                              "k_observation * n(ha)^alpha_observation")
                  .above(0));
  p.push_back(ParamSpec::real("alpha_observation", 0.5, "observation widening exponent").at_least(0).at_most(1));
  p.push_back(ParamSpec::boolean("check_repeat_obs", true,
                                 "a generated observation equal to an existing child reuses that child (off: every "
                                 "generated observation is a new child)"));
  p.push_back(ParamSpec::text("rollout", "gcb", "the rollout policy plugin that values a new tree node"));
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
  s.k_action = values.real("k_action");
  s.alpha_action = values.real("alpha_action");
  s.k_observation = values.real("k_observation");
  s.alpha_observation = values.real("alpha_observation");
  s.check_repeat_obs = values.boolean("check_repeat_obs");
  s.max_time_ms = values.real("max_time_ms");
  s.preferred = preferred_action_prior(values);
  return s;
}

// The weight of particle (s', r) in the child for observation o of action a taken in s.
inline double particle_weight(const Problem& problem, const State& s, Action a, const State& next,
                              const Observation& o) {
  return problem.observation_likelihood(s, a, next, o);
}

class PomcpowPlanner final : public Planner {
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

  PomcpowPlanner(Settings settings, std::shared_ptr<const Problem> problem,
                 std::shared_ptr<const RolloutPolicy> rollout, std::uint64_t seed)
      : settings_(settings), problem_(std::move(problem)), rollout_(std::move(rollout)), rng_(seed) {
    if (!problem_) throw UsageError(fmt::format("{}: no problem given", solver_name));
    if (!rollout_) throw UsageError(fmt::format("{} needs a rollout policy (parameter 'rollout')", solver_name));
    discount_ = problem_->discount();
    needs_belief_ = rollout_->needs_belief();
    observations_.reserve(static_cast<std::size_t>(settings_.max_depth) + 1);
    for (int i = 0; i <= settings_.max_depth; ++i) observations_.push_back(problem_->make_observation());
  }

  Plan plan(const Belief& belief, const State* world) override {
    const auto start = std::chrono::steady_clock::now();
    if (belief.is_terminal())
      throw Error(fmt::format("{}: cannot plan from a terminal belief (the episode is over)", solver_name));
    clear_tree();
    HistoryNode& root = nodes_.emplace_back();
    root.belief = std::shared_ptr<const Belief>(std::shared_ptr<const Belief>(), &belief);
    belief.actions(feasible_);
    if (feasible_.empty())
      throw Error(fmt::format("{}: no feasible action at the root belief of '{}'", solver_name, problem_->name()));
    add_actions(0);

    long iterations = 0;
    int terminal_in_a_row = 0;
    while (iterations < settings_.tree_queries) {
      // simulate() does not modify the root state, so the oracle's world is used as it is.
      std::unique_ptr<State> sample;
      const State* state = world;
      if (!state) {
        sample = belief.sample(rng_);
        state = sample.get();
      }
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
    release_beliefs();
    result.statistics.wall_ms = elapsed_ms(start);
    return result;
  }

  // Every particle of the last tree, node by node, in creation order.
  template <class Visit>
  void for_each_particle(Visit&& visit) const {
    for (std::size_t n = 1; n < nodes_.size(); ++n) {
      const HistoryNode& node = nodes_[n];
      if (node.bucket < 0) continue;
      for (int p : buckets_[node.bucket].particles)
        visit(ParticleView{static_cast<int>(n), actions_[node.parent_action].action, *node.observation,
                           *particles_[p].state, particles_[p].reward, particles_[p].weight});
    }
  }

  // The root's widened actions after the last planning call, in the order added.
  std::vector<RootAction> root_actions() const {
    std::vector<RootAction> out;
    if (nodes_.empty()) return out;
    const HistoryNode& root = nodes_[0];
    for (int i = 0; i < root.children; ++i) {
      const ActionNode& a = actions_[root.first_action + i];
      out.push_back({a.action, a.visits, a.value, a.child_count});
    }
    return out;
  }

  const Settings& settings() const { return settings_; }

 private:
  struct HistoryNode {
    std::unique_ptr<Observation> observation;  // null at the root
    std::size_t hash = 0;                      // observation->hash()
    std::shared_ptr<const Belief> belief;      // belief-reading rollouts only, computed lazily
    int parent = -1;
    int parent_action = -1;  // index into actions_
    int depth = 0;
    int first_action = -1;  // block in actions_, -1 until first visited
    int action_count = 0;   // feasible actions
    int children = 0;       // widened actions (the block's prefix)
    long visits = 0;        // N(h)
    int next_sibling = -1;  // the next child of the same action entry
    long generated = 0;     // generations of this observation (entries in POMCPOW.jl's `generated`)
    int bucket = -1;        // its particle set in buckets_ (-1 at the root)
  };
  struct ActionNode {
    Action action = no_action;
    long visits = 0;     // n(ha)
    double value = 0.0;  // V(ha)
    int first_child = -1, last_child = -1;
    int child_count = 0;  // children(ha)
    long generated = 0;   // sum of the children's generations
  };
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

  static double elapsed_ms(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }

  void clear_tree() {
    nodes_.clear();
    actions_.clear();
    particles_.clear();
    buckets_used_ = 0;  // the buckets keep their capacity for the next call
    max_depth_ = 0;
  }

  void release_beliefs() {
    if (!needs_belief_) {
      if (!nodes_.empty()) nodes_[0].belief.reset();
      return;
    }
    for (auto& n : nodes_) n.belief.reset();
  }

  void add_actions(int node) {
    HistoryNode& n = nodes_[node];
    n.first_action = static_cast<int>(actions_.size());
    n.action_count = static_cast<int>(feasible_.size());
    for (Action a : feasible_) actions_.push_back(ActionNode{a});
  }

  // The preferred-action prior for the block of `node`, first expanded with `state` (a no-op when off):
  // the preferred actions move to the front of the block, already widened, with their prior.
  void apply_preferences(int node, const State& state) {
    if (!settings_.preferred.enabled) return;
    HistoryNode& n = nodes_[node];
    block_.clear();
    for (int i = 0; i < n.action_count; ++i) block_.push_back(actions_[n.first_action + i].action);
    mark_preferred(*problem_, state, block_, preferred_scratch_, preferred_);
    int front = n.children;
    for (int i = n.children; i < n.action_count; ++i) {
      if (!preferred_[static_cast<std::size_t>(i)]) continue;
      std::swap(actions_[n.first_action + front], actions_[n.first_action + i]);
      ActionNode& a = actions_[n.first_action + front];
      a.visits = settings_.preferred.count;
      a.value = settings_.preferred.value;
      n.visits += settings_.preferred.count;
      ++front;
    }
    n.children = front;
  }

  const Belief* belief_of(int node) {
    if (!nodes_[node].belief) {
      const Belief* before = belief_of(nodes_[node].parent);
      const HistoryNode& n = nodes_[node];
      auto after = before->update(actions_[n.parent_action].action, *n.observation, rng_);
      nodes_[node].belief = std::move(after);
    }
    return nodes_[node].belief.get();
  }

  void add_particle(int node, std::unique_ptr<State> state, double reward, double weight) {
    const int index = static_cast<int>(particles_.size());
    particles_.push_back(Particle{std::move(state), reward, weight});
    Bucket& b = buckets_[nodes_[node].bucket];
    b.cumulative.push_back((b.cumulative.empty() ? 0.0 : b.cumulative.back()) + weight);
    b.particles.push_back(index);
  }

  // One particle of `node` drawn with probability proportional to its weight (uniformly if every weight is
  // 0): the first whose running weight sum exceeds uniform * total, as Rng::categorical's linear scan.
  int resample(int node) {
    const Bucket& b = buckets_[nodes_[node].bucket];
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
  int find_child(const ActionNode& a, const Observation& o) const {
    const std::size_t hash = o.hash();
    for (int c = a.first_child; c >= 0; c = nodes_[c].next_sibling)
      if (nodes_[c].hash == hash && nodes_[c].observation->equals(o)) return c;
    return -1;
  }

  // A child of action entry `a` drawn uniformly among the generated observations.
  int pick_generated(const ActionNode& a) {
    long k = a.generated == 1 ? 0 : static_cast<long>(rng_.below(static_cast<std::uint64_t>(a.generated)));
    int c = a.first_child;
    for (; nodes_[c].next_sibling >= 0; c = nodes_[c].next_sibling) {
      k -= nodes_[c].generated;
      if (k < 0) break;
    }
    return c;
  }

  int select(const HistoryNode& n) {
    const int first = n.first_action;
    const double log_n = n.visits > 0 ? std::log(static_cast<double>(n.visits)) : 0.0;
    double best = -std::numeric_limits<double>::infinity();
    int chosen = first, ties = 0;
    for (int i = 0; i < n.children; ++i) {
      const ActionNode& a = actions_[first + i];
      if (a.visits == 0) return first + i;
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

  double simulate(int node, const State& state, int d) {
    if (d == 0 || problem_->is_terminal(state)) return 0.0;
    if (nodes_[node].first_action < 0) {
      problem_->actions(state, feasible_);
      add_actions(node);
      apply_preferences(node, state);
    }
    {
      HistoryNode& n = nodes_[node];
      if (n.action_count == 0) return 0.0;
      // Action widening: a feasible action not yet a child, uniformly (a partial Fisher-Yates shuffle).
      if (n.children < n.action_count &&
          n.children <= settings_.k_action * std::pow(static_cast<double>(n.visits), settings_.alpha_action)) {
        const int untried = n.action_count - n.children;
        const int j = n.children + (untried == 1 ? 0 : rng_.uniform_int(untried));
        std::swap(actions_[n.first_action + n.children].action, actions_[n.first_action + j].action);
        ++n.children;
      }
    }
    const int chosen = select(nodes_[node]);
    const Action action = actions_[chosen].action;
    const int depth = nodes_[node].depth;
    Observation& observation = *observations_[depth];
    std::unique_ptr<State> next = state.clone();
    const double r = problem_->step(*next, action, rng_, observation);

    double q = 0.0;
    bool done = false;
    {
      ActionNode& a = actions_[chosen];
      const double allowed = settings_.k_observation * std::pow(static_cast<double>(a.visits), settings_.alpha_observation);
      if (a.child_count <= allowed) {
        const int existing = settings_.check_repeat_obs ? find_child(a, observation) : -1;
        if (existing >= 0) {
          ++nodes_[existing].generated;
          ++a.generated;
        } else {
          const double weight = particle_weight(*problem_, state, action, *next, observation);
          const int child = new_child(node, chosen, observation.clone(), depth + 1);
          if (d > 1) {
            add_particle(child, next->clone(), r, weight);
            q = r + discount_ * rollout(*next, needs_belief_ ? belief_of(child) : nullptr, d - 1);
          } else {
            add_particle(child, std::move(next), r, weight);  // no rollout step left
            q = r;
          }
          done = true;
        }
      }
    }
    if (!done) {
      const int child = pick_generated(actions_[chosen]);
      const double weight = particle_weight(*problem_, state, action, *next, *nodes_[child].observation);
      add_particle(child, std::move(next), r, weight);
      const int p = resample(child);
      const Particle& particle = particles_[p];
      // The particle's state lives on the heap: growing particles_ during the recursion does not move it.
      const State& resampled = *particle.state;
      const double reward = particle.reward;
      q = reward + (d > 1 ? discount_ * simulate(child, resampled, d - 1) : 0.0);
    }

    ++nodes_[node].visits;
    ActionNode& a = actions_[chosen];
    ++a.visits;
    a.value += (q - a.value) / static_cast<double>(a.visits);
    return q;
  }

  int new_child(int parent, int action_entry, std::unique_ptr<Observation> observation, int depth) {
    const int child = static_cast<int>(nodes_.size());
    HistoryNode& c = nodes_.emplace_back();
    c.observation = std::move(observation);
    c.hash = c.observation->hash();
    c.parent = parent;
    c.parent_action = action_entry;
    c.depth = depth;
    c.generated = 1;
    if (buckets_used_ == static_cast<int>(buckets_.size())) buckets_.emplace_back();
    c.bucket = buckets_used_++;
    buckets_[c.bucket].particles.clear();
    buckets_[c.bucket].cumulative.clear();
    if (depth > max_depth_) max_depth_ = depth;
    ActionNode& a = actions_[action_entry];
    if (a.last_child >= 0) nodes_[a.last_child].next_sibling = child;
    else a.first_child = child;
    a.last_child = child;
    ++a.child_count;
    ++a.generated;
    return child;
  }

  double rollout(State& state, const Belief* belief, int steps) {
    return rollout_return(*problem_, *rollout_, state, belief, steps, rng_, *observations_[settings_.max_depth]);
  }

  Action best_root_action() const {
    const HistoryNode& root = nodes_[0];
    Action best_action = no_action;
    double best = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < root.children; ++i) {
      const ActionNode& a = actions_[root.first_action + i];
      if (a.visits == 0) continue;
      if (best_action == no_action || a.value > best) {
        best = a.value;
        best_action = a.action;
      }
    }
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
  std::vector<Particle> particles_;
  std::vector<Bucket> buckets_;  // buckets_used_ of them belong to the current tree
  int buckets_used_ = 0;
  std::vector<std::unique_ptr<Observation>> observations_;
  std::vector<Action> feasible_;
  std::vector<Action> block_, preferred_scratch_;
  std::vector<char> preferred_;
  int max_depth_ = 0;
};

}  // namespace aippms::pomcpow
