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
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/settings_descriptors.hpp"
#include "tour_search.hpp"

namespace {

using aippms::Action;

using aippms::isrs::bad_reward;
using aippms::isrs::good_reward;
using aippms::isrs::move_count;
using aippms::isrs::Rock;
using aippms::isrs::rock_state;

enum IsrsAction : Action { up, down, left, right, sense_near, sense_far };
constexpr int isrs_action_count = 6;
constexpr std::array<const char*, isrs_action_count> action_names{"up",   "down",       "left",
                                                                  "right", "sense_near", "sense_far"};
constexpr std::array<int, move_count> move_dx{0, 0, -1, 1};
constexpr std::array<int, move_count> move_dy{1, -1, 0, 0};
constexpr double move_cost = 1.0;  // every edge of the grid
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

class IsrsProblem final : public aippms::FieldProblem,
                          public aippms::BeliefMdpModel,
                          public aippms::DiscreteField,
                          public aippms::PerfectInformation,
                          public aippms::FigureHints {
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
  // the budget (TourSearch::best_tour in tour_search.hpp: rock-free legs, or where no rock-free tour gets
  // home legs entering up to max_tour_entries bad rocks in all, -10 each, so that a walled-in start can
  // be left and reached; most reward, then fewest entries, then least length; Held-Karp for up to
  // `max_exact_rocks` good rocks, or `hindsight_exact_rocks` at PlanEffort::fast, else a heuristic tour).
  // At a walled-in start the spare budget is burned on the way, before the last entry; after the tour,
  // zero-reward moves next to the start (or sensing) until the episode ends. The value is what step()
  // pays for the plan. The bound is the same Held-Karp on plain grid distances without the penalties
  // (TourSearch::most_rocks: any walk that first enters the rocks S in some order is at least as long as
  // that tour, and earns at most 10 |S|); with more good rocks than that, or at PlanEffort::fast, 10 x
  // their number. value == bound proves the plan optimal.
  std::optional<aippms::PerfectInformationPlan> perfect_information_plan(const aippms::State& state,
                                                                         aippms::PlanEffort effort) const override {
    const bool best = effort == aippms::PlanEffort::best;
    const auto& world = aippms::as_field_state(state);
    const double remaining = budget() - world.agent.spent;
    constexpr double tolerance = 1e-9;
    std::vector<int> good;
    good_rocks(world, good);
    const int g = static_cast<int>(good.size());
    const aippms::isrs::TourSearch tours = tour_search();
    aippms::isrs::TourLegs legs;
    const aippms::isrs::Tour tour =
        tours.best_tour(world, good, remaining, best ? max_exact_rocks : hindsight_exact_rocks, legs);
    double bound = good_reward * g;
    if (best && g <= max_exact_rocks)
      bound = good_reward * static_cast<double>(tours.most_rocks(world.agent.location, good, remaining + tolerance));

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
  // of the best tour from where it leads (TourSearch::best_tour, the tour part of perfect_information_plan,
  // without the plan's replay and bound), Held-Karp up to hindsight_exact_rocks good rocks and the
  // heuristic tour beyond; an approximation of the perfect-information value where the heuristic is used,
  // where no tour with at most max_tour_entries bad rocks gets home (then 0), or where a walled-in start's
  // spare budget cannot be burned on the way home. Slack: the budget the tour leaves.
  bool perfect_information_action_values(const aippms::State& state, std::span<const Action> actions,
                                         std::vector<aippms::PerfectInformationValue>& out) const override {
    out.clear();
    aippms::FieldObservation o;
    std::vector<int> good;
    const aippms::isrs::TourSearch tours = tour_search();
    aippms::isrs::TourLegs legs;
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
      const aippms::isrs::Tour tour = tours.best_tour(next, good, remaining, hindsight_exact_rocks, legs);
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

  // The tour search (tour_search.hpp) over this instance's tables.
  aippms::isrs::TourSearch tour_search() const {
    return {graph(), start(), next_, rocks_, rock_index_, burnable_, start_walled_, cheapest_start_edge_};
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

// The parameters, each bound to its field of IsrsSettings (core/settings_schema.hpp).
void bind_parameters(aippms::SettingsSchema<IsrsSettings>& s) {
  using S = IsrsSettings;
  s.bind("size", &S::size, "grid side n (start and goal (1,1))").at_least(2).at_most(1000);
  s.bind("rocks", &S::rocks, "number of rocks k, on distinct random cells other than (1,1) (k <= n*n - 1)")
      .at_least(0);
  s.bind("beacons", &S::beacons,
         "number of beacons b, on distinct random cells holding no rock (rocks + beacons <= n*n)")
      .at_least(0);
  s.bind_probability("good_probability", &S::good_probability,
                     "probability p that a rock is good, independently for every rock");
  s.bind("budget", &S::budget, "travel budget B; an action is feasible if spent + cost + dist(next, start) <= B")
      .above(0.0);
  s.bind("info_weight", &S::info_weight,
         "weight of the variance reduction TrSigma(b) - TrSigma(b') in the belief reward of sensing")
      .at_least(0.0);
  s.bind("near_cost", &S::near_cost, "cost of the near sensor (sense_near, at a beacon)").above(0.0);
  s.bind("near_efficiency", &S::near_efficiency,
         "efficiency e of the near sensor: a reading is right with probability 0.5 (1 + 2^(-4 d / e))")
      .above(0.0);
  s.bind("far_cost", &S::far_cost, "cost of the far sensor (sense_far, at a beacon)").above(0.0);
  s.bind("far_efficiency", &S::far_efficiency,
         "efficiency e of the far sensor: a reading is right with probability 0.5 (1 + 2^(-4 d / e))")
      .above(0.0);
}

aippms::PluginDescriptor describe() {
  return aippms::problem_descriptor(
      "isrs",
      "Information Search RockSample: sample good rocks on an n x n grid, sensing them from beacons, and return to "
      "(1,1) within a budget",
      bind_parameters,
      [](const IsrsSettings& s, const aippms::ParamValues& values, std::uint64_t instance_seed) {
        // The instance is the rock and beacon layout (from instance_seed); initial_state draws the goodness.
        // Checked as given (64 bits), before the settings' ints are used.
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
        return std::make_shared<IsrsProblem>(s, instance_seed);
      });
}

}  // namespace

AIPPMS_PLUGIN(describe)
