#pragma once
// DESPOT: the regularised Determinized Sparse Partially Observable Tree of Ye, Somani, Hsu and Lee
// (JAIR 2017), as this header ("despot") says. Header-only so that the plugin and the tests compile the
// same code. Generic over aippms::Problem: it samples states from the belief and steps them, nothing more.
//
// Scenarios. Each planning call draws K scenarios: scenario k is a start state drawn from the belief
// (Belief::sample; terminal samples are skipped, 1000 in a row is an error; with planner_model = oracle a
// copy of the true state) and a seed. Whenever a scenario is stepped at depth t (in the tree or in a
// rollout) the step's random draws come from Rng(stream(seed_k, t)), a generator of its own for that
// scenario and depth: the same scenario, depth, state and action always give the same outcome, so the
// tree over the K scenarios is a fixed, sparse tree (at most K branches per action at any depth).
//
// The tree. A belief node b holds the scenarios whose history it is (|Phi_b| of them, each with its state
// at depth Delta(b)). Its actions are the root belief's at the root, elsewhere problem.actions of b's first
// non-terminal scenario state. Taking action a steps every non-terminal scenario of b with a and groups the
// results by observation (Observation::hash and equals): one child per observation. A terminal scenario
// contributes nothing further (its remaining value is 0).
//
// Expanding b gives each action its reward and a first upper bound from one step of every live scenario
// (a scratch copy; the children counted but not kept: rho(b, a) + sum over the next states of
// gamma^(Delta+1) / K * U0(s') - lambda per child). An action's children are made, with their states and
// bounds, when a trial first takes it (at the root, all at once: the answer compares every root action's
// lower bound). Until then the action has no lower bound of its own; the node's lower bound counts only the
// actions whose children exist, so it is still a lower bound, and the same numbers come out as if every
// action had been made, except where a made action's lower bound would have raised it. This saves the
// default-policy rollouts of the actions no trial ever takes, most of a node's actions.
//
// Values are weighted as the paper's: a node's numbers are sums over its scenarios of gamma^Delta / K
// times a scenario's value, so that the children of an action add up. With lambda the regularisation:
//   rho(b, a)  = sum over b's scenarios of gamma^Delta / K * R(s, a), minus lambda;
//   l0(b)      = the default policy's value: sum over b's scenarios of gamma^Delta / K times the discounted
//                return of a rollout of the rollout policy from the scenario's state, D - Delta steps at
//                most, stepped with the scenario's streams (the rollout at depth t draws its action and its
//                step from stream(seed, t)); a policy that reads the history (RolloutMemory) starts from b's
//                memory: the root's made from the episode's real steps, a child's its parent's told the step;
//   u0(b)      = sum over b's scenarios of gamma^Delta / K * U0(s), U0 the problem's ValueBound, or the
//                generic bound below;
//   lower(b)   = max(l0(b) - lambda, max_a [rho(b, a) + sum of lower(b') over the children of a]);
//   upper(b)   = max(l0(b) - lambda, max_a [rho(b, a) + sum of upper(b')]), starting at
//                max(l0(b), u0(b)) - lambda;
//   U(b)       = the same upper bound without lambda (for pruning).
// A node with no non-terminal scenario is worth exactly 0 (no policy node is needed there).
//
// Which U0 (`upper_bound`): `value_bound`, the problem's ValueBound; `mdp`, the value of the scenario's state
// in the fully observed MDP of an EnumerableModel, V_h(s) with h = min(D - Delta, the problem's steps left)
// (search/value_iteration.hpp's upper_bound, computed once per planner for h up to D: admissible, since no
// policy, even one that knows the state, collects more in h steps); `generic`, the bound below; `auto`, the
// first of these the problem allows.
//
// Generic upper bound (a problem with neither ValueBound nor EnumerableModel): R * (1 - gamma^h) / (1 - gamma) (R * h for
// gamma = 1), h = D - Delta the steps left, R the largest reward seen, at least 0, when each root scenario
// is stepped once with every root action and rolled out once with the rollout policy at the start of the
// call. It is a guess, not a guarantee (a larger reward deeper down is not seen), and loose.
//
// Search. Trials from the root while the budget allows (`iterations` trials, `max_time_ms` of this
// thread's CPU time, checked after each trial; the first trial always runs, and the search ends early
// once the root's gap upper - lower is closed). A trial at node b:
//   - b is closed (made default) and the trial ends if Delta(b) >= D, or (lambda > 0) b is blocked: some
//     node x on the path from the root to b, b included, has U(x) - l0(x) <= lambda (Delta(b) - Delta(x)),
//     so no policy below x that reaches b can pay for its extra nodes (pruning). A closed node's upper
//     bound is set to its lower bound;
//   - b is expanded if it is a leaf;
//   - a* = the action with the largest upper bound (ties: the first in the node's block; its children are
//     made now if they do not exist yet), then b* = the child of a*
//     with the largest excess uncertainty E(b') = (upper(b') - lower(b')) - |Phi_b'| / K * xi *
//     (upper(root) - lower(root)); the trial goes on to b* if E(b*) > 0, and ends otherwise.
// Then the bounds are backed up from the trial's last node to the root.
//
// The action: the root action with the largest lower bound rho(root, a) + sum lower(b') (ties: the first),
// the first action of the best policy the search has found (the default policy below its leaves).
//
// Statistics: `iterations` trials; `nodes` belief nodes made (root included); `max_depth` the deepest belief
// node; `wall_ms`; keyed values `cpu_ms`, `lower_bound` and `upper_bound` (the root's), `scenarios` and, per
// root action, `N:<name>` (the trials that took it) and `Q:<name>` (its lower bound) and `U:<name>` (its
// upper bound).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/core/parameters.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/random.hpp"
#include "aippms/core/settings_schema.hpp"
#include "aippms/search/planning_budget.hpp"
#include "aippms/search/search_tree.hpp"
#include "aippms/search/tree_store.hpp"
#include "aippms/search/value_iteration.hpp"

namespace aippms::despot {

inline constexpr const char* solver_name = "despot";

// Where U0 comes from (see the top of this file).
enum class UpperBound { automatic, value_bound, mdp, generic };

struct Settings {
  long scenarios = 500;          // K
  int max_depth = 90;            // D
  double xi = 0.95;              // the share of the root's gap a node may keep before a trial stops there
  double lambda = 0.0;           // regularisation: the cost of one policy node
  double max_time_ms = 100.0;    // this thread's CPU time per planning step; 0: no limit
  long iterations = 1000000;     // trials per planning step at most
  UpperBound upper_bound = UpperBound::automatic;
  PlanningBudget budget() const { return {iterations, 0.0, max_time_ms}; }
};

// The parameters, each bound to its field of Settings (core/settings_schema.hpp).
inline void bind_parameters(SettingsSchema<Settings>& s) {
  s.bind("scenarios", &Settings::scenarios,
         "K: sampled scenarios (a start state from the belief and a random stream per depth) per planning step")
      .at_least(1)
      .at_most(1000000);
  s.bind("max_depth", &Settings::max_depth,
         "D: depth of the tree; a node's default-policy rollout runs D - depth steps at most")
      .at_least(1)
      .at_most(100000);
  s.bind("xi", &Settings::xi,
         "a trial stops at a node whose gap is at most xi times its scenarios' share of the root's gap")
      .above(0.0)
      .at_most(1.0);
  s.bind("lambda", &Settings::lambda,
         "regularisation: each node of the policy tree costs lambda (0 = unregularised DESPOT; > 0 also prunes)")
      .at_least(0.0);
  s.bind("max_time_ms", &Settings::max_time_ms,
         "CPU time limit per planning step in milliseconds (this thread's), checked after each trial (the first "
         "always runs); 0 = off")
      .at_least(0.0);
  s.bind("iterations", &Settings::iterations, "trials per planning step at most (the search also ends once the "
                                              "root's bounds meet)")
      .at_least(1);
  s.bind_choice("upper_bound", &Settings::upper_bound,
                {{"auto", UpperBound::automatic}, {"value_bound", UpperBound::value_bound},
                 {"mdp", UpperBound::mdp}, {"generic", UpperBound::generic}},
                "the scenarios' upper bound: value_bound = the problem's ValueBound; mdp = the value of the fully "
                "observed MDP (capability enumerable); generic = the largest reward seen, every step (loose, a "
                "guess); auto = the first of these the problem has");
  s.add(ParamSpec::text("rollout", "random",
                        "the default policy whose rollouts give the lower bound; it must read only what the agent "
                        "observes of the state and the history (random, problem; preferred is a fully observed "
                        "guess, not a lower bound)"));
}

class DespotPlanner final : public Planner, public HistoryListener {
 public:
  // What the last planning call left at the root, for tests and diagnostics.
  struct RootAction {
    Action action = no_action;
    long trials = 0;
    double lower = 0.0;
    double upper = 0.0;
  };
  struct RootBounds {
    double lower = 0.0;
    double upper = 0.0;
    double default_value = 0.0;
  };

  DespotPlanner(Settings settings, std::shared_ptr<const Problem> problem, std::shared_ptr<const RolloutPolicy> rollout,
                std::uint64_t seed)
      : settings_(settings), problem_(std::move(problem)), rollout_(std::move(rollout)), rng_(seed) {
    if (!problem_) throw UsageError(fmt::format("{}: no problem given", solver_name));
    if (!rollout_) throw UsageError(fmt::format("{} needs a default policy (parameter 'rollout')", solver_name));
    if (rollout_->needs_belief())
      throw UsageError(fmt::format("{}: the rollout reads the belief, and DESPOT rolls out each scenario's state "
                                   "alone; choose a rollout that reads the state (random, problem)",
                                   solver_name));
    discount_ = problem_->discount();
    choose_upper_bound();
    observation_ = problem_->make_observation();
    rollout_observation_ = problem_->make_observation();
    discount_power_.resize(static_cast<std::size_t>(settings_.max_depth) + 2);
    discount_power_[0] = 1.0;
    for (std::size_t t = 1; t < discount_power_.size(); ++t) discount_power_[t] = discount_power_[t - 1] * discount_;
  }

  Plan plan(const Belief& belief, const State* world) override {
    const PlanningClock clock;
    if (belief.is_terminal())
      throw Error(fmt::format("{}: cannot plan from a terminal belief (the episode is over)", solver_name));
    belief.actions(root_actions_);
    if (root_actions_.empty())
      throw Error(fmt::format("{}: no feasible action at the root belief of '{}'", solver_name, problem_->name()));
    sample_scenarios(belief, world);
    tree_.nodes[0].memory = rollout_->remember(*problem_, *particles_[0].state, real_steps_);
    if (!value_bound_ && !mdp_) estimate_reward_bound();
    initialise_bounds(0);
    const PlanningBudget budget = settings_.budget();
    long trials = 0;
    do {
      trial();
      ++trials;
    } while (trials < budget.iterations && tree_.nodes[0].upper - tree_.nodes[0].lower > gap_tolerance() &&
             !clock.must_stop(budget));
    return result(trials, clock);
  }

  // The session's real steps, for a rollout policy that reads the history (RolloutPolicy::remember).
  void observed(Action action, const Observation& observation) override {
    real_observations_.push_back(observation.clone());
    real_steps_.push_back({action, real_observations_.back().get()});
  }

  bool search_tree(SearchTree& out, int depth_limit) const override {
    if (tree_.nodes.empty()) return false;
    tree_.export_to(out, *problem_, solver_name, depth_limit, [&](int node, SearchTreeNode& e) {
      const BeliefNode& n = tree_.nodes[static_cast<std::size_t>(node)];
      if (n.observation) e.label = observation_label(*n.observation);
      e.values = {{"lower", n.lower}, {"upper", n.upper}, {"default", n.default_value},
                  {"scenarios", static_cast<double>(n.particle_count)}};
    });
    return true;
  }

  std::vector<RootAction> root_actions() const {
    std::vector<RootAction> out;
    if (tree_.nodes.empty()) return out;
    for (int k = 0; k < tree_.nodes[0].action_count; ++k) {
      const Entry& a = tree_.entries[static_cast<std::size_t>(tree_.nodes[0].first_action + k)];
      out.push_back({a.action, a.visits, a.value, a.upper});
    }
    return out;
  }
  RootBounds root_bounds() const {
    if (tree_.nodes.empty()) return {};
    return {tree_.nodes[0].lower, tree_.nodes[0].upper, tree_.nodes[0].default_value};
  }
  const Settings& settings() const { return settings_; }

 private:
  struct Particle {
    int scenario = 0;
    std::unique_ptr<State> state;
  };
  // A belief node: TreeNode's parent, entry (parent_action), depth, block of action entries (first_action,
  // action_count, all in use) and visits (trials that reached it), and DESPOT's own.
  struct BeliefNode : TreeNode {
    int first_particle = 0;  // the node's scenarios: particles_[first_particle, + particle_count)
    int particle_count = 0;
    int live_particles = 0;  // of them, not terminal
    std::unique_ptr<Observation> observation;  // the observation that led here (null at the root)
    double default_value = 0.0;  // l0(b)
    double lower = 0.0;          // lower(b)
    double upper = 0.0;          // upper(b)
    double value_upper = 0.0;    // U(b): the upper bound without the regularisation
    bool closed = false;         // made default: never explored further
    std::unique_ptr<RolloutMemory> memory;  // the rollout policy's memory of the node's history, if it keeps one
  };
  // An action entry: ActionEntry's action, visits (trials that took it) and value, which is its lower bound
  // (what the export and the Q:<name> values show), and DESPOT's own.
  struct Entry : ActionEntry {
    double reward = 0.0;  // rho(b, a) + lambda: the weighted discounted reward of the step
    int first_child = 0;  // children: nodes[first_child, + child_count)
    int child_count = 0;
    double upper = 0.0, value_upper = 0.0;
  };

  double gap_tolerance() const { return 1e-9 * (1.0 + std::abs(tree_.nodes[0].upper) + std::abs(tree_.nodes[0].lower)); }

  static std::uint64_t stream_seed(std::uint64_t scenario_seed, int depth) {
    return splitmix64(scenario_seed ^ (static_cast<std::uint64_t>(depth) + 1) * 0xD1B54A32D192ED03ULL);
  }
  // A fresh copy of scenario k's generator at `depth`. A scenario's generators are seeded once per planning
  // call, in depth order up to the deepest asked for: a scenario is stepped at a depth once per action and
  // again in rollouts, and copying a generator is cheaper than seeding one. They are kept per scenario, in depth
  // order, because a rollout reads one scenario's depths in turn (kept per depth, its reads missed the cache
  // and took 18% of DESPOT's time on Tag).
  Rng stream_of(int scenario, int depth) {
    std::vector<Rng>& column = streams_[static_cast<std::size_t>(scenario)];
    const std::uint64_t seed = scenario_seeds_[static_cast<std::size_t>(scenario)];
    while (column.size() <= static_cast<std::size_t>(depth))
      column.emplace_back(stream_seed(seed, static_cast<int>(column.size())));
    return column[static_cast<std::size_t>(depth)];
  }

  // gamma^depth / K: a scenario's weight at `depth`.
  double weight(int depth) const {
    return discount_power_[static_cast<std::size_t>(depth)] / static_cast<double>(scenario_seeds_.size());
  }

  void sample_scenarios(const Belief& belief, const State* world) {
    particles_.clear();
    scenario_seeds_.clear();
    for (auto& column : streams_) column.clear();  // (capacity kept)
    tree_.restart();
    int terminal_in_a_row = 0;
    while (static_cast<long>(particles_.size()) < settings_.scenarios) {
      std::unique_ptr<State> state = world ? world->clone() : belief.sample(rng_);
      if (problem_->is_terminal(*state)) {
        if (++terminal_in_a_row >= max_terminal_samples)
          throw Error(fmt::format("{}: {} root samples in a row were terminal states of '{}' although the belief is "
                                  "not terminal",
                                  solver_name, max_terminal_samples, problem_->name()));
        continue;
      }
      terminal_in_a_row = 0;
      particles_.push_back({static_cast<int>(scenario_seeds_.size()), std::move(state)});
      scenario_seeds_.push_back(rng_.next());
      if (streams_.size() < scenario_seeds_.size()) streams_.emplace_back();
    }
    BeliefNode& root = tree_.nodes[0];
    root.particle_count = static_cast<int>(particles_.size());
    root.live_particles = root.particle_count;
  }

  // The generic upper bound's reward (see the top of this file).
  void estimate_reward_bound() {
    double largest = 0.0;
    std::vector<Action> feasible = root_actions_;
    for (const Particle& p : particles_) {
      for (Action a : feasible) {
        std::unique_ptr<State> next = p.state->clone();
        Rng stream = stream_of(p.scenario, 0);
        largest = std::max(largest, problem_->step(*next, a, stream, *observation_));
      }
      std::unique_ptr<State> rolled = p.state->clone();
      rollout_value(*rolled, p.scenario, 0, tree_.nodes[0].memory.get(), &largest);
    }
    reward_bound_ = largest;
  }

  // The discounted return of the default policy from `state` (stepped in place) at `depth`, for at most
  // D - depth steps, with the scenario's streams; `memory` is the node's (null for a policy without one),
  // copied and told each step; `largest_reward`, if given, is raised to every reward seen.
  double rollout_value(State& state, int scenario, int depth, const RolloutMemory* memory,
                       double* largest_reward = nullptr) {
    double value = 0.0, scale = 1.0;
    std::unique_ptr<RolloutMemory> seen =
        memory && depth < settings_.max_depth && !problem_->is_terminal(state) ? memory->clone() : nullptr;
    for (int t = depth; t < settings_.max_depth && !problem_->is_terminal(state); ++t) {
      Rng stream = stream_of(scenario, t);
      const Action a = rollout_->action(RolloutInput{*problem_, &state, nullptr, seen.get()}, stream);
      if (a == no_action) break;
      const double r = problem_->step(state, a, stream, *rollout_observation_);
      if (seen) rollout_->observe(*problem_, *seen, state, a, *rollout_observation_);
      if (largest_reward) *largest_reward = std::max(*largest_reward, r);
      value += scale * r;
      scale *= discount_;
    }
    return value;
  }

  // U0 (see the top of this file): the problem's ValueBound, the MDP value, or the generic bound.
  void choose_upper_bound() {
    const auto* bound = problem_interface<ValueBound>(*problem_);
    const auto* model = problem_interface<EnumerableModel>(*problem_);
    UpperBound use = settings_.upper_bound;
    if (use == UpperBound::automatic) use = bound ? UpperBound::value_bound : model ? UpperBound::mdp : UpperBound::generic;
    if (use == UpperBound::value_bound) {
      value_bound_ = &require_problem_interface<ValueBound>(*problem_, "despot with upper_bound = value_bound");
    } else if (use == UpperBound::mdp) {
      enumerable_ = &require_problem_interface<EnumerableModel>(*problem_, "despot with upper_bound = mdp");
      ValueIterationOptions options;
      options.steps = settings_.max_depth;
      mdp_ = std::make_unique<MdpValues>(*problem_, options);
    }
  }

  double state_upper_bound(const State& state, int depth) const {
    if (value_bound_) return value_bound_->upper_bound(state);
    if (mdp_) {
      int steps = settings_.max_depth - depth;
      if (const std::optional<int> left = enumerable_->steps_left(state)) steps = std::min(steps, *left);
      return mdp_->upper_bound(enumerable_->state_index(state), steps);
    }
    const int steps = settings_.max_depth - depth;
    if (discount_ == 1.0) return reward_bound_ * steps;
    return reward_bound_ * (1.0 - discount_power_[static_cast<std::size_t>(steps)]) / (1.0 - discount_);
  }

  // The initial bounds of a new node (see the top of this file).
  void initialise_bounds(int node) {
    BeliefNode& b = tree_.nodes[static_cast<std::size_t>(node)];
    if (node != 0) remember_step(b);
    const double w = weight(b.depth);
    double default_value = 0.0, upper = 0.0;
    int live = 0;
    for (int i = 0; i < b.particle_count; ++i) {
      Particle& p = particles_[static_cast<std::size_t>(b.first_particle + i)];
      if (problem_->is_terminal(*p.state)) continue;
      ++live;
      std::unique_ptr<State> rolled = p.state->clone();
      default_value += w * rollout_value(*rolled, p.scenario, b.depth, b.memory.get());
      upper += w * state_upper_bound(*p.state, b.depth);
    }
    BeliefNode& n = b;
    n.live_particles = live;
    if (live == 0) {  // nothing left to decide
      n.default_value = n.lower = n.upper = n.value_upper = 0.0;
      n.closed = true;
      return;
    }
    n.default_value = default_value;
    n.lower = default_value - settings_.lambda;
    n.value_upper = std::max(default_value, upper);
    n.upper = n.value_upper - settings_.lambda;
    if (n.depth >= settings_.max_depth) close(node);
  }

  // A child's memory: its parent's, told the step that led to it (`state` one of its scenarios).
  void remember_step(BeliefNode& child) {
    const BeliefNode& parent = tree_.nodes[static_cast<std::size_t>(child.parent)];
    if (!parent.memory || child.particle_count == 0 || child.depth >= settings_.max_depth) return;
    child.memory = parent.memory->clone();
    const State& state = *particles_[static_cast<std::size_t>(child.first_particle)].state;
    rollout_->observe(*problem_, *child.memory, state,
                      tree_.entries[static_cast<std::size_t>(child.parent_action)].action, *child.observation);
  }

  void close(int node) {
    BeliefNode& n = tree_.nodes[static_cast<std::size_t>(node)];
    n.closed = true;
    n.upper = n.lower;
    n.value_upper = std::max(n.default_value, n.lower + settings_.lambda);
  }

  // Expanding `node`: its actions (the root's are the belief's; elsewhere problem.actions of the first live
  // scenario), each with its reward and first upper bound from one step of every live scenario (see
  // estimate). An action's children are made when a trial first takes it (materialise); at the root at once,
  // since the answer compares every root action's lower bound.
  void expand(int node) {
    const int first = tree_.nodes[static_cast<std::size_t>(node)].first_particle;
    const int count = tree_.nodes[static_cast<std::size_t>(node)].particle_count;
    if (node == 0) {
      feasible_ = root_actions_;
    } else {
      feasible_.clear();
      for (int i = 0; i < count; ++i) {
        const State& s = *particles_[static_cast<std::size_t>(first + i)].state;
        if (!problem_->is_terminal(s)) {
          problem_->actions(s, feasible_);
          break;
        }
      }
    }
    // In use (TreeNode::children) are the materialised entries, a prefix of the block.
    tree_.add_actions(node, feasible_, /*widened=*/true);
    const BeliefNode& n = tree_.nodes[static_cast<std::size_t>(node)];
    for (int k = 0; k < n.action_count; ++k) estimate(node, n.first_action + k);
    if (node == 0)
      while (tree_.nodes[0].children < tree_.nodes[0].action_count)
        materialise(0, tree_.nodes[0].first_action + tree_.nodes[0].children);
  }

  // An action's weighted reward and its upper bound before its children exist: each live scenario stepped
  // once (a scratch copy), grouped by observation to count the children, the upper bound of each next
  // state. The same numbers its children give when made, the regularisation and a rollout above the
  // upper bound aside.
  void estimate(int node, int entry_index) {
    const BeliefNode& n = tree_.nodes[static_cast<std::size_t>(node)];
    Entry& entry = tree_.entries[static_cast<std::size_t>(entry_index)];
    const double w = weight(n.depth), w_next = weight(n.depth + 1);
    clear_groups();
    double reward = 0.0, upper = 0.0;
    for (int i = 0; i < n.particle_count; ++i) {
      const Particle& p = particles_[static_cast<std::size_t>(n.first_particle + i)];
      if (problem_->is_terminal(*p.state)) continue;
      std::unique_ptr<State> next = p.state->clone();
      Rng stream = stream_of(p.scenario, n.depth);
      reward += w * problem_->step(*next, entry.action, stream, *observation_);
      group_for(*observation_);
      if (!problem_->is_terminal(*next)) upper += w_next * state_upper_bound(*next, n.depth + 1);
    }
    entry.reward = reward;
    entry.value_upper = reward + upper;
    entry.upper = reward - settings_.lambda * (1.0 + static_cast<double>(groups_.size())) + upper;
    entry.value = -std::numeric_limits<double>::infinity();  // no policy below it is known yet
  }

  // Makes the children of the node's entry `entry_index` (not yet in use): it moves to the end of the
  // entries in use, every live scenario is stepped with its action and kept in the child of its
  // observation, each child gets its bounds. Returns the entry's new index.
  int materialise(int node, int entry_index) {
    const int depth = tree_.nodes[static_cast<std::size_t>(node)].depth;
    const int first = tree_.nodes[static_cast<std::size_t>(node)].first_particle;
    const int count = tree_.nodes[static_cast<std::size_t>(node)].particle_count;
    const int slot = tree_.nodes[static_cast<std::size_t>(node)].first_action + tree_.nodes[static_cast<std::size_t>(node)].children;
    // Only entries without children move, so no child's parent_action changes.
    std::swap(tree_.entries[static_cast<std::size_t>(slot)], tree_.entries[static_cast<std::size_t>(entry_index)]);
    ++tree_.nodes[static_cast<std::size_t>(node)].children;
    Entry& entry = tree_.entries[static_cast<std::size_t>(slot)];  // `entries` does not grow below
    group_of_.assign(static_cast<std::size_t>(count), -1);
    next_states_.resize(static_cast<std::size_t>(count));
    clear_groups();
    for (int i = 0; i < count; ++i) {
      const Particle& p = particles_[static_cast<std::size_t>(first + i)];
      if (problem_->is_terminal(*p.state)) continue;
      std::unique_ptr<State> next = p.state->clone();
      Rng stream = stream_of(p.scenario, depth);
      problem_->step(*next, entry.action, stream, *observation_);  // the reward is the estimate's
      next_states_[static_cast<std::size_t>(i)] = std::move(next);
      group_of_[static_cast<std::size_t>(i)] = group_for(*observation_);
    }
    entry.first_child = static_cast<int>(tree_.nodes.size());
    entry.child_count = static_cast<int>(groups_.size());
    for (int g = 0; g < entry.child_count; ++g) {
      const int created = tree_.add_child(node, slot);  // may reallocate the nodes
      BeliefNode& child = tree_.nodes[static_cast<std::size_t>(created)];
      child.observation = std::move(groups_[static_cast<std::size_t>(g)]);
      child.first_particle = static_cast<int>(particles_.size());
      for (int i = 0; i < count; ++i)
        if (group_of_[static_cast<std::size_t>(i)] == g)
          particles_.push_back({particles_[static_cast<std::size_t>(first + i)].scenario,
                                std::move(next_states_[static_cast<std::size_t>(i)])});
      child.particle_count = static_cast<int>(particles_.size()) - child.first_particle;
      initialise_bounds(created);
    }
    update_entry(slot);
    return slot;
  }

  // The child group of an observation among this expansion's (a new one if it is new): a scan of the
  // groups' hashes while they are few (most problems' observations), a hash index once they are many.
  int group_for(const Observation& observation) {
    const std::size_t hash = observation.hash();
    if (groups_.size() <= scanned_groups) {
      for (std::size_t g = 0; g < groups_.size(); ++g)
        if (group_hashes_[g] == hash && groups_[g]->equals(observation)) return static_cast<int>(g);
    } else {
      const auto [from, to] = group_by_hash_.equal_range(hash);
      for (auto it = from; it != to; ++it)
        if (groups_[static_cast<std::size_t>(it->second)]->equals(observation)) return it->second;
    }
    const int g = static_cast<int>(groups_.size());
    groups_.push_back(observation.clone());
    group_hashes_.push_back(hash);
    if (groups_.size() == scanned_groups + 1) {
      for (std::size_t k = 0; k < groups_.size(); ++k) group_by_hash_.emplace(group_hashes_[k], static_cast<int>(k));
    } else if (groups_.size() > scanned_groups + 1) {
      group_by_hash_.emplace(hash, g);
    }
    return g;
  }
  void clear_groups() {
    groups_.clear();
    group_hashes_.clear();
    if (!group_by_hash_.empty()) group_by_hash_.clear();
  }

  void update_entry(int index) {
    Entry& e = tree_.entries[static_cast<std::size_t>(index)];
    double lower = 0.0, upper = 0.0, value_upper = 0.0;
    for (int c = 0; c < e.child_count; ++c) {
      const BeliefNode& child = tree_.nodes[static_cast<std::size_t>(e.first_child + c)];
      lower += child.lower;
      upper += child.upper;
      value_upper += child.value_upper;
    }
    e.value = e.reward - settings_.lambda + lower;
    e.upper = e.reward - settings_.lambda + upper;
    e.value_upper = e.reward + value_upper;
  }

  // Backs up a node's bounds: the lower bound over the entries in use (materialised), the upper bounds over
  // every entry (an estimate stands for the children not made yet).
  void update_node(int node) {
    BeliefNode& n = tree_.nodes[static_cast<std::size_t>(node)];
    if (n.action_count == 0) return;
    double lower = n.default_value - settings_.lambda, upper = lower, value_upper = n.default_value;
    for (int k = 0; k < n.action_count; ++k) {
      if (k < n.children) update_entry(n.first_action + k);
      const Entry& e = tree_.entries[static_cast<std::size_t>(n.first_action + k)];
      lower = std::max(lower, e.value);
      upper = std::max(upper, e.upper);
      value_upper = std::max(value_upper, e.value_upper);
    }
    n.lower = lower;
    n.upper = n.closed ? lower : std::max(upper, lower);
    n.value_upper = value_upper;
  }

  // Pruning: whether some node on the path from the root to `node` cannot gain from a policy that reaches it.
  bool blocked(int node) const {
    const int depth = tree_.nodes[static_cast<std::size_t>(node)].depth;
    for (int x = node; x >= 0; x = tree_.nodes[static_cast<std::size_t>(x)].parent) {
      const BeliefNode& n = tree_.nodes[static_cast<std::size_t>(x)];
      if (n.value_upper - n.default_value <= settings_.lambda * (depth - n.depth)) return true;
    }
    return false;
  }

  double excess_uncertainty(const BeliefNode& n) const {
    const BeliefNode& root = tree_.nodes[0];
    const double share = static_cast<double>(n.particle_count) / static_cast<double>(scenario_seeds_.size());
    return (n.upper - n.lower) - share * settings_.xi * (root.upper - root.lower);
  }

  void trial() {
    int node = 0;
    for (;;) {
      BeliefNode& n = tree_.nodes[static_cast<std::size_t>(node)];
      ++n.visits;
      if (n.closed) break;
      // The root is never closed: its actions are what the call answers with.
      if (node > 0 && (n.depth >= settings_.max_depth || (settings_.lambda > 0.0 && blocked(node)))) {
        close(node);
        break;
      }
      if (n.first_action < 0) expand(node);
      const BeliefNode& expanded = tree_.nodes[static_cast<std::size_t>(node)];
      if (expanded.action_count == 0) {  // a problem with no feasible action in a non-terminal state
        if (node == 0) throw Error(fmt::format("{}: no feasible action at the root of '{}'", solver_name, problem_->name()));
        close(node);
        break;
      }
      int best_entry = expanded.first_action;
      for (int k = 1; k < expanded.action_count; ++k)
        if (tree_.entries[static_cast<std::size_t>(expanded.first_action + k)].upper >
            tree_.entries[static_cast<std::size_t>(best_entry)].upper)
          best_entry = expanded.first_action + k;
      if (best_entry >= expanded.first_action + expanded.children) best_entry = materialise(node, best_entry);
      Entry& chosen = tree_.entries[static_cast<std::size_t>(best_entry)];
      ++chosen.visits;
      int best_child = -1;
      double best_excess = 0.0;
      for (int c = 0; c < chosen.child_count; ++c) {
        const double excess = excess_uncertainty(tree_.nodes[static_cast<std::size_t>(chosen.first_child + c)]);
        if (excess > best_excess) {
          best_excess = excess;
          best_child = chosen.first_child + c;
        }
      }
      if (best_child < 0) break;
      node = best_child;
    }
    for (int x = node; x >= 0; x = tree_.nodes[static_cast<std::size_t>(x)].parent) update_node(x);
  }

  // The plan_result of the tree (iterations, nodes, max_depth, N:, Q: and cpu_ms), with DESPOT's action and
  // its bounds.
  Plan result(long trials, const PlanningClock& clock) {
    Plan plan = tree_.plan_result(*problem_, trials, clock);
    const BeliefNode& root = tree_.nodes[0];
    int best = root.first_action;
    for (int k = 1; k < root.action_count; ++k)
      if (tree_.entries[static_cast<std::size_t>(root.first_action + k)].value >
          tree_.entries[static_cast<std::size_t>(best)].value)
        best = root.first_action + k;
    plan.action = tree_.entries[static_cast<std::size_t>(best)].action;
    std::vector<std::pair<std::string, double>>& values = plan.statistics.values;
    for (int k = 0; k < root.action_count; ++k) {
      const Entry& a = tree_.entries[static_cast<std::size_t>(root.first_action + k)];
      values.emplace_back("U:" + problem_->action_name(a.action), a.upper);
    }
    values.emplace_back("lower_bound", root.lower);
    values.emplace_back("upper_bound", root.upper);
    values.emplace_back("scenarios", static_cast<double>(scenario_seeds_.size()));
    return plan;
  }

  Settings settings_;
  std::shared_ptr<const Problem> problem_;
  std::shared_ptr<const RolloutPolicy> rollout_;
  const ValueBound* value_bound_ = nullptr;        // U0 is the problem's ValueBound, or
  const EnumerableModel* enumerable_ = nullptr;    // with mdp_, the MDP value (else the generic bound)
  std::unique_ptr<MdpValues> mdp_;
  Rng rng_;
  double discount_ = 1.0;
  std::vector<double> discount_power_;  // gamma^t for t = 0..D+1
  double reward_bound_ = 0.0;           // the generic upper bound's reward, per planning call
  std::unique_ptr<Observation> observation_, rollout_observation_;
  std::vector<std::unique_ptr<Observation>> real_observations_;  // the episode's, for real_steps_
  std::vector<HistoryStep> real_steps_;

  std::vector<Action> root_actions_, feasible_;
  std::vector<std::uint64_t> scenario_seeds_;
  std::vector<std::vector<Rng>> streams_;  // [scenario][depth], seeded on first use in a planning call
  std::vector<Particle> particles_;
  SearchTreeStore<BeliefNode, Entry> tree_;

  // Scratch of one expansion.
  std::vector<int> group_of_;
  std::vector<std::unique_ptr<State>> next_states_;
  static constexpr std::size_t scanned_groups = 16;
  std::vector<std::unique_ptr<Observation>> groups_;
  std::vector<std::size_t> group_hashes_;
  std::unordered_multimap<std::size_t, int> group_by_hash_;  // once there are more than scanned_groups
};

}  // namespace aippms::despot
