#pragma once
// MCTS with double progressive widening on the belief MDP (as this header describes; Algorithm 1 of
// the paper). Header-only so that the plugin and the tests (tree export) compile the same code.
//
// The tree lives in two flat vectors that keep their capacity from one planning call to the next:
//   - belief nodes (`BeliefNode`): one per stored transition, plus the root. The transitions of one
//     action node form a singly linked list through `next_sibling` (there are few of them: at most
//     k_s * N(b,a)^alpha_s + 1);
//   - action entries (`ActionNode`): when a belief node is first visited, one contiguous block holding
//     all of its feasible actions is appended. The first `children` entries of the block are the
//     action children in the order they were added; the rest are the untried feasible actions, from
//     which widening draws uniformly (a partial Fisher-Yates shuffle, so no extra set is needed).
// Nodes refer to each other by index, never by pointer, since the vectors grow during a simulation.
//
// Statistics of a planning call: `iterations` simulations run; `nodes` belief nodes in the tree (the root
// included, so 1 + the transitions stored); `max_depth` the depth of the deepest belief node (root = 0;
// rollout steps are not tree nodes and do not count); `wall_ms` the wall time of the call.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/belief_mdp.hpp"
#include "aippms/error.hpp"
#include "aippms/field.hpp"
#include "aippms/parameters.hpp"
#include "aippms/pomdp.hpp"
#include "aippms/stop.hpp"

namespace aippms::mcts_dpw {

inline constexpr const char* solver_name = "mcts_dpw";

struct Settings {
  long iterations = 100;
  int depth = 5;  // tree depth budget: simulate(root, depth)
  double exploration = 1.0;
  double k_action = 10000.0;
  double alpha_action = 0.5;
  double k_state = 0.5;
  double alpha_state = 0.5;
  int rollout_depth = remaining;  // `remaining` (d - 1) or a fixed number of rollout steps
  double max_time_ms = 0.0;       // 0: no time limit
  bool keep_tree = false;

  static constexpr int remaining = -1;
};

// The parameter schema of the plugin.
inline std::vector<ParamSpec> parameters() {
  std::vector<ParamSpec> p;
  p.push_back(ParamSpec::integer("iterations", 100, "simulations per planning step (the primary budget)").at_least(1));
  p.push_back(ParamSpec::integer("depth", 5,
                                 "tree depth budget: belief-MDP steps a simulation may take from the root, the "
                                 "rollout included when rollout_depth = remaining")
                  .at_least(1));
  p.push_back(ParamSpec::real("exploration", 1.0, "UCB constant c in Q + c * sqrt(ln N(b) / N(b,a))").at_least(0));
  p.push_back(ParamSpec::real("k_action", 10000.0,
                              "action widening: add an action while children <= k_action * N(b)^alpha_action")
                  .above(0));
  p.push_back(ParamSpec::real("alpha_action", 0.5, "action widening exponent").at_least(0).at_most(1));
  p.push_back(ParamSpec::real("k_state", 0.5,
                              "state widening: sample a new transition while children(b,a) <= k_state * "
                              "N(b,a)^alpha_state")
                  .above(0));
  p.push_back(ParamSpec::real("alpha_state", 0.5, "state widening exponent").at_least(0).at_most(1));
  p.push_back(ParamSpec::text("rollout", "random", "the rollout policy plugin that values a new tree node"));
  {
    ParamSpec s = ParamSpec::text("rollout_depth", "remaining",
                                  "rollout length in belief-MDP steps: 'remaining' = the tree depth still unused "
                                  "(d - 1, the paper's Algorithm 1), or a fixed number (50 = MCTS.jl's default)");
    s.words = {"remaining"};
    s.min = 0;
    p.push_back(std::move(s));
  }
  p.push_back(ParamSpec::real("max_time_ms", 0.0,
                              "wall-clock limit per planning step in milliseconds, checked after each iteration "
                              "(at least one runs); 0 = off")
                  .at_least(0));
  p.push_back(ParamSpec::boolean("keep_tree", false,
                                 "keep the last search tree after a planning step so that it can be exported "
                                 "(as JSON); off: the tree's beliefs are released when the step returns"));
  return p;
}

inline Settings settings_from(const ParamValues& values) {
  Settings s;
  s.iterations = static_cast<long>(values.integer("iterations"));
  s.depth = static_cast<int>(values.integer("depth"));
  s.exploration = values.real("exploration");
  s.k_action = values.real("k_action");
  s.alpha_action = values.real("alpha_action");
  s.k_state = values.real("k_state");
  s.alpha_state = values.real("alpha_state");
  const std::string& rollout_depth = values.text("rollout_depth");
  if (rollout_depth == "remaining") {
    s.rollout_depth = Settings::remaining;
  } else {
    try {
      const long h = std::stol(rollout_depth);
      if (h < 0 || h > std::numeric_limits<int>::max()) throw std::out_of_range("rollout_depth");
      s.rollout_depth = static_cast<int>(h);
    } catch (const std::exception&) {
      throw UsageError(fmt::format("{}: parameter 'rollout_depth' = '{}' is not allowed: expected remaining or an "
                                   "integer in [0, {}]",
                                   solver_name, rollout_depth, std::numeric_limits<int>::max()));
    }
  }
  s.max_time_ms = values.real("max_time_ms");
  s.keep_tree = values.has("keep_tree") && values.boolean("keep_tree");
  return s;
}

class DpwPlanner final : public Planner {
 public:
  DpwPlanner(Settings settings, std::shared_ptr<const FieldProblem> problem,
             std::shared_ptr<const RolloutPolicy> rollout, std::uint64_t seed)
      : settings_(settings), problem_(std::move(problem)), rollout_(std::move(rollout)), mdp_(problem_), rng_(seed) {
    if (!rollout_) throw UsageError(fmt::format("{} needs a rollout policy (parameter 'rollout')", solver_name));
    discount_ = problem_->discount();
  }

  Plan plan(const Belief& belief, const State* world) override {
    const auto start = std::chrono::steady_clock::now();
    const FieldBelief& root_belief = as_field_belief(belief);
    if (root_belief.is_terminal())
      throw Error(fmt::format("{}: cannot plan from a terminal belief (the episode is over)", solver_name));
    world_ = nullptr;
    if (world) {
      world_ = dynamic_cast<const FieldState*>(world);
      if (!world_) throw Error(fmt::format("{}: the world state given for oracle planning is not a field state",
                                           solver_name));
    }

    clear_tree();
    // The root holds a non-owning pointer to the caller's belief, which outlives this call (an aliasing
    // shared_ptr with no control block: no allocation, no reference count).
    new_node(std::shared_ptr<const FieldBelief>(std::shared_ptr<const FieldBelief>(), &root_belief), 0.0, -1, -1, 0);
    expand(0);
    if (nodes_[0].action_count == 0)
      throw Error(fmt::format("{}: no feasible action at the root belief (location {}, cost spent {})", solver_name,
                              root_belief.agent().location, root_belief.agent().spent));

    Plan result;
    long iterations = 0;
    while (iterations < settings_.iterations) {
      simulate(0, settings_.depth);
      ++iterations;
      if (settings_.max_time_ms > 0.0 && elapsed_ms(start) >= settings_.max_time_ms) break;
      if (stop_requested()) break;  // the simulator ends the trial as interrupted
    }

    result.action = best_root_action();
    result.status = PlanStatus::ok;
    result.statistics.iterations = iterations;
    result.statistics.nodes = static_cast<long>(nodes_.size());
    result.statistics.max_depth = max_depth_;
    last_iterations_ = iterations;
    has_tree_ = true;
    if (settings_.keep_tree) {
      // The root points at the caller's belief, which may die after this call: keep a copy of what the
      // export needs instead.
      root_location_ = root_belief.agent().location;
      root_total_variance_ = root_belief.total_variance();
      nodes_[0].belief.reset();
    } else {
      clear_tree();
    }
    result.statistics.wall_ms = elapsed_ms(start);
    return result;
  }

  // The last search tree as JSON; an Error if keep_tree is off or nothing was planned yet.
  std::string tree_json() const override {
    if (!settings_.keep_tree)
      throw Error(fmt::format("{}: no search tree was kept; set keep_tree = true to export it", solver_name));
    if (!has_tree_) throw Error(fmt::format("{}: no planning step has run yet, so there is no tree", solver_name));
    std::string out;
    out.reserve(256 + nodes_.size() * 200);
    fmt::format_to(std::back_inserter(out), R"({{"solver":"{}","iterations":{},"depth":{},"root":0,"nodes":[)",
                   solver_name, last_iterations_, settings_.depth);
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      const BeliefNode& n = nodes_[i];
      const int location = i == 0 ? root_location_ : n.belief->agent().location;
      const double tr = i == 0 ? root_total_variance_ : n.belief->total_variance();
      fmt::format_to(std::back_inserter(out),
                     R"({}{{"id":{},"parent":{},"parent_action":{},"depth":{},"reward":{},"visits":{},"terminal":{},)"
                     R"("location":{},"total_variance":{},"feasible":{},"actions":[)",
                     i ? "," : "", i, n.parent, n.parent_action < 0 ? -1 : actions_[n.parent_action].action, n.depth,
                     json_number(n.reward), n.visits, n.terminal == 1 ? "true" : "false", location, json_number(tr),
                     n.action_count);
      for (int c = 0; c < n.children; ++c) {
        const ActionNode& a = actions_[n.first_action + c];
        fmt::format_to(std::back_inserter(out), R"({}{{"action":{},"name":"{}","visits":{},"q":{},"children":[)",
                       c ? "," : "", a.action, json_text(problem_->action_name(a.action)), a.visits, json_number(a.q));
        // Children in the order they were sampled (the list is newest first).
        std::vector<int> children;
        for (int t = a.first_transition; t >= 0; t = nodes_[t].next_sibling) children.push_back(t);
        for (std::size_t k = children.size(); k-- > 0;)
          fmt::format_to(std::back_inserter(out), "{}{}", k + 1 == children.size() ? "" : ",", children[k]);
        out += "]}";
      }
      out += "]}";
    }
    out += "]}";
    return out;
  }

  const Settings& settings() const { return settings_; }

 private:
  struct BeliefNode {
    std::shared_ptr<const FieldBelief> belief;
    double reward = 0.0;     // r of the transition that created this node
    int parent = -1;         // parent belief node (-1 at the root)
    int parent_action = -1;  // index into actions_ (-1 at the root)
    int next_sibling = -1;   // the previous transition of the same action node
    int depth = 0;           // root = 0
    int first_action = -1;   // block in actions_, -1 until first visited
    int action_count = 0;    // feasible actions (size of the block)
    int children = 0;        // action children added so far (the block's prefix)
    long visits = 0;         // N(b)
    signed char terminal = -1;  // -1 unknown, 0 no, 1 yes
  };
  struct ActionNode {
    Action action = no_action;
    long visits = 0;  // N(b,a)
    double q = 0.0;   // running mean of q
    int first_transition = -1;
    int transitions = 0;  // children(b,a)
  };

  static double elapsed_ms(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }
  static std::string json_number(double v) {
    if (std::isfinite(v)) return fmt::format("{}", v);
    return "null";
  }

  static std::string json_text(const std::string& text) {
    std::string out;
    for (char ch : text) {
      if (ch == '"' || ch == '\\') out += '\\';
      if (static_cast<unsigned char>(ch) >= 0x20) out += ch;
    }
    return out;
  }

  void clear_tree() {
    nodes_.clear();
    actions_.clear();
    max_depth_ = 0;
    has_tree_ = false;
  }

  int new_node(std::shared_ptr<const FieldBelief> belief, double reward, int parent, int parent_action, int depth) {
    BeliefNode& n = nodes_.emplace_back();
    n.belief = std::move(belief);
    n.reward = reward;
    n.parent = parent;
    n.parent_action = parent_action;
    n.depth = depth;
    if (depth > max_depth_) max_depth_ = depth;
    return static_cast<int>(nodes_.size()) - 1;
  }

  // First visit: is it terminal, and which actions are feasible (one block in actions_).
  void expand(int node) {
    BeliefNode& n = nodes_[node];
    if (n.terminal >= 0) return;
    n.terminal = n.belief->is_terminal() ? 1 : 0;
    if (n.terminal) return;
    n.belief->actions(feasible_);
    n.first_action = static_cast<int>(actions_.size());
    n.action_count = static_cast<int>(feasible_.size());
    for (Action a : feasible_) actions_.push_back(ActionNode{a});
  }

  double simulate(int node, int d) {
    if (d == 0) return 0.0;
    expand(node);
    BeliefNode* n = &nodes_[node];
    if (n->terminal || n->action_count == 0) return 0.0;

    // Action widening: a feasible action not yet a child, uniformly at random.
    if (n->children < n->action_count &&
        n->children <= settings_.k_action * std::pow(static_cast<double>(n->visits), settings_.alpha_action)) {
      const int j = n->children + rng_.uniform_int(n->action_count - n->children);
      std::swap(actions_[n->first_action + n->children].action, actions_[n->first_action + j].action);
      ++n->children;
    }

    // UCB; an untried child scores +inf and ties go to the earliest added.
    int chosen = -1;
    {
      const double log_n = n->visits > 0 ? std::log(static_cast<double>(n->visits)) : 0.0;
      double best = -std::numeric_limits<double>::infinity();
      for (int c = 0; c < n->children; ++c) {
        const ActionNode& a = actions_[n->first_action + c];
        if (a.visits == 0) {
          chosen = n->first_action + c;
          break;
        }
        const double score = a.q + settings_.exploration * std::sqrt(log_n / static_cast<double>(a.visits));
        if (chosen < 0 || score > best) {
          best = score;
          chosen = n->first_action + c;
        }
      }
    }

    // State widening.
    double q;
    ActionNode* a = &actions_[chosen];
    if (a->transitions <= settings_.k_state * std::pow(static_cast<double>(a->visits), settings_.alpha_state)) {
      BeliefMDP::Transition t = mdp_.step(*n->belief, a->action, rng_, world_);
      const int depth = n->depth + 1;
      const double r = t.reward;
      const int child = new_node(std::move(t.next), r, node, chosen, depth);  // may reallocate nodes_
      a->first_transition = link(child, a->first_transition);
      ++a->transitions;
      const int h = settings_.rollout_depth == Settings::remaining ? d - 1 : settings_.rollout_depth;
      q = r + discount_ * rollout(*nodes_[child].belief, h);
    } else {
      int pick = rng_.uniform_int(a->transitions);
      int child = a->first_transition;
      while (pick-- > 0) child = nodes_[child].next_sibling;
      const double r = nodes_[child].reward;
      q = r + discount_ * simulate(child, d - 1);  // may reallocate both vectors
    }

    n = &nodes_[node];
    a = &actions_[chosen];
    ++n->visits;
    ++a->visits;
    a->q += (q - a->q) / static_cast<double>(a->visits);
    return q;
  }

  int link(int child, int head) {
    nodes_[child].next_sibling = head;
    return child;
  }

  double rollout(const FieldBelief& from, int steps) {
    double value = 0.0;
    double weight = 1.0;
    const FieldBelief* belief = &from;
    std::shared_ptr<const FieldBelief> current;
    for (int i = 0; i < steps; ++i) {
      if (belief->is_terminal()) break;
      const Action action = rollout_->action(RolloutInput{*problem_, nullptr, belief}, rng_);
      if (action == no_action) break;
      BeliefMDP::Transition t = mdp_.step(*belief, action, rng_, world_);
      value += weight * t.reward;
      weight *= discount_;
      current = std::move(t.next);
      belief = current.get();
    }
    return value;
  }

  Action best_root_action() const {
    const BeliefNode& root = nodes_[0];
    Action best_action = no_action;
    double best = -std::numeric_limits<double>::infinity();
    for (int c = 0; c < root.children; ++c) {
      const ActionNode& a = actions_[root.first_action + c];
      if (a.visits == 0) continue;
      if (best_action == no_action || a.q > best) {
        best = a.q;
        best_action = a.action;
      }
    }
    return best_action;
  }

  Settings settings_;
  std::shared_ptr<const FieldProblem> problem_;
  std::shared_ptr<const RolloutPolicy> rollout_;
  BeliefMDP mdp_;
  Rng rng_;
  double discount_ = 1.0;
  const FieldState* world_ = nullptr;

  std::vector<BeliefNode> nodes_;
  std::vector<ActionNode> actions_;
  std::vector<Action> feasible_;
  int max_depth_ = 0;
  long last_iterations_ = 0;
  bool has_tree_ = false;
  int root_location_ = 0;
  double root_total_variance_ = 0.0;
};

}  // namespace aippms::mcts_dpw
