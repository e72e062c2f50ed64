// `clairvoyant`: plans with the true world (an oracle, for the bound on what any planner can collect).
//
// It is refused unless the run hands the planner the true world (planner_model = oracle), so every
// trial it plays is recorded as an oracle trial. At each step:
//   - if the problem provides PerfectInformation::perfect_information_plan (rover, isrs), it follows that plan: an
//     open-loop action sequence from the world, which it replays on a copy of the world to check that
//     every action is feasible and that the rewards sum to the plan's value (a mismatch is an Error). The
//     plan is kept while the world stays on it, so it is computed once per trial;
//   - otherwise it searches the fully observed problem from the world: UCT with progressive widening
//     over sampled next states (closed-loop: each tree node holds a state), `iterations` simulations,
//     random rollouts of `rollout_steps` (at most `search_horizon` steps in all). Its value is a lower bound.
// Step statistics (trials.jsonl `planner_values`): `bound_value` the plan's value from this step (or the
// searched root value), `bound_upper` the problem's upper bound (absent for a search), `exact` 1 when the
// plan is proved optimal (value == upper bound), else 0.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/settings_schema.hpp"
#include "aippms/search/solver_support.hpp"
#include "aippms/core/stop.hpp"

namespace {

using namespace aippms;

struct Settings {
  long iterations = 2000;
  int horizon = 200;
  int rollout_steps = 200;  // random rollout length valuing a new node (0: no rollout)
  double exploration = 10.0;
  // Its simulations are one step deep each as the estimates count them (it has no depth parameter).
  SearchEffort effort() const { return {static_cast<double>(iterations), 1.0}; }
};

class ClairvoyantPlanner final : public Planner {
 public:
  ClairvoyantPlanner(Settings settings, std::shared_ptr<const Problem> problem, std::uint64_t seed)
      : settings_(settings), problem_(std::move(problem)), rng_(seed) {}

  Plan plan(const Belief& belief, const State* world) override {
    const auto started = std::chrono::steady_clock::now();
    if (!world)
      throw UsageError("clairvoyant: it plans with the true world, and this run does not give it (planner_model = "
                       "oracle)");
    if (belief.is_terminal() || problem_->is_terminal(*world))
      throw Error("clairvoyant: called on a terminal belief (no feasible action remains)");
    Plan result;
    if (follows_plan(*world) || make_plan(*world)) {
      result.action = plan_->actions[next_];
      result.statistics.iterations = 1;
      result.statistics.values = {{"bound_value", values_[next_]},
                                  {"bound_upper", upper_[next_]},
                                  {"exact", values_[next_] >= upper_[next_] - 1e-9 ? 1.0 : 0.0}};
      ++next_;
    } else {
      result = search(*world);
    }
    result.statistics.wall_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
    return result;
  }

 private:
  // The world is where the kept plan says it is after next_ actions (field problems: the agent part).
  bool follows_plan(const State& world) const {
    if (!plan_ || next_ >= plan_->actions.size()) return false;
    const auto* field = dynamic_cast<const FieldState*>(&world);
    if (!field) return false;
    const AgentState& a = field->agent;
    const AgentState& b = agents_[next_];
    return a.steps == b.steps && a.location == b.location && std::abs(a.spent - b.spent) <= 1e-9 &&
           field->field == fields_[next_];
  }

  // Asks the problem for its plan and replays it on a copy of the world; false if it has none.
  bool make_plan(const State& world) {
    const auto* perfect = problem_interface<PerfectInformation>(*problem_);
    plan_ = perfect ? perfect->perfect_information_plan(world) : std::nullopt;
    next_ = 0;
    if (!plan_) return false;
    if (plan_->actions.empty()) throw Error(fmt::format("clairvoyant: problem '{}' returned an empty plan from a "
                                                        "non-terminal state", problem_->name()));
    agents_.clear();
    fields_.clear();
    values_.clear();
    upper_.clear();
    std::unique_ptr<State> s = world.clone();
    auto o = problem_->make_observation();
    Rng replay(0);
    std::vector<Action> feasible;
    std::vector<double> rewards;
    for (Action a : plan_->actions) {
      problem_->actions(*s, feasible);
      if (std::find(feasible.begin(), feasible.end(), a) == feasible.end())
        throw Error(fmt::format("clairvoyant: problem '{}' planned action {} where it is not feasible",
                                problem_->name(), problem_->action_name(a)));
      if (const auto* field = dynamic_cast<const FieldState*>(s.get())) {
        agents_.push_back(field->agent);
        fields_.push_back(field->field);
      }
      rewards.push_back(problem_->step(*s, a, replay, *o));
    }
    double total = 0.0;
    for (double r : rewards) total += r;
    if (std::abs(total - plan_->value) > 1e-6)
      throw Error(fmt::format("clairvoyant: problem '{}' said its plan collects {}, and replaying it collects {}",
                              problem_->name(), plan_->value, total));
    // From step i on the plan collects the rewards from i; the bound from there is the problem's bound
    // less what the plan has collected before i.
    double before = 0.0;
    for (double r : rewards) {
      values_.push_back(total - before);
      upper_.push_back(plan_->upper_bound - before);
      before += r;
    }
    return true;
  }

  // UCT with progressive widening over sampled next states on the fully observed problem from `world`:
  // every tree node holds a state; an action keeps up to 1 + sqrt(N(s,a)) sampled successors (with
  // their rewards), a new one valued by a random rollout to the end, an old one searched further. So the
  // tree is closed-loop: after a random transition the search knows where it is, as the agent will.
  struct Child {
    int node = -1;
    double reward = 0.0;
  };
  struct Edge {
    Action action = no_action;
    long count = 0;
    double value = 0.0;
    std::vector<Child> children = {};
  };
  struct Node {
    std::unique_ptr<State> state;
    std::vector<Edge> edges;
    long visits = 0;
    int depth = 0;
  };

  int make_node(std::unique_ptr<State> state, int depth) {
    Node n;
    std::vector<Action> actions;
    if (!problem_->is_terminal(*state)) problem_->actions(*state, actions);
    for (Action a : actions) n.edges.push_back(Edge{.action = a});
    n.state = std::move(state);
    n.depth = depth;
    nodes_.push_back(std::move(n));
    return static_cast<int>(nodes_.size()) - 1;
  }

  double rollout(State& s, int depth) {
    auto o = problem_->make_observation();
    std::vector<Action> feasible;
    double total = 0.0, weight = 1.0;
    for (int d = depth; d < settings_.horizon && d < depth + settings_.rollout_steps && !problem_->is_terminal(s); ++d) {
      problem_->actions(s, feasible);
      if (feasible.empty()) break;
      total += weight * problem_->step(s, feasible[rng_.below(feasible.size())], rng_, *o);
      weight *= problem_->discount();
    }
    return total;
  }

  double simulate(int node, int& max_depth) {
    if (nodes_[node].edges.empty() || nodes_[node].depth >= settings_.horizon) return 0.0;
    max_depth = std::max(max_depth, nodes_[node].depth);
    std::size_t pick = 0;
    {
      const Node& n = nodes_[node];
      double best = -std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < n.edges.size(); ++i) {
        const Edge& e = n.edges[i];
        if (e.count == 0) {
          pick = i;
          break;
        }
        const double score = e.value + settings_.exploration * std::sqrt(std::log(static_cast<double>(n.visits)) /
                                                                          static_cast<double>(e.count));
        if (score > best) {
          best = score;
          pick = i;
        }
      }
    }
    double q;
    const Edge& e = nodes_[node].edges[pick];
    if (static_cast<double>(e.children.size()) <= std::sqrt(static_cast<double>(e.count))) {
      std::unique_ptr<State> next = nodes_[node].state->clone();
      auto o = problem_->make_observation();
      const double r = problem_->step(*next, e.action, rng_, *o);
      std::unique_ptr<State> copy = next->clone();
      const int depth = nodes_[node].depth + 1;
      const int child = make_node(std::move(next), depth);  // may reallocate nodes_
      nodes_[node].edges[pick].children.push_back({child, r});
      q = r + problem_->discount() * rollout(*copy, depth);
    } else {
      const Child c = e.children[rng_.below(e.children.size())];
      q = c.reward + problem_->discount() * simulate(c.node, max_depth);
    }
    Node& n = nodes_[node];
    Edge& edge = n.edges[pick];
    ++n.visits;
    ++edge.count;
    edge.value += (q - edge.value) / static_cast<double>(edge.count);
    return q;
  }

  Plan search(const State& world) {
    nodes_.clear();
    make_node(world.clone(), 0);
    long iterations = 0;
    int max_depth = 0;
    for (; iterations < settings_.iterations && !stop_requested(); ++iterations) simulate(0, max_depth);
    const Node& root = nodes_[0];
    std::size_t best = 0;
    for (std::size_t i = 1; i < root.edges.size(); ++i)
      if (root.edges[i].count > 0 && (root.edges[best].count == 0 || root.edges[i].value > root.edges[best].value))
        best = i;
    Plan result;
    result.action = root.edges[best].action;
    result.statistics.iterations = std::max<long>(iterations, 1);
    result.statistics.nodes = static_cast<long>(nodes_.size());
    result.statistics.max_depth = max_depth;
    result.statistics.values = {{"bound_value", root.edges[best].value}, {"exact", 0.0}};
    for (const Edge& e : root.edges)
      result.statistics.values.emplace_back("q_" + problem_->action_name(e.action), e.value);
    return result;
  }

  Settings settings_;
  std::shared_ptr<const Problem> problem_;
  Rng rng_;
  std::optional<PerfectInformationPlan> plan_;
  std::size_t next_ = 0;
  std::vector<AgentState> agents_;          // the agent before each planned action (field problems)
  std::vector<std::vector<double>> fields_;  // the field before each planned action (field problems)
  std::vector<double> values_, upper_;      // what the plan collects from each step on, and the bound
  std::vector<Node> nodes_;
};

// The parameters, each bound to its field of Settings (core/settings_schema.hpp).
void bind_parameters(SettingsSchema<Settings>& s) {
  s.bind("iterations", &Settings::iterations,
         "simulations per step of the search used when the problem has no perfect-information plan")
      .at_least(1);
  s.bind("search_horizon", &Settings::horizon, "search: steps a simulation may take from the root, rollout included")
      .at_least(1)
      .at_most(100000);
  s.bind("exploration", &Settings::exploration, "search: UCB constant").at_least(0.0);
  s.bind("rollout_steps", &Settings::rollout_steps,
         "search: length of the random rollout that values a new node (0: none, the tree alone)")
      .at_least(0)
      .at_most(100000);
}

PluginDescriptor describe() {
  return planner_descriptor<ClairvoyantPlanner>(
      "clairvoyant",
      "oracle: plans with the true world (only with planner_model = oracle); the problem's "
      "exact perfect-information plan where it has one (rover, isrs), else a search on the "
      "fully observed problem (a lower bound)",
      bind_parameters, Requirements{.world = true});
}

}  // namespace

AIPPMS_PLUGIN(describe)
