// The `rocksample` problem plugin, through the registry and the public interfaces: layouts (the standard
// RockSample(7,8) and (11,11), and the documented random draw), feasibility at the walls, rewards, the exit,
// the check accuracy 0.5 (1 + 2^(-d / d0)) at known distances, the observation model, the preferred actions
// in hand-built states, and the suggestions. Numbers worked out by hand are in the comments.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../../problems/rocksample/rocksample_state.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/host/runner.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

using rocksample::Reading;
using rocksample::RockSampleObservation;
using rocksample::RockSampleState;

constexpr Action north = 0, south = 1, east = 2, west = 3, sample = 4;
Action check(int rock_number) { return 4 + rock_number; }  // check_1 is action 5

struct Cell {
  int x, y;
  bool operator==(const Cell&) const = default;
};

// The RockSample(7,8) layout of the POMCP and DESPOT code, rock i at index i.
const std::vector<Cell> layout_7_8{{2, 0}, {0, 1}, {3, 1}, {6, 3}, {2, 4}, {3, 4}, {5, 5}, {1, 6}};

std::shared_ptr<Problem> rocksample_7_8(const std::vector<std::string>& more = {}) {
  std::vector<std::string> settings{"size=7", "rocks=8"};
  settings.insert(settings.end(), more.begin(), more.end());
  return test::make_problem("rocksample", settings);
}

RockSampleState rover_at(int x, int y, std::uint64_t good = 0) {
  RockSampleState s;
  s.x = x;
  s.y = y;
  s.good = good;
  return s;
}

RockSampleObservation reading(Reading r) {
  RockSampleObservation o;
  o.reading = r;
  return o;
}

std::vector<std::string> with_checks(std::vector<std::string> actions, int rocks) {
  for (int i = 1; i <= rocks; ++i) actions.push_back("check_" + std::to_string(i));
  return actions;
}

// Where each rock lies, read through the public interface only: sample is feasible exactly on a rock's
// cell, and with rock i alone good, sampling there pays +10 exactly when the rock there is rock i.
std::vector<Cell> layout_of(const Problem& problem, int size, int rocks) {
  std::vector<Cell> found(static_cast<std::size_t>(rocks), Cell{-1, -1});
  Rng rng(0);
  auto observation = problem.make_observation();
  std::vector<Action> actions;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      problem.actions(rover_at(x, y), actions);
      if (std::find(actions.begin(), actions.end(), sample) == actions.end()) continue;
      int owners = 0;
      for (int i = 0; i < rocks; ++i) {
        RockSampleState s = rover_at(x, y, std::uint64_t{1} << i);
        if (problem.step(s, sample, rng, *observation) == 10.0) {
          EXPECT_EQ(found[i], (Cell{-1, -1})) << "rock " << i << " found twice";
          found[i] = {x, y};
          ++owners;
        }
      }
      EXPECT_EQ(owners, 1) << "cell (" << x << ", " << y << ")";
    }
  return found;
}

// The documented random draw: Rng(seed), a partial Fisher-Yates shuffle of the cells y n + x, sorted.
std::vector<Cell> documented_random_layout(int size, int rocks, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<int> cells(static_cast<std::size_t>(size * size));
  for (int c = 0; c < size * size; ++c) cells[c] = c;
  for (int i = 0; i < rocks; ++i) std::swap(cells[i], cells[i + rng.below(cells.size() - i)]);
  cells.resize(rocks);
  std::sort(cells.begin(), cells.end());
  std::vector<Cell> out;
  for (int c : cells) out.push_back({c % size, c / size});
  return out;
}

const PluginDescriptor& descriptor() { return test::plugins().require("rocksample", PluginKind::problem).descriptor; }

std::string usage_error_of_creation(const std::vector<std::string>& settings) { return test::problem_creation_error("rocksample", settings); }

TEST(RockSampleProblem, SuggestsDepthRolloutExplorationAndEpisodeCap) {
  ASSERT_TRUE(descriptor().suggest);
  auto suggestions = [](std::int64_t size, std::int64_t rocks) {
    ParamValues values(descriptor().parameters);
    values.set("size", size);
    values.set("rocks", rocks);
    return descriptor().suggest(values);
  };
  using Settings = std::vector<std::pair<std::string, ParamValue>>;
  // max_depth = max(30, 2 (n + k)): 30 for (4,4) and (7,8), 44 for (11,11), 60 for (15,15); exploration =
  // the reward range of one step, 10 - (-10); the prior on, its value above the returns.
  EXPECT_EQ(suggestions(4, 4).settings, (Settings{{"max_depth", std::int64_t{30}},
                                                  {"rollout", std::string("problem")},
                                                  {"exploration", 20.0},
                                                  {"preferred_actions", true},
                                                  {"preferred_value", 30.0}}));
  EXPECT_EQ(suggestions(4, 4).max_steps, 200);
  EXPECT_EQ(suggestions(7, 8).settings[0], (std::pair<std::string, ParamValue>{"max_depth", std::int64_t{30}}));
  EXPECT_EQ(suggestions(11, 11).settings[0], (std::pair<std::string, ParamValue>{"max_depth", std::int64_t{44}}));
  EXPECT_EQ(suggestions(15, 15).settings[0], (std::pair<std::string, ParamValue>{"max_depth", std::int64_t{60}}));
  EXPECT_EQ(suggestions(15, 15).max_steps, 200);
}

TEST(RockSampleProblem, StandardLayoutOfRockSample78) {
  const auto problem = rocksample_7_8();
  EXPECT_EQ(problem->name(), "rocksample");
  EXPECT_DOUBLE_EQ(problem->discount(), 0.95);
  EXPECT_EQ(layout_of(*problem, 7, 8), layout_7_8);
  // The instance seed plays no part in a standard layout.
  EXPECT_EQ(layout_of(*test::make_problem("rocksample", {"size=7", "rocks=8"}, 12345), 7, 8), layout_7_8);
  // The rover starts at (0, 7/2) = (0, 3).
  Rng rng(1);
  const auto state = problem->initial_state(rng);
  const auto& s = static_cast<const RockSampleState&>(*state);
  EXPECT_EQ(s.x, 0);
  EXPECT_EQ(s.y, 3);
  EXPECT_FALSE(s.exited);
  test::expect_action_names(*problem, with_checks({"north", "south", "east", "west", "sample"}, 8));
}

TEST(RockSampleProblem, StandardLayoutOfRockSample1111) {
  const auto problem = test::make_problem("rocksample", {"size=11", "rocks=11"});
  const std::vector<Cell> expected{{0, 3}, {0, 7}, {1, 8}, {2, 4}, {3, 3}, {3, 8},
                                   {4, 3}, {5, 8}, {6, 1}, {9, 3}, {9, 9}};
  EXPECT_EQ(layout_of(*problem, 11, 11), expected);
  Rng rng(1);
  EXPECT_EQ(static_cast<const RockSampleState&>(*problem->initial_state(rng)).y, 5);
}

TEST(RockSampleProblem, RandomLayoutsFollowTheDocumentedDraw) {
  // (4,4) has no standard layout: drawn from the instance seed, the same seed the same layout.
  for (std::uint64_t seed : {1u, 2u, 3u, 99u}) {
    const auto problem = test::make_problem("rocksample", {}, seed);
    const std::vector<Cell> layout = layout_of(*problem, 4, 4);
    EXPECT_EQ(layout, documented_random_layout(4, 4, seed)) << seed;
    EXPECT_EQ(layout_of(*test::make_problem("rocksample", {}, seed), 4, 4), layout) << seed;
  }
  EXPECT_NE(layout_of(*test::make_problem("rocksample", {}, 1), 4, 4),
            layout_of(*test::make_problem("rocksample", {}, 2), 4, 4));
  // layout=random draws even where a standard layout exists.
  const auto random_7_8 = test::make_problem("rocksample", {"size=7", "rocks=8", "layout=random"}, 5);
  EXPECT_EQ(layout_of(*random_7_8, 7, 8), documented_random_layout(7, 8, 5));
  EXPECT_NE(layout_of(*random_7_8, 7, 8), layout_7_8);
  // Every cell a rock: the draw is a permutation, sorted.
  std::vector<Cell> all;
  for (int c = 0; c < 9; ++c) all.push_back({c % 3, c / 3});
  EXPECT_EQ(layout_of(*test::make_problem("rocksample", {"size=3", "rocks=9"}, 4), 3, 9), all);
  // The rover starts at (0, n/2): (0, 2) on a 4 x 4 and on a 5 x 5 grid.
  Rng rng(1);
  EXPECT_EQ(static_cast<const RockSampleState&>(*test::make_problem("rocksample")->initial_state(rng)).y, 2);
  EXPECT_EQ(static_cast<const RockSampleState&>(
                *test::make_problem("rocksample", {"size=5", "rocks=5"})->initial_state(rng))
                .y,
            2);
}

TEST(RockSampleProblem, EachRockIsGoodWithProbabilityOneHalf) {
  const auto problem = rocksample_7_8();
  Rng rng(6);
  const int count = 20000;
  std::vector<int> good(8, 0);
  int first_two_good = 0;
  for (int i = 0; i < count; ++i) {
    const auto state = problem->initial_state(rng);
    const auto& s = static_cast<const RockSampleState&>(*state);
    ASSERT_EQ(s.good >> 8, 0u);  // no bits beyond the rocks
    for (int r = 0; r < 8; ++r) good[r] += s.is_good(r);
    first_two_good += s.is_good(0) && s.is_good(1);
  }
  // 1/2 each and 1/4 for two together (independent): within 4 standard deviations (0.014, 0.012).
  for (int r = 0; r < 8; ++r) EXPECT_NEAR(good[r] / double(count), 0.5, 0.015) << r;
  EXPECT_NEAR(first_two_good / double(count), 0.25, 0.013);
}

TEST(RockSampleProblem, FeasibleActionsStopAtTheWallsButNotAtTheExit) {
  const auto problem = rocksample_7_8();
  using V = std::vector<std::string>;
  EXPECT_EQ(test::feasible_names(*problem, rover_at(0, 3)), with_checks({"north", "south", "east"}, 8));  // the start
  EXPECT_EQ(test::feasible_names(*problem, rover_at(0, 0)), with_checks({"north", "east"}, 8));
  EXPECT_EQ(test::feasible_names(*problem, rover_at(0, 6)), with_checks({"south", "east"}, 8));
  EXPECT_EQ(test::feasible_names(*problem, rover_at(6, 6)), with_checks({"south", "east", "west"}, 8));  // east: the exit
  EXPECT_EQ(test::feasible_names(*problem, rover_at(6, 0)), with_checks({"north", "east", "west"}, 8));
  EXPECT_EQ(test::feasible_names(*problem, rover_at(4, 4)), with_checks({"north", "south", "east", "west"}, 8));
  // On a rock (rock 2 at (0,1), rock 4 at (6,3)) sampling is feasible, whatever the rock's value.
  EXPECT_EQ(test::feasible_names(*problem, rover_at(0, 1)), with_checks({"north", "south", "east", "sample"}, 8));
  EXPECT_EQ(test::feasible_names(*problem, rover_at(6, 3, 0xFF)), with_checks({"north", "south", "east", "west", "sample"}, 8));
  RockSampleState done = rover_at(6, 3);
  done.exited = true;
  EXPECT_TRUE(problem->is_terminal(done));
  EXPECT_EQ(test::feasible_names(*problem, done), V{});
}

TEST(RockSampleProblem, MovesAndTheExit) {
  const auto problem = rocksample_7_8();
  Rng rng(2);
  auto observation = problem->make_observation();
  const auto& o = static_cast<const RockSampleObservation&>(*observation);
  RockSampleState s = rover_at(3, 3);
  EXPECT_EQ(problem->step(s, north, rng, *observation), 0.0);
  EXPECT_EQ((Cell{s.x, s.y}), (Cell{3, 4}));
  EXPECT_EQ(o.reading, Reading::none);
  EXPECT_EQ(problem->step(s, east, rng, *observation), 0.0);
  EXPECT_EQ((Cell{s.x, s.y}), (Cell{4, 4}));
  EXPECT_EQ(problem->step(s, south, rng, *observation), 0.0);
  EXPECT_EQ(problem->step(s, south, rng, *observation), 0.0);
  EXPECT_EQ((Cell{s.x, s.y}), (Cell{4, 2}));
  EXPECT_EQ(problem->step(s, west, rng, *observation), 0.0);
  EXPECT_EQ((Cell{s.x, s.y}), (Cell{3, 2}));
  EXPECT_FALSE(problem->is_terminal(s));
  // Moving east from the east column: +10, terminal, nothing feasible any more.
  s = rover_at(6, 2, 0xFF);
  EXPECT_EQ(problem->step(s, east, rng, *observation), 10.0);
  EXPECT_TRUE(s.exited);
  EXPECT_TRUE(problem->is_terminal(s));
  EXPECT_EQ(o.reading, Reading::none);
  EXPECT_TRUE(test::feasible_names(*problem, s).empty());
  EXPECT_THROW(problem->step(s, check(1), rng, *observation), Error);
  // Infeasible actions are refused: off the grid to the west, north and south; sampling without a rock.
  s = rover_at(0, 3);
  EXPECT_THROW(problem->step(s, west, rng, *observation), Error);
  EXPECT_THROW(problem->step(s, sample, rng, *observation), Error);
  s = rover_at(2, 6);
  EXPECT_THROW(problem->step(s, north, rng, *observation), Error);
  s = rover_at(1, 0);
  EXPECT_THROW(problem->step(s, south, rng, *observation), Error);
  EXPECT_THROW(problem->step(s, 13, rng, *observation), Error);
}

TEST(RockSampleProblem, SamplingPaysForAGoodRockOnceAndRetiresTheRock) {
  const auto problem = rocksample_7_8();
  Rng rng(3);
  auto observation = problem->make_observation();
  // Rock 1 (bit 0) at (2,0) good, rock 2 (bit 1) good too: sampling rock 1 pays 10 and makes it bad.
  RockSampleState s = rover_at(2, 0, 0b11);
  EXPECT_EQ(problem->step(s, sample, rng, *observation), 10.0);
  EXPECT_EQ(s.good, 0b10u);
  EXPECT_EQ(s.sampled, 0b01u);
  EXPECT_EQ(static_cast<const RockSampleObservation&>(*observation).reading, Reading::none);
  EXPECT_EQ((Cell{s.x, s.y}), (Cell{2, 0}));
  EXPECT_FALSE(problem->is_terminal(s));
  // A sampled rock is retired: neither sampling it nor checking it is feasible any more (both only
  // delay, as a wall does), and step() refuses them.
  std::vector<Action> feasible;
  problem->actions(s, feasible);
  EXPECT_EQ(std::count(feasible.begin(), feasible.end(), sample), 0);
  EXPECT_EQ(std::count(feasible.begin(), feasible.end(), check(1)), 0);
  EXPECT_EQ(std::count(feasible.begin(), feasible.end(), check(2)), 1);
  EXPECT_THROW(problem->step(s, sample, rng, *observation), Error);
  EXPECT_THROW(problem->step(s, check(1), rng, *observation), Error);
  // A bad rock: -10, and it is retired too.
  s = rover_at(3, 4, 0b11);  // rock 6 (bit 5)
  EXPECT_EQ(problem->step(s, sample, rng, *observation), -10.0);
  EXPECT_EQ(s.good, 0b11u);
  EXPECT_EQ(s.sampled, 0b100000u);
}

TEST(RockSampleProblem, CheckAccuracyFollowsTheHalfEfficiencyDistance) {
  // Rock 6 lies at (3,4). From (0,0) it is 5 away (3-4-5), from (3,0) 4 away, from (3,4) 0.
  const Action check_6 = check(6);
  auto accuracy = [&](const Problem& problem, RockSampleState s) {
    s.good = std::uint64_t{1} << 5;  // rock 6 good
    return problem.observation_likelihood(s, check_6, s, reading(Reading::good));
  };
  const auto classic = rocksample_7_8();
  // d0 = 20, d = 5: 0.5 (1 + 2^(-1/4)) = 0.5 (1 + 0.8408964152537145) = 0.9204482076268573.
  EXPECT_NEAR(accuracy(*classic, rover_at(0, 0)), 0.9204482076268573, 1e-12);
  EXPECT_DOUBLE_EQ(accuracy(*classic, rover_at(3, 4)), 1.0);  // on the rock
  const auto d0_5 = rocksample_7_8({"half_efficiency_distance=5"});
  EXPECT_DOUBLE_EQ(accuracy(*d0_5, rover_at(0, 0)), 0.75);  // d = d0: 0.5 (1 + 1/2)
  const auto d0_2 = rocksample_7_8({"half_efficiency_distance=2"});
  EXPECT_DOUBLE_EQ(accuracy(*d0_2, rover_at(3, 0)), 0.625);  // d = 2 d0: 0.5 (1 + 1/4)
  const auto d0_tiny = rocksample_7_8({"half_efficiency_distance=0.01"});
  EXPECT_DOUBLE_EQ(accuracy(*d0_tiny, rover_at(0, 0)), 0.5);  // far away: a fair coin

  // The same accuracy for a bad rock and a "bad" reading; the likelihoods over none/good/bad sum to 1.
  for (std::uint64_t good : {std::uint64_t{0}, std::uint64_t{1} << 5}) {
    const RockSampleState s = rover_at(0, 0, good);
    const double p_good = classic->observation_likelihood(s, check_6, s, reading(Reading::good));
    const double p_bad = classic->observation_likelihood(s, check_6, s, reading(Reading::bad));
    const double p_none = classic->observation_likelihood(s, check_6, s, reading(Reading::none));
    EXPECT_EQ(p_none, 0.0);
    EXPECT_DOUBLE_EQ(p_good + p_bad + p_none, 1.0);
    EXPECT_NEAR(good ? p_good : p_bad, 0.9204482076268573, 1e-12);
  }

  // step() reads right with that probability: 4 standard deviations of 20000 draws, 4 * 0.0019 = 0.0077.
  Rng rng(4);
  auto observation = classic->make_observation();
  const int count = 20000;
  int right = 0;
  for (int i = 0; i < count; ++i) {
    const bool good = i % 2 == 0;
    RockSampleState s = rover_at(0, 0, good ? std::uint64_t{1} << 5 : 0);
    EXPECT_EQ(classic->step(s, check_6, rng, *observation), 0.0);
    const Reading r = static_cast<const RockSampleObservation&>(*observation).reading;
    ASSERT_NE(r, Reading::none);
    right += (r == Reading::good) == good;
    ASSERT_EQ((Cell{s.x, s.y}), (Cell{0, 0}));  // a check changes nothing
  }
  EXPECT_NEAR(right / double(count), 0.9204482076268573, 0.008);
  // On the rock the reading is always right.
  for (int i = 0; i < 100; ++i) {
    RockSampleState s = rover_at(3, 4, 0);
    classic->step(s, check_6, rng, *observation);
    ASSERT_EQ(static_cast<const RockSampleObservation&>(*observation).reading, Reading::bad);
  }
}

TEST(RockSampleProblem, MovesAndSamplingObserveNothing) {
  const auto problem = rocksample_7_8();
  const RockSampleState s = rover_at(2, 0, 0xFF);
  for (Action action : {north, east, west, sample}) {
    RockSampleState next = s;
    if (action == north) next.y = 1;
    EXPECT_EQ(problem->observation_likelihood(s, action, next, reading(Reading::none)), 1.0) << action;
    EXPECT_EQ(problem->observation_likelihood(s, action, next, reading(Reading::good)), 0.0) << action;
    EXPECT_EQ(problem->observation_likelihood(s, action, next, reading(Reading::bad)), 0.0) << action;
  }
}

TEST(RockSampleProblem, ObservationsCompareByReading) {
  const auto problem = rocksample_7_8();
  auto a = problem->make_observation();
  auto b = problem->make_observation();
  EXPECT_TRUE(a->equals(*b));  // both `none`
  static_cast<RockSampleObservation&>(*a).reading = Reading::good;
  static_cast<RockSampleObservation&>(*b).reading = Reading::bad;
  EXPECT_FALSE(a->equals(*b));
  EXPECT_NE(a->hash(), b->hash());
  const auto copy = a->clone();
  EXPECT_TRUE(copy->equals(*a));
  EXPECT_EQ(copy->hash(), a->hash());
}

TEST(RockSampleProblem, PreferredActionsInHandBuiltStates) {
  const auto problem = rocksample_7_8();
  using V = std::vector<std::string>;
  auto bit = [](int rock_number) { return std::uint64_t{1} << (rock_number - 1); };
  // On a good rock (rock 1 at (2,0)): sample.
  EXPECT_EQ(test::preferred_names(*problem, rover_at(2, 0, bit(1))), V{"sample"});
  // Only rock 4 at (6,3) good, from the start (0,3): straight east.
  EXPECT_EQ(test::preferred_names(*problem, rover_at(0, 3, bit(4))), V{"east"});
  // Only rock 5 at (2,4) good: north and east both bring it closer.
  EXPECT_EQ(test::preferred_names(*problem, rover_at(0, 3, bit(5))), (V{"north", "east"}));
  // Rocks 2 at (0,1) (distance 2) and 8 at (1,6) (distance 4) good: towards the nearer, south.
  EXPECT_EQ(test::preferred_names(*problem, rover_at(0, 3, bit(2) | bit(8))), V{"south"});
  // A tie at (2,2): rock 3 at (3,1) and rock 5 at (2,4), both 2 away: north, south and east.
  EXPECT_EQ(test::preferred_names(*problem, rover_at(2, 2, bit(3) | bit(5))), (V{"north", "south", "east"}));
  // West, from (6,6) to rock 8 at (1,6).
  EXPECT_EQ(test::preferred_names(*problem, rover_at(6, 6, bit(8))), V{"west"});
  // On a bad rock (rock 1), with rock 2 at (0,1) good: move on, west and north.
  EXPECT_EQ(test::preferred_names(*problem, rover_at(2, 0, bit(2))), (V{"north", "west"}));
  // No good rock left: east, to the exit, also from a bad rock.
  EXPECT_EQ(test::preferred_names(*problem, rover_at(0, 3)), V{"east"});
  EXPECT_EQ(test::preferred_names(*problem, rover_at(2, 0)), V{"east"});
  RockSampleState done = rover_at(6, 3, 0xFF);
  done.exited = true;
  EXPECT_EQ(test::preferred_names(*problem, done), V{});

  // Always a non-empty subset of the feasible actions, in every cell, for several rock values.
  for (std::uint64_t good : {std::uint64_t{0}, std::uint64_t{0xFF}, std::uint64_t{0b10100101}, bit(7)})
    for (int y = 0; y < 7; ++y)
      for (int x = 0; x < 7; ++x) {
        const RockSampleState s = rover_at(x, y, good);
        const V options = test::feasible_names(*problem, s);
        const V chosen = test::preferred_names(*problem, s);
        EXPECT_FALSE(chosen.empty());
        for (const auto& a : chosen)
          EXPECT_NE(std::find(options.begin(), options.end(), a), options.end()) << a << " at " << x << "," << y;
      }
}

// Only a check on the rock can contradict a particle: the reinvigorated state has that rock as read, the
// rest of the particle as it was; a noisy reading from afar and other actions' "none" keep the particle;
// a reading after a move, no reading after a check and a reading of a sampled rock have no consistent state.
TEST(RockSampleProblem, ReinvigorationMakesTheCheckedRockWhatTheReadingSays) {
  const auto problem = rocksample_7_8();
  const auto& hook = require_problem_interface<ParticleReinvigoration>(*problem, "test");
  Rng rng(1);
  const RockSampleObservation good = reading(Reading::good), bad = reading(Reading::bad), none = reading(Reading::none);
  auto good_rocks_of = [](const std::unique_ptr<State>& state) {
    EXPECT_NE(state, nullptr);
    return state ? static_cast<const RockSampleState&>(*state).good : ~std::uint64_t{0};
  };
  RockSampleState on_rock_1 = rover_at(2, 0, 0b10100000);  // rock 1 (bit 0) bad in the particle
  on_rock_1.sampled = 0b100;                                 // rock 3 sampled (and bad)
  EXPECT_EQ(problem->observation_likelihood(on_rock_1, check(1), on_rock_1, good), 0.0);
  auto made = hook.consistent_state(on_rock_1, check(1), good, rng);
  ASSERT_NE(made, nullptr);
  const auto& fixed = static_cast<const RockSampleState&>(*made);
  EXPECT_EQ(fixed.good, std::uint64_t{0b10100001});
  EXPECT_EQ(fixed.sampled, on_rock_1.sampled);
  EXPECT_EQ(fixed.x, 2);
  EXPECT_EQ(fixed.y, 0);
  EXPECT_EQ(problem->observation_likelihood(on_rock_1, check(1), fixed, good), 1.0);
  EXPECT_EQ(good_rocks_of(hook.consistent_state(rover_at(2, 0, 0xFF), check(1), bad, rng)), std::uint64_t{0xFE});
  // From (0,3) rock 1 at (2,0) is read right with probability below 1: the particle stays as it was.
  EXPECT_EQ(good_rocks_of(hook.consistent_state(rover_at(0, 3, 0xFF), check(1), bad, rng)), std::uint64_t{0xFF});
  EXPECT_EQ(good_rocks_of(hook.consistent_state(rover_at(2, 0, 0xFF), north, none, rng)), std::uint64_t{0xFF});
  EXPECT_EQ(hook.consistent_state(rover_at(2, 0, 0xFF), north, good, rng), nullptr);
  EXPECT_EQ(hook.consistent_state(rover_at(2, 0, 0xFF), check(1), none, rng), nullptr);
  EXPECT_EQ(hook.consistent_state(on_rock_1, check(3), good, rng), nullptr);
}

// With one particle, a check on a rock that the particle has wrong kills it: with depletion = fail some
// trials end in an error at such a check, and with RockSample's reinvigoration (the default, auto) the same
// trials finish.
TEST(RockSampleProblem, AParticleBeliefRecoversFromACheckOnTheRock) {
  const std::vector<std::string> one_particle{"size=5", "rocks=3", "particles=1", "tree_queries=50", "max_steps=40"};
  auto with = [&](std::vector<std::string> more) {
    more.insert(more.begin(), one_particle.begin(), one_particle.end());
    return test::configure("rocksample", "particles", "pomcp", more);
  };
  const RunConfiguration failing = with({"depletion=fail"});
  const RunConfiguration recovering = with(std::vector<std::string>{});
  int failed = 0;
  for (int trial = 1; trial <= 12; ++trial) {
    const TrialResult result = run_trial(failing, 1, trial);
    if (result.status != "error") continue;
    ++failed;
    EXPECT_NE(result.error.find("every particle was inconsistent"), std::string::npos) << result.error;
    EXPECT_EQ(result.steps.back().action_name.rfind("check_", 0), 0u) << result.steps.back().action_name;
    EXPECT_EQ(run_trial(recovering, 1, trial).status, "ok") << trial;
  }
  EXPECT_GT(failed, 0);
}

// By default (knowledge = policy) the history knowledge is the checks policy's one action for the history.
TEST(RockSampleProblem, HistoryKnowledgeIsTheChecksPolicysAction) {
  const auto problem = rocksample_7_8();
  const HistoryKnowledge* knowledge = problem_interface<HistoryKnowledge>(*problem);
  const auto& policy = *problem_interface<DefaultPolicy>(*problem);
  ASSERT_NE(knowledge, nullptr);
  const RockSampleObservation good = reading(Reading::good), bad = reading(Reading::bad), none = reading(Reading::none);
  Rng rng(1);
  auto both = [&](const RockSampleState& state, const std::vector<HistoryStep>& history) {
    std::vector<Action> out;
    knowledge->history_preferred_actions(state, history, out);
    const std::unique_ptr<RolloutMemory> memory = policy.remember(state, history);
    EXPECT_EQ(out, std::vector<Action>{policy.default_action(state, memory.get(), rng)});
    return test::action_names(*problem, out);
  };
  using V = std::vector<std::string>;
  // No reading from the start (0,3): check the nearest rock, rock 2 at (0,1), as the policy does, where
  // the net-reading rule would offer moves and every check.
  EXPECT_EQ(both(rover_at(0, 3, 0xFF), {}), V{"check_2"});
  // Rock 1 at (2,0) read good on it (a check there decides): sample.
  EXPECT_EQ(both(rover_at(2, 0, 0x00), {{check(1), &good}}), V{"sample"});
  // Every rock read bad from the start: east, to the exit.
  std::vector<HistoryStep> all_bad;
  for (int i = 1; i <= 8; ++i) all_bad.push_back({check(i), &bad});
  EXPECT_EQ(both(rover_at(0, 3), all_bad), V{"east"});
  all_bad.push_back({east, &none});
  EXPECT_EQ(both(rover_at(1, 3), all_bad), V{"east"});
  RockSampleState done = rover_at(6, 3);
  done.exited = true;
  std::vector<Action> out{sample};
  knowledge->history_preferred_actions(done, all_bad, out);
  EXPECT_TRUE(out.empty());
  // The knowledge is the checks policy's also when the rollout policy is east: rock 2 at (0,1) read good
  // from (0,3) and every other rock read bad, south towards it.
  const auto east_rollout = rocksample_7_8({"default_policy=east"});
  knowledge = problem_interface<HistoryKnowledge>(*east_rollout);
  knowledge->history_preferred_actions(rover_at(0, 3, 0xFF), {}, out);
  EXPECT_EQ(test::action_names(*problem, out), V{"check_2"});
  std::vector<HistoryStep> only_2;
  for (int i = 1; i <= 8; ++i) only_2.push_back({check(i), i == 2 ? &good : &bad});
  knowledge->history_preferred_actions(rover_at(0, 3, 0xFF), only_2, out);
  EXPECT_EQ(test::action_names(*problem, out), V{"south"});
}

// With knowledge = readings the history knowledge is Silver and Veness's kind, on hand-made histories of
// check readings: it reads the net readings (good minus bad) and the rover's cell, never the hidden rock
// values.
TEST(RockSampleProblem, HistoryKnowledgeReadsTheCheckReadings) {
  const auto problem = rocksample_7_8({"knowledge=readings"});
  const auto* knowledge = problem_interface<HistoryKnowledge>(*problem);
  ASSERT_NE(knowledge, nullptr);
  using V = std::vector<std::string>;
  const RockSampleObservation good = reading(Reading::good), bad = reading(Reading::bad), none = reading(Reading::none);
  auto preferred_after = [&](const RockSampleState& state, const std::vector<HistoryStep>& history) {
    std::vector<Action> out;
    knowledge->history_preferred_actions(state, history, out);
    return test::action_names(*problem, out);
  };
  // On rock 1 at (2,0) after one good reading of it: sample, whatever the state's hidden values say.
  EXPECT_EQ(preferred_after(rover_at(2, 0, 0), {{check(1), &good}}), V{"sample"});
  EXPECT_EQ(preferred_after(rover_at(2, 0, 0xFF), {{check(1), &good}}), V{"sample"});
  // Without a reading, or with as many bad as good ones: never sample; the moves towards rocks not known
  // bad (every rock here: north, east and west; south is the wall) and every check.
  const V undecided = with_checks({"north", "east", "west"}, 8);
  EXPECT_EQ(preferred_after(rover_at(2, 0, 0xFF), {}), undecided);
  EXPECT_EQ(preferred_after(rover_at(2, 0, 0xFF), {{check(1), &good}, {east, &none}, {west, &none}, {check(1), &bad}}),
            undecided);
  // A good reading of another rock does not make this one worth sampling.
  EXPECT_EQ(preferred_after(rover_at(2, 0, 0xFF), {{check(2), &good}}), undecided);
  // Every rock read bad once: east, to the exit.
  std::vector<HistoryStep> all_bad;
  for (int i = 1; i <= 8; ++i) all_bad.push_back({check(i), &bad});
  EXPECT_EQ(preferred_after(rover_at(0, 3, 0xFF), all_bad), V{"east"});
  // Only rock 2 at (0,1) not read bad, from (0,3): south towards it; rock 2's check, the others' too
  // (a net reading of -1 is not decided).
  std::vector<HistoryStep> but_2 = all_bad;
  but_2.erase(but_2.begin() + 1);
  EXPECT_EQ(preferred_after(rover_at(0, 3), but_2), with_checks({"south"}, 8));
  // A rock read bad twice is decided: no move towards it and no check of it; a rock checked 5 times is
  // not checked again; a sampled rock is neither a goal nor checked.
  std::vector<HistoryStep> decided = all_bad;
  decided.push_back({check(2), &bad});  // rock 2: net -2
  for (int k = 0; k < 5; ++k) decided.push_back({check(8), k % 2 == 0 ? &good : &bad});  // rock 8: net 0, 6 checks
  RockSampleState at = rover_at(0, 3);
  EXPECT_EQ(preferred_after(at, decided),
            (V{"north", "east", "check_1", "check_3", "check_4", "check_5", "check_6", "check_7"}));
  at.sampled = std::uint64_t{1} << 7;  // rock 8 at (1,6) sampled: nothing left worth going to
  EXPECT_EQ(preferred_after(at, decided), V{"east"});
  // After the exit, nothing.
  RockSampleState done = rover_at(6, 3);
  done.exited = true;
  EXPECT_EQ(preferred_after(done, {}), V{});
}

TEST(RockSampleProblem, ChecksDefaultPolicyFollowsTheHistorysOdds) {
  const auto problem = rocksample_7_8();
  const auto& policy = *problem_interface<DefaultPolicy>(*problem);
  const RockSampleObservation good = reading(Reading::good), bad = reading(Reading::bad), none = reading(Reading::none);
  Rng rng(1);
  auto action_after = [&](const RockSampleState& state, const std::vector<HistoryStep>& history) {
    const std::unique_ptr<RolloutMemory> memory = policy.remember(state, history);
    EXPECT_NE(memory, nullptr);
    return problem->action_name(policy.default_action(state, memory.get(), rng));
  };
  // Every rock read bad but those named, from the start (0,3): each reading decides its rock, since the
  // farthest, rock 4 at (6,3), is read right with probability 0.5 (1 + 2^(-6/20)) = 0.906: log odds
  // 2.27 > log 4.
  auto all_bad_but = [&](std::vector<int> spared) {
    std::vector<HistoryStep> history;
    for (int i = 1; i <= 8; ++i)
      if (std::find(spared.begin(), spared.end(), i) == spared.end()) history.push_back({check(i), &bad});
    return history;
  };
  // Without a memory: east. Without a reading: check the nearest rock, rock 2 at (0,1) (distance 2;
  // rock 5 at (2,4) is 3 away). The hidden values are never read.
  EXPECT_EQ(problem->action_name(policy.default_action(rover_at(0, 3, 0xFF), nullptr, rng)), "east");
  EXPECT_EQ(action_after(rover_at(0, 3, 0xFF), {}), "check_2");
  EXPECT_EQ(action_after(rover_at(0, 3, 0x00), {}), "check_2");
  // Rock 2 at (0,1) read good from the start (0,3), the others bad: go to it (south twice); on it the odds
  // are 0.9665 / 0.0335 = 29:1, at least 20:1, so sample without checking again.
  std::vector<HistoryStep> only_2 = all_bad_but({2});
  only_2.push_back({check(2), &good});
  EXPECT_EQ(action_after(rover_at(0, 3), only_2), "south");
  only_2.push_back({south, &none});
  only_2.push_back({south, &none});
  EXPECT_EQ(action_after(rover_at(0, 1), only_2), "sample");
  // Once sampled (the state says so): nothing left, east.
  RockSampleState sampled = rover_at(0, 1);
  sampled.sampled = 0x02;
  EXPECT_EQ(action_after(sampled, only_2), "east");
  // Rock 1 at (2,0) read good from the start (distance 3.61: accuracy 0.5 (1 + 2^(-3.61/20)) = 0.9415,
  // odds 16:1): along x first (east twice), then south three times; on it, below 20:1, check it (a check
  // there decides), and sample once it reads good.
  std::vector<HistoryStep> only_1 = all_bad_but({1});
  only_1.push_back({check(1), &good});
  EXPECT_EQ(action_after(rover_at(0, 3), only_1), "east");
  only_1.push_back({east, &none});
  only_1.push_back({east, &none});
  EXPECT_EQ(action_after(rover_at(2, 3), only_1), "south");
  for (int k = 0; k < 3; ++k) only_1.push_back({south, &none});
  EXPECT_EQ(action_after(rover_at(2, 0), only_1), "check_1");
  only_1.push_back({check(1), &good});
  EXPECT_EQ(action_after(rover_at(2, 0), only_1), "sample");
  // Read bad there instead: decided, and nothing else is left: east.
  only_1.back() = {check(1), &bad};
  EXPECT_EQ(action_after(rover_at(2, 0), only_1), "east");
  // The nearest of two good rocks: from (0,3) rock 2 (distance 2) before rock 5 (distance 3).
  std::vector<HistoryStep> two = all_bad_but({2, 5});
  two.push_back({check(5), &good});
  two.push_back({check(2), &good});
  EXPECT_EQ(action_after(rover_at(0, 3), two), "south");
  // A reading is weighed by where it was made, found by undoing the moves: good on rock 2 itself is
  // certain, so two bad readings from (0,3) (accuracy 0.5 (1 + 2^(-2/20)) = 0.967 each) do not outweigh
  // it; from (0,3) alone the three readings leave it bad (odds 1:29).
  std::vector<HistoryStep> on_then_away = all_bad_but({2});
  for (const HistoryStep& step : std::vector<HistoryStep>{{south, &none}, {south, &none}, {check(2), &good}, {north, &none},
                                                          {north, &none}, {check(2), &bad}, {check(2), &bad}})
    on_then_away.push_back(step);
  EXPECT_EQ(action_after(rover_at(0, 3), on_then_away), "south");
  std::vector<HistoryStep> away = all_bad_but({2});
  for (const HistoryStep& step : std::vector<HistoryStep>{{check(2), &good}, {check(2), &bad}, {check(2), &bad}})
    away.push_back(step);
  EXPECT_EQ(action_after(rover_at(0, 3), away), "east");
  // One good and one bad reading from the same cell cancel: the rock is uncertain again, so check it.
  std::vector<HistoryStep> cancel = all_bad_but({2});
  cancel.push_back({check(2), &good});
  cancel.push_back({check(2), &bad});
  EXPECT_EQ(action_after(rover_at(0, 3), cancel), "check_2");
  // Readings from afar barely move the odds when the half-efficiency distance is short (d0 = 0.01: right
  // with probability 0.5 (1 + 2^-200) from (0,3)); after three readings of rock 2 the policy checks the
  // next nearest rock, rock 5 at (2,4), instead of checking rock 2 until its rollout ends.
  const auto blurred = rocksample_7_8({"half_efficiency_distance=0.01"});
  const auto& blurred_policy = *problem_interface<DefaultPolicy>(*blurred);
  std::vector<HistoryStep> three{{check(2), &good}, {check(2), &bad}};
  auto blurred_action = [&](const std::vector<HistoryStep>& history) {
    const auto memory = blurred_policy.remember(rover_at(0, 3), history);
    return blurred->action_name(blurred_policy.default_action(rover_at(0, 3), memory.get(), rng));
  };
  EXPECT_EQ(blurred_action(three), "check_2");
  three.push_back({check(2), &good});
  EXPECT_EQ(blurred_action(three), "check_5");
  // observe() adds a step as remember() reads it.
  std::unique_ptr<RolloutMemory> memory = policy.remember(rover_at(0, 3), all_bad_but({2}));
  policy.observe(*memory, rover_at(0, 3), check(2), good);
  EXPECT_EQ(problem->action_name(policy.default_action(rover_at(0, 3), memory.get(), rng)), "south");
  // default_policy = east keeps no memory and goes east.
  const auto east_only = rocksample_7_8({"default_policy=east"});
  const auto& east_policy = *problem_interface<DefaultPolicy>(*east_only);
  const std::vector<HistoryStep> one_reading{{check(2), &good}};
  EXPECT_EQ(east_policy.remember(rover_at(0, 3), one_reading), nullptr);
  EXPECT_EQ(problem->action_name(east_policy.default_action(rover_at(0, 3), nullptr, rng)), "east");
}

TEST(RockSampleProblem, WithoutRocksOnlyTheExitRemains) {
  const auto problem = test::make_problem("rocksample", {"size=3", "rocks=0"});
  EXPECT_EQ(problem->action_count(), 5);
  Rng rng(1);
  const auto state = problem->initial_state(rng);
  EXPECT_EQ(test::feasible_names(*problem, *state), (std::vector<std::string>{"north", "south", "east"}));
  EXPECT_EQ(test::preferred_names(*problem, *state), std::vector<std::string>{"east"});
}

TEST(RockSampleProblem, RefusesImpossibleParametersNamingThePlugin) {
  const std::string crowded = usage_error_of_creation({"size=4", "rocks=17"});
  EXPECT_NE(crowded.find("rocksample"), std::string::npos) << crowded;
  EXPECT_NE(crowded.find("17 rocks"), std::string::npos) << crowded;
  EXPECT_EQ(usage_error_of_creation({"size=4", "rocks=16"}), "");
  for (const auto& bad : std::vector<std::vector<std::string>>{{"size=0"},
                                                               {"size=20", "rocks=65"},
                                                               {"rocks=-1"},
                                                               {"half_efficiency_distance=0"},
                                                               {"layout=fixed"}}) {
    const std::string message = usage_error_of_creation(bad);
    EXPECT_NE(message.find("rocksample"), std::string::npos) << bad.back() << ": " << message;
  }
}

}  // namespace
}  // namespace aippms
