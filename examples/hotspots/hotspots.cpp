// `hotspots`: the smallest complete field problem, as an out-of-tree plugin written against the installed
// aippms headers only. It writes the eight functions every field problem has and nothing optional.
//
// An agent walks an n x n grid (four-connected, unit steps) from the bottom-left to the top-right corner
// within a budget. The hidden field is a few smooth bumps of heat; entering a location earns its heat the
// first time, and the agent reads it there with Gaussian noise.
//   state        the agent (location, budget spent, steps, the locations visited) and the field.
//   actions      up, down, left, right; feasible if the move stays on the grid and the goal is still
//                reachable within the budget from where it leads (FieldProblem::feasible).
//   reward       the field's value at the location entered, the first time it is entered (0 after).
//   observation  the new location and one reading of its value, Gaussian with variance `noise`.
//   field        `bumps` Gaussian bumps of height 1 and width 1.5 at uniformly random centres, summed.
//   the end      no feasible action remains (FieldProblem's default), which happens at the goal once the
//                budget is spent, or earlier when every move would strand the agent.
//
// With nothing optional written it runs with the field belief that needs only a field problem (gp) and
// the solvers that need nothing more (pomcp; clairvoyant with --planner-model oracle). mcts_dpw is
// refused until the problem also derives from aippms::BeliefMdpModel, the discrete belief until it
// derives from aippms::DiscreteField, pomcpow until it defines observation_likelihood (docs/plugins.md).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <aippms/core/descriptors.hpp>
#include <aippms/core/error.hpp>
#include <aippms/core/field.hpp>
#include <aippms/core/plugin.hpp>

namespace {

using aippms::Action;

constexpr int move_count = 4;
constexpr int dx[move_count] = {0, 0, -1, 1};
constexpr int dy[move_count] = {1, -1, 0, 0};
const char* const move_names[move_count] = {"up", "down", "left", "right"};

class Hotspots final : public aippms::FieldProblem {
 public:
  Hotspots(int n, double budget, int bumps, double noise)
      // Cell (x, y) is vertex (y-1)*n + (x-1) (location_graph.hpp): the start (1,1) is 0, the goal (n,n) n*n-1.
      : FieldProblem(aippms::LocationGraph::grid(n, aippms::GridConnectivity::four), 0, n * n - 1, budget,
                     aippms::BudgetRule::inclusive),
        n_(n), bumps_(bumps), noise_(noise) {}

  // 1. A world: the agent at the start, a field of random bumps.
  std::unique_ptr<aippms::State> initial_state(aippms::Rng& rng) const override {
    auto state = std::make_unique<aippms::FieldState>();
    state->agent = initial_agent();
    state->field.assign(static_cast<std::size_t>(graph().size()), 0.0);
    for (int b = 0; b < bumps_; ++b) {
      const double cx = rng.uniform(1.0, n_), cy = rng.uniform(1.0, n_);
      for (int v = 0; v < graph().size(); ++v) {
        const aippms::Point2 p = graph().coordinates(v);
        state->field[v] += std::exp(-((p.x - cx) * (p.x - cx) + (p.y - cy) * (p.y - cy)) / (2 * 1.5 * 1.5));
      }
    }
    return state;
  }

  // 2. One step of the world: the reward, the reading, and the agent moved by advance().
  double step(aippms::State& state, Action action, aippms::Rng& rng, aippms::Observation& observation) const override {
    auto& world = aippms::as_field_state(state);
    auto& seen = aippms::as_field_observation(observation);
    const int next = neighbour(world.agent.location, action);
    if (next < 0) throw aippms::Error("hotspots: move " + action_name(action) + " leaves the grid");
    const double reward = visited(world.agent, next) ? 0.0 : world.field[next];
    seen.location = next;
    seen.measurements.assign(1, aippms::Measurement::point(next, world.field[next] + std::sqrt(noise_) * rng.normal(),
                                                           aippms::SensorNoise::gaussian(noise_)));
    advance(world.agent, action, seen);
    return reward;
  }

  // 3-5. Names and counts.
  int action_count() const override { return move_count; }
  std::string action_name(Action action) const override {
    if (action < 0 || action >= move_count) throw aippms::Error("hotspots: no action " + std::to_string(action));
    return move_names[action];
  }
  std::string name() const override { return "hotspots"; }

  // 6. The moves that stay on the grid and keep the goal within the budget.
  void feasible_actions(const aippms::AgentState& agent, std::vector<Action>& out) const override {
    out.clear();
    for (Action a = 0; a < move_count; ++a) {
      const int next = neighbour(agent.location, a);
      if (next >= 0 && feasible(agent, 1.0, next)) out.push_back(a);
    }
  }

  // 7. Every move costs one unit of budget.
  double action_cost(const aippms::AgentState& /*agent*/, Action /*action*/) const override { return 1.0; }

  // 8. The agent's transition, the only place it moves. The visited set is shared and immutable, so a
  // copy of an agent copies a pointer; a move makes a new set.
  void advance(aippms::AgentState& agent, Action action, const aippms::FieldObservation& observation) const override {
    auto now = std::make_shared<std::vector<bool>>(static_cast<std::size_t>(graph().size()), false);
    if (const auto* before = static_cast<const std::vector<bool>*>(agent.problem_part.get())) *now = *before;
    (*now)[static_cast<std::size_t>(agent.location)] = true;
    agent.location = observation.location >= 0 ? observation.location : neighbour(agent.location, action);
    (*now)[static_cast<std::size_t>(agent.location)] = true;
    agent.spent += 1.0;
    agent.steps += 1;
    agent.problem_part = std::move(now);
  }

 private:
  int neighbour(int location, Action action) const {
    const aippms::Point2 p = graph().coordinates(location);
    // vertex_at is -1 off the grid.
    return graph().vertex_at(static_cast<int>(std::lround(p.x)) + dx[action], static_cast<int>(std::lround(p.y)) + dy[action]);
  }
  bool visited(const aippms::AgentState& agent, int location) const {
    if (location == start()) return true;
    const auto* set = static_cast<const std::vector<bool>*>(agent.problem_part.get());
    return set != nullptr && (*set)[static_cast<std::size_t>(location)];
  }

  int n_, bumps_;
  double noise_;
};

aippms::PluginDescriptor describe() {
  using aippms::ParamSpec;
  aippms::PluginDescriptor d = aippms::problem_descriptor(
      "hotspots", "collect a smooth field's heat on a grid walk to the far corner (the smallest field problem)",
      {ParamSpec::integer("size", 5, "the grid's side n").at_least(2).at_most(100),
       ParamSpec::real("budget", 12.0, "moves the walk may take").at_least(0.0),
       ParamSpec::integer("bumps", 3, "bumps of heat in the field").at_least(0).at_most(1000),
       ParamSpec::real("noise", 0.01, "variance of a reading").at_least(1e-9)},
      [](const aippms::ParamValues& values, std::uint64_t /*instance_seed*/) {
        return std::make_shared<Hotspots>(static_cast<int>(values.integer("size")), values.real("budget"),
                                          static_cast<int>(values.integer("bumps")), values.real("noise"));
      });
  // An episode is at most `budget` moves long: search that deep, and stop there.
  d.suggest = [](const aippms::ParamValues& values) {
    aippms::ProblemSuggestions suggestions;
    const auto moves = static_cast<std::int64_t>(values.real("budget"));
    suggestions.settings.emplace_back("max_depth", std::max<std::int64_t>(moves, 1));
    suggestions.max_steps = static_cast<int>(std::max<std::int64_t>(moves, 1));
    return suggestions;
  };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
