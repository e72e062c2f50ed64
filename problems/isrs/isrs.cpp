// `isrs`: Information Search RockSample (Ott, Balaban, Kochenderfer, ICRA 2023), as this header says.
//
// An n x n grid, 4-connected, every edge cost 1; cell (x, y) (1-based, (1,1) bottom-left) is vertex
// (y-1)*n + (x-1), the numbering of LocationGraph::grid. The agent starts at (1,1) and must return there
// within the budget (inclusive rule: spent + cost + dist(next, start) <= B). k rocks lie on distinct cells
// other than (1,1), each good or bad; b beacons lie on distinct cells that hold no rock (a beacon may be
// at (1,1)). Entering a good rock's cell pays +10 and the rock becomes bad; entering a bad rock's cell
// pays -10. At a beacon the agent may sense every rock with the near or the far sensor: the reading of
// rock i is right with probability p_i = 0.5 * (1 + 2^(-4 d_i / efficiency)), d_i the Euclidean distance
// from the agent's cell to the rock.
//
// The field (one value per location) is the rock "goodness": 1 at a good rock, 0 at a bad rock and at
// every cell without a rock. A state sampled from a belief may also hold 0.5 at a rock cell ("no rock
// there", see field_from_sample): entering it pays 0, sensing it reads a fair coin.
//
// Instance (from the instance seed, Rng(instance_seed)), in this draw order:
//   rocks:   the candidates are every vertex except the start, in increasing order; a partial Fisher-Yates
//            shuffle picks k of them (for i = 0..k-1: j = i + below(m - i), swap c[i] and c[j], take c[i]);
//   beacons: the candidates are every vertex without a rock (the start included), in increasing order;
//            the same partial shuffle picks b of them.
// Both lists are then kept in increasing vertex order: initial_state draws the goodness of the rocks in
// that order (one Bernoulli(good_probability) each), and a sensing observation lists the rocks in that
// order (one uniform draw each).
//
// Actions are ids 0..5: up, down, left, right, sense_near, sense_far.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/plugin.hpp"

namespace {

using aippms::Action;

enum IsrsAction : Action { up, down, left, right, sense_near, sense_far };
constexpr int move_count = 4;
constexpr int isrs_action_count = 6;
constexpr std::array<const char*, isrs_action_count> action_names{"up",   "down",       "left",
                                                                  "right", "sense_near", "sense_far"};
constexpr std::array<int, move_count> move_dx{0, 0, -1, 1};
constexpr std::array<int, move_count> move_dy{1, -1, 0, 0};
constexpr double move_cost = 1.0;  // every edge of the grid
constexpr double good_reward = 10.0;
constexpr double bad_reward = -10.0;
// A value sampled from a belief between these thresholds means "no rock there".
constexpr double good_threshold = 0.6;
constexpr double bad_threshold = 0.4;
// Sensor ids (Measurement::sensor): the near and far sensors are 0 and 1; entering a rock cell reads it.
constexpr int entry_sensor = 2;
constexpr double no_rock_value = 0.5;
// perfect_information_plan's Held-Karp keeps 2^rocks x rocks entries.
constexpr int max_exact_rocks = 16;
// perfect_information_action_values (hindsight) and plans at PlanEffort::fast (posterior_rollout), many
// calls per step, stop Held-Karp earlier.
constexpr int hindsight_exact_rocks = 10;
// A tour may enter this many bad rocks in all (-10 each), e.g. the rock that walls in the start, twice.
constexpr int max_tour_entries = 2;

// What a field value at a rock cell says about the rock. The world holds 0 or 1; a belief-sampled state
// may hold 0.5 (no rock); anything else (NaN: a location nobody sampled) counts as no rock.
enum class Rock { bad, good, none };
Rock rock_state(double value) {
  if (value > 0.75) return Rock::good;
  if (value < 0.25) return Rock::bad;
  return Rock::none;
}

bool is_sense(Action action) { return action == sense_near || action == sense_far; }
bool is_move(Action action) { return action >= up && action <= right; }

struct IsrsSettings {
  int size = 10;
  int rocks = 10;
  int beacons = 10;
  double good_probability = 0.5;
  double budget = 100.0;
  double info_weight = 0.6;
  double near_cost = 0.5;
  double near_efficiency = 2.5;
  double far_cost = 2.0;
  double far_efficiency = 10.0;
};

// Picks `count` of `candidates` (in increasing order) by a partial Fisher-Yates shuffle; returns them sorted.
std::vector<int> pick(std::vector<int> candidates, int count, aippms::Rng& rng) {
  const std::size_t m = candidates.size();
  for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) {
    const std::size_t j = i + static_cast<std::size_t>(rng.below(m - i));
    std::swap(candidates[i], candidates[j]);
  }
  candidates.resize(static_cast<std::size_t>(count));
  std::sort(candidates.begin(), candidates.end());
  return candidates;
}

class IsrsProblem final : public aippms::FieldProblem {
 public:
  IsrsProblem(const IsrsSettings& s, std::uint64_t instance_seed)
      : FieldProblem(aippms::LocationGraph::grid(s.size, aippms::GridConnectivity::four), 0, 0, s.budget,
                     aippms::BudgetRule::inclusive),
        n_(s.size),
        good_probability_(s.good_probability),
        info_weight_(s.info_weight),
        cost_{s.near_cost, s.far_cost},
        efficiency_{s.near_efficiency, s.far_efficiency} {
    const int cells = n_ * n_;  // the create function checked that the rocks and beacons fit
    next_.assign(static_cast<std::size_t>(cells) * move_count, -1);
    for (int v = 0; v < cells; ++v) {
      const int x = v % n_ + 1, y = v / n_ + 1;
      for (int m = 0; m < move_count; ++m) next_[v * move_count + m] = graph().vertex_at(x + move_dx[m], y + move_dy[m]);
    }
    cheapest_start_edge_ = std::numeric_limits<double>::infinity();
    for (const auto& e : graph().neighbours(start())) cheapest_start_edge_ = std::min(cheapest_start_edge_, e.cost);

    // The instance (see the draw order at the top of this file).
    aippms::Rng rng(instance_seed);
    std::vector<int> candidates;
    candidates.reserve(static_cast<std::size_t>(cells));
    for (int v = 0; v < cells; ++v)
      if (v != start()) candidates.push_back(v);
    rocks_ = pick(std::move(candidates), s.rocks, rng);
    rock_index_.assign(static_cast<std::size_t>(cells), -1);
    for (std::size_t i = 0; i < rocks_.size(); ++i) rock_index_[rocks_[i]] = static_cast<int>(i);
    candidates.clear();
    for (int v = 0; v < cells; ++v)
      if (rock_index_[v] < 0) candidates.push_back(v);
    beacons_ = pick(std::move(candidates), s.beacons, rng);
    beacon_index_.assign(static_cast<std::size_t>(cells), -1);
    for (std::size_t b = 0; b < beacons_.size(); ++b) beacon_index_[beacons_[b]] = static_cast<int>(b);
    // Where spare budget can be burned for nothing: a rock-free cell next to another (there and back) or a
    // beacon whose cheaper sensor costs at most 2 (what a tour burns at a time). A start that is neither
    // is walled in: coming home with 2 or more left forces a way out through a rock again.
    burnable_.assign(static_cast<std::size_t>(cells), false);
    for (int v = 0; v < cells; ++v) {
      if (rock_index_[v] >= 0) continue;
      burnable_[v] = beacon_index_[v] >= 0 && std::min(cost_[0], cost_[1]) <= 2.0 * move_cost;
      for (int m = 0; m < move_count; ++m) {
        const int w = next_[v * move_count + m];
        if (w >= 0 && rock_index_[w] < 0) burnable_[v] = true;
      }
    }
    start_walled_ = !burnable_[start()];

    // Accuracies at the beacons: accuracy_[(beacon * 2 + sensor) * k + rock].
    const std::size_t k = rocks_.size();
    accuracy_.resize(beacons_.size() * 2 * k);
    for (std::size_t b = 0; b < beacons_.size(); ++b)
      for (int sensor = 0; sensor < 2; ++sensor)
        for (std::size_t i = 0; i < k; ++i)
          accuracy_[(b * 2 + sensor) * k + i] = compute_accuracy(beacons_[b], rocks_[i], efficiency_[sensor]);
  }

  // ---- Problem ----
  std::unique_ptr<aippms::State> initial_state(aippms::Rng& rng) const override {
    auto state = std::make_unique<aippms::FieldState>();
    state->agent = initial_agent();
    state->field.assign(static_cast<std::size_t>(graph().size()), 0.0);
    for (int cell : rocks_) state->field[cell] = rng.bernoulli(good_probability_) ? 1.0 : 0.0;
    return state;
  }

  double step(aippms::State& state, Action action, aippms::Rng& rng, aippms::Observation& observation) const override {
    auto& s = aippms::as_field_state(state);
    auto& o = aippms::as_field_observation(observation);
    const int here = s.agent.location;
    if (is_sense(action)) {
      const int sensor = action - sense_near;
      o.location = here;
      o.measurements.resize(rocks_.size());  // no allocation once the observation has held a sensing reading
      for (std::size_t i = 0; i < rocks_.size(); ++i) {
        const int cell = rocks_[i];
        const double p = accuracy(here, sensor, i);
        const double u = rng.uniform();
        double reading;
        switch (rock_state(s.field[cell])) {
          case Rock::good: reading = u < p ? 1.0 : 0.0; break;
          case Rock::bad: reading = u < p ? 0.0 : 1.0; break;
          default: reading = u < 0.5 ? 1.0 : 0.0; break;  // no rock there: a fair coin
        }
        o.measurements[i] = aippms::Measurement::point(cell, reading, binary_noise(p), sensor);
      }
      advance(s.agent, action, o);
      return 0.0;
    }
    const int next = next_location(here, action);
    o.location = next;
    double reward = 0.0;
    if (rock_index_[next] < 0) {
      o.measurements.clear();
    } else {
      // Entering a rock cell: the rock is sampled and is bad from now on, which the observation says.
      o.measurements.resize(1);
      o.measurements[0] = aippms::Measurement::point(next, 0.0, aippms::SensorNoise::exact(), entry_sensor);
      double& value = s.field[next];
      const Rock rock = rock_state(value);
      value = 0.0;
      reward = rock == Rock::good ? good_reward : rock == Rock::bad ? bad_reward : 0.0;
    }
    advance(s.agent, action, o);
    return reward;
  }

  // The binary sensors' likelihood: a reading is right (1 for a good rock, 0 for a bad one) with the
  // probability the measurement carries.
  double sensor_likelihood(const aippms::Measurement& m, double value) const override {
    const double p = m.noise.parameter;
    return (m.reading > 0.5) == (value > 0.5) ? p : 1.0 - p;
  }

  double observation_likelihood(const aippms::State& state, Action action, const aippms::State& /*next_state*/,
                                const aippms::Observation& observation) const override {
    const auto& s = aippms::as_field_state(state);
    const auto& o = aippms::as_field_observation(observation);
    const int here = s.agent.location;
    if (is_sense(action)) {
      if (o.location != here || o.measurements.size() != rocks_.size()) return 0.0;
      const int sensor = action - sense_near;
      double likelihood = 1.0;
      for (std::size_t i = 0; i < rocks_.size(); ++i) {
        const aippms::Measurement& m = o.measurements[i];
        if (m.location() != rocks_[i] || m.noise.kind != aippms::NoiseKind::problem) return 0.0;
        const double p = accuracy(here, sensor, i);
        const bool read_good = m.reading > 0.5;
        switch (rock_state(s.field[rocks_[i]])) {
          case Rock::good: likelihood *= read_good ? p : 1.0 - p; break;
          case Rock::bad: likelihood *= read_good ? 1.0 - p : p; break;
          default: likelihood *= 0.5; break;
        }
      }
      return likelihood;
    }
    // A move is deterministic: the new location, and at a rock cell the exact "now bad" reading.
    if (!is_move(action)) return 0.0;
    const int next = next_[here * move_count + action];
    if (next < 0 || o.location != next) return 0.0;
    if (rock_index_[next] < 0) return o.measurements.empty() ? 1.0 : 0.0;
    if (o.measurements.size() != 1) return 0.0;
    const aippms::Measurement& m = o.measurements[0];
    return m.location() == next && m.noise.kind == aippms::NoiseKind::exact && std::abs(m.reading) <= 1e-9 ? 1.0 : 0.0;
  }

  int action_count() const override { return isrs_action_count; }
  std::string action_name(Action action) const override {
    if (action < 0 || action >= isrs_action_count) throw aippms::Error(fmt::format("isrs: no action {}", action));
    return action_names[action];
  }
  std::string name() const override { return "isrs"; }

  // ---- FieldProblem ----
  // The rocks as the world holds them (good or bad) and the beacons, for figures.
  std::vector<std::pair<int, std::string>> landmarks(const aippms::FieldState& world) const override {
    std::vector<std::pair<int, std::string>> out;
    for (int cell : rocks_)
      out.emplace_back(cell, rock_state(world.field.at(static_cast<std::size_t>(cell))) == Rock::good ? "good rock"
                                                                                                       : "bad rock");
    for (int cell : beacons_) out.emplace_back(cell, "beacon");
    return out;
  }

  void feasible_actions(const aippms::AgentState& agent, std::vector<Action>& out) const override {
    out.clear();
    if (back_home_and_done(agent)) return;
    const int here = agent.location;
    for (int m = 0; m < move_count; ++m) {
      const int next = next_[here * move_count + m];
      if (next >= 0 && feasible(agent, move_cost, next)) out.push_back(m);
    }
    if (beacon_index_[here] >= 0) {
      if (feasible(agent, cost_[0], here)) out.push_back(sense_near);
      if (feasible(agent, cost_[1], here)) out.push_back(sense_far);
    }
  }

  using FieldProblem::is_terminal;
  // No feasible action remains, or the agent is back at the start after leaving it with less than twice
  // the cheapest edge at the start left (1e-9 of slack, as in the feasibility test).
  bool is_terminal(const aippms::AgentState& agent) const override {
    return back_home_and_done(agent) || FieldProblem::is_terminal(agent);
  }

  double action_cost(const aippms::AgentState& /*agent*/, Action action) const override { return cost_of(action); }

  void advance(aippms::AgentState& agent, Action action, const aippms::FieldObservation& /*observation*/) const override {
    agent.steps += 1;
    agent.spent += cost_of(action);
    if (is_sense(action)) return;
    agent.location = next_location(agent.location, action);
    if (agent.location != start()) agent.problem_part = left_start_;
  }

  bool figure_shows_mean() const override { return false; }

  void observed_locations(const aippms::AgentState& agent, Action action, std::vector<int>& out) const override {
    out.clear();
    if (is_sense(action)) {
      out.assign(rocks_.begin(), rocks_.end());
      return;
    }
    const int next = next_location(agent.location, action);
    if (rock_index_[next] >= 0) out.push_back(next);
  }

  // Rock cells: a sampled goodness above 0.6 is a good rock (1), below 0.4 a bad one (0), in between no
  // rock there (0.5). Every other cell holds 0.
  void field_from_sample(std::span<const int> locations, std::span<double> values) const override {
    for (std::size_t i = 0; i < locations.size(); ++i) {
      if (rock_index_[locations[i]] < 0) {
        values[i] = 0.0;
        continue;
      }
      const double v = values[i];
      values[i] = v > good_threshold ? 1.0 : v < bad_threshold ? 0.0 : no_rock_value;
    }
  }

  // Perfect information: the best tour from the agent through good rocks and back to the start within
  // the budget (best_tour: rock-free legs, or where no rock-free tour gets home legs entering up to
  // max_tour_entries bad rocks in all, -10 each, so that a walled-in start can be left and reached;
  // most reward, then fewest entries, then least length; Held-Karp for up to `max_exact_rocks` good
  // rocks, or `hindsight_exact_rocks` at PlanEffort::fast, else a heuristic tour). At a walled-in start
  // the spare budget is burned on the way, before the last entry; after the tour, zero-reward moves next
  // to the start (or sensing) until the episode ends. The value is what step() pays for the plan. The bound is the same Held-Karp on plain grid distances without the penalties
  // (any walk that first enters the rocks S in some order is at least as long as that tour, and earns at
  // most 10 |S|); with more good rocks than that, or at PlanEffort::fast, 10 x their number. value == bound
  // proves the plan optimal.
  std::optional<aippms::PerfectInformationPlan> perfect_information_plan(const aippms::State& state,
                                                                         aippms::PlanEffort effort) const override {
    const bool best = effort == aippms::PlanEffort::best;
    const auto& world = aippms::as_field_state(state);
    const double remaining = budget() - world.agent.spent;
    constexpr double tolerance = 1e-9;
    std::vector<int> good;
    good_rocks(world, good);
    const int g = static_cast<int>(good.size());
    TourLegs legs;
    const Tour tour = best_tour(world, good, remaining, best ? max_exact_rocks : hindsight_exact_rocks, legs);
    auto plain = [&](int p, int q) {
      const int from = p == 0 ? world.agent.location : good[p - 1];
      const int to = q == 0 ? start() : good[q - 1];
      return graph().distances_to(to)[from];
    };
    double bound = good_reward * g;
    if (best && g <= max_exact_rocks) {
      std::vector<int> points{world.agent.location};
      points.insert(points.end(), good.begin(), good.end());
      const Tour most = exact_tour(g, 0, 1, remaining + tolerance, tour_bounds(points, false),
                                   [&](int p, int q, bool) { return Leg{plain(p, q)}; },
                                   [](double) { return true; });
      bound = good_reward * static_cast<double>(most.order.size());
    }

    aippms::PerfectInformationPlan plan;
    plan.upper_bound = bound;
    aippms::FieldState s = world;
    aippms::FieldObservation o;
    aippms::Rng rng(0);  // sensing readings are random; rewards never are
    auto take = [&](Action a) {
      plan.value += step(s, a, rng, o);
      plan.actions.push_back(a);
    };
    auto move_towards = [&](int next) {
      for (int mv = 0; mv < move_count; ++mv)
        if (next_[s.agent.location * move_count + mv] == next) return take(mv);
      throw aippms::Error("isrs: a path step is not a move (perfect_information_plan)");
    };
    // Spare budget burned at the tour's first burnable cell where the start is walled in (coming home
    // with 2 or more left would force another way out through a rock): there and back to a rock-free
    // neighbour, or sensing, until the `rest` of the tour arrives with less than that left.
    auto burn = [&](double rest) {
      const int here = s.agent.location;
      auto arrives_done = [&] { return budget() - s.agent.spent - rest < 2.0 * cheapest_start_edge_ - tolerance; };
      for (int mv = 0; mv < move_count && !arrives_done(); ++mv) {
        const int w = next_[here * move_count + mv];
        if (w < 0 || rock_index_[w] >= 0) continue;
        while (!arrives_done()) {
          take(mv);
          move_towards(here);
        }
      }
      const Action cheaper = cost_[0] <= cost_[1] ? sense_near : sense_far;
      while (beacon_index_[here] >= 0 && !arrives_done() && feasible(s.agent, cost_of(cheaper), here)) take(cheaper);
    };
    if (!std::isfinite(tour.length)) {
      // No way home fits: the plain shortest way home (entering what rocks it must).
      const std::vector<double>& home = graph().distances_to(start());
      while (s.agent.location != start()) {
        int next = -1;
        for (int mv = 0; mv < move_count; ++mv) {
          const int w = next_[s.agent.location * move_count + mv];
          if (w >= 0 && home[w] + move_cost <= home[s.agent.location] + tolerance) next = w;
        }
        move_towards(next);
      }
    } else {
      std::vector<int> path;
      double walked = 0.0;
      bool burned = !start_walled_;
      for (std::size_t leg = 0; leg <= tour.order.size(); ++leg) {
        const int from = leg == 0 ? 0 : tour.order[leg - 1];
        const int to = leg == tour.order.size() ? start() : good[tour.order[leg] - 1];
        legs.path(from, to, tour.entries[leg], tour.through[leg], path);
        for (int cell : path) {
          if (!burned && burnable_[s.agent.location]) {
            burn(tour.length - walked);
            burned = true;
          }
          move_towards(cell);
          walked += move_cost;
        }
      }
    }
    // Until the end, burning the budget left without entering a bad rock where that can be helped: from
    // the start out to a rock-free neighbour, from a rock-free cell next to the start back to it (so the
    // next exit is rock-free too), else sense, else a rock-free move elsewhere, else what is feasible
    // (a start walled in by bad rocks forces an entry).
    std::vector<Action> feasible;
    while (!is_terminal(s.agent)) {
      feasible_actions(s.agent, feasible);
      const int here = s.agent.location;
      auto target = [&](Action a) { return move_target(here, a); };
      auto safe = [&](Action a) {
        const int w = target(a);
        return w < 0 || rock_index_[w] < 0 || rock_state(s.field[w]) == Rock::good;
      };
      Action chosen = aippms::no_action;
      for (Action a : feasible)
        if (chosen == aippms::no_action && target(a) >= 0 && safe(a) && rock_index_[target(a)] < 0 &&
            ((here == start() && target(a) != start()) || (here != start() && rock_index_[here] < 0 && target(a) == start())))
          chosen = a;
      for (Action a : feasible)
        if (chosen == aippms::no_action && is_sense(a)) chosen = a;
      for (Action a : feasible)
        if (chosen == aippms::no_action && target(a) >= 0 && target(a) != start() && safe(a)) chosen = a;
      for (Action a : feasible)
        if (chosen == aippms::no_action && safe(a)) chosen = a;
      take(chosen == aippms::no_action ? feasible.front() : chosen);
    }
    return plan;
  }

  // For hindsight planners, which call this on many sampled worlds: each action's reward plus the value
  // of the best tour from where it leads (best_tour, the tour part of perfect_information_plan, without
  // the plan's replay and bound), Held-Karp up to hindsight_exact_rocks good rocks and the heuristic tour
  // beyond; an approximation of the perfect-information value where the heuristic is used, where no tour
  // with at most max_tour_entries bad rocks gets home (then 0), or where a walled-in start's spare budget
  // cannot be burned on the way home. Slack: the budget the tour leaves.
  bool perfect_information_action_values(const aippms::State& state, std::span<const Action> actions,
                                         std::vector<aippms::PerfectInformationValue>& out) const override {
    out.clear();
    aippms::FieldObservation o;
    std::vector<int> good;
    TourLegs legs;
    for (Action a : actions) {
      aippms::FieldState next = aippms::as_field_state(state);
      aippms::Rng rng(0);
      const double reward = step(next, a, rng, o);
      if (is_terminal(next.agent)) {
        out.push_back({reward, budget() - next.agent.spent});
        continue;
      }
      good_rocks(next, good);
      const double remaining = budget() - next.agent.spent;
      const Tour tour = best_tour(next, good, remaining, hindsight_exact_rocks, legs);
      if (!std::isfinite(tour.length)) {
        out.push_back({reward, 0.0});
        continue;
      }
      out.push_back({reward + tour.value(), remaining + 1e-9 - tour.length});
    }
    return true;
  }

  std::span<const double> value_support(int location) const override {
    static constexpr std::array<double, 2> rock_support{0.0, 1.0};
    static constexpr std::array<double, 1> empty_support{0.0};
    if (rock_index_.at(static_cast<std::size_t>(location)) >= 0) return rock_support;
    return empty_support;
  }

  aippms::GaussianProcessSuggestion suggested_gp_prior() const override { return {"squared_exponential", 0.5, 0.0}; }

  double belief_reward(const aippms::FieldBelief& before, Action action, const aippms::FieldBelief& after) const override {
    if (is_sense(action)) return info_weight_ * (before.total_variance() - after.total_variance());
    const int next = move_target(before.agent().location, action);
    if (next < 0 || rock_index_[next] < 0) return 0.0;
    // The expected value of +10 / -10 under the belief's mean goodness before entering.
    return 20.0 * before.mean(next) - 10.0;
  }

  std::optional<double> expected_reward(const aippms::FieldBelief& belief, Action action) const override {
    const int next = move_target(belief.agent().location, action);
    if (next < 0 || rock_index_[next] < 0) return std::nullopt;
    const std::span<const double> probabilities = belief.probabilities(next);
    double good = std::clamp(belief.mean(next), 0.0, 1.0);
    if (probabilities.size() == 2) good = probabilities[1];  // over value_support = {0, 1}
    return 20.0 * good - 10.0;
  }

 private:
  double cost_of(Action action) const {
    if (is_move(action)) return move_cost;
    if (is_sense(action)) return cost_[action - sense_near];
    throw aippms::Error(fmt::format("isrs: no action {}", action));
  }

  void good_rocks(const aippms::FieldState& world, std::vector<int>& good) const {
    good.clear();
    for (int cell : rocks_)
      if (rock_state(world.field[cell]) == Rock::good) good.push_back(cell);
  }

  // A leg of a tour: its length (infinite: none), the bad rocks it enters and whether it passes a
  // burnable cell (see burnable_).
  struct Leg {
    double length = std::numeric_limits<double>::infinity();
    int entries = 0;
    bool burnable = false;
  };

  // The legs of tours: from each point (0 the agent, 1..g the good rocks) a breadth-first search over
  // states (cell, bad rocks entered, burnable cell passed), the last tracked only where the start is
  // walled in. A path passes rock-free cells and bad rocks (its source too, bad once left) and ends at,
  // but never passes, a good rock or a "no rock" cell, so entering each cell pays what step() pays: 0, or
  // -10 per bad rock.
  enum class CellKind : unsigned char { open, bad_rock, other_rock };
  struct TourLegs {
    int cells = 0, levels = 1, layers = 1, points = 0;  // levels: 1 + the entries searched for
    int most_entries = 0;                               // over all legs
    std::vector<int> source;          // the cell of each point
    std::vector<int> distance, pred;  // [p * states() + state]: path length (-1: unreached), previous state
    std::vector<Leg> legs;            // [(p * points + q) * 2 + through], see leg()
    std::vector<int> queue, seeds, next_seeds;
    std::vector<CellKind> cell_kind;  // per cell, for the rock-free search
    int states() const { return cells * levels * layers; }
    int state(int cell, int entries, int burned) const { return (burned * levels + entries) * cells + cell; }
    // From point p to q (0: the start; through: passing a burnable cell), the shortest that enters no
    // bad rock, else the shortest of those that enter the fewest. Entering one to save steps would pay
    // -10 for a rock more only where the budget binds, and tours prefer fewer entries on equal value.
    const Leg& leg(int p, int q, bool through) const {
      return legs[(static_cast<std::size_t>(p) * points + q) * 2 + (through ? 1 : 0)];
    }
    // The last state of that shortest path to `cell` (of equal ones: fewer entries, then burnable), -1: none.
    int end(int p, int cell, int j, bool through) const {
      const int* d = distance.data() + static_cast<std::size_t>(p) * states();
      int best = -1;
      for (int e = 0; e <= j; ++e)
        for (int b = layers - 1; b >= (through ? 1 : 0); --b) {
          const int s = state(cell, e, b);
          if (d[s] >= 0 && (best < 0 || d[s] < d[best])) best = s;
        }
      return best;
    }
    // The cells that path enters, in order.
    void path(int p, int cell, int j, bool through, std::vector<int>& out) const {
      out.clear();
      const std::size_t base = static_cast<std::size_t>(p) * states();
      for (int s = end(p, cell, j, through); s >= 0 && distance[base + s] > 0; s = pred[base + s]) out.push_back(s % cells);
      std::reverse(out.begin(), out.end());
    }
  };

  // The legs with at most max_entries bad rocks each (0: the rock-free ones).
  void tour_legs(const aippms::FieldState& world, const std::vector<int>& good, int max_entries, TourLegs& legs) const {
    legs.cells = graph().size();
    legs.levels = max_entries + 1;
    legs.layers = start_walled_ ? 2 : 1;
    legs.points = static_cast<int>(good.size()) + 1;
    legs.source.assign(1, world.agent.location);
    legs.source.insert(legs.source.end(), good.begin(), good.end());
    const std::size_t states = static_cast<std::size_t>(legs.states());
    legs.distance.assign(static_cast<std::size_t>(legs.points) * states, -1);
    legs.pred.assign(legs.distance.size(), -1);
    auto burnable = [&](int cell) { return start_walled_ && burnable_[cell] ? 1 : 0; };
    if (legs.levels == 1 && legs.layers == 1) {
      // Rock-free legs from a start that is not walled in: a plain breadth-first search over cells, the
      // same paths as the general search below at a fraction of its cost (planners ask for these most).
      legs.cell_kind.assign(static_cast<std::size_t>(legs.cells), CellKind::open);
      for (const int r : rocks_)
        legs.cell_kind[r] = rock_state(world.field[r]) == Rock::bad ? CellKind::bad_rock : CellKind::other_rock;
      for (int p = 0; p < legs.points; ++p) {
        const int source = legs.source[p];
        int* d = legs.distance.data() + p * states;
        int* pred = legs.pred.data() + p * states;
        d[source] = 0;
        legs.queue.assign(1, source);
        for (std::size_t head = 0; head < legs.queue.size(); ++head) {
          const int v = legs.queue[head];
          if (v != source && legs.cell_kind[v] == CellKind::other_rock) continue;
          for (int mv = 0; mv < move_count; ++mv) {
            const int w = next_[v * move_count + mv];
            if (w < 0 || d[w] >= 0 || legs.cell_kind[w] == CellKind::bad_rock ||
                (w == source && legs.cell_kind[w] != CellKind::open))
              continue;
            d[w] = d[v] + 1;
            pred[w] = v;
            legs.queue.push_back(w);
          }
        }
      }
    }
    for (int p = 0; p < (legs.levels == 1 && legs.layers == 1 ? 0 : legs.points); ++p) {
      const int source = legs.source[p];
      int* d = legs.distance.data() + p * states;
      int* pred = legs.pred.data() + p * states;
      // Reached with fewer entries (any burned flag at least as set): a state no leg needs.
      auto dominated = [&](int t) {
        const int w = t % legs.cells, e = t / legs.cells % legs.levels, b = t / legs.cells / legs.levels;
        for (int fewer = 0; fewer < e; ++fewer)
          for (int b2 = b; b2 < legs.layers; ++b2)
            if (d[legs.state(w, fewer, b2)] >= 0) return true;
        return false;
      };
      // Level by level, fewest entries first: level e starts from the bad rocks entered from level e - 1,
      // in the order of their distance (breadth first, so already sorted), merged into its own queue.
      legs.seeds.assign(1, legs.state(source, 0, burnable(source)));
      d[legs.seeds[0]] = 0;
      for (int e = 0; e <= max_entries && !legs.seeds.empty(); ++e) {
        legs.queue.clear();
        legs.next_seeds.clear();
        for (std::size_t head = 0, seed = 0;;) {
          int s;
          if (seed < legs.seeds.size() && (head == legs.queue.size() || d[legs.seeds[seed]] <= d[legs.queue[head]])) {
            s = legs.seeds[seed++];
            if (dominated(s)) continue;
          } else if (head < legs.queue.size()) {
            s = legs.queue[head++];
          } else {
            break;
          }
          const int v = s % legs.cells, b = s / legs.cells / legs.levels;
          if (v != source && rock_index_[v] >= 0 && rock_state(world.field[v]) != Rock::bad) continue;
          for (int mv = 0; mv < move_count; ++mv) {
            const int w = next_[v * move_count + mv];
            if (w < 0) continue;
            const bool bad = rock_index_[w] >= 0 && (w == source || rock_state(world.field[w]) == Rock::bad);
            if (bad && e == max_entries) continue;
            const int t = legs.state(w, e + (bad ? 1 : 0), b | burnable(w));
            if (d[t] >= 0 || dominated(t)) continue;
            d[t] = d[s] + 1;
            pred[t] = s;
            (bad ? legs.next_seeds : legs.queue).push_back(t);
          }
        }
        std::swap(legs.seeds, legs.next_seeds);
      }
    }
    legs.legs.assign(static_cast<std::size_t>(legs.points) * legs.points * 2, Leg{});
    legs.most_entries = 0;
    const std::size_t layer_states = static_cast<std::size_t>(legs.cells) * legs.levels;
    for (int p = 0; p < legs.points; ++p)
      for (int q = 0; q < legs.points; ++q)
        for (int through = 0; through < legs.layers; ++through)
          for (int j = 0; j < legs.levels; ++j) {
            const int s = legs.end(p, q == 0 ? start() : legs.source[q], j, through == 1);
            if (s < 0) continue;
            legs.legs[(static_cast<std::size_t>(p) * legs.points + q) * 2 + through] =
                Leg{static_cast<double>(legs.distance[p * states + s]), j, s / layer_states == 1};
            legs.most_entries = std::max(legs.most_entries, j);
            break;
          }
  }

  // Grid distances between a tour's points (0 the agent, then the good rocks) and from each to the
  // start: no walk between them is shorter.
  struct TourBounds {
    std::vector<double> home, distance;
    int points = 0;
    bool visit_all = false;  // the best tour takes every good rock
    double between(int p, int q) const { return distance[static_cast<std::size_t>(p) * points + q]; }
  };
  // The distances between the points only with `visit_all` (no other search reads them).
  TourBounds tour_bounds(const std::vector<int>& cells, bool visit_all) const {
    TourBounds bounds;
    bounds.points = static_cast<int>(cells.size());
    bounds.visit_all = visit_all;
    const std::vector<double>& to_start = graph().distances_to(start());
    for (const int from : cells) bounds.home.push_back(to_start[from]);
    if (!visit_all) return bounds;
    bounds.distance.resize(cells.size() * cells.size());
    for (std::size_t q = 0; q < cells.size(); ++q) {
      const std::vector<double>& to = graph().distances_to(cells[q]);
      for (std::size_t p = 0; p < cells.size(); ++p) bounds.distance[p * cells.size() + q] = to[cells[p]];
    }
    return bounds;
  }

  // A tour: good rocks (points 1..g) in visiting order and, per leg (the last one home), the bad rocks it
  // may enter and whether it is the path through a burnable cell.
  struct Tour {
    std::vector<int> order;
    std::vector<int> entries;
    std::vector<bool> through;
    double length = std::numeric_limits<double>::infinity();  // infinite: no tour gets home in the budget
    int total_entries() const { return std::accumulate(entries.begin(), entries.end(), 0); }
    double value() const { return good_reward * static_cast<double>(order.size()) + bad_reward * total_entries(); }
  };

  // Of two tours (value, bad rocks entered, length; infinite for none), the first is better: it exists,
  // then collects more, then enters fewer bad rocks, then is shorter.
  static bool tour_better(double value, int entries, double length, double other_value, int other_entries,
                          double other_length) {
    if (!std::isfinite(other_length)) return std::isfinite(length);
    if (!std::isfinite(length)) return false;
    if (value != other_value) return value > other_value;
    if (entries != other_entries) return entries < other_entries;
    return length < other_length;
  }
  static bool tour_better(const Tour& a, const Tour& b) {
    return tour_better(a.value(), a.total_entries(), a.length, b.value(), b.total_entries(), b.length);
  }

  // The best tour (tour_better) from the agent through some of the good rocks and home within the
  // remaining budget: Held-Karp (exact_tour) for up to exact_limit good rocks, else the heuristic order.
  // Legs that enter bad rocks are searched for only where no rock-free tour gets home (a walled-in start
  // or agent): elsewhere they could only add rocks worth what their entries cost, or less, and searching
  // them everywhere made hindsight's steps 2.3 to 3.3 times slower on Table I.
  Tour best_tour(const aippms::FieldState& world, const std::vector<int>& good, double remaining, int exact_limit,
                 TourLegs& legs) const {
    const int g = static_cast<int>(good.size());
    const double allowed = remaining + 1e-9;
    auto arrives_done = [&](double length) { return remaining - length < 2.0 * cheapest_start_edge_ - 1e-9; };
    auto search = [&] {
      // The tour along an order, its way home as in exact_tour: through a burnable cell where the start
      // is walled in, none has been passed, and the direct way would arrive with 2 or more left.
      auto tour_of = [&](std::vector<int> order) {
        Tour tour;
        tour.order = std::move(order);
        double length = 0.0;
        bool burned = false;
        for (std::size_t i = 0, from = 0; i <= tour.order.size(); ++i) {
          const int to = i < tour.order.size() ? tour.order[i] : 0;
          Leg leg = legs.leg(static_cast<int>(from), to, false);
          const bool through = to == 0 && start_walled_ && !burned && !leg.burnable && !arrives_done(length + leg.length);
          if (through) leg = legs.leg(static_cast<int>(from), 0, true);
          burned = burned || leg.burnable;
          length += leg.length;
          tour.entries.push_back(leg.entries);
          tour.through.push_back(through);
          from = static_cast<std::size_t>(to);
        }
        if (length <= allowed) tour.length = length;
        return tour;
      };
      if (g <= exact_limit) {
        // Entries counted only as far as some leg has them (none: the Held-Karp of rock-free tours).
        const int max_entries = std::min(max_tour_entries, legs.most_entries * (g + 1));
        // Where a rock-free heuristic tour takes every good rock, so does the best tour, and it is no
        // longer: Held-Karp then keeps only the states that can still do that.
        double within = allowed;
        bool visit_all = false;
        if (max_entries == 0 && legs.layers == 1) {
          const Tour all =
              tour_of(heuristic_rock_order(g, allowed, [&](int p, int q) { return legs.leg(p, q, false).length; }, true));
          visit_all = static_cast<int>(all.order.size()) == g && std::isfinite(all.length);
          if (visit_all) within = std::min(allowed, all.length + 1e-9);
        }
        return exact_tour(g, max_entries, legs.layers, within, tour_bounds(legs.source, visit_all),
                          [&](int p, int q, bool through) { return legs.leg(p, q, through); }, arrives_done);
      }
      // The order sees the direct ways (the one through a burnable cell is rarely needed: a tour mostly
      // passes one before).
      Tour tour = tour_of(heuristic_rock_order(g, allowed, [&](int p, int q) { return legs.leg(p, q, false).length; }));
      // The heuristic orders by length alone: drop the rocks whose legs' entries cost what they pay, or
      // more (else a smaller budget, dropping them, could look worth more), and any that keep the tour
      // from fitting with its way home.
      for (bool better = tour.total_entries() > 0 || !std::isfinite(tour.length); better;) {
        better = false;
        for (std::size_t i = 0; i < tour.order.size() && !better; ++i) {
          std::vector<int> fewer = tour.order;
          fewer.erase(fewer.begin() + static_cast<long>(i));
          Tour candidate = tour_of(std::move(fewer));
          better = tour_better(candidate, tour);
          if (better) tour = std::move(candidate);
        }
      }
      return tour;
    };
    Tour rock_free;
    if (!start_walled_) {
      tour_legs(world, good, 0, legs);
      rock_free = search();
      if (std::isfinite(rock_free.length)) return rock_free;
    }
    tour_legs(world, good, max_tour_entries, legs);
    if (legs.most_entries == 0 && !start_walled_) return rock_free;
    const Tour priced = search();
    return tour_better(priced, rock_free) ? priced : rock_free;
  }

  // Held-Karp's tables, kept per thread: planners search hundreds of times a step, and a fresh table of
  // 2^g states cost more to allocate and fill than the search it served.
  struct HeldKarpTables {
    std::vector<double> least;                      // per state: the shortest way there (infinity: unreached)
    std::vector<int> parent;                        // the previous state (-1: the agent)
    std::vector<char> via;                          // the leg into the state passes a burnable cell
    std::vector<std::vector<std::size_t>> reached;  // the states reached, by the number of rocks visited
  };
  // Tables larger than this (searches at PlanEffort::best with many rocks) are released after use.
  static constexpr std::size_t kept_table_states = std::size_t{1} << 17;
  // Out of line so that a search looks the thread's tables up once, not at every use in its lambdas.
  [[gnu::noinline]] static HeldKarpTables& held_karp_tables() {
    thread_local HeldKarpTables tables;
    return tables;
  }

  // Held-Karp over (good rocks visited, last rock, bad rocks entered, burnable cell passed) for the best
  // tour (tour_better) within `allowed`, entering at most max_entries bad rocks. leg(p, q, through): the
  // Leg from point p (0 the agent) to q (1..g a rock, 0 the start), through: the one passing a burnable cell.
  // With layers == 2 (a walled-in start) a tour that has passed no burnable cell must come home with
  // less than 2 left (arrives_done(length)), else its way home is the one through a burnable cell.
  // `bounds`: lower bounds on walks between the points (grid distances). A state that cannot get home
  // within `allowed` (or, with bounds.visit_all, cannot also reach every rock it has not visited) is not
  // kept: the same tour, found with a fraction of the states.
  template <class LegOf, class ArrivesDone>
  Tour exact_tour(int g, int max_entries, int layers, double allowed, const TourBounds& bounds, const LegOf& leg,
                  const ArrivesDone& arrives_done) const {
    const std::vector<double>& least_home = bounds.home;
    const double infinity = std::numeric_limits<double>::infinity();
    const int levels = max_entries + 1;
    const std::size_t masks = std::size_t{1} << g;
    auto at = [&](std::size_t mask, int i, int e, int b) {
      return ((mask * static_cast<std::size_t>(g) + i) * levels + e) * layers + b;
    };
    // Only the states reached are visited, and reset afterwards.
    HeldKarpTables& tables = held_karp_tables();
    std::vector<double>& least = tables.least;
    std::vector<int>& parent = tables.parent;
    std::vector<char>& via = tables.via;
    std::vector<std::vector<std::size_t>>& reached = tables.reached;
    const std::size_t states = masks * g * levels * layers;
    if (least.size() < states) {
      least.resize(states, infinity);
      parent.resize(states);
      via.resize(states);
    }
    if (reached.size() < static_cast<std::size_t>(g) + 1) reached.resize(static_cast<std::size_t>(g) + 1);
    for (auto& layer : reached) layer.clear();
    auto relax = [&](std::size_t k, int count, double length, int from, bool through) {
      if (length >= least[k]) return;
      if (least[k] == infinity) reached[static_cast<std::size_t>(count)].push_back(k);
      least[k] = length;
      parent[k] = from;
      via[k] = through;
    };
    double best_value = 0.0, best_length = infinity;
    int best_total = 0, best_home = 0;
    bool best_home_through = false;
    int best_state = -1;
    auto complete = [&](int p, int k, int count, int e, int b, double cost) {
      const Leg direct = leg(p, 0, false);
      const bool through = layers == 2 && b == 0 && !direct.burnable && !arrives_done(cost + direct.length);
      const Leg& home = through ? leg(p, 0, true) : direct;
      const double length = cost + home.length;
      const int entries = e + home.entries;
      const double value = good_reward * count + bad_reward * entries;
      if (entries > max_entries || length > allowed || !tour_better(value, entries, length, best_value, best_total, best_length))
        return;
      best_value = value;
      best_total = entries;
      best_length = length;
      best_home = home.entries;
      best_home_through = through;
      best_state = k;
    };
    auto extend = [&](int p, int k, int e, int b, double cost, std::size_t mask, int count, int q) {
      for (int through = 0; through < (layers == 2 && b == 0 ? 2 : 1); ++through) {
        const Leg& l = leg(p, q + 1, through == 1);
        // A prefix whose leg home would not fit is still kept (a later rock may lie on the way), one that
        // could not get home even by the grid distance is not.
        if (l.length == infinity || e + l.entries > max_entries || cost + l.length + least_home[q + 1] > allowed) continue;
        relax(at(mask | (std::size_t{1} << q), q, e + l.entries, b | (l.burnable ? 1 : 0)), count + 1, cost + l.length, k,
              through == 1);
      }
    };
    complete(0, -1, 0, 0, 0, 0.0);
    for (int q = 0; q < g; ++q) extend(0, -1, 0, 0, 0.0, 0, 0, q);
    // Every extension visits one more rock, so a layer is final once the one before is done; within a
    // layer, the states in the order of a full table's loop (ties go to the same tour).
    for (int count = 1; count <= g; ++count) {
      std::vector<std::size_t>& layer = reached[static_cast<std::size_t>(count)];
      std::sort(layer.begin(), layer.end());
      for (const std::size_t k : layer) {
        const int b = static_cast<int>(k % layers), e = static_cast<int>(k / layers % levels);
        const int i = static_cast<int>(k / layers / levels % g);
        const std::size_t mask = k / layers / levels / g;
        const double cost = least[k];
        // A state no shorter than one with fewer entries or a burnable cell passed cannot do better.
        bool dominated = false;
        for (int e2 = 0; e2 <= e; ++e2)
          for (int b2 = b; b2 < layers; ++b2)
            dominated = dominated || ((e2 != e || b2 != b) && least[at(mask, i, e2, b2)] <= cost);
        if (dominated) continue;
        if (bounds.visit_all) {
          double farthest = least_home[i + 1];
          for (int r = 0; r < g; ++r)
            if (!((mask >> r) & 1U)) farthest = std::max(farthest, bounds.between(i + 1, r + 1) + least_home[r + 1]);
          if (cost + farthest > allowed) continue;
        }
        complete(i + 1, static_cast<int>(k), count, e, b, cost);
        for (int q = 0; q < g; ++q)
          if (!((mask >> q) & 1U)) extend(i + 1, static_cast<int>(k), e, b, cost, mask, count, q);
      }
    }
    // Back from the last state: each leg's entries are the difference of the entries after and before it.
    Tour best;
    best.length = best_length;
    best.entries.push_back(best_home);
    best.through.push_back(best_home_through);
    for (int k = best_state; k >= 0;) {
      const auto e = static_cast<int>(k / layers % levels);
      best.order.push_back(static_cast<int>(k / layers / levels % g) + 1);
      const int previous = parent[k];
      best.entries.push_back(e - (previous < 0 ? 0 : static_cast<int>(previous / layers % levels)));
      best.through.push_back(via[k]);
      k = previous;
    }
    std::reverse(best.order.begin(), best.order.end());
    std::reverse(best.entries.begin(), best.entries.end());
    std::reverse(best.through.begin(), best.through.end());
    for (const auto& layer : reached)
      for (const std::size_t k : layer) least[k] = infinity;
    if (least.size() > kept_table_states) tables = HeldKarpTables{};
    return best;
  }

  // The heuristic order of good rocks 1..g (points; 0 is the agent, and distance(p, 0) the way home)
  // for more rocks than Held-Karp takes, within `allowed`. Every rock pays the same, so the best order
  // holds the most rocks, then the shortest way. Candidates: nearest neighbour through every rock, cut
  // down by dropping the rock that saves most until it fits (good when nearly all fit); and cheapest
  // insertion while a rock fits, from an empty tour and from each rock that fits alone (good when few do:
  // cutting down a tour through all of them keeps a spread-out choice), all shortened by 2-opt. The best
  // insertion and the cut-down tour are then improved by taking one rock out and inserting again while
  // that gains a rock or length; the better of the two wins.
  // With `through_all`, only the 2-opted nearest-neighbour order through every rock (what Held-Karp
  // needs as a bound: the caller checks whether it fits).
  template <class Distance>
  std::vector<int> heuristic_rock_order(int g, double allowed, const Distance& distance, bool through_all = false) const {
    // The legs' lengths in one table: the searches below read them millions of times a step.
    const int points = g + 1;
    std::vector<double> lengths(static_cast<std::size_t>(points) * points);
    for (int p = 0; p < points; ++p)
      for (int q = 0; q < points; ++q) lengths[static_cast<std::size_t>(p) * points + q] = distance(p, q);
    const auto leg_length = [&](int p, int q) { return lengths[static_cast<std::size_t>(p) * points + q]; };
    const double infinity = std::numeric_limits<double>::infinity();
    auto tour_cost = [&](const std::vector<int>& t) {
      double c = 0.0;
      int from = 0;
      for (int q : t) {
        c += leg_length(from, q);
        from = q;
      }
      return c + leg_length(from, 0);
    };
    // Positions 1..n along the tour (0 and n + 1: the agent and the way home). Reversing positions
    // i..j replaces the edges into i and out of j; the legs are symmetric, so that difference decides,
    // and the full cost confirms.
    std::vector<int> path;  // two_opt's positions 0..n + 1
    auto two_opt = [&](std::vector<int>& order) {
      const auto load = [&] {
        path.assign(1, 0);
        path.insert(path.end(), order.begin(), order.end());
        path.push_back(0);
      };
      const auto at = [&](std::size_t k) { return path[k]; };
      load();
      for (bool better = true; better;) {
        better = false;
        for (std::size_t i = 1; i < order.size(); ++i)
          for (std::size_t j = i + 1; j <= order.size(); ++j) {
            const double change = leg_length(at(i - 1), at(j)) + leg_length(at(i), at(j + 1)) -
                                  leg_length(at(i - 1), at(i)) - leg_length(at(j), at(j + 1));
            if (!(change < -1e-9)) continue;
            std::vector<int> candidate = order;
            std::reverse(candidate.begin() + static_cast<long>(i) - 1, candidate.begin() + static_cast<long>(j));
            if (tour_cost(candidate) < tour_cost(order) - 1e-9) {
              order = std::move(candidate);
              load();
              better = true;
            }
          }
      }
    };

    std::vector<int> dropped;
    std::vector<bool> used(static_cast<std::size_t>(g) + 1, false);
    for (int from = 0, step = 0; step < g; ++step) {
      int next = -1;
      for (int q = 1; q <= g; ++q)
        if (!used[q] && leg_length(from, q) < infinity && (next < 0 || leg_length(from, q) < leg_length(from, next))) next = q;
      if (next < 0) break;
      used[next] = true;
      dropped.push_back(next);
      from = next;
    }
    two_opt(dropped);
    if (through_all) return dropped;
    while (!dropped.empty() && tour_cost(dropped) > allowed) {
      std::size_t drop = 0;
      double best = infinity;
      for (std::size_t i = 0; i < dropped.size(); ++i) {
        std::vector<int> candidate = dropped;
        candidate.erase(candidate.begin() + static_cast<long>(i));
        if (tour_cost(candidate) < best) {
          best = tour_cost(candidate);
          drop = i;
        }
      }
      dropped.erase(dropped.begin() + static_cast<long>(drop));
      two_opt(dropped);
    }

    // Cheapest insertion of the rocks not in `order` while one fits, 2-opt after each round.
    auto fill = [&](std::vector<int>& order) {
      std::vector<bool> in(static_cast<std::size_t>(g) + 1, false);
      for (int q : order) in[q] = true;
      double length = tour_cost(order);
      for (bool grew = true; grew;) {
        grew = false;
        for (;;) {
          int rock = -1;
          std::size_t at = 0;
          double least = infinity;
          for (int q = 1; q <= g; ++q) {
            if (in[q]) continue;
            for (std::size_t i = 0; i <= order.size(); ++i) {
              const int before = i == 0 ? 0 : order[i - 1], after = i == order.size() ? 0 : order[i];
              const double added = leg_length(before, q) + leg_length(q, after) - leg_length(before, after);
              if (added < least) {
                least = added;
                rock = q;
                at = i;
              }
            }
          }
          if (rock < 0 || !(length + least <= allowed)) break;
          order.insert(order.begin() + static_cast<long>(at), rock);
          in[rock] = true;
          length = tour_cost(order);
          grew = true;
        }
        if (grew) {
          two_opt(order);
          length = tour_cost(order);
        }
      }
    };
    const auto better = [&](const std::vector<int>& a, const std::vector<int>& b) {
      return a.size() > b.size() || (a.size() == b.size() && tour_cost(a) < tour_cost(b) - 1e-9);
    };
    // Local search: take one rock out and fill again, while that gains a rock or shortens the tour.
    auto improve = [&](std::vector<int>& order) {
      for (bool improved = true; improved;) {
        improved = false;
        for (std::size_t i = 0; i < order.size() && !improved; ++i) {
          std::vector<int> candidate = order;
          candidate.erase(candidate.begin() + static_cast<long>(i));
          two_opt(candidate);
          fill(candidate);
          if (better(candidate, order)) {
            order = std::move(candidate);
            improved = true;
          }
        }
      }
    };
    // Insertion from an empty tour and from each first rock that fits on its own; the local search
    // improves the best of them and the cut-down tour.
    std::vector<int> inserted;
    for (int first = 0; first <= g; ++first) {
      if (first > 0 && !(leg_length(0, first) + leg_length(first, 0) <= allowed)) continue;
      std::vector<int> order;
      if (first > 0) order.push_back(first);
      fill(order);
      if (first == 0 || better(order, inserted)) inserted = std::move(order);
    }
    improve(inserted);
    improve(dropped);
    return better(dropped, inserted) ? dropped : inserted;
  }

  // The cell a move reaches, or -1 for a move off the grid and for any other action.
  int move_target(int location, Action action) const {
    return is_move(action) ? next_[location * move_count + action] : -1;
  }

  int next_location(int location, Action action) const {
    if (is_sense(action)) return location;
    if (!is_move(action)) throw aippms::Error(fmt::format("isrs: no action {}", action));
    const int next = next_[location * move_count + action];
    if (next < 0)
      throw aippms::Error(fmt::format("isrs: action {} leaves the grid at vertex {}", action_names[action], location));
    return next;
  }

  bool back_home_and_done(const aippms::AgentState& agent) const {
    return agent.problem_part != nullptr && agent.location == start() && budget() - agent.spent < 2.0 * cheapest_start_edge_ - 1e-9;
  }

  double compute_accuracy(int from, int rock, double efficiency) const {
    const aippms::Point2 a = graph().coordinates(from), b = graph().coordinates(rock);
    const double d = std::hypot(a.x - b.x, a.y - b.y);
    return 0.5 * (1.0 + std::exp2(-4.0 * d / efficiency));
  }

  // p_i for rock i sensed from `location` with sensor 0 (near) or 1 (far): from the table at a beacon,
  // computed elsewhere (sensing happens at beacons only, but the physics is defined everywhere).
  double accuracy(int location, int sensor, std::size_t rock) const {
    const int b = beacon_index_[location];
    if (b >= 0) return accuracy_[(static_cast<std::size_t>(b) * 2 + sensor) * rocks_.size() + rock];
    return compute_accuracy(location, rocks_[rock], efficiency_[sensor]);
  }

  // How a binary reading right with probability p enters a GP: as Gaussian noise of variance 1 - p (the
  // paper's mapping), declared with the problem's own likelihood (sensor_likelihood).
  static aippms::SensorNoise binary_noise(double p) { return aippms::SensorNoise::problem_defined(p, 1.0 - p); }

  // ISRS's bookkeeping in AgentState::problem_part: set (to this marker) once the agent has left the
  // start, null before. One marker per instance, so trials on different threads share no counter.
  std::shared_ptr<const void> left_start_ = std::make_shared<const bool>(true);
  int n_;
  double good_probability_;
  double info_weight_;
  std::array<double, 2> cost_;        // near, far
  std::array<double, 2> efficiency_;  // near, far
  double cheapest_start_edge_ = 1.0;
  std::vector<int> next_;
  std::vector<int> rocks_;         // rock cells, increasing
  std::vector<int> rock_index_;    // per vertex: index into rocks_, or -1
  std::vector<int> beacons_;       // beacon cells, increasing
  std::vector<int> beacon_index_;  // per vertex: index into beacons_, or -1
  std::vector<double> accuracy_;
  std::vector<bool> burnable_;  // per vertex, see the constructor
  bool start_walled_ = false;
};

aippms::PluginDescriptor describe() {
  using aippms::ParamSpec;
  aippms::PluginDescriptor d;
  d.kind = aippms::PluginKind::problem;
  d.name = "isrs";
  d.summary =
      "Information Search RockSample: sample good rocks on an n x n grid, sensing them from beacons, and return to "
      "(1,1) within a budget";
  d.parameters = {
      ParamSpec::integer("size", 10, "grid side n (start and goal (1,1))").at_least(2).at_most(1000),
      ParamSpec::integer("rocks", 10, "number of rocks k, on distinct random cells other than (1,1) (k <= n*n - 1)")
          .at_least(0),
      ParamSpec::integer("beacons", 10,
                         "number of beacons b, on distinct random cells holding no rock (rocks + beacons <= n*n)")
          .at_least(0),
      ParamSpec::real("good_probability", 0.5, "probability p that a rock is good, independently for every rock")
          .at_least(0.0)
          .at_most(1.0),
      ParamSpec::real("budget", 100.0,
                      "travel budget B; an action is feasible if spent + cost + dist(next, start) <= B")
          .above(0.0),
      ParamSpec::real("info_weight", 0.6,
                      "weight of the variance reduction TrSigma(b) - TrSigma(b') in the belief reward of sensing")
          .at_least(0.0),
      ParamSpec::real("near_cost", 0.5, "cost of the near sensor (sense_near, at a beacon)").above(0.0),
      ParamSpec::real("near_efficiency", 2.5,
                      "efficiency e of the near sensor: a reading is right with probability 0.5 (1 + 2^(-4 d / e))")
          .above(0.0),
      ParamSpec::real("far_cost", 2.0, "cost of the far sensor (sense_far, at a beacon)").above(0.0),
      ParamSpec::real("far_efficiency", 10.0,
                      "efficiency e of the far sensor: a reading is right with probability 0.5 (1 + 2^(-4 d / e))")
          .above(0.0),
  };
  d.capabilities.field = true;
  d.capabilities.belief_reward = true;
  d.capabilities.observation_likelihood = true;
  d.capabilities.sweep = false;
  d.capabilities.perfect_information = true;
  d.create_problem = [](const aippms::ParamValues& values, std::uint64_t instance_seed) {
    // The instance is the rock and beacon layout (from instance_seed); initial_state draws the goodness.
    IsrsSettings s;
    s.size = static_cast<int>(values.integer("size"));
    const std::int64_t rocks = values.integer("rocks"), beacons = values.integer("beacons");
    const std::int64_t cells = static_cast<std::int64_t>(s.size) * s.size;
    if (rocks > cells - 1)
      throw aippms::UsageError(fmt::format("isrs: {} rocks do not fit on a {} x {} board (at most {}: never at (1,1))",
                                           rocks, s.size, s.size, cells - 1));
    if (beacons > cells - rocks)
      throw aippms::UsageError(fmt::format(
          "isrs: {} rocks and {} beacons do not fit on a {} x {} board (at most {} together: a beacon never shares "
          "a cell with a rock)",
          rocks, beacons, s.size, s.size, cells));
    s.rocks = static_cast<int>(rocks);
    s.beacons = static_cast<int>(beacons);
    s.good_probability = values.real("good_probability");
    s.budget = values.real("budget");
    s.info_weight = values.real("info_weight");
    s.near_cost = values.real("near_cost");
    s.near_efficiency = values.real("near_efficiency");
    s.far_cost = values.real("far_cost");
    s.far_efficiency = values.real("far_efficiency");
    return std::static_pointer_cast<aippms::Problem>(std::make_shared<IsrsProblem>(s, instance_seed));
  };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
