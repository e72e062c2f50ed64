// `rover`: Rover Exploration (Ott, Balaban, Kochenderfer, ICRA 2023), exactly as this header says.
//
// An n x n grid, 8-connected; cell (x, y) (1-based, (1,1) bottom-left) is vertex (y-1)*n + (x-1), the
// numbering of LocationGraph::grid. The rover starts at (1,1) and must end at (n,n) within the budget
// (strict rule: spent + cost + dist(next, goal) < B). Each cell hides a rock type; moving or waiting reads
// the new cell with a noisy spectrometer, drilling reads the current cell exactly and pays +1 for a rock
// type not drilled before, -1 for a repeat.
//
// The hidden field (generate_field below) is the paper's: spatially correlated. With `field = independent`
// each cell instead draws its value on its own from the paper generator's marginal at that cell
// (value_prior): the same per-cell laws without the correlation, a model in which a per-cell belief with
// that prior is the exact posterior (for studies of what the correlation is worth).
//
// The spectrometer's noise is the paper's, N(0, sigma_s) rounded to 0.1. With `noise = discretized` it is
// k / 10 with P(k) proportional to exp(-k^2 / (200 sigma_s^2)) over the integers k (cut where a weight falls
// below 1e-17 of the largest): a law whose likelihood is the Gaussian density the beliefs use, so that a
// per-cell belief updated with it is the exact posterior (with sigma_s 0.1 the two laws differ by at most
// 0.016 in any P(k)).
//
// Actions are ids 0..9: up, down, left, right, NE, NW, SE, SW, wait, drill.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/latent_field.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/settings_descriptors.hpp"
#include "perfect_information.hpp"

namespace {

using aippms::Action;

enum RoverAction : Action { up, down, left, right, north_east, north_west, south_east, south_west, wait, drill };
constexpr int move_count = 8;
constexpr Action no_move = -1;
constexpr int rover_action_count = 10;
constexpr std::array<const char*, rover_action_count> action_names{"up", "down", "left", "right", "NE",
                                                                  "NW", "SE", "SW", "wait", "drill"};
constexpr std::array<int, move_count> move_dx{0, 0, -1, 1, 1, -1, 1, -1};
constexpr std::array<int, move_count> move_dy{1, -1, 0, 0, 1, 1, -1, -1};

// Field generation: the probability that a cell (other than the start) takes its neighbours' mean
// rather than 0.0.
constexpr double neighbour_mean_probability = 0.95;

// Readings and values compare equal within this tolerance (they are multiples of 0.1 computed exactly,
// but a belief MDP may hand us values that went through arithmetic).
constexpr double value_tolerance = 1e-9;

// Sensor ids of the rover's readings (Measurement::sensor).
constexpr int spectrometer_sensor = 0;
constexpr int drill_sensor = 1;

double round_to_tenth(double x) { return std::round(10.0 * x) / 10.0; }

// A spectrometer reading is a value plus a multiple of 0.1; as doubles, 0.3 + 0.1 and 0.2 + 0.2 differ in
// the last bit, which would make equal readings unequal observations (POMCP keys its tree by them). The
// sum rounded to 1e-9 is one double per real reading (far finer than any sensor here).
double canonical_reading(double x) { return std::round(x * 1e9) / 1e9; }

bool contains_value(std::span<const double> values, double v) {
  for (double d : values)
    if (std::abs(d - v) <= value_tolerance) return true;
  return false;
}

struct RoverSettings {
  int size = 10;
  int sample_types = 10;
  double budget = 100.0;
  double sigma_s = 0.1;
  double drill_cost = 3.0;
  double info_weight = 0.1;
  bool independent_cells = false;  // field = independent
  bool discretized_noise = false;  // noise = discretized
};

class RoverProblem final : public aippms::FieldProblem,
                           public aippms::BeliefMdpModel,
                           public aippms::DiscreteField,
                           public aippms::PerfectInformation,
                           public aippms::GridSweep,
                           public aippms::FigureHints,
                           public aippms::LatentFieldModel {
 public:
  explicit RoverProblem(const RoverSettings& s)
      : FieldProblem(aippms::LocationGraph::grid(s.size, aippms::GridConnectivity::eight), 0,
                     s.size * s.size - 1, s.budget, aippms::BudgetRule::strict),
        n_(s.size),
        beta_(s.sample_types),
        sigma_s_(s.sigma_s),
        reading_variance_(std::max(s.sigma_s * s.sigma_s, 1e-9)),
        drill_cost_(s.drill_cost),
        info_weight_(s.info_weight),
        independent_cells_(s.independent_cells) {
    if (s.discretized_noise && sigma_s_ > 0.0) {
      const double spread = 10.0 * sigma_s_;  // the standard deviation in tenths
      for (int k = 0; std::exp(-0.5 * (k / spread) * (k / spread)) >= 1e-17; ++k) noise_reach_ = k;
      for (int k = -noise_reach_; k <= noise_reach_; ++k)
        noise_weights_.push_back(std::exp(-0.5 * (k / spread) * (k / spread)));
    }
    // k / beta exactly (not k * (1/beta)), so that a value computed the same way compares equal.
    sample_types_.resize(beta_);
    for (int k = 0; k < beta_; ++k) sample_types_[k] = static_cast<double>(k) / static_cast<double>(beta_);
    // next_[v * 8 + m]: the cell reached by move m from v, or -1 off the grid.
    next_.assign(static_cast<std::size_t>(n_) * n_ * move_count, -1);
    for (int v = 0; v < n_ * n_; ++v) {
      const int x = v % n_ + 1, y = v / n_ + 1;
      for (int m = 0; m < move_count; ++m) next_[v * move_count + m] = graph().vertex_at(x + move_dx[m], y + move_dy[m]);
    }
    build_value_prior();
    if (independent_cells_ && value_prior_.empty())
      throw aippms::UsageError(fmt::format(
          "rover: field = independent draws each cell from the generator's marginal, which exists only for "
          "sample_types = 10 (not {})", beta_));
    if (!independent_cells_) build_latent_model();
    const double shortest = distance_to_goal(start());
    if (!aippms::within_budget(0.0, 0.0, shortest, budget(), budget_rule()))
      throw aippms::UsageError(fmt::format("rover: budget {} cannot reach the goal (shortest path costs {:.6g})",
                                           budget(), shortest));
  }

  // ---- Problem ----
  std::unique_ptr<aippms::State> initial_state(aippms::Rng& rng) const override {
    auto state = std::make_unique<aippms::FieldState>();
    state->agent = initial_agent();
    if (independent_cells_) {
      state->field.resize(static_cast<std::size_t>(n_) * n_);
      for (int v = 0; v < n_ * n_; ++v) state->field[v] = sample_types_[rng.categorical(value_prior(v))];
    } else {
      generate_field(rng, state->field);
    }
    return state;
  }

  double step(aippms::State& state, Action action, aippms::Rng& rng, aippms::Observation& observation) const override {
    auto& s = aippms::as_field_state(state);
    auto& o = aippms::as_field_observation(observation);
    o.measurements.resize(1);
    aippms::Measurement& m = o.measurements[0];
    double reward = 0.0;
    if (action == drill) {
      const int here = s.agent.location;
      const double value = s.field[here];
      o.location = here;
      m = aippms::Measurement::point(here, value, aippms::SensorNoise::exact(), drill_sensor);
      reward = contains_value(drilled(s.agent), value) ? -1.0 : 1.0;
    } else {
      const int next = next_location(s.agent.location, action);
      // The noise is rounded to 0.1, not the sum (the reference's spectrometer); or drawn in tenths.
      double noise = 0.0;
      if (!noise_weights_.empty()) noise = (rng.categorical(noise_weights_) - noise_reach_) / 10.0;
      else if (sigma_s_ > 0.0) noise = round_to_tenth(rng.normal(0.0, sigma_s_));
      o.location = next;
      m = aippms::Measurement::point(next, canonical_reading(s.field[next] + noise),
                                     aippms::SensorNoise::gaussian(reading_variance_), spectrometer_sensor);
    }
    advance(s.agent, action, o);
    return reward;
  }

  double observation_likelihood(const aippms::State& /*state*/, Action action, const aippms::State& next_state,
                                const aippms::Observation& observation) const override {
    const auto& next = aippms::as_field_state(next_state);
    const auto& o = aippms::as_field_observation(observation);
    if (o.location != next.agent.location || o.measurements.size() != 1) return 0.0;
    const aippms::Measurement& m = o.measurements[0];
    if (m.location() != next.agent.location) return 0.0;
    if ((action == drill) != (m.noise.kind == aippms::NoiseKind::exact) || m.terms.size() != 1) return 0.0;
    // Gaussian density for a spectrometer reading (the belief's model of it), 1/0 for a drill.
    return reading_likelihood(m, next.field[m.location()]);
  }

  int action_count() const override { return rover_action_count; }
  std::string action_name(Action action) const override {
    if (action < 0 || action >= rover_action_count) throw aippms::Error(fmt::format("rover: no action {}", action));
    return action_names[action];
  }
  std::string name() const override { return "rover"; }

  // ---- FieldProblem ----
  void feasible_actions(const aippms::AgentState& agent, std::vector<Action>& out) const override {
    out.clear();
    const int here = agent.location;
    for (int m = 0; m < move_count; ++m) {
      const int next = next_[here * move_count + m];
      if (next >= 0 && feasible(agent, cost_of(m), next)) out.push_back(m);
    }
    if (feasible(agent, 1.0, here)) out.push_back(wait);
    if (feasible(agent, drill_cost_, here)) out.push_back(drill);
  }

  double action_cost(const aippms::AgentState& /*agent*/, Action action) const override { return cost_of(action); }

  void advance(aippms::AgentState& agent, Action action, const aippms::FieldObservation& observation) const override {
    agent.steps += 1;
    agent.spent += cost_of(action);
    if (action == drill) {
      if (observation.measurements.empty())
        throw aippms::Error("rover: a drill observation must carry the drilled value");
      // The record is shared and immutable: a drill makes a new one with the value appended.
      auto record = std::make_shared<DrillRecord>();
      if (const auto* before = record_of(agent)) record->values = before->values;
      record->values.push_back(observation.measurements.front().reading);
      agent.problem_part = std::move(record);
      return;
    }
    agent.location = next_location(agent.location, action);
  }

  void observed_locations(const aippms::AgentState& agent, Action action, std::vector<int>& out) const override {
    out.clear();
    out.push_back(action == drill ? agent.location : next_location(agent.location, action));
  }

  std::span<const double> value_support(int /*location*/) const override { return sample_types_; }

  // The exact marginal of generate_field at each cell (empty when the rounded means are not all sample
  // types, which happens only for sample_types != 10).
  std::span<const double> value_prior(int location) const override {
    if (value_prior_.empty()) return {};
    return std::span<const double>(value_prior_).subspan(static_cast<std::size_t>(location) * beta_, beta_);
  }

  // A value sampled from a belief (a GP's is continuous) becomes the nearest sample type, so that a
  // simulated drill reads a value the world can hold and "already drilled" can fire in a search tree.
  void field_from_sample(std::span<const int> /*locations*/, std::span<double> values) const override {
    for (double& v : values) {
      const double k = std::clamp(std::round(v * beta_), 0.0, static_cast<double>(beta_ - 1));
      v = sample_types_[static_cast<std::size_t>(k)];
    }
  }

  aippms::GaussianProcessSuggestion suggested_gp_prior() const override {
    return {"squared_exponential", 1.0, 0.0};
  }

  double belief_reward(const aippms::FieldBelief& before, Action action, const aippms::FieldBelief& after) const override {
    if (action != drill) return info_weight_ * (before.total_variance() - after.total_variance());
    const int here = before.agent().location;
    const double mu = before.mean(here);
    const double sd = std::sqrt(std::max(before.variance(here), 0.0));
    const double rounded = round_to_tenth(mu);
    for (double d : drilled(before.agent())) {
      if (mu - 1.4 * sd <= d && d <= mu + 1.4 * sd) return -1.0;
      if (std::abs(rounded - d) <= value_tolerance) return -1.0;
    }
    return 1.0;
  }

  // Drilling: +1 times the probability that the cell holds a value not drilled yet, -1 times the rest.
  // A discrete belief gives the probabilities over the sample types; for a GP they are its density at
  // each sample type, normalised.
  std::optional<double> expected_reward(const aippms::FieldBelief& belief, Action action) const override {
    if (action != drill) return std::nullopt;
    const int here = belief.agent().location;
    const auto support = value_support(here);
    std::span<const double> probabilities = belief.probabilities(here);
    thread_local std::vector<double> weights;
    if (probabilities.size() != support.size()) {
      const double mu = belief.mean(here), variance = std::max(belief.variance(here), 1e-12);
      weights.resize(support.size());
      for (std::size_t i = 0; i < support.size(); ++i)
        weights[i] = std::exp(-0.5 * (support[i] - mu) * (support[i] - mu) / variance);
      probabilities = weights;
    }
    double total = 0.0, expected = 0.0;
    for (std::size_t i = 0; i < support.size(); ++i) {
      bool repeat = false;
      for (double d : drilled(belief.agent())) repeat |= std::abs(d - support[i]) <= value_tolerance;
      expected += probabilities[i] * (repeat ? -1.0 : 1.0);
      total += probabilities[i];
    }
    return total > 0.0 ? expected / total : 0.0;
  }

  // Perfect information: the best walk over (location, set of drilled values) within the budget: the
  // drill sites of best_drill_plan (perfect_information.hpp; exact for up to max_exact_values distinct new
  // values in the field, else greedy) with the bound it gives.
  std::optional<aippms::PerfectInformationPlan> perfect_information_plan(const aippms::State& state,
                                                                         aippms::PlanEffort /*effort*/) const override {
    const auto& world = aippms::as_field_state(state);
    std::vector<int> value_of;
    const int m = new_values(world, value_of);
    const aippms::rover::DrillPlan drills = aippms::rover::best_drill_plan(*this, drill_cost_, world.agent, value_of, m);

    // The actions: shortest paths between the sites with a drill at each, then to the goal, then wait
    // (drill only if nothing else is affordable) until nothing is feasible; rewards from step() itself.
    aippms::PerfectInformationPlan plan;
    plan.upper_bound = drills.upper_bound;
    aippms::FieldState s = world;
    aippms::FieldObservation o;
    aippms::Rng rng(0);  // the spectrometer's noise: it changes readings, never rewards
    std::vector<Action> feasible;
    auto take = [&](Action a) {
      plan.value += step(s, a, rng, o);
      plan.actions.push_back(a);
    };
    auto walk_to = [&](int target) {
      const std::vector<double>& to = graph().distances_to(target);
      while (s.agent.location != target) {
        Action chosen = no_move;
        for (int mv = 0; mv < move_count; ++mv) {
          const int next = next_[s.agent.location * move_count + mv];
          if (next >= 0 && std::abs(cost_of(mv) + to[next] - to[s.agent.location]) <= 1e-9) {
            chosen = mv;
            break;
          }
        }
        if (chosen == no_move) throw aippms::Error("rover: no shortest-path move (perfect_information_plan)");
        take(chosen);
      }
    };
    for (int site : drills.sites) {
      walk_to(site);
      take(drill);
    }
    walk_to(goal());
    for (;;) {
      feasible_actions(s.agent, feasible);
      if (feasible.empty()) break;
      Action a = feasible.back() == drill && feasible.size() > 1 ? feasible[feasible.size() - 2] : feasible.back();
      if (std::find(feasible.begin(), feasible.end(), wait) != feasible.end()) a = wait;
      take(a);
    }
    return plan;
  }

  // The same optimum for every first action at once (hindsight planners call this on many sampled
  // fields), from the backward DP of perfect_information.hpp: an action's value is its reward plus the
  // most values a mask holds whose cheapest start from the action's next location fits the budget left
  // (strict rule). The slack is the budget that best plan leaves.
  bool perfect_information_action_values(const aippms::State& state, std::span<const Action> actions,
                                         std::vector<aippms::PerfectInformationValue>& out) const override {
    const auto& world = aippms::as_field_state(state);
    const aippms::AgentState& agent = world.agent;
    std::vector<int> value_of;
    const int m = new_values(world, value_of);
    if (m > aippms::rover::max_exact_values) return PerfectInformation::perfect_information_action_values(state, actions, out);
    const aippms::rover::DrillValueTable table(*this, drill_cost_, agent, value_of, m);
    out.clear();
    for (Action a : actions) {
      double reward = 0.0;
      int next = agent.location;
      int drilled = -1;  // the new value a drill here takes (-1: none, or a repeat)
      if (a == drill) {
        drilled = value_of[agent.location];
        reward = drilled >= 0 ? 1.0 : -1.0;
      } else {
        next = next_location(agent.location, a);
      }
      const double spent = agent.spent + cost_of(a);
      const aippms::rover::DrillValueTable::MostNewValues best = table.most_new_values(next, spent, drilled);
      out.push_back({reward + best.count, budget() - spent - best.cost});
    }
    return true;
  }

  std::optional<std::string> action_mark(Action action) const override {
    if (action == drill) return "drill site";
    return std::nullopt;
  }

  aippms::SweepActions sweep_actions() const override {
    return aippms::SweepActions{up, down, right, drill, wait};
  }

 private:
  // The rover's own bookkeeping in AgentState::problem_part: the values drilled so far, in order.
  struct DrillRecord {
    std::vector<double> values;
  };
  static const DrillRecord* record_of(const aippms::AgentState& agent) {
    return static_cast<const DrillRecord*>(agent.problem_part.get());
  }
  static std::span<const double> drilled(const aippms::AgentState& agent) {
    const DrillRecord* record = record_of(agent);
    return record ? std::span<const double>(record->values) : std::span<const double>();
  }

  // The distinct values of `world`'s field not drilled yet, numbered 0..m-1 in vertex order; value_of
  // gets each cell's number (-1: its value was drilled before, drilling it repeats). Returns m.
  int new_values(const aippms::FieldState& world, std::vector<int>& value_of) const {
    const int cells = n_ * n_;
    std::vector<double> values;
    value_of.assign(static_cast<std::size_t>(cells), -1);
    for (int v = 0; v < cells; ++v) {
      const double x = world.field[v];
      if (contains_value(drilled(world.agent), x)) continue;
      int index = -1;
      for (std::size_t i = 0; i < values.size(); ++i)
        if (std::abs(values[i] - x) <= value_tolerance) index = static_cast<int>(i);
      if (index < 0) {
        index = static_cast<int>(values.size());
        values.push_back(x);
      }
      value_of[v] = index;
    }
    return static_cast<int>(values.size());
  }

  double cost_of(Action action) const {
    if (action >= up && action <= right) return 1.0;
    if (action >= north_east && action <= south_west) return std::numbers::sqrt2;  // the graph's diagonal cost
    if (action == wait) return 1.0;
    if (action == drill) return drill_cost_;
    throw aippms::Error(fmt::format("rover: no action {}", action));
  }

  int next_location(int location, Action action) const {
    if (action == wait || action == drill) return location;
    if (action < 0 || action >= move_count) throw aippms::Error(fmt::format("rover: no action {}", action));
    const int next = next_[location * move_count + action];
    if (next < 0)
      throw aippms::Error(fmt::format("rover: action {} leaves the grid at vertex {}", action_names[action], location));
    return next;
  }

  // Field generation: init i.i.d. uniform over the sample types (vertex order); then,
  // in vertex order, every cell but (1,1) draws a Bernoulli(0.95): on success it becomes the mean of init
  // over its in-bounds 4-neighbours rounded to 1 decimal, otherwise 0.0; (1,1) is 0.0 and draws nothing.
  void generate_field(aippms::Rng& rng, std::vector<double>& field) const {
    const int cells = n_ * n_;
    std::vector<int> init(cells);
    for (int v = 0; v < cells; ++v) init[v] = rng.uniform_int(beta_);
    field.assign(cells, 0.0);
    for (int v = 0; v < cells; ++v) {
      if (v == start()) continue;
      if (!rng.bernoulli(neighbour_mean_probability)) continue;
      int sum = 0, count = 0;
      for (int m = up; m <= right; ++m) {
        const int w = next_[v * move_count + m];
        if (w < 0) continue;
        sum += init[w];
        ++count;
      }
      field[v] = neighbour_mean(sum, count);
    }
  }

  // ---- LatentFieldModel: the generator above, with each cell's initial type as a latent ----
  // None for independent cells (parents_ is then empty): their values have no latents in common.
  int latent_count() const override { return value_prior_.empty() || independent_cells_ ? 0 : n_ * n_; }
  int latent_values() const override { return beta_; }
  std::span<const int> latent_parents(int location) const override {
    const auto first = static_cast<std::size_t>(parent_offsets_.at(static_cast<std::size_t>(location)));
    return std::span<const int>(parents_).subspan(first, parent_offsets_[location + 1] - first);
  }
  // The start holds 0.0; another cell 0.0 with probability 1 - 0.95, else the sample type of its
  // neighbours' rounded mean.
  void value_given_latents(int /*location*/, std::span<const int> parent_values, std::span<double> out) const override {
    std::fill(out.begin(), out.end(), 0.0);
    if (parent_values.empty()) {
      out[0] = 1.0;
      return;
    }
    int sum = 0;
    for (int k : parent_values) sum += k;
    out[0] += 1.0 - neighbour_mean_probability;
    out[mean_type_[parent_values.size()][sum]] += neighbour_mean_probability;
  }

  // The mean of `count` initial types summing to `sum` (as type indices), rounded to 1 decimal: the mean is
  // sum / (beta * count); its rounding is r / 10 for the integer r below, and r / 10.0 is the same double
  // as the sample type r / 10 when beta = 10.
  double neighbour_mean(int sum, int count) const {
    const double r = std::round(10.0 * sum / (static_cast<double>(beta_) * count));
    return r / 10.0;
  }

  // value_prior_: per cell, the probability of each sample type under generate_field: the start holds
  // 0.0; any other cell 0.0 with probability 1 - neighbour_mean_probability, else the rounded mean of its
  // in-bounds 4-neighbours' initial types (each uniform, so the sum's law is a convolution).
  void build_value_prior() {
    const int cells = n_ * n_;
    std::vector<double> prior(static_cast<std::size_t>(cells) * beta_, 0.0);
    for (int v = 0; v < cells; ++v) {
      double* p = &prior[static_cast<std::size_t>(v) * beta_];
      if (v == start()) {
        p[0] = 1.0;
        continue;
      }
      int count = 0;
      for (int m = up; m <= right; ++m) count += next_[v * move_count + m] >= 0 ? 1 : 0;
      std::vector<double> sum_law{1.0};  // P(sum of the first i neighbours' types = s)
      for (int i = 0; i < count; ++i) {
        std::vector<double> next(sum_law.size() + beta_ - 1, 0.0);
        for (std::size_t s = 0; s < sum_law.size(); ++s)
          for (int k = 0; k < beta_; ++k) next[s + k] += sum_law[s] / beta_;
        sum_law = std::move(next);
      }
      p[0] += 1.0 - neighbour_mean_probability;
      for (std::size_t s = 0; s < sum_law.size(); ++s) {
        const double value = neighbour_mean(static_cast<int>(s), count);
        const auto type = std::find_if(sample_types_.begin(), sample_types_.end(),
                                       [&](double t) { return std::abs(t - value) <= value_tolerance; });
        if (type == sample_types_.end()) return;  // not representable: the problem states no prior
        p[type - sample_types_.begin()] += neighbour_mean_probability * sum_law[s];
      }
    }
    value_prior_ = std::move(prior);
  }

  // parents_: every cell's in-bounds 4-neighbours (none for the start), cell v's at parent_offsets_[v] ..
  // parent_offsets_[v + 1]; mean_type_[count][sum]: the sample type of neighbour_mean(sum, count). Built
  // only where value_prior_ is (the rounded means are sample types).
  void build_latent_model() {
    if (value_prior_.empty()) return;
    const int cells = n_ * n_;
    parent_offsets_.assign(1, 0);
    for (int v = 0; v < cells; ++v) {
      for (int m = up; m <= right && v != start(); ++m)
        if (next_[v * move_count + m] >= 0) parents_.push_back(next_[v * move_count + m]);
      parent_offsets_.push_back(static_cast<int>(parents_.size()));
    }
    mean_type_.assign(5, {});
    for (int count = 1; count <= 4; ++count)
      for (int sum = 0; sum <= count * (beta_ - 1); ++sum) {
        const double value = neighbour_mean(sum, count);
        const auto type = std::find_if(sample_types_.begin(), sample_types_.end(),
                                       [&](double t) { return std::abs(t - value) <= value_tolerance; });
        mean_type_[count].push_back(static_cast<int>(type - sample_types_.begin()));
      }
  }

  int n_;
  int beta_;
  double sigma_s_;
  double reading_variance_;
  double drill_cost_;
  double info_weight_;
  bool independent_cells_;
  std::vector<double> noise_weights_;  // noise = discretized: the weights of k = -noise_reach_ .. noise_reach_
  int noise_reach_ = 0;
  std::vector<double> sample_types_;
  std::vector<double> value_prior_;  // cells x beta, see build_value_prior (empty: none)
  std::vector<int> next_;
  std::vector<int> parents_, parent_offsets_;
  std::vector<std::vector<int>> mean_type_;
};

// The parameters, each bound to its field of RoverSettings (core/settings_schema.hpp); field and noise are
// words read into bools.
void bind_parameters(aippms::SettingsSchema<RoverSettings>& s) {
  s.bind("size", &RoverSettings::size, "grid side n (start (1,1), goal (n,n))").at_least(2).at_most(1000);
  s.bind("sample_types", &RoverSettings::sample_types,
         "number of rock types beta: values 0, 1/beta, ..., 1 - 1/beta")
      .at_least(1)
      .at_most(1000);
  s.bind("budget", &RoverSettings::budget,
         "travel budget B; an action is feasible if spent + cost + dist(next, goal) < B")
      .above(0.0);
  s.bind("sigma_s", &RoverSettings::sigma_s, "spectrometer noise standard deviation (the noise is rounded to 0.1)")
      .at_least(0.0);
  s.bind("drill_cost", &RoverSettings::drill_cost,
         "cost of the drill action (> 0, or drilling at the goal would never end)")
      .above(0.0);
  s.bind("info_weight", &RoverSettings::info_weight,
         "lambda: weight of the variance reduction TrSigma(b) - TrSigma(b') in the belief reward")
      .at_least(0.0);
  s.bind_choice("field", &RoverSettings::independent_cells, {{"generator", false}, {"independent", true}},
                "how the hidden field is drawn: generator = the paper's (each cell the rounded mean of its "
                "4-neighbours' initial types, or 0.0 with probability 0.05); independent = each cell on its own "
                "from the generator's marginal there (same per-cell laws, no spatial correlation; sample_types = "
                "10)");
  s.bind_choice("noise", &RoverSettings::discretized_noise, {{"rounded", false}, {"discretized", true}},
                "the spectrometer's noise in tenths: rounded = N(0, sigma_s) rounded to 0.1 (the paper's); "
                "discretized = k / 10 with P(k) proportional to the Gaussian density exp(-k^2 / (200 sigma_s^2)), "
                "whose per-cell posterior is exactly the beliefs' Gaussian update");
}

aippms::PluginDescriptor describe() {
  return aippms::problem_descriptor(
      "rover",
      "Rover Exploration: drill distinct rock types on an n x n grid from (1,1) to (n,n) within a budget",
      bind_parameters, [](const RoverSettings& s, std::uint64_t /*instance_seed*/) {
        // The instance is the grid alone (no randomness); the hidden field is drawn by initial_state.
        return std::make_shared<RoverProblem>(s);
      });
}

}  // namespace

AIPPMS_PLUGIN(describe)
