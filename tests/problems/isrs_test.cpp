// The `isrs` problem plugin, through the registry and the public interfaces (the semantics in the
// header of problems/isrs/isrs.cpp). Numbers are worked out by hand in the comments.
//
// The layout of an instance is random (from the instance seed), so the tests find it through the public
// interface: a rock cell is a location whose value support is {0, 1}; a beacon is a cell where
// sense_near is feasible with the budget to spare.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/format.h>

#include "support/interfaces.hpp"
#include "support/known_field.hpp"
#include "aippms/search/belief_mdp.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

// p = 0.5 (1 + 2^(-4 d / e)) for the default efficiencies, near e = 2.5 and far e = 10:
constexpr double near_d1 = 0.6649384888466118;      // 0.5 (1 + 2^-1.6)
constexpr double far_d1 = 0.8789291416275995;       // 0.5 (1 + 2^-0.4)
constexpr double near_d5 = 0.501953125;             // 0.5 (1 + 2^-8)
constexpr double far_d5 = 0.625;                    // 0.5 (1 + 2^-2)
constexpr double near_sqrt2 = 0.6041878030153548;   // 0.5 (1 + 2^(-4 sqrt2 / 2.5)) = 0.5 (1 + 2^-2.2627)
constexpr double far_sqrt2 = 0.8378171730606174;    // 0.5 (1 + 2^(-4 sqrt2 / 10)) = 0.5 (1 + 2^-0.5657)

int cell(int x, int y, int n = 10) { return (y - 1) * n + (x - 1); }
int x_of(int v, int n = 10) { return v % n + 1; }
int y_of(int v, int n = 10) { return v / n + 1; }

using test::action_named;
using test::feasible_names;

bool has(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

// ISRS records that the agent has left the start in AgentState::problem_part (the end rule at the start
// reads it). That part is the problem's own, so the tests take it from the problem's advance(): the part
// of an agent that has made one move away from the start.
std::shared_ptr<const void> left_start(const FieldProblem& problem) {
  const AgentState start = problem.initial_agent();
  std::vector<Action> actions;
  problem.feasible_actions(start, actions);
  for (Action a : actions) {
    AgentState moved = start;
    problem.advance(moved, a, FieldObservation{});
    if (moved.location != problem.start()) return moved.problem_part;
  }
  ADD_FAILURE() << "no move leaves the start";
  return nullptr;
}
bool has_left_start(const FieldProblem& problem, const AgentState& agent) {
  return agent.problem_part != nullptr && agent.problem_part == left_start(problem);
}

// `bookkeeping`: the problem's part of the agent state (left_start(problem) once the agent has left the
// start, null before).
AgentState agent_at(int v, double spent = 0.0, std::shared_ptr<const void> bookkeeping = nullptr) {
  AgentState agent;
  agent.location = v;
  agent.spent = spent;
  agent.problem_part = std::move(bookkeeping);
  return agent;
}

// An ISRS reading that is right with probability p: the problem's own noise (its sensor_likelihood), which
// a GP sees as Gaussian noise of variance 1 - p.
SensorNoise binary(double p) { return SensorNoise::problem_defined(p, 1.0 - p); }

std::vector<int> rock_cells(const FieldProblem& problem) {
  std::vector<int> out;
  for (int v = 0; v < problem.graph().size(); ++v)
    if (discrete_field(problem).value_support(v).size() == 2) out.push_back(v);
  return out;
}

std::vector<int> beacon_cells(const FieldProblem& problem) {
  std::vector<int> out;
  for (int v = 0; v < problem.graph().size(); ++v)
    if (has(feasible_names(problem, agent_at(v)), "sense_near")) out.push_back(v);
  return out;
}

// A world with every rock at `goodness` (1 good, 0 bad) and 0 elsewhere.
FieldState world_of(const FieldProblem& problem, AgentState agent, double goodness) {
  FieldState state;
  state.agent = std::move(agent);
  state.field.assign(problem.graph().size(), 0.0);
  for (int r : rock_cells(problem)) state.field[r] = goodness;
  return state;
}

std::shared_ptr<const FieldProblem> make_isrs(const std::vector<std::string>& settings, std::uint64_t seed = 1) {
  auto problem = test::make_field_problem("isrs", settings, seed);
  if (!problem) throw std::runtime_error("isrs is not a field problem");
  return problem;
}

// A 2 x 2 board with its two rocks at (2,1) and (2,2) (and so beacons at (1,1) and (1,2)): from (1,1) the
// rocks are at distance 1 and sqrt(2). The first instance seed with that layout.
std::shared_ptr<const FieldProblem> two_rock_board() {
  for (std::uint64_t seed = 1; seed < 200; ++seed) {
    auto problem = make_isrs({"size=2", "rocks=2", "beacons=2"}, seed);
    if (rock_cells(*problem) == std::vector<int>{cell(2, 1, 2), cell(2, 2, 2)}) return problem;
  }
  ADD_FAILURE() << "no seed below 200 puts the rocks at (2,1) and (2,2)";
  return nullptr;
}

// A belief with a given mean per location, a fixed TrSigma and, optionally, probabilities over {0, 1}.
class FixedBelief final : public FieldBelief {
 public:
  FixedBelief(std::shared_ptr<const FieldProblem> problem, AgentState agent, double mean, double total_variance,
              std::optional<double> p_good = std::nullopt)
      : FieldBelief(std::move(problem), std::move(agent)), mean_(mean), total_(total_variance) {
    if (p_good) probabilities_ = {1.0 - *p_good, *p_good};
  }
  double mean(int) const override { return mean_; }
  double variance(int) const override { return 0.0; }
  double total_variance() const override { return total_; }
  void sample_field(std::span<const int>, Rng&, std::span<double> out) const override {
    std::fill(out.begin(), out.end(), mean_);
  }
  std::shared_ptr<const FieldBelief> conditioned(AgentState next_agent, std::span<const Measurement>) const override {
    return std::make_shared<FixedBelief>(problem_pointer(), std::move(next_agent), mean_, total_);
  }
  std::span<const double> probabilities(int) const override { return probabilities_; }

 private:
  double mean_, total_;
  std::vector<double> probabilities_;
};

std::string usage_error_of_creation(const std::vector<std::string>& settings) { return test::problem_creation_error("isrs", settings); }

TEST(IsrsProblem, InstanceShape) {
  const auto problem = make_isrs({});
  EXPECT_EQ(problem->name(), "isrs");
  EXPECT_EQ(problem->graph().size(), 100);
  EXPECT_EQ(problem->graph().grid_size(), 10);
  test::expect_route_and_budget(*problem, cell(1, 1), cell(1, 1), BudgetRule::inclusive, 100.0);
  EXPECT_DOUBLE_EQ(problem->distance_to_goal(cell(10, 10)), 18.0);  // Manhattan distance back to (1,1)
  EXPECT_DOUBLE_EQ(problem->distance_to_goal(cell(4, 2)), 4.0);
  EXPECT_DOUBLE_EQ(problem->discount(), 1.0);
  test::expect_action_names(*problem, {"up", "down", "left", "right", "sense_near", "sense_far"});
  test::expect_suggested_gp_prior(*problem, "squared_exponential", 0.5, 0.0);
  const AgentState start = problem->initial_agent();
  EXPECT_EQ(start.location, cell(1, 1));
  EXPECT_EQ(start.spent, 0.0);
  EXPECT_FALSE(has_left_start(*problem, start));
  // Costs: moves 1, near 0.5, far 2.
  EXPECT_DOUBLE_EQ(problem->action_cost(start, action_named(*problem, "up")), 1.0);
  EXPECT_DOUBLE_EQ(problem->action_cost(start, action_named(*problem, "left")), 1.0);
  EXPECT_DOUBLE_EQ(problem->action_cost(start, action_named(*problem, "sense_near")), 0.5);
  EXPECT_DOUBLE_EQ(problem->action_cost(start, action_named(*problem, "sense_far")), 2.0);
  const auto costly = make_isrs({"near_cost=0.25", "far_cost=3"});
  EXPECT_DOUBLE_EQ(costly->action_cost(start, action_named(*costly, "sense_near")), 0.25);
  EXPECT_DOUBLE_EQ(costly->action_cost(start, action_named(*costly, "sense_far")), 3.0);
}

TEST(IsrsProblem, InstanceGenerationPlacesDistinctRocksAndBeacons) {
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const auto problem = make_isrs({"rocks=25", "beacons=25"}, seed);
    const auto rocks = rock_cells(*problem);
    const auto beacons = beacon_cells(*problem);
    ASSERT_EQ(rocks.size(), 25u) << seed;  // distinct by construction: one support per location
    ASSERT_EQ(beacons.size(), 25u) << seed;
    EXPECT_EQ(std::count(rocks.begin(), rocks.end(), cell(1, 1)), 0) << seed;
    for (int b : beacons) EXPECT_EQ(std::count(rocks.begin(), rocks.end(), b), 0) << "beacon on a rock, seed " << seed;
    // Support {0, 1} at rocks, {0} everywhere else.
    for (int v = 0; v < 100; ++v) {
      const auto support = discrete_field(*problem).value_support(v);
      if (std::count(rocks.begin(), rocks.end(), v)) {
        EXPECT_EQ(std::vector<double>(support.begin(), support.end()), (std::vector<double>{0.0, 1.0}));
      } else {
        EXPECT_EQ(std::vector<double>(support.begin(), support.end()), (std::vector<double>{0.0}));
      }
    }
  }
  // Deterministic per instance seed; different seeds give different layouts.
  const auto a = make_isrs({}, 7), b = make_isrs({}, 7), c = make_isrs({}, 8);
  EXPECT_EQ(rock_cells(*a), rock_cells(*b));
  EXPECT_EQ(beacon_cells(*a), beacon_cells(*b));
  EXPECT_NE(rock_cells(*a), rock_cells(*c));
  EXPECT_NE(beacon_cells(*a), beacon_cells(*c));
  // Defaults: 10 rocks, 10 beacons.
  EXPECT_EQ(rock_cells(*a).size(), 10u);
  EXPECT_EQ(beacon_cells(*a).size(), 10u);
  // Zero of each.
  const auto empty = make_isrs({"rocks=0", "beacons=0"});
  EXPECT_TRUE(rock_cells(*empty).empty());
  EXPECT_TRUE(beacon_cells(*empty).empty());
}

TEST(IsrsProblem, InstanceGenerationFollowsTheDocumentedDrawOrder) {
  // Rebuilt independently: rocks by a partial Fisher-Yates shuffle of every vertex but (1,1) (increasing
  // order), then beacons by the same shuffle of the vertices without a rock; both kept sorted.
  auto pick = [](std::vector<int> c, int k, Rng& rng) {
    for (int i = 0; i < k; ++i) std::swap(c[i], c[i + static_cast<int>(rng.below(c.size() - i))]);
    c.resize(k);
    std::sort(c.begin(), c.end());
    return c;
  };
  for (std::uint64_t seed : {3u, 4u, 5u}) {
    const auto problem = make_isrs({"rocks=12", "beacons=9"}, seed);
    Rng rng(seed);
    std::vector<int> candidates;
    for (int v = 1; v < 100; ++v) candidates.push_back(v);
    const auto rocks = pick(candidates, 12, rng);
    candidates.clear();
    for (int v = 0; v < 100; ++v)
      if (!std::binary_search(rocks.begin(), rocks.end(), v)) candidates.push_back(v);
    const auto beacons = pick(candidates, 9, rng);
    EXPECT_EQ(rock_cells(*problem), rocks) << seed;
    EXPECT_EQ(beacon_cells(*problem), beacons) << seed;
  }
}

TEST(IsrsProblem, AFullBoardPutsABeaconAtTheStart) {
  // 3 x 3 with 8 rocks: every cell but (1,1) holds a rock, and the one beacon must be at (1,1).
  const auto problem = make_isrs({"size=3", "rocks=8", "beacons=1"});
  EXPECT_EQ(rock_cells(*problem).size(), 8u);
  EXPECT_EQ(beacon_cells(*problem), (std::vector<int>{cell(1, 1, 3)}));
}

TEST(IsrsProblem, InitialStateDrawsEachRockGoodWithTheGoodProbability) {
  const auto problem = make_isrs({"rocks=25", "beacons=10"});
  const auto rocks = rock_cells(*problem);
  auto field_of = [&](const FieldProblem& p, std::uint64_t seed) {
    Rng rng(seed);
    auto state = p.initial_state(rng);
    const auto& s = as_field_state(*state);
    EXPECT_EQ(s.agent.location, cell(1, 1));
    EXPECT_EQ(s.agent.spent, 0.0);
    EXPECT_FALSE(has_left_start(p, s.agent));
    return s.field;
  };
  EXPECT_EQ(field_of(*problem, 42), field_of(*problem, 42));
  EXPECT_NE(field_of(*problem, 42), field_of(*problem, 43));
  int good = 0;
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    const auto field = field_of(*problem, seed);
    ASSERT_EQ(field.size(), 100u);
    for (int v = 0; v < 100; ++v) {
      if (std::binary_search(rocks.begin(), rocks.end(), v)) {
        EXPECT_TRUE(field[v] == 0.0 || field[v] == 1.0) << field[v];
        good += field[v] == 1.0;
      } else {
        EXPECT_EQ(field[v], 0.0);
      }
    }
  }
  // 10000 rocks at p = 0.5: the frequency's sd is 0.005.
  EXPECT_NEAR(good / 10000.0, 0.5, 0.02);
  // p = 1: every rock good; p = 0: every rock bad; the draw order is one Bernoulli per rock, in vertex order.
  const auto all_good = make_isrs({"rocks=25", "beacons=10", "good_probability=1"});
  const auto all_bad = make_isrs({"rocks=25", "beacons=10", "good_probability=0"});
  for (int r : rocks) {
    EXPECT_EQ(field_of(*all_good, 5)[r], 1.0);
    EXPECT_EQ(field_of(*all_bad, 5)[r], 0.0);
  }
  Rng replay(9);
  const auto field = field_of(*problem, 9);
  for (int r : rocks) EXPECT_EQ(field[r], replay.bernoulli(0.5) ? 1.0 : 0.0) << r;
}

TEST(IsrsProblem, SensingAccuracyAtDistanceZeroOneAndFive) {
  // One rock; the agent is put at distance 0 (on the rock), 1 (a 4-neighbour) and 5 (3 across, 4 up or
  // down: a 3-4-5 triangle), wherever the rock is. Sensing works from any cell (feasible_actions offers
  // it at beacons only, and a beacon is never on a rock, so distance 0 needs a hand-built state).
  const auto problem = make_isrs({"rocks=1", "beacons=3", "budget=1000"});
  const int rock = rock_cells(*problem).at(0);
  const int rx = x_of(rock), ry = y_of(rock);
  const int at0 = rock;
  const int at1 = ry < 10 ? cell(rx, ry + 1) : cell(rx, ry - 1);
  const int at5 = cell(rx + 3 <= 10 ? rx + 3 : rx - 3, ry + 4 <= 10 ? ry + 4 : ry - 4);
  struct Case {
    int location;
    const char* sensor;
    double p;
  };
  const std::vector<Case> cases{{at0, "sense_near", 1.0},     {at0, "sense_far", 1.0},
                                {at1, "sense_near", near_d1}, {at1, "sense_far", far_d1},
                                {at5, "sense_near", near_d5}, {at5, "sense_far", far_d5}};
  Rng rng(17);
  auto obs = problem->make_observation();
  for (const auto& c : cases) {
    FieldState world = world_of(*problem, agent_at(c.location, 10.0, left_start(*problem)), 1.0);
    const auto before = world.field;
    EXPECT_EQ(problem->step(world, action_named(*problem, c.sensor), rng, *obs), 0.0);
    const auto& o = as_field_observation(*obs);
    EXPECT_EQ(o.location, c.location);
    ASSERT_EQ(o.measurements.size(), 1u);
    const Measurement& m = o.measurements[0];
    EXPECT_EQ(m.location(), rock);
    EXPECT_EQ(m.noise.kind, NoiseKind::problem);
    EXPECT_NEAR(m.noise.parameter, c.p, 1e-15) << c.sensor << " at " << c.location;
    EXPECT_NEAR(m.noise.variance, 1.0 - c.p, 1e-15);  // the GP's view: Gaussian noise of variance 1 - p
    EXPECT_TRUE(m.reading == 0.0 || m.reading == 1.0);
    if (c.p == 1.0) {
      EXPECT_EQ(m.reading, 1.0);  // a perfect reading of a good rock
    }
    EXPECT_EQ(world.field, before);  // sensing changes nothing
    EXPECT_EQ(world.agent.location, c.location);
    EXPECT_DOUBLE_EQ(world.agent.spent, 10.0 + (std::string(c.sensor) == "sense_near" ? 0.5 : 2.0));
    EXPECT_EQ(world.agent.steps, 1);
  }
  // The efficiencies are parameters: near e = 5 at distance 5 gives 0.5 (1 + 2^-4) = 0.53125.
  const auto tuned = make_isrs({"rocks=1", "beacons=3", "near_efficiency=5"});
  ASSERT_EQ(rock_cells(*tuned), rock_cells(*problem));  // the layout does not depend on the sensors
  FieldState world = world_of(*tuned, agent_at(at5), 0.0);
  tuned->step(world, action_named(*tuned, "sense_near"), rng, *obs);
  EXPECT_DOUBLE_EQ(as_field_observation(*obs).measurements.at(0).noise.parameter, 0.53125);
}

TEST(IsrsProblem, SensingReadsEveryRockAtABeacon) {
  // The 2 x 2 board: from (1,1), rock (2,1) is at distance 1 and rock (2,2) at sqrt(2).
  const auto problem = two_rock_board();
  ASSERT_TRUE(problem);
  FieldState world = world_of(*problem, agent_at(cell(1, 1, 2)), 0.0);
  Rng rng(3);
  auto obs = problem->make_observation();
  for (const char* sensor : {"sense_near", "sense_far"}) {
    problem->step(world, action_named(*problem, sensor), rng, *obs);
    const auto& o = as_field_observation(*obs);
    ASSERT_EQ(o.measurements.size(), 2u);
    EXPECT_EQ(o.measurements[0].location(), cell(2, 1, 2));
    EXPECT_EQ(o.measurements[1].location(), cell(2, 2, 2));
    const bool near = std::string(sensor) == "sense_near";
    EXPECT_NEAR(o.measurements[0].noise.parameter, near ? near_d1 : far_d1, 1e-15);
    EXPECT_NEAR(o.measurements[1].noise.parameter, near ? near_sqrt2 : far_sqrt2, 1e-15);
  }
}

TEST(IsrsProblem, SensingActionsOnlyAtBeacons) {
  const auto problem = make_isrs({"rocks=10", "beacons=10"}, 11);
  const auto beacons = beacon_cells(*problem);
  ASSERT_EQ(beacons.size(), 10u);
  int checked = 0;
  for (int v = 0; v < 100; ++v) {
    const auto names = feasible_names(*problem, agent_at(v, 0.0, v != 0 ? left_start(*problem) : nullptr));
    const bool beacon = std::binary_search(beacons.begin(), beacons.end(), v);
    EXPECT_EQ(has(names, "sense_near"), beacon) << v;
    EXPECT_EQ(has(names, "sense_far"), beacon) << v;
    ++checked;
  }
  EXPECT_EQ(checked, 100);
  // Moves stay on the grid: at (1,1) only up and right; at (10,10) only down and left; inside all four.
  auto moves = [&](int v) {
    std::vector<std::string> out;
    for (const auto& name : feasible_names(*problem, agent_at(v, 0.0, left_start(*problem))))
      if (name != "sense_near" && name != "sense_far") out.push_back(name);
    return out;
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(moves(cell(1, 1)), (V{"up", "right"}));
  EXPECT_EQ(moves(cell(10, 10)), (V{"down", "left"}));
  EXPECT_EQ(moves(cell(1, 10)), (V{"down", "right"}));
  EXPECT_EQ(moves(cell(10, 1)), (V{"up", "left"}));
  EXPECT_EQ(moves(cell(5, 5)), (V{"up", "down", "left", "right"}));
  // At a beacon with budget for the near sensor only (spent + 0.5 + dist <= B, spent + 2 + dist > B).
  const int b = beacons.back() != cell(1, 1) ? beacons.back() : beacons.front();
  ASSERT_NE(b, cell(1, 1));
  const double dist = problem->distance_to_goal(b);
  const auto tight = feasible_names(*problem, agent_at(b, 100.0 - dist - 1.0, left_start(*problem)));
  EXPECT_TRUE(has(tight, "sense_near"));
  EXPECT_FALSE(has(tight, "sense_far"));
}

TEST(IsrsProblem, RockRewardsGoodThenBadAndBad) {
  const auto problem = make_isrs({"rocks=30", "beacons=0", "budget=1000"}, 2);
  const auto rocks = rock_cells(*problem);
  // A rock cell with a cell below it (y > 1), entered from there by `up`.
  int rock = -1;
  for (int r : rocks)
    if (y_of(r) > 1) {
      rock = r;
      break;
    }
  ASSERT_GE(rock, 0);
  const int below = rock - 10;
  const Action up = action_named(*problem, "up"), down = action_named(*problem, "down");
  Rng rng(1);
  auto obs = problem->make_observation();

  FieldState world = world_of(*problem, agent_at(below, 4.0, left_start(*problem)), 0.0);
  world.field[rock] = 1.0;  // good
  EXPECT_EQ(problem->step(world, up, rng, *obs), 10.0);
  EXPECT_EQ(world.field[rock], 0.0);  // sampled: bad from now on
  EXPECT_EQ(world.agent.location, rock);
  EXPECT_DOUBLE_EQ(world.agent.spent, 5.0);
  const auto& o = as_field_observation(*obs);
  EXPECT_EQ(o.location, rock);
  ASSERT_EQ(o.measurements.size(), 1u);  // "the rock is now bad"
  EXPECT_EQ(o.measurements[0].location(), rock);
  EXPECT_EQ(o.measurements[0].reading, 0.0);
  EXPECT_EQ(o.measurements[0].noise.kind, NoiseKind::exact);
  // Leave and come back: -10.
  const double leave = problem->step(world, down, rng, *obs);
  EXPECT_EQ(leave, std::binary_search(rocks.begin(), rocks.end(), below) ? -10.0 : 0.0);
  EXPECT_EQ(problem->step(world, up, rng, *obs), -10.0);
  EXPECT_EQ(world.agent.steps, 3);

  // A bad rock: -10, and it stays bad.
  FieldState bad = world_of(*problem, agent_at(below, 0.0, left_start(*problem)), 0.0);
  EXPECT_EQ(problem->step(bad, up, rng, *obs), -10.0);
  EXPECT_EQ(bad.field[rock], 0.0);
  ASSERT_EQ(as_field_observation(*obs).measurements.size(), 1u);

  // A cell without a rock: 0, no measurement.
  int empty = -1;
  for (int v = 10; v < 100; ++v)
    if (!std::binary_search(rocks.begin(), rocks.end(), v)) {
      empty = v;
      break;
    }
  ASSERT_GE(empty, 0);
  FieldState plain = world_of(*problem, agent_at(empty - 10, 0.0, left_start(*problem)), 1.0);
  EXPECT_EQ(problem->step(plain, up, rng, *obs), 0.0);
  EXPECT_EQ(as_field_observation(*obs).location, empty);
  EXPECT_TRUE(as_field_observation(*obs).measurements.empty());
}

TEST(IsrsProblem, LeavingTheStartIsRecorded) {
  const auto problem = make_isrs({"rocks=0", "beacons=0"});
  FieldState world = world_of(*problem, problem->initial_agent(), 0.0);
  Rng rng(1);
  auto obs = problem->make_observation();
  EXPECT_FALSE(has_left_start(*problem, world.agent));
  problem->step(world, action_named(*problem, "up"), rng, *obs);
  EXPECT_TRUE(has_left_start(*problem, world.agent));
  problem->step(world, action_named(*problem, "down"), rng, *obs);
  EXPECT_EQ(world.agent.location, cell(1, 1));
  EXPECT_TRUE(has_left_start(*problem, world.agent));  // stays set back at the start
  EXPECT_DOUBLE_EQ(world.agent.spent, 2.0);
}

TEST(IsrsProblem, EndRuleAtTheStart) {
  // 3 x 3, 1 rock, 8 beacons: every cell without the rock is a beacon, (1,1) included. Budget 10.
  const auto problem = make_isrs({"size=3", "rocks=1", "beacons=8", "budget=10"});
  ASSERT_EQ(beacon_cells(*problem).size(), 8u);
  const int start = cell(1, 1, 3);
  using V = std::vector<std::string>;
  // Back at the start after leaving, 1.5 left (< 2 x the edge cost 1): terminal, no action offered, even
  // though sense_near (0.5) would fit the budget.
  EXPECT_TRUE(problem->is_terminal(agent_at(start, 8.5, left_start(*problem))));
  EXPECT_TRUE(feasible_names(*problem, agent_at(start, 8.5, left_start(*problem))).empty());
  // Before leaving the rule does not apply: sense_near fits (8.5 + 0.5 + 0 <= 10); moves do not
  // (8.5 + 1 + 1 = 10.5), nor sense_far (8.5 + 2 = 10.5).
  EXPECT_FALSE(problem->is_terminal(agent_at(start, 8.5, nullptr)));
  EXPECT_EQ(feasible_names(*problem, agent_at(start, 8.5, nullptr)), (V{"sense_near"}));
  // 2.5 left after leaving: not terminal; moves (7.5 + 1 + 1 = 9.5) and both sensors fit.
  EXPECT_FALSE(problem->is_terminal(agent_at(start, 7.5, left_start(*problem))));
  EXPECT_EQ(feasible_names(*problem, agent_at(start, 7.5, left_start(*problem))), (V{"up", "right", "sense_near", "sense_far"}));
  // Exactly 2 left is not less than 2: not terminal, and the moves fit exactly (8 + 1 + 1 = 10).
  EXPECT_FALSE(problem->is_terminal(agent_at(start, 8.0, left_start(*problem))));
  EXPECT_EQ(feasible_names(*problem, agent_at(start, 8.0, left_start(*problem))), (V{"up", "right", "sense_near", "sense_far"}));
  EXPECT_TRUE(problem->is_terminal(agent_at(start, 8.01, left_start(*problem))));
  // Through the State interface and through a belief, the same.
  FieldState state;
  state.agent = agent_at(start, 8.5, left_start(*problem));
  state.field.assign(9, 0.0);
  EXPECT_TRUE(static_cast<const Problem&>(*problem).is_terminal(state));
  std::vector<Action> actions;
  static_cast<const Problem&>(*problem).actions(state, actions);
  EXPECT_TRUE(actions.empty());

  // Without a beacon at the start, 1.5 left before leaving: terminal only because nothing is feasible.
  const auto plain = make_isrs({"rocks=1", "beacons=0", "budget=10"});
  EXPECT_TRUE(feasible_names(*plain, agent_at(cell(1, 1), 8.5, nullptr)).empty());
  EXPECT_TRUE(plain->is_terminal(agent_at(cell(1, 1), 8.5, nullptr)));
  EXPECT_FALSE(plain->is_terminal(agent_at(cell(1, 1), 7.5, nullptr)));
  // Away from the start with little left: terminal only when nothing is feasible.
  EXPECT_FALSE(plain->is_terminal(agent_at(cell(2, 1), 9.0, left_start(*plain))));  // left: 9 + 1 + 0 = 10
  EXPECT_TRUE(plain->is_terminal(agent_at(cell(2, 1), 9.5, left_start(*plain))));
}

TEST(IsrsProblem, FeasibilityIsInclusiveAtTheBoundary) {
  const auto problem = make_isrs({"rocks=0", "beacons=0", "budget=100"});
  using V = std::vector<std::string>;
  // At (3,1) (2 from the start): left reaches (2,1): spent + 1 + 1 = 100 when spent = 98: feasible.
  EXPECT_EQ(feasible_names(*problem, agent_at(cell(3, 1), 98.0, left_start(*problem))), (V{"left"}));
  // right: 98 + 1 + 3 = 102, up: 98 + 1 + 3 = 102: not. With 0.01 more even left is out: terminal.
  EXPECT_TRUE(feasible_names(*problem, agent_at(cell(3, 1), 98.01, left_start(*problem))).empty());
  EXPECT_TRUE(problem->is_terminal(agent_at(cell(3, 1), 98.01, left_start(*problem))));
  EXPECT_FALSE(problem->is_terminal(agent_at(cell(3, 1), 98.0, left_start(*problem))));
  // A sum that is 98 only up to rounding (0.2 added 490 times: 98.00000000000085) is still feasible
  // (1e-9 of slack).
  double spent = 0.0;
  for (int i = 0; i < 490; ++i) spent += 0.2;
  EXPECT_GT(spent, 98.0);
  EXPECT_EQ(feasible_names(*problem, agent_at(cell(3, 1), spent, left_start(*problem))), (V{"left"}));
  // Sensing at a beacon: spent + cost + dist <= B.
  const auto beaconed = make_isrs({"rocks=0", "beacons=100", "budget=100"});
  const double d = beaconed->distance_to_goal(cell(5, 5));  // 8
  EXPECT_TRUE(has(feasible_names(*beaconed, agent_at(cell(5, 5), 100.0 - d - 2.0, left_start(*beaconed))), "sense_far"));
  EXPECT_FALSE(has(feasible_names(*beaconed, agent_at(cell(5, 5), 100.0 - d - 1.99, left_start(*beaconed))), "sense_far"));
  EXPECT_TRUE(has(feasible_names(*beaconed, agent_at(cell(5, 5), 100.0 - d - 0.5, left_start(*beaconed))), "sense_near"));
  EXPECT_FALSE(has(feasible_names(*beaconed, agent_at(cell(5, 5), 100.0 - d - 0.49, left_start(*beaconed))), "sense_near"));
}

TEST(IsrsProblem, ObservationLikelihoodOfKnownReadings) {
  // The 2 x 2 board: from (1,1) rock A = (2,1) at distance 1 and rock B = (2,2) at sqrt(2).
  const auto problem = two_rock_board();
  ASSERT_TRUE(problem);
  const int a = cell(2, 1, 2), b = cell(2, 2, 2);
  FieldState s = world_of(*problem, agent_at(cell(1, 1, 2), 3.0, left_start(*problem)), 0.0);
  s.field[a] = 1.0;  // A good, B bad
  FieldState next = s;
  const Action near = action_named(*problem, "sense_near"), far = action_named(*problem, "sense_far");
  FieldObservation o;
  o.location = cell(1, 1, 2);
  // Near: A reads good (right, p_A = 0.66494), B reads good (wrong, 1 - p_B = 1 - 0.60419):
  // 0.6649384888466118 * 0.3958121969846452 = 0.2631907641300274.
  next.agent.spent += 0.5;
  o.measurements = {Measurement::point(a, 1.0, binary(near_d1)), Measurement::point(b, 1.0, binary(near_sqrt2))};
  EXPECT_NEAR(problem->observation_likelihood(s, near, next, o), 0.2631907641300274, 1e-15);
  // Far: A reads bad (wrong, 1 - 0.87893), B reads bad (right, 0.83782):
  // 0.1210708583724005 * 0.8378171730606174 = 0.10143524430158697.
  next.agent.spent = s.agent.spent + 2.0;
  o.measurements = {Measurement::point(a, 0.0, binary(far_d1)), Measurement::point(b, 0.0, binary(far_sqrt2))};
  EXPECT_NEAR(problem->observation_likelihood(s, far, next, o), 0.10143524430158697, 1e-15);
  // All four reading vectors of one sensing action sum to 1.
  double total = 0.0;
  for (double ra : {0.0, 1.0})
    for (double rb : {0.0, 1.0}) {
      o.measurements = {Measurement::point(a, ra, binary(near_d1)), Measurement::point(b, rb, binary(near_sqrt2))};
      total += problem->observation_likelihood(s, near, next, o);
    }
  EXPECT_NEAR(total, 1.0, 1e-15);
  // A "no rock there" state (0.5) gives 0.5 whatever the reading: A no rock, B bad reading good:
  // 0.5 * 0.3958121969846452 = 0.1979060984923226.
  FieldState sampled = s;
  sampled.field[a] = 0.5;
  o.measurements = {Measurement::point(a, 0.0, binary(near_d1)), Measurement::point(b, 1.0, binary(near_sqrt2))};
  EXPECT_NEAR(problem->observation_likelihood(sampled, near, next, o), 0.1979060984923226, 1e-15);
  // The wrong rocks, the wrong number of readings or the wrong location: impossible.
  o.measurements = {Measurement::point(b, 0.0, binary(near_d1)), Measurement::point(a, 1.0, binary(near_sqrt2))};
  EXPECT_EQ(problem->observation_likelihood(s, near, next, o), 0.0);
  o.measurements = {Measurement::point(a, 0.0, binary(near_d1))};
  EXPECT_EQ(problem->observation_likelihood(s, near, next, o), 0.0);
  o.measurements = {Measurement::point(a, 0.0, binary(near_d1)), Measurement::point(b, 1.0, binary(near_sqrt2))};
  o.location = cell(1, 2, 2);
  EXPECT_EQ(problem->observation_likelihood(s, near, next, o), 0.0);
  // And what step() produces has the likelihood the product says.
  Rng rng(5);
  auto produced = problem->make_observation();
  for (int i = 0; i < 20; ++i) {
    FieldState before = s, after = s;
    problem->step(after, near, rng, *produced);
    const auto& po = as_field_observation(*produced);
    const double pa = po.measurements[0].reading == 1.0 ? near_d1 : 1.0 - near_d1;
    const double pb = po.measurements[1].reading == 0.0 ? near_sqrt2 : 1.0 - near_sqrt2;
    EXPECT_NEAR(problem->observation_likelihood(before, near, after, *produced), pa * pb, 1e-15);
  }
}

TEST(IsrsProblem, MoveObservationLikelihoodIsDeterministic) {
  const auto problem = two_rock_board();
  ASSERT_TRUE(problem);
  const int a = cell(2, 1, 2);
  FieldState s = world_of(*problem, agent_at(cell(1, 1, 2)), 1.0);
  const Action right = action_named(*problem, "right"), up = action_named(*problem, "up");
  Rng rng(2);
  auto obs = problem->make_observation();
  FieldState after = s;
  problem->step(after, right, rng, *obs);  // into rock A: {A, 0, exact}
  EXPECT_EQ(problem->observation_likelihood(s, right, after, *obs), 1.0);
  FieldObservation o = as_field_observation(*obs);
  o.measurements[0].reading = 1.0;
  EXPECT_EQ(problem->observation_likelihood(s, right, after, o), 0.0);
  o.measurements.clear();
  EXPECT_EQ(problem->observation_likelihood(s, right, after, o), 0.0);
  o.location = cell(1, 2, 2);
  EXPECT_EQ(problem->observation_likelihood(s, right, after, o), 0.0);
  // Up to (1,2), a beacon without a rock: no measurement.
  FieldState after_up = s;
  problem->step(after_up, up, rng, *obs);
  EXPECT_TRUE(as_field_observation(*obs).measurements.empty());
  EXPECT_EQ(problem->observation_likelihood(s, up, after_up, *obs), 1.0);
  o = as_field_observation(*obs);
  o.measurements = {Measurement::point(cell(1, 2, 2), 0.0, SensorNoise::exact())};
  EXPECT_EQ(problem->observation_likelihood(s, up, after_up, o), 0.0);
  o.measurements.clear();
  o.location = a;
  EXPECT_EQ(problem->observation_likelihood(s, up, after_up, o), 0.0);
}

TEST(IsrsProblem, EmpiricalReadingAccuracyMatchesTheModel) {
  // Three rocks at random cells, sensed 20000 times with each sensor from (1,1) (whatever it is): the
  // frequency of right readings of rock i is p_i within 0.01 (its sd is at most 0.0035).
  const auto problem = make_isrs({"rocks=3", "beacons=0", "budget=1000000"}, 4);
  const auto rocks = rock_cells(*problem);
  ASSERT_EQ(rocks.size(), 3u);
  FieldState world = world_of(*problem, agent_at(cell(1, 1)), 0.0);
  world.field[rocks[0]] = 1.0;  // good, bad, good
  world.field[rocks[2]] = 1.0;
  Rng rng(123);
  auto obs = problem->make_observation();
  for (const char* sensor : {"sense_near", "sense_far"}) {
    const Action a = action_named(*problem, sensor);
    const double e = std::string(sensor) == "sense_near" ? 2.5 : 10.0;
    std::vector<int> right(3, 0);
    std::vector<double> p(3, 0.0);
    const int count = 20000;
    for (int n = 0; n < count; ++n) {
      problem->step(world, a, rng, *obs);
      const auto& ms = as_field_observation(*obs).measurements;
      ASSERT_EQ(ms.size(), 3u);
      for (int i = 0; i < 3; ++i) {
        right[i] += ms[i].reading == world.field[rocks[i]];
        p[i] = ms[i].noise.parameter;
      }
    }
    for (int i = 0; i < 3; ++i) {
      const double d = std::hypot(x_of(rocks[i]) - 1.0, y_of(rocks[i]) - 1.0);
      EXPECT_NEAR(p[i], 0.5 * (1.0 + std::exp2(-4.0 * d / e)), 1e-12);
      EXPECT_NEAR(static_cast<double>(right[i]) / count, p[i], 0.01) << sensor << " rock " << i;
    }
  }
}

TEST(IsrsProblem, NoRockStatesFromABeliefSample) {
  const auto problem = two_rock_board();
  ASSERT_TRUE(problem);
  const int a = cell(2, 1, 2), b = cell(2, 2, 2);
  // field_from_sample: at rocks > 0.6 good, < 0.4 bad, else no rock (0.5); elsewhere 0.
  const std::vector<int> locations{a, a, a, a, a, b, cell(1, 1, 2), cell(1, 2, 2)};
  std::vector<double> values{0.61, 0.6, 0.5, 0.4, 0.39, 1.7, 0.9, -0.3};
  problem->field_from_sample(locations, values);
  EXPECT_EQ(values, (std::vector<double>{1.0, 0.5, 0.5, 0.5, 0.0, 1.0, 0.0, 0.0}));
  // Entering a no-rock cell pays 0 (and the cell is sampled: 0 afterwards, as the observation says).
  FieldState s = world_of(*problem, agent_at(cell(1, 1, 2)), 0.5);
  Rng rng(8);
  auto obs = problem->make_observation();
  FieldState entered = s;
  EXPECT_EQ(problem->step(entered, action_named(*problem, "right"), rng, *obs), 0.0);
  EXPECT_EQ(entered.field[a], 0.0);
  ASSERT_EQ(as_field_observation(*obs).measurements.size(), 1u);
  // Sensing a no-rock cell reads a fair coin, whatever p_i (here p_A = 0.66494).
  int ones = 0;
  const int count = 20000;
  for (int n = 0; n < count; ++n) {
    FieldState t = s;
    problem->step(t, action_named(*problem, "sense_near"), rng, *obs);
    ones += as_field_observation(*obs).measurements[0].reading == 1.0;
  }
  EXPECT_NEAR(static_cast<double>(ones) / count, 0.5, 0.01);
}

TEST(IsrsProblem, NextAgentAndObservedLocationsFollowStep) {
  const auto problem = make_isrs({"rocks=20", "beacons=80", "budget=1000"}, 6);
  const auto rocks = rock_cells(*problem);
  Rng world_rng(1);
  auto initial = problem->initial_state(world_rng);
  FieldState world = as_field_state(*initial);
  Rng rng(9);
  auto obs = problem->make_observation();
  std::vector<int> observed;
  std::vector<Action> actions;
  for (int i = 0; i < 300; ++i) {
    problem->feasible_actions(world.agent, actions);
    ASSERT_FALSE(actions.empty());
    const Action a = actions[rng.uniform_int(static_cast<int>(actions.size()))];
    belief_mdp(*problem).observed_locations(world.agent, a, observed);
    const AgentState before = world.agent;
    problem->step(world, a, rng, *obs);
    const auto& o = as_field_observation(*obs);
    AgentState next = before;
    problem->advance(next, a, o);
    EXPECT_EQ(next.location, world.agent.location);
    EXPECT_DOUBLE_EQ(next.spent, world.agent.spent);
    EXPECT_EQ(next.steps, world.agent.steps);
    EXPECT_EQ(has_left_start(*problem, next), has_left_start(*problem, world.agent));
    EXPECT_EQ(next.problem_part, world.agent.problem_part);
    EXPECT_EQ(o.location, world.agent.location);
    // The cells step() read are exactly the cells its measurements are about.
    std::vector<int> measured;
    for (const auto& m : o.measurements)
      for (const auto& t : m.terms) measured.push_back(t.location);
    EXPECT_EQ(observed, measured) << problem->action_name(a);
    if (a >= 4) {
      EXPECT_EQ(observed, rocks);
    } else {
      EXPECT_EQ(observed.size(), std::binary_search(rocks.begin(), rocks.end(), world.agent.location) ? 1u : 0u);
    }
  }
}

TEST(IsrsProblem, StepReusesTheObservationsStorage) {
  const auto problem = make_isrs({"rocks=25", "beacons=25"}, 3);
  FieldState world = world_of(*problem, agent_at(cell(5, 5)), 1.0);
  Rng rng(1);
  auto obs = problem->make_observation();
  auto& o = as_field_observation(*obs);
  problem->step(world, action_named(*problem, "sense_far"), rng, *obs);
  ASSERT_EQ(o.measurements.size(), 25u);
  const Measurement* data = o.measurements.data();
  for (const char* name : {"up", "down", "sense_near", "left", "right", "sense_far"}) {
    problem->step(world, action_named(*problem, name), rng, *obs);
    EXPECT_EQ(o.measurements.data(), data) << name;
  }
}

TEST(IsrsBelief, BeliefRewardForRocksMovesAndSensing) {
  const auto problem = two_rock_board();
  ASSERT_TRUE(problem);
  const AgentState at_start = agent_at(cell(1, 1, 2), 1.0, left_start(*problem));
  const FixedBelief before(problem, at_start, 0.7, 2.0);
  const FixedBelief after(problem, at_start, 0.7, 1.5);
  // Into rock (2,1): 20 * 0.7 - 10 = 4, from the belief before.
  EXPECT_NEAR(belief_mdp(*problem).belief_reward(before, action_named(*problem, "right"), after), 4.0, 1e-12);
  const FixedBelief low(problem, at_start, 0.1, 2.0);
  EXPECT_NEAR(belief_mdp(*problem).belief_reward(low, action_named(*problem, "right"), after), -8.0, 1e-12);
  // Into (1,2), no rock: 0, whatever the variances.
  EXPECT_EQ(belief_mdp(*problem).belief_reward(before, action_named(*problem, "up"), after), 0.0);
  // Sensing: 0.6 * (2 - 1.5) = 0.3; with info_weight 0.25: 0.125.
  EXPECT_NEAR(belief_mdp(*problem).belief_reward(before, action_named(*problem, "sense_near"), after), 0.3, 1e-12);
  EXPECT_NEAR(belief_mdp(*problem).belief_reward(before, action_named(*problem, "sense_far"), after), 0.3, 1e-12);
  const auto weighted = make_isrs({"info_weight=0.25"});
  const FixedBelief b2(weighted, agent_at(cell(3, 3), 1.0, left_start(*weighted)), 0.0, 10.0);
  const FixedBelief a2(weighted, agent_at(cell(3, 3), 1.0, left_start(*weighted)), 0.0, 9.5);
  EXPECT_NEAR(belief_mdp(*weighted).belief_reward(b2, action_named(*weighted, "sense_far"), a2), 0.125, 1e-12);
}

TEST(IsrsBelief, ExpectedRewardOfEnteringARock) {
  const auto problem = two_rock_board();
  ASSERT_TRUE(problem);
  const AgentState at_start = agent_at(cell(1, 1, 2));
  const Action right = action_named(*problem, "right"), up = action_named(*problem, "up");
  // With probabilities over {0, 1}: 20 P(good) - 10 = 20 * 0.8 - 10 = 6 (the mean is ignored).
  const FixedBelief discrete(problem, at_start, 0.3, 1.0, 0.8);
  ASSERT_TRUE(belief_mdp(*problem).expected_reward(discrete, right).has_value());
  EXPECT_NEAR(*belief_mdp(*problem).expected_reward(discrete, right), 6.0, 1e-12);
  // Without probabilities: the mean clamped to [0, 1]: 0.3 -> -4, 1.4 -> 1 -> +10, -0.2 -> 0 -> -10.
  EXPECT_NEAR(*belief_mdp(*problem).expected_reward(FixedBelief(problem, at_start, 0.3, 1.0), right), -4.0, 1e-12);
  EXPECT_NEAR(*belief_mdp(*problem).expected_reward(FixedBelief(problem, at_start, 1.4, 1.0), right), 10.0, 1e-12);
  EXPECT_NEAR(*belief_mdp(*problem).expected_reward(FixedBelief(problem, at_start, -0.2, 1.0), right), -10.0, 1e-12);
  // Other actions: no reward to expect.
  EXPECT_FALSE(belief_mdp(*problem).expected_reward(discrete, up).has_value());
  EXPECT_FALSE(belief_mdp(*problem).expected_reward(discrete, action_named(*problem, "sense_near")).has_value());
  EXPECT_FALSE(belief_mdp(*problem).expected_reward(discrete, action_named(*problem, "sense_far")).has_value());
}

TEST(IsrsBelief, DiscreteBeliefIsABayesUpdateOfTheReadings) {
  if (!test::plugins().find("discrete")) GTEST_SKIP() << "the discrete belief plugin is not in this build";
  const auto problem = two_rock_board();
  ASSERT_TRUE(problem);
  const int a = cell(2, 1, 2), b = cell(2, 2, 2);
  std::shared_ptr<const Belief> belief = test::initial_field_belief("discrete", problem);
  Rng belief_rng(1);  // the discrete belief draws nothing
  auto field = [&] { return &as_field_belief(*belief); };
  auto p_good = [&](int v) { return field()->probabilities(v)[1]; };
  // P(good) = 0.5 at both rocks; TrSigma = 2 * 0.25; the cells without a rock are known.
  EXPECT_DOUBLE_EQ(p_good(a), 0.5);
  EXPECT_DOUBLE_EQ(p_good(b), 0.5);
  EXPECT_NEAR(field()->total_variance(), 0.5, 1e-15);
  EXPECT_EQ(field()->variance(cell(1, 1, 2)), 0.0);
  EXPECT_NEAR(*belief_mdp(*problem).expected_reward(*field(), action_named(*problem, "right")), 0.0, 1e-15);

  // Near sensor from (1,1): A reads good, B reads bad. Bayes from 0.5: P(A good) = p_A = 0.6649384888466118,
  // P(B good) = 1 - p_B = 0.3958121969846452.
  const Action near = action_named(*problem, "sense_near");
  FieldObservation o;
  o.location = cell(1, 1, 2);
  o.measurements = {Measurement::point(a, 1.0, binary(near_d1)), Measurement::point(b, 0.0, binary(near_sqrt2))};
  const auto prior = belief;
  belief = belief->update(near, o, belief_rng);
  EXPECT_NEAR(p_good(a), 0.6649384888466118, 1e-15);
  EXPECT_NEAR(p_good(b), 0.3958121969846452, 1e-15);
  EXPECT_DOUBLE_EQ(field()->agent().spent, 0.5);
  EXPECT_EQ(field()->agent().location, cell(1, 1, 2));
  // TrSigma = p_A (1 - p_A) + p_B (1 - p_B) = 0.46194019659982977; the sensing reward is
  // 0.6 * (0.5 - 0.46194019659982977) = 0.02283588204010214.
  EXPECT_NEAR(field()->total_variance(), 0.46194019659982977, 1e-14);
  EXPECT_NEAR(belief_mdp(*problem).belief_reward(as_field_belief(*prior), near, *field()), 0.02283588204010214, 1e-14);
  // Expected reward of entering A: 20 * 0.6649384888466118 - 10 = 3.298769776932236.
  EXPECT_NEAR(*belief_mdp(*problem).expected_reward(*field(), action_named(*problem, "right")), 3.298769776932236, 1e-13);

  // A second good reading of A: p^2 / (p^2 + (1 - p)^2) = 0.7975030470448253.
  belief = belief->update(near, o, belief_rng);
  EXPECT_NEAR(p_good(a), 0.7975030470448253, 1e-14);

  // Entering A: P(A good) = 0, and the agent moved.
  FieldObservation enter;
  enter.location = a;
  enter.measurements = {Measurement::point(a, 0.0, SensorNoise::exact())};
  belief = belief->update(action_named(*problem, "right"), enter, belief_rng);
  EXPECT_EQ(p_good(a), 0.0);
  EXPECT_EQ(field()->agent().location, a);
  EXPECT_TRUE(has_left_start(*problem, field()->agent()));
  EXPECT_DOUBLE_EQ(field()->agent().spent, 2.0);

  // A sample of the belief thresholds nothing away: rocks hold 0 or 1, other cells 0; A is 0 now.
  Rng rng(4);
  for (int i = 0; i < 50; ++i) {
    const auto s = belief->sample(rng);
    const auto& f = as_field_state(*s).field;
    EXPECT_EQ(f[a], 0.0);
    EXPECT_TRUE(f[b] == 0.0 || f[b] == 1.0);
    EXPECT_EQ(f[cell(1, 1, 2)], 0.0);
    EXPECT_EQ(f[cell(1, 2, 2)], 0.0);
  }
}

TEST(IsrsBelief, GpBeliefMdpSensesAndEntersRocks) {
  if (!test::plugins().find("gp")) GTEST_SKIP() << "the gp belief plugin is not in this build";
  // The 2 x 2 board on the belief MDP with the GP belief (the problem's prior: length scale 0.5, mean 0).
  const auto problem = two_rock_board();
  ASSERT_TRUE(problem);
  const int a = cell(2, 1, 2), b = cell(2, 2, 2);
  const auto prior = test::initial_field_belief("gp", problem);
  ASSERT_TRUE(prior);
  BeliefMDP mdp(problem);
  Rng rng(21);
  // Sensing: the readings enter with noise variance 1 - p_i, so the variance at both rocks drops and the
  // reward is 0.6 * (TrSigma before - after) > 0; the agent paid 0.5 and stayed.
  const auto sensed = mdp.step(*prior, action_named(*problem, "sense_near"), rng);
  EXPECT_LT(sensed.next->variance(a), prior->variance(a));
  EXPECT_LT(sensed.next->variance(b), prior->variance(b));
  EXPECT_GT(sensed.reward, 0.0);
  EXPECT_NEAR(sensed.reward, 0.6 * (prior->total_variance() - sensed.next->total_variance()), 1e-12);
  EXPECT_DOUBLE_EQ(sensed.next->agent().spent, 0.5);
  EXPECT_EQ(sensed.next->agent().location, cell(1, 1, 2));
  // Entering rock A: reward 20 mu - 10 with the mean before, then A is known to be 0.
  const double mu = sensed.next->mean(a);
  const auto entered = mdp.step(*sensed.next, action_named(*problem, "right"), rng);
  EXPECT_NEAR(entered.reward, 20.0 * mu - 10.0, 1e-12);
  EXPECT_NEAR(entered.next->mean(a), 0.0, 1e-6);
  EXPECT_LT(entered.next->variance(a), 1e-6);
  EXPECT_EQ(entered.next->agent().location, a);
  EXPECT_TRUE(has_left_start(*problem, entered.next->agent()));
  // Samples of the belief hold 0, 0.5 or 1 at rocks and 0 elsewhere.
  for (int i = 0; i < 50; ++i) {
    const auto sample = entered.next->sample(rng);
    const auto& f = as_field_state(*sample).field;
    EXPECT_EQ(f[a], 0.0);
    EXPECT_TRUE(f[b] == 0.0 || f[b] == 0.5 || f[b] == 1.0) << f[b];
    EXPECT_EQ(f[cell(1, 1, 2)], 0.0);
    EXPECT_EQ(f[cell(1, 2, 2)], 0.0);
  }
}

// ---- Perfect information: tours that may enter bad rocks ----

// The first instance seed below 500 of a board whose rocks include `wanted`.
std::shared_ptr<const FieldProblem> board_with_rocks(const std::vector<std::string>& settings, const std::vector<int>& wanted) {
  for (std::uint64_t seed = 1; seed < 500; ++seed) {
    auto problem = make_isrs(settings, seed);
    const auto rocks = rock_cells(*problem);
    if (std::all_of(wanted.begin(), wanted.end(), [&](int r) { return std::binary_search(rocks.begin(), rocks.end(), r); }))
      return problem;
  }
  ADD_FAILURE() << "no instance seed below 500 has the rocks wanted";
  return nullptr;
}

// Replays a plan from `world` through feasible actions only; returns what step() pays.
double replay(const FieldProblem& problem, FieldState world, const std::vector<Action>& actions) {
  auto obs = problem.make_observation();
  Rng rng(1);
  std::vector<Action> feasible;
  double total = 0.0;
  for (Action a : actions) {
    problem.feasible_actions(world.agent, feasible);
    EXPECT_TRUE(std::find(feasible.begin(), feasible.end(), a) != feasible.end()) << problem.action_name(a);
    total += problem.step(world, a, rng, *obs);
  }
  EXPECT_TRUE(problem.is_terminal(world));
  return total;
}

std::vector<PerfectInformationValue> values_at(const FieldProblem& problem, const FieldState& world,
                                               std::vector<Action>& actions) {
  problem.actions(world, actions);
  std::vector<PerfectInformationValue> values;
  EXPECT_TRUE(perfect_information(problem).perfect_information_action_values(world, actions, values));
  return values;
}

// A 4 x 4 board without beacons whose rocks include both neighbours of the start, (2,1) bad and (1,2)
// good, and two more good ones. Every way out of the start and back in enters (2,1) or (1,2), and (1,2)
// is bad once sampled, so the best a walk can do is 3 good rocks and one bad entry: 10 x 3 - 10 = 20,
// whichever way it leaves: up into (1,2) pays +10 and comes back through a bad rock (-10) after the
// other two (+20); right into (2,1) pays -10 and comes back through (1,2) (+10) after the other two.
// The old rock-free tours saw no way home from (1,2) (valued 10 for up) and the plan, with no rock-free
// tour at all, walked the plain way home.
TEST(IsrsPerfectInformation, AStartWalledInByOneBadRockIsLeftThroughIt) {
  const auto problem = board_with_rocks({"size=4", "rocks=4", "beacons=0", "budget=30"}, {cell(2, 1, 4), cell(1, 2, 4)});
  ASSERT_TRUE(problem);
  FieldState world = world_of(*problem, problem->initial_agent(), 1.0);
  world.field[cell(2, 1, 4)] = 0.0;
  const auto plan = perfect_information(*problem).perfect_information_plan(world);
  ASSERT_TRUE(plan);
  EXPECT_DOUBLE_EQ(plan->value, 20.0);
  EXPECT_DOUBLE_EQ(replay(*problem, world, plan->actions), 20.0);
  EXPECT_DOUBLE_EQ(plan->upper_bound, 30.0);  // the bound prices no entry
  std::vector<Action> actions;
  const auto values = values_at(*problem, world, actions);
  ASSERT_EQ(feasible_names(*problem, world.agent), (std::vector<std::string>{"up", "right"}));
  for (std::size_t i = 0; i < actions.size(); ++i) EXPECT_DOUBLE_EQ(values[i].value, 20.0) << problem->action_name(actions[i]);
}

// Both neighbours of the start bad: leaving costs -10 and coming back -10, so the good rocks beyond
// are worth it: 2 of them pay 10 x 2 - 20 = 0, the least any walk pays. And back at the start with 10
// left (everything sampled), the agent must go out and in again: -20, where the rock-free tours valued
// each way out at -10 and the plan looped; the burnable cell beyond the wall absorbs the rest.
TEST(IsrsPerfectInformation, AStartWalledInByTwoBadRocksPaysBothEntries) {
  const auto problem = board_with_rocks({"size=4", "rocks=4", "beacons=0", "budget=30"}, {cell(2, 1, 4), cell(1, 2, 4)});
  ASSERT_TRUE(problem);
  FieldState world = world_of(*problem, problem->initial_agent(), 1.0);
  world.field[cell(2, 1, 4)] = 0.0;
  world.field[cell(1, 2, 4)] = 0.0;
  const auto plan = perfect_information(*problem).perfect_information_plan(world);
  ASSERT_TRUE(plan);
  EXPECT_DOUBLE_EQ(plan->value, 0.0);
  EXPECT_DOUBLE_EQ(replay(*problem, world, plan->actions), 0.0);
  std::vector<Action> actions;
  for (const auto& v : values_at(*problem, world, actions)) EXPECT_DOUBLE_EQ(v.value, 0.0);

  FieldState home = world_of(*problem, agent_at(problem->start(), 20.0, left_start(*problem)), 0.0);
  const auto again = perfect_information(*problem).perfect_information_plan(home);
  ASSERT_TRUE(again);
  EXPECT_DOUBLE_EQ(again->value, -20.0);
  EXPECT_DOUBLE_EQ(replay(*problem, home, again->actions), -20.0);
  const auto values = values_at(*problem, home, actions);
  ASSERT_EQ(actions.size(), 2u);
  for (const auto& v : values) EXPECT_DOUBLE_EQ(v.value, -20.0);
}

// Where a rock-free tour exists, nothing changes: a 3 x 3 board whose two rocks are a good one at (3,3)
// and a bad one at (2,2). From (2,1) (after `right`, 1 spent) the rock-free
// tour (3,1), (3,2), (3,3) and back by (2,3), (1,3), (1,2), (1,1) is 3 + 4 = 7 long: value 10, slack
// 9 - 7 = 2; `up` is the mirror image. With budget 7 the rock does not fit (8 > 7): value 0, slack 6 - 1.
TEST(IsrsPerfectInformation, WhereARockFreeTourExistsItIsTheOne) {
  for (const auto& [budget, value, slack] : std::vector<std::tuple<int, double, double>>{{10, 10.0, 2.0}, {7, 0.0, 5.0}}) {
    const auto problem = board_with_rocks({"size=3", "rocks=2", "beacons=0", fmt::format("budget={}", budget)},
                                          {cell(3, 3, 3), cell(2, 2, 3)});
    ASSERT_TRUE(problem);
    FieldState world = world_of(*problem, problem->initial_agent(), 0.0);
    world.field[cell(3, 3, 3)] = 1.0;
    std::vector<Action> actions;
    const auto values = values_at(*problem, world, actions);
    ASSERT_EQ(actions.size(), 2u);
    for (const auto& v : values) {
      EXPECT_DOUBLE_EQ(v.value, value) << "budget " << budget;
      EXPECT_NEAR(v.slack, slack, 1e-6) << "budget " << budget;
    }
    const auto plan = perfect_information(*problem).perfect_information_plan(world);
    ASSERT_TRUE(plan);
    EXPECT_DOUBLE_EQ(plan->value, value);
    EXPECT_TRUE(plan->exact());
  }
}

// The fast action values equal stepping each action and replaying the successor's plan (the framework's
// PerfectInformation::perfect_information_action_values): a tour's value is what step() pays along it, walled-in
// starts included. Random 4 x 4 boards with 5 rocks and no beacon (walled-in starts are common there),
// by Held-Karp; and 10 x 10 boards with 30 rocks, 27 good on average, where both use the heuristic tour.
TEST(IsrsPerfectInformation, ActionValuesArePaidByThePlan) {
  int walled = 0, compared = 0;
  for (std::uint64_t instance = 1; instance <= 16; ++instance) {
    const auto problem = make_isrs(instance <= 12 ? std::vector<std::string>{"size=4", "rocks=5", "beacons=0", "budget=16", "good_probability=0.6"}
                                                  : std::vector<std::string>{"size=10", "rocks=30", "beacons=5", "budget=60", "good_probability=0.9"},
                                   instance);
    const auto rocks = rock_cells(*problem);
    const int n = instance <= 12 ? 4 : 10;
    walled += std::binary_search(rocks.begin(), rocks.end(), cell(2, 1, n)) &&
              std::binary_search(rocks.begin(), rocks.end(), cell(1, 2, n));
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      Rng rng(seed);
      const FieldState world = as_field_state(*problem->initial_state(rng));
      compared += test::expect_action_values_paid_by_the_plan(
          *problem, world, rng, 5, "instance " + std::to_string(instance) + " seed " + std::to_string(seed));
    }
  }
  EXPECT_GE(walled, 1);
  EXPECT_GE(compared, 100);
}

// The heuristic tour (beyond hindsight_exact_rocks = 10 good rocks) against Held-Karp, which the
// framework's step-and-replan values use up to 16: random 10 x 10 boards with 11 to 16 good rocks and
// budgets too small for all of them. The heuristic's value never exceeds the optimum (its tour is one
// the DP also prices) and equals it for most first actions: 112 of these 120 (the nearest-neighbour tour
// through every rock, cut down until it fits, which was the heuristic before the insertion and local
// search: 46 of 120).
TEST(IsrsPerfectInformation, HeuristicTourIsNearlyOptimal) {
  int compared = 0, optimal = 0;
  for (std::uint64_t instance = 1; instance <= 200 && compared < 120; ++instance) {
    const int budget = 24 + 4 * static_cast<int>(instance % 6);
    const auto problem = make_isrs({"size=10", "rocks=16", "beacons=0", fmt::format("budget={}", budget),
                                    "good_probability=0.85"},
                                   instance);
    Rng rng(instance);
    FieldState world = as_field_state(*problem->initial_state(rng));
    int good = 0;
    for (int r : rock_cells(*problem)) good += world.field[r] == 1.0;
    if (good <= 10) continue;
    std::vector<Action> actions;
    problem->actions(world, actions);
    std::vector<PerfectInformationValue> fast, exact;
    ASSERT_TRUE(perfect_information(*problem).perfect_information_action_values(world, actions, fast));
    ASSERT_TRUE(perfect_information(*problem).PerfectInformation::perfect_information_action_values(world, actions, exact));
    for (std::size_t i = 0; i < actions.size(); ++i, ++compared) {
      EXPECT_LE(fast[i].value, exact[i].value + 1e-9) << "instance " << instance << " action " << i;
      optimal += std::abs(fast[i].value - exact[i].value) < 1e-9;
    }
  }
  ASSERT_GE(compared, 100);
  EXPECT_GE(optimal, compared * 9 / 10) << optimal << " of " << compared;
}

// PlanEffort::fast (posterior_rollout asks for a plan in every sampled world) is the best plan up to
// hindsight_exact_rocks = 10 good rocks, and beyond a heuristic tour that step() pays as planned, worth
// no more than the best plan, under a valid (10 x good rocks) bound. Random 10 x 10 boards with 16 rocks,
// some with more than 10 good.
TEST(IsrsPerfectInformation, AFastPlanIsTheBestUpToTenGoodRocksAndPaysWhatItPromises) {
  int small = 0, large = 0;
  for (std::uint64_t instance = 1; instance <= 24; ++instance) {
    const auto problem = make_isrs({"size=10", "rocks=16", "beacons=3", fmt::format("budget={}", 20 + 3 * (instance % 8)),
                                    fmt::format("good_probability={}", instance % 2 ? 0.5 : 0.9)},
                                   instance);
    Rng rng(instance);
    const FieldState world = as_field_state(*problem->initial_state(rng));
    int good = 0;
    for (int r : rock_cells(*problem)) good += world.field[r] == 1.0;
    const auto best = perfect_information(*problem).perfect_information_plan(world, PlanEffort::best);
    const auto fast = perfect_information(*problem).perfect_information_plan(world, PlanEffort::fast);
    ASSERT_TRUE(best && fast);
    EXPECT_DOUBLE_EQ(replay(*problem, world, fast->actions), fast->value) << "instance " << instance;
    EXPECT_LE(fast->value, best->value + 1e-9) << "instance " << instance;
    EXPECT_GE(fast->upper_bound, best->upper_bound - 1e-9) << "instance " << instance;
    EXPECT_GE(fast->upper_bound, fast->value) << "instance " << instance;
    if (good <= 10) {
      EXPECT_DOUBLE_EQ(fast->value, best->value) << "instance " << instance;
      ++small;
    } else {
      ++large;
    }
  }
  EXPECT_GE(small, 5);
  EXPECT_GE(large, 5);
}

TEST(IsrsProblem, BadParametersAreRejected) {
  test::expect_refused("isrs", {{"budget", "0"},
                                {"budget", "-5"},
                                {"good_probability", "1.5"},
                                {"good_probability", "-0.1"},
                                {"size", "1"},
                                {"size", "1001"},
                                {"rocks", "-1"},
                                {"beacons", "-1"},
                                {"info_weight", "-0.1"},
                                {"near_cost", "0"},
                                {"near_efficiency", "0"},
                                {"far_cost", "0"},
                                {"far_efficiency", "0"}});
  test::expect_accepted("isrs", {{"good_probability", "1"},
                                 {"good_probability", "0"},
                                 {"near_cost", "0.1"},
                                 {"near_efficiency", "0.1"},
                                 {"far_cost", "0.1"},
                                 {"far_efficiency", "0.1"}});
  EXPECT_THROW(test::make_problem("isrs", {"budget=0"}), UsageError);
  EXPECT_THROW(test::make_problem("isrs", {"good_probability=1.5"}), UsageError);

  // Too many for the board: 3 x 3 holds at most 8 rocks (never at (1,1)) and 9 rocks + beacons.
  EXPECT_EQ(usage_error_of_creation({"size=3", "rocks=9", "beacons=0"}),
            "isrs: 9 rocks do not fit on a 3 x 3 board (at most 8: never at (1,1))");
  EXPECT_EQ(usage_error_of_creation({"size=3", "rocks=8", "beacons=2"}),
            "isrs: 8 rocks and 2 beacons do not fit on a 3 x 3 board (at most 9 together: a beacon never shares a "
            "cell with a rock)");
  EXPECT_NE(usage_error_of_creation({"size=10", "rocks=100"}), "");
  EXPECT_EQ(usage_error_of_creation({"size=3", "rocks=8", "beacons=1"}), "");
  EXPECT_EQ(usage_error_of_creation({"size=3", "rocks=0", "beacons=9"}), "");
  EXPECT_NE(usage_error_of_creation({"size=3", "rocks=0", "beacons=10"}), "");
  EXPECT_NE(usage_error_of_creation({"beacons=9223372036854775807"}), "");  // no overflow in the check
}

}  // namespace
}  // namespace aippms
