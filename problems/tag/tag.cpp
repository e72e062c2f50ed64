// `tag`: the Tag POMDP of Pineau, Gordon and Thrun (2003), "Point-based value iteration: An anytime
// algorithm for POMDPs", as used in the DESPOT papers (Somani et al. 2013; Ye et al. 2017).
//
// A robot chases an opponent on the 29-cell map of tag_state.hpp. Actions, by id: 0 north, 1 south,
// 2 east, 3 west, 4 tag. All five are feasible in every non-terminal state (the agent does not know its
// cell before its first step, and every particle must allow the same actions).
//   moves: the robot moves one cell; a move into a wall or off the map leaves it where it is. Reward -1.
//   tag:   the robot stays. +10 if the opponent is in the robot's cell, and the state is terminal;
//          otherwise -10.
// Unless the tag succeeds, the opponent then moves, from its cell and the robot's cell before the step
// (both move at once), by the published model (Pineau et al.'s, the same in the DESPOT code): with
// probability 1 - p (p = move_away_probability, 0.8) it stays; the other p is split evenly between the
// two axes. On the x axis: if the robot's column differs from the opponent's, p/2 goes to the one step
// away from the robot; if they share the column, p/4 to each side. The same on the y axis with rows. A
// step into a wall or off the map leaves the opponent where it is (its probability adds to staying). So
// the opponent never decreases its row or column distance to the robot, and never enters the robot's
// cell (see the upper bound). (A uniform choice among the moves that do not decrease the distance, as
// some later codes do, redistributes the blocked moves' probability; we keep the published model.)
// Observation, of the state after the step: the robot's cell and whether the opponent is in it ("seen").
// Discount 0.95.
//
// Initial state, as published (the .pomdp file's start distribution, the DESPOT code's prior): the robot
// and the opponent uniform over the 29 cells, independently (the same cell allowed). The agent learns its
// cell from its first observation, so its first action is chosen without knowing it.
//
// Random draws, in order: initial_state two below(29) (the robot's cell, then the opponent's); step one
// uniform() for the opponent's move (none when the tag succeeds), over the outcomes in the order stay,
// x-axis steps (east before west), y-axis steps (north before south), outcomes that land on the same
// cell merged into the first of them.
//
// Observation likelihood, p(o | s, a, s'): 1 if o names the robot's cell of s' and o.seen says whether the
// opponent of s' is there, 0 otherwise (the observation is a function of the next state).
//
// Reinvigoration (ParticleReinvigoration, when every particle contradicts an observation): the particle
// with the robot in the observed cell; if the opponent was seen, the opponent there too (tagged if the
// action was tag: a failed tag never leaves the opponent in the robot's cell, so seen after tag means the
// tag succeeded); if not seen and the particle's opponent is in the robot's cell, the opponent moved to a
// neighbour of that cell, drawn uniformly (the opponent moves at most one cell per step).
//
// Upper bound (ValueBound, DESPOT's), `upper_bound` = mdp (the default) or shortest_path:
//   shortest_path: U(d) = -(1 - gamma^d) / (1 - gamma) + 10 gamma^d, with d the shortest-path distance
//     between the robot and the opponent (on this map the Manhattan distance: the map is orthogonally
//     convex and the lower block joins every column, which the tests check for every pair). Admissible:
//     (1) the Manhattan distance shrinks by at most one per step. The opponent's step, taken relative to
//     the robot's cell r before the step, never decreases |x_o - x_r| or |y_o - y_r| (it steps away on an
//     axis where they differ, either way where they agree, or stays), so d(r, o') >= d(r, o); the robot
//     moves at most one cell, so d(r', o') >= d(r, o') - 1 >= d(r, o) - 1. (2) A tag pays +10 only at
//     distance 0, so the first success is at some step T >= d; every reward before it is -1 or -10, at
//     most -1. So any run's return is at most g(T) = -(1 - gamma^T) / (1 - gamma) + 10 gamma^T (and a run
//     that never tags returns at most -1 / (1 - gamma) = lim g). g(T + 1) - g(T) = gamma^T (10 gamma - 11)
//     < 0: g decreases, so every run returns at most g(d) = U(d), and so does every policy's expectation.
//     U(d) is attained exactly when the opponent stays put and the robot walks the shortest path and tags.
//   mdp: the optimal value of the fully observed problem (the robot sees the opponent), by value iteration
//     over the 29 x 29 (robot, opponent) pairs to 1e-10. It is the perfect-information value, admissible
//     by the definition of ValueBound, and at most U(d) (by the argument above applied to every policy of
//     the fully observed problem), so it is the tighter of the two.
//
// Preferred actions (domain knowledge for POMCP's prior and the `preferred` rollout), a function of the
// sampled state: tag if the opponent is in the robot's cell, otherwise the moves that shorten the distance
// to the opponent: the greedy chase of the fully observed problem (optimistic as a rollout, like QMDP).
//
// Default policy (DefaultPolicy, the `problem` rollout), `default_policy` = sweep (the default) or
// random_walk. Both read only what the agent has observed: whether a step has been taken (before the first
// one the agent knows neither its own cell nor the opponent's: a uniformly random move), its own cell,
// whether the opponent shares it (then tag), and its last action.
//   sweep: a fixed move per cell, a loop through 26 of the 29 cells that herds the opponent (who never
//     steps towards the robot) into the loop's path: (0,0) north, row 1 east to (5,1), up column 5 to
//     (5,4), east to (7,4), down column 7 to (7,1), east to (9,1), south, row 0 west back to (0,0); the
//     three cells off the loop join it ((6,1) east, (6,2) and (6,3) west). From the uniform start it
//     returns about -6.7 (the tests measure it), near the published optimum, so DESPOT's lower bound
//     starts close to the value.
//   random_walk: the DESPOT code's history-based rollout for Tag: a uniformly random move into an open
//     cell that does not undo the last move (doubling back only at a dead end). About -13.4 from the start.
// Their returns are values of policies the agent can run, so DESPOT's lower bound is a bound.
//
// Suggested settings: exploration = 20, the range of one step's reward (-10 .. 10), as for RockSample;
// rollout `problem` (a `random` rollout tags blindly a fifth of the time at -10 a try, and its returns
// then say more about the rollout than about the node: POMCP at 16384 queries, 50 trials, 5000 particles,
// scored -10.76 +- 1.04 with it, -7.00 +- 0.96 with the sweep, -7.21 +- 0.89 with the preferred chase);
// max_depth = 90, DESPOT's own depth (0.95^90 = 0.01: every chase the planners can see fits); max_steps =
// 200: every reward is at most 10 in size, so the return after step 200 is at most 10 * 0.95^200 / 0.05 <
// 0.01 in size.
//
// Published values (discounted return from the initial belief, discount 0.95): SARSOP -6.03, DESPOT
// -6.26, POMCP -7.14 (the DESPOT papers' tables; quoted, not re-derived here). Measured here (5000
// particles, seed 1, the MDP bound): DESPOT at 20 ms of CPU per step with the sweep, -6.13 +- 0.19 over
// 1000 trials, -6.49 +- 0.43 over the first 200 and -7.66 over the first 50 (seed 1's first worlds are hard
// ones); the sweep alone, played as the policy, -6.97 +- 0.45 on the first 200 (-6.72 +- 0.10 over 4000).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/observation_text.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/settings_descriptors.hpp"
#include "tag_state.hpp"

namespace {

using aippms::Action;
using aippms::tag::cell_at;
using aippms::tag::cell_count;
using aippms::tag::Coord;
using aippms::tag::coordinates;
using aippms::tag::TagObservation;
using aippms::tag::TagState;

enum TagAction : Action { north, south, east, west, tag_action };
constexpr int tag_action_count = 5;
constexpr std::array<const char*, tag_action_count> action_names{"north", "south", "east", "west", "tag"};
constexpr double move_reward = -1.0;
constexpr double tag_reward = 10.0;
constexpr double failed_tag_reward = -10.0;
constexpr double tag_discount = 0.95;
constexpr std::int64_t suggested_depth = 90;
constexpr int suggested_max_steps = 200;

const TagState& as_tag(const aippms::State& state) { return static_cast<const TagState&>(state); }
const TagObservation& as_tag(const aippms::Observation& observation) {
  return static_cast<const TagObservation&>(observation);
}

constexpr bool is_move(Action action) { return action >= north && action <= west; }
constexpr Action opposite(Action move) {
  switch (move) {
    case north: return south;
    case south: return north;
    case east: return west;
    default: return east;
  }
}

// The cell a step in direction `move` leads to from `cell` (the cell itself where a wall is).
int neighbour(int cell, Action move) {
  const Coord c = coordinates(cell);
  const int dx = move == east ? 1 : move == west ? -1 : 0;
  const int dy = move == north ? 1 : move == south ? -1 : 0;
  const int next = cell_at(c.x + dx, c.y + dy);
  return next < 0 ? cell : next;
}

struct TagSettings {
  double move_away_probability = 0.8;
  std::string upper_bound = "mdp";
  std::string default_policy = "sweep";
};

// The opponent's next cell: at most five outcomes (stay, two x steps, two y steps), merged by cell.
struct Outcome {
  std::int8_t cell = 0;
  double probability = 0.0;
};
struct OpponentMoves {
  std::array<Outcome, 5> outcomes{};
  int count = 0;
  void add(int cell, double probability) {
    if (probability <= 0.0) return;
    for (int i = 0; i < count; ++i)
      if (outcomes[i].cell == cell) {
        outcomes[i].probability += probability;
        return;
      }
    outcomes[count++] = {static_cast<std::int8_t>(cell), probability};
  }
};

class TagProblem final : public aippms::Problem,
                         public aippms::ObservationText,
                         public aippms::ParticleReinvigoration,
                         public aippms::ValueBound,
                         public aippms::DefaultPolicy {
 public:
  explicit TagProblem(const TagSettings& settings)
      : settings_(settings), sweep_(settings.default_policy == "sweep") {
    for (int c = 0; c < cell_count; ++c)
      for (Action m = north; m <= west; ++m) next_cell_[c][m] = static_cast<std::int8_t>(neighbour(c, m));
    tabulate_distances();
    tabulate_opponent_moves();
    tabulate_bounds();
  }

  // See the top of this file.
  double upper_bound(const aippms::State& state) const override {
    const auto& s = as_tag(state);
    if (s.tagged) return 0.0;
    return bound_[pair(s.robot, s.opponent)];
  }

  // See the top of this file: only the observed part of the state is read.
  Action default_action(const aippms::State& state, const aippms::RolloutMemory* /*memory*/,
                        aippms::Rng& rng) const override {
    const auto& s = as_tag(state);
    if (!s.observed) return static_cast<Action>(rng.uniform_int(4));
    if (s.robot == s.opponent) return tag_action;  // the last observation said "seen"
    if (sweep_) return sweep_move(s.robot);
    std::array<Action, 4> options{};
    int count = 0;
    for (Action m = north; m <= west; ++m)
      if (next_cell_[s.robot][m] != s.robot && !(is_move(s.last_action) && m == opposite(s.last_action)))
        options[count++] = m;
    if (count == 0)
      for (Action m = north; m <= west; ++m)
        if (next_cell_[s.robot][m] != s.robot) options[count++] = m;
    return options[rng.uniform_int(count)];
  }

  std::unique_ptr<aippms::State> initial_state(aippms::Rng& rng) const override {
    auto state = std::make_unique<TagState>();
    state->robot = static_cast<std::int8_t>(rng.uniform_int(cell_count));
    state->opponent = static_cast<std::int8_t>(rng.uniform_int(cell_count));
    return state;
  }

  void actions(const aippms::State& state, std::vector<Action>& out) const override {
    out.clear();
    if (as_tag(state).tagged) return;
    out.insert(out.end(), {north, south, east, west, tag_action});
  }

  double step(aippms::State& state, Action action, aippms::Rng& rng, aippms::Observation& observation) const override {
    auto& s = static_cast<TagState&>(state);
    auto& o = static_cast<TagObservation&>(observation);
    if (s.tagged) throw aippms::Error("tag: step from a terminal state");
    if (action < north || action > tag_action) throw aippms::Error(fmt::format("tag: no action {}", action));
    s.observed = true;
    s.last_action = static_cast<std::int8_t>(action);
    double reward = move_reward;
    if (action == tag_action) {
      if (s.robot == s.opponent) {
        s.tagged = true;
        o.robot = s.robot;
        o.seen = true;
        return tag_reward;
      }
      reward = failed_tag_reward;
    }
    const OpponentMoves& moves = opponent_moves_[pair(s.robot, s.opponent)];
    const double u = rng.uniform();
    double cumulative = 0.0;
    int next = moves.outcomes[moves.count - 1].cell;  // the last outcome takes any rounding
    for (int i = 0; i + 1 < moves.count; ++i) {
      cumulative += moves.outcomes[i].probability;
      if (u < cumulative) {
        next = moves.outcomes[i].cell;
        break;
      }
    }
    if (is_move(action)) s.robot = next_cell_[s.robot][action];
    s.opponent = static_cast<std::int8_t>(next);
    o.robot = s.robot;
    o.seen = s.robot == s.opponent;
    return reward;
  }

  std::unique_ptr<aippms::Observation> make_observation() const override {
    return std::make_unique<TagObservation>();
  }

  bool is_terminal(const aippms::State& state) const override { return as_tag(state).tagged; }

  double discount() const override { return tag_discount; }

  double observation_likelihood(const aippms::State& /*state*/, Action action, const aippms::State& next_state,
                                const aippms::Observation& observation) const override {
    if (action < north || action > tag_action) throw aippms::Error(fmt::format("tag: no action {}", action));
    const auto& s = as_tag(next_state);
    const auto& o = as_tag(observation);
    return o.robot == s.robot && o.seen == (s.robot == s.opponent) ? 1.0 : 0.0;
  }

  int action_count() const override { return tag_action_count; }

  std::string action_name(Action action) const override {
    if (action < north || action > tag_action) throw aippms::Error(fmt::format("tag: no action {}", action));
    return action_names[action];
  }

  // See the top of this file.
  void preferred_actions(const aippms::State& state, std::vector<Action>& out) const override {
    out.clear();
    const auto& s = as_tag(state);
    if (s.tagged) return;
    if (s.robot == s.opponent) {
      out.push_back(tag_action);
      return;
    }
    const int here = distance(s.robot, s.opponent);
    for (Action m = north; m <= west; ++m)
      if (distance(next_cell_[s.robot][m], s.opponent) < here) out.push_back(m);
  }

  // See the top of this file.
  std::unique_ptr<aippms::State> consistent_state(const aippms::State& particle, Action action,
                                                  const aippms::Observation& observation,
                                                  aippms::Rng& rng) const override {
    const auto& o = as_tag(observation);
    if (o.robot < 0 || o.robot >= cell_count) return nullptr;
    auto state = std::make_unique<TagState>(as_tag(particle));
    state->robot = o.robot;
    state->observed = true;
    state->last_action = static_cast<std::int8_t>(action);
    if (o.seen) {
      state->opponent = o.robot;
      state->tagged = action == tag_action;
      return state;
    }
    state->tagged = false;
    if (state->opponent == state->robot) {
      std::array<int, 4> around{};
      int count = 0;
      for (Action m = north; m <= west; ++m)
        if (next_cell_[o.robot][m] != o.robot) around[count++] = next_cell_[o.robot][m];
      state->opponent = static_cast<std::int8_t>(around[rng.uniform_int(count)]);
    }
    return state;
  }

  // As JSON: an observation {"robot": [x, y], "seen": bool}; a state {"robot": [x, y], "opponent": [x, y],
  // "tagged", "observed", "last_action": name or null}.
  nlohmann::json observation_to_json(const aippms::Observation& observation) const override {
    const auto& o = as_tag(observation);
    const Coord c = coordinates(o.robot);
    return {{"robot", {c.x, c.y}}, {"seen", o.seen}};
  }
  void observation_from_json(const nlohmann::json& text, const aippms::State& /*state*/, Action /*action*/,
                             aippms::Observation& out) const override {
    const auto shape = [&] {
      return aippms::UsageError(fmt::format(
          "a tag observation is {{\"robot\": [x, y] (a cell of the map), \"seen\": true or false}}, not {}",
          text.dump()));
    };
    if (!text.is_object() || text.size() != 2 || !text.contains("robot") || !text.contains("seen")) throw shape();
    const auto& robot = text.at("robot");
    const auto& seen = text.at("seen");
    if (!seen.is_boolean() || !robot.is_array() || robot.size() != 2 || !robot[0].is_number_integer() ||
        !robot[1].is_number_integer())
      throw shape();
    const std::int64_t x = robot[0].get<std::int64_t>(), y = robot[1].get<std::int64_t>();
    const int cell = x < 0 || y < 0 || x > 100 || y > 100 ? -1 : cell_at(static_cast<int>(x), static_cast<int>(y));
    if (cell < 0) throw shape();
    auto& o = static_cast<TagObservation&>(out);
    o.robot = static_cast<std::int8_t>(cell);
    o.seen = seen.get<bool>();
  }
  nlohmann::json state_to_json(const aippms::State& state) const override {
    const auto& s = as_tag(state);
    const Coord r = coordinates(s.robot), p = coordinates(s.opponent);
    nlohmann::json last = nullptr;
    if (s.last_action >= 0) last = action_names[s.last_action];
    return {{"robot", {r.x, r.y}},     {"opponent", {p.x, p.y}},  {"tagged", s.tagged},
            {"observed", s.observed}, {"last_action", std::move(last)}};
  }

  std::string name() const override { return "tag"; }

 private:
  static std::size_t pair(int robot, int opponent) {
    return static_cast<std::size_t>(robot) * cell_count + static_cast<std::size_t>(opponent);
  }
  int distance(int a, int b) const { return distance_[pair(a, b)]; }

  // The sweep's move in each cell (see the top of this file).
  static Action sweep_move(int cell) {
    const Coord c = coordinates(cell);
    if (c.y == 0) return c.x == 0 ? north : west;
    if (c.y == 1) {
      if (c.x == 5) return north;
      return c.x == 9 ? south : east;
    }
    if (c.x == 5) return c.y == 4 ? east : north;
    if (c.x == 6) return c.y == 4 ? east : west;
    return south;
  }

  // Breadth-first search from every cell.
  void tabulate_distances() {
    distance_.assign(static_cast<std::size_t>(cell_count) * cell_count, -1);
    for (int from = 0; from < cell_count; ++from) {
      std::vector<int> queue{from};
      distance_[pair(from, from)] = 0;
      for (std::size_t i = 0; i < queue.size(); ++i)
        for (Action m = north; m <= west; ++m) {
          const int next = next_cell_[queue[i]][m];
          if (distance_[pair(from, next)] >= 0) continue;
          distance_[pair(from, next)] = distance_[pair(from, queue[i])] + 1;
          queue.push_back(next);
        }
    }
  }

  // The published opponent model (see the top of this file), from the robot's cell before the step.
  void tabulate_opponent_moves() {
    const double p = settings_.move_away_probability;
    opponent_moves_.assign(static_cast<std::size_t>(cell_count) * cell_count, OpponentMoves{});
    for (int robot = 0; robot < cell_count; ++robot)
      for (int opponent = 0; opponent < cell_count; ++opponent) {
        OpponentMoves& moves = opponent_moves_[pair(robot, opponent)];
        const Coord r = coordinates(robot), o = coordinates(opponent);
        moves.add(opponent, 1.0 - p);
        if (o.x == r.x) {
          moves.add(neighbour(opponent, east), p / 4);
          moves.add(neighbour(opponent, west), p / 4);
        } else {
          moves.add(neighbour(opponent, o.x > r.x ? east : west), p / 2);
        }
        if (o.y == r.y) {
          moves.add(neighbour(opponent, north), p / 4);
          moves.add(neighbour(opponent, south), p / 4);
        } else {
          moves.add(neighbour(opponent, o.y > r.y ? north : south), p / 2);
        }
      }
  }

  void tabulate_bounds() {
    const std::size_t pairs = static_cast<std::size_t>(cell_count) * cell_count;
    bound_.assign(pairs, 0.0);
    if (settings_.upper_bound == "shortest_path") {
      for (std::size_t i = 0; i < pairs; ++i) {
        const double gd = std::pow(tag_discount, distance_[i]);
        bound_[i] = move_reward * (1.0 - gd) / (1.0 - tag_discount) + tag_reward * gd;
      }
      return;
    }
    // Value iteration of the fully observed problem (Gauss-Seidel sweeps), from 0.
    for (int sweep = 0; sweep < 100000; ++sweep) {
      double change = 0.0;
      for (int robot = 0; robot < cell_count; ++robot)
        for (int opponent = 0; opponent < cell_count; ++opponent) {
          const OpponentMoves& moves = opponent_moves_[pair(robot, opponent)];
          double best = robot == opponent ? tag_reward : -1e300;
          for (Action a = north; a <= tag_action; ++a) {
            if (a == tag_action && robot == opponent) continue;
            const int next_robot = a == tag_action ? robot : next_cell_[robot][a];
            double expected = 0.0;
            for (int i = 0; i < moves.count; ++i)
              expected += moves.outcomes[i].probability * bound_[pair(next_robot, moves.outcomes[i].cell)];
            best = std::max(best, (a == tag_action ? failed_tag_reward : move_reward) + tag_discount * expected);
          }
          double& value = bound_[pair(robot, opponent)];
          change = std::max(change, std::abs(best - value));
          value = best;
        }
      if (change < 1e-10) break;
    }
  }

  TagSettings settings_;
  bool sweep_;
  std::array<std::array<std::int8_t, 4>, cell_count> next_cell_{};  // per cell and move: the cell reached
  std::vector<int> distance_;                                        // shortest-path distance per pair
  std::vector<OpponentMoves> opponent_moves_;  // per (robot, opponent): the opponent's next cell
  std::vector<double> bound_;                  // the upper bound per (robot, opponent), not tagged
};

// The parameters, each bound to its field of TagSettings (core/settings_schema.hpp).
void bind_parameters(aippms::SettingsSchema<TagSettings>& s) {
  s.bind_probability("move_away_probability", &TagSettings::move_away_probability,
                     "p: the opponent steps away from the robot with probability p (p/2 per axis), else stays");
  s.bind_choice("upper_bound", &TagSettings::upper_bound, {"mdp", "shortest_path"},
                "the ValueBound (DESPOT's upper bound): mdp = the fully observed problem's optimal "
                "value; shortest_path = walk the shortest path to a standing opponent and tag");
  s.bind_choice("default_policy", &TagSettings::default_policy, {"sweep", "random_walk"},
                "the DefaultPolicy (the `problem` rollout, DESPOT's lower bound): sweep = a fixed loop "
                "that herds the opponent; random_walk = random moves that do not double back; both tag "
                "when the opponent is seen");
}

aippms::PluginDescriptor describe() {
  auto d = aippms::problem_descriptor(
      "tag",
      "Tag (Pineau, Gordon, Thrun 2003): chase an opponent that runs away on a 29-cell map, seeing it only in "
      "the robot's cell; move -1, tag +10 on it, -10 elsewhere",
      bind_parameters,
      [](const TagSettings& s, std::uint64_t /*instance_seed*/) { return std::make_shared<TagProblem>(s); },
      aippms::ProblemTraits{.observation_equality = true});
  d.suggest = [](const aippms::ParamValues& /*values*/) {
    return aippms::tree_search_suggestions(suggested_depth, "problem", tag_reward - failed_tag_reward,
                                           suggested_max_steps);
  };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
