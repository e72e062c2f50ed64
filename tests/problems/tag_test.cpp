// The `tag` problem plugin, through the registry and the public interfaces: the 29-cell map and its
// neighbours, the robot's moves, the opponent's published move distribution in known configurations,
// rewards and the terminal tag, the observation model against step's frequencies, the upper bounds
// (exact against a standing opponent, admissible ordering), reinvigoration, the preferred actions, the
// default policy's rules and the suggestions. Numbers worked out by hand are in the comments.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "../../problems/tag/tag_state.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

using tag::cell_at;
using tag::cell_count;
using tag::coordinates;
using tag::TagObservation;
using tag::TagState;

constexpr Action north = 0, south = 1, east = 2, west = 3, tag_action = 4;
constexpr double discount_factor = 0.95;

// The state with the robot and the opponent in the cells of those indices (nothing observed yet).
TagState in_cells(int robot, int opponent) {
  TagState s;
  s.robot = static_cast<std::int8_t>(robot);
  s.opponent = static_cast<std::int8_t>(opponent);
  return s;
}

TagState at(int robot_x, int robot_y, int opponent_x, int opponent_y, bool observed = true) {
  TagState s = in_cells(cell_at(robot_x, robot_y), cell_at(opponent_x, opponent_y));
  s.observed = observed;
  EXPECT_GE(s.robot, 0);
  EXPECT_GE(s.opponent, 0);
  return s;
}

TagObservation observed(int x, int y, bool seen) {
  TagObservation o;
  o.robot = static_cast<std::int8_t>(cell_at(x, y));
  o.seen = seen;
  return o;
}


const PluginDescriptor& descriptor() { return test::plugins().require("tag", PluginKind::problem).descriptor; }

// The shortest-path bound's value at distance d: d moves at -1, then +10, discounted.
double shortest_path_value(int d) {
  return -(1.0 - std::pow(discount_factor, d)) / (1.0 - discount_factor) + 10.0 * std::pow(discount_factor, d);
}

// The opponent's next cell from `start` after `action`, over `count` steps: frequency per cell.
std::map<int, double> opponent_frequencies(const Problem& problem, const TagState& start, Action action, int count,
                                           std::uint64_t seed) {
  Rng rng(seed);
  auto observation = problem.make_observation();
  std::map<int, double> frequency;
  for (int i = 0; i < count; ++i) {
    TagState s = start;
    problem.step(s, action, rng, *observation);
    frequency[s.opponent] += 1.0 / count;
  }
  return frequency;
}

TEST(TagProblem, TheMapHas29CellsAnd43Passages) {
  int cells = 0;
  for (int y = 0; y < tag::map_height; ++y)
    for (int x = 0; x < tag::map_width; ++x)
      if (cell_at(x, y) >= 0) {
        ++cells;
        EXPECT_EQ(coordinates(cell_at(x, y)), (tag::Coord{x, y}));
      }
  EXPECT_EQ(cells, 29);
  // The numbering of tag_state.hpp: the lower block row by row, then the 3 x 3 block.
  EXPECT_EQ(cell_at(0, 0), 0);
  EXPECT_EQ(cell_at(9, 1), 19);
  EXPECT_EQ(cell_at(5, 2), 20);
  EXPECT_EQ(cell_at(7, 4), 28);
  EXPECT_EQ(cell_at(4, 2), -1);
  EXPECT_EQ(cell_at(8, 3), -1);
  EXPECT_EQ(cell_at(10, 0), -1);
  EXPECT_EQ(cell_at(0, -1), -1);

  // The robot's moves, one cell or none at a wall. Passages: the lower block 9 x 2 across and 10 up, the
  // upper block 2 x 3 across and 2 x 3 up, and 3 between the blocks: 43, each usable both ways.
  const auto problem = test::make_problem("tag");
  Rng rng(1);
  auto observation = problem->make_observation();
  int passages = 0;
  for (int c = 0; c < cell_count; ++c)
    for (Action move : {north, south, east, west}) {
      TagState s = in_cells(c, c == 28 ? 0 : 28);
      EXPECT_EQ(problem->step(s, move, rng, *observation), -1.0);
      if (s.robot != c) ++passages;
    }
  EXPECT_EQ(passages, 2 * 43);
  // Hand-picked neighbours.
  auto moved = [&](int x, int y, Action move) {
    TagState s = at(x, y, 9, 0);
    problem->step(s, move, rng, *observation);
    return coordinates(s.robot);
  };
  EXPECT_EQ(moved(0, 0, north), (tag::Coord{0, 1}));
  EXPECT_EQ(moved(0, 0, south), (tag::Coord{0, 0}));
  EXPECT_EQ(moved(0, 0, west), (tag::Coord{0, 0}));
  EXPECT_EQ(moved(0, 0, east), (tag::Coord{1, 0}));
  EXPECT_EQ(moved(4, 1, north), (tag::Coord{4, 1}));  // under the wall left of the tower
  EXPECT_EQ(moved(5, 1, north), (tag::Coord{5, 2}));  // into the tower
  EXPECT_EQ(moved(5, 3, west), (tag::Coord{5, 3}));
  EXPECT_EQ(moved(7, 4, north), (tag::Coord{7, 4}));
  EXPECT_EQ(moved(7, 2, east), (tag::Coord{7, 2}));
  EXPECT_EQ(moved(7, 2, south), (tag::Coord{7, 1}));
}

TEST(TagProblem, InstanceShapeAndTheUniformStart) {
  const auto problem = test::make_problem("tag");
  EXPECT_EQ(problem->name(), "tag");
  EXPECT_DOUBLE_EQ(problem->discount(), 0.95);
  test::expect_action_names(*problem, {"north", "south", "east", "west", "tag"});
  // Every action everywhere (walls included: a blocked move stays), none once tagged.
  std::vector<Action> actions;
  problem->actions(at(0, 0, 9, 1), actions);
  EXPECT_EQ(actions, (std::vector<Action>{north, south, east, west, tag_action}));
  TagState done = at(3, 0, 3, 0);
  done.tagged = true;
  EXPECT_TRUE(problem->is_terminal(done));
  problem->actions(done, actions);
  EXPECT_TRUE(actions.empty());

  // The robot and the opponent uniform and independent: 1/29 = 0.0345 each, 1/29 for the same cell;
  // 4 standard deviations of 29000 draws: 4 * sqrt(0.0345 * 0.9655 / 29000) = 0.0043.
  Rng rng(3);
  const int count = 29000;
  std::vector<double> robot(cell_count, 0.0), opponent(cell_count, 0.0);
  double same = 0.0;
  for (int i = 0; i < count; ++i) {
    const auto state = problem->initial_state(rng);
    const auto& s = static_cast<const TagState&>(*state);
    ASSERT_FALSE(s.tagged);
    ASSERT_FALSE(s.observed);
    ASSERT_EQ(s.last_action, -1);
    robot[s.robot] += 1.0 / count;
    opponent[s.opponent] += 1.0 / count;
    same += (s.robot == s.opponent) / double(count);
  }
  for (int c = 0; c < cell_count; ++c) {
    EXPECT_NEAR(robot[c], 1.0 / 29, 0.0043) << c;
    EXPECT_NEAR(opponent[c], 1.0 / 29, 0.0043) << c;
  }
  EXPECT_NEAR(same, 1.0 / 29, 0.0043);
}

TEST(TagProblem, RewardsAndTheTerminalTag) {
  const auto problem = test::make_problem("tag");
  Rng rng(2);
  auto observation = problem->make_observation();
  const auto& o = static_cast<const TagObservation&>(*observation);
  // A tag in the opponent's cell: +10, terminal, nothing moves, the opponent seen.
  TagState s = at(6, 3, 6, 3);
  EXPECT_EQ(problem->step(s, tag_action, rng, *observation), 10.0);
  EXPECT_TRUE(s.tagged);
  EXPECT_TRUE(problem->is_terminal(s));
  EXPECT_EQ(coordinates(s.robot), (tag::Coord{6, 3}));
  EXPECT_EQ(o.robot, cell_at(6, 3));
  EXPECT_TRUE(o.seen);
  EXPECT_THROW(problem->step(s, north, rng, *observation), Error);
  // A tag elsewhere: -10, the robot stays, the game goes on; a failed tag never leaves the opponent in
  // the robot's cell (it never steps closer).
  for (int i = 0; i < 200; ++i) {
    s = at(6, 3, 7, 3);
    EXPECT_EQ(problem->step(s, tag_action, rng, *observation), -10.0);
    EXPECT_FALSE(s.tagged);
    EXPECT_EQ(coordinates(s.robot), (tag::Coord{6, 3}));
    EXPECT_FALSE(o.seen);
    EXPECT_EQ(s.last_action, tag_action);
    EXPECT_TRUE(s.observed);
  }
  // Moves: -1, into a wall too.
  s = at(0, 0, 9, 1);
  EXPECT_EQ(problem->step(s, west, rng, *observation), -1.0);
  EXPECT_EQ(problem->step(s, north, rng, *observation), -1.0);
  EXPECT_EQ(coordinates(s.robot), (tag::Coord{0, 1}));
  EXPECT_EQ(o.robot, cell_at(0, 1));
  EXPECT_THROW(problem->step(s, 5, rng, *observation), Error);
}

TEST(TagProblem, TheOpponentMovesAsPublished) {
  const auto problem = test::make_problem("tag");
  const int count = 40000;  // 4 standard deviations of a frequency near 0.4: 4 * 0.00245 = 0.0098
  // Robot (0,0), opponent (3,0), the robot bumping into the west wall: the columns differ, so 0.4 east
  // to (4,0); the rows agree, so 0.2 north to (3,1) and 0.2 south into the wall (stays); 0.2 stays.
  auto f = opponent_frequencies(*problem, at(0, 0, 3, 0), west, count, 4);
  EXPECT_EQ(f.size(), 3u);
  EXPECT_NEAR(f[cell_at(3, 0)], 0.4, 0.01);
  EXPECT_NEAR(f[cell_at(4, 0)], 0.4, 0.01);
  EXPECT_NEAR(f[cell_at(3, 1)], 0.2, 0.01);
  // Robot (6,1), opponent (6,3) above it in the tower, the robot tagging (and staying): the columns agree,
  // 0.2 east to (7,3) and 0.2 west to (5,3); the opponent is north, 0.4 north to (6,4); 0.2 stays.
  f = opponent_frequencies(*problem, at(6, 1, 6, 3), tag_action, count, 5);
  EXPECT_EQ(f.size(), 4u);
  EXPECT_NEAR(f[cell_at(7, 3)], 0.2, 0.01);
  EXPECT_NEAR(f[cell_at(5, 3)], 0.2, 0.01);
  EXPECT_NEAR(f[cell_at(6, 4)], 0.4, 0.01);
  EXPECT_NEAR(f[cell_at(6, 3)], 0.2, 0.01);
  // Cornered at (9,1) with the robot at (0,0): east and north are walls, so it never moves.
  f = opponent_frequencies(*problem, at(0, 0, 9, 1), east, 2000, 6);
  EXPECT_EQ(f.size(), 1u);
  EXPECT_NEAR(f[cell_at(9, 1)], 1.0, 1e-9);
  // The opponent moves from the robot's cell before the step: robot (2,0) moving east to (3,0), opponent
  // (4,0): judged from (2,0) the columns differ, 0.4 east to (5,0); rows agree, 0.2 north to (4,1), 0.2
  // south into the wall; 0.2 stays: (4,0) with 0.4.
  f = opponent_frequencies(*problem, at(2, 0, 4, 0), east, count, 7);
  EXPECT_EQ(f.size(), 3u);
  EXPECT_NEAR(f[cell_at(4, 0)], 0.4, 0.01);
  EXPECT_NEAR(f[cell_at(5, 0)], 0.4, 0.01);
  EXPECT_NEAR(f[cell_at(4, 1)], 0.2, 0.01);
  // move_away_probability = 0.5: robot (0,0), opponent (3,0): east 0.25, north 0.125, stays 0.625.
  f = opponent_frequencies(*test::make_problem("tag", {"move_away_probability=0.5"}), at(0, 0, 3, 0), west, count, 8);
  EXPECT_NEAR(f[cell_at(4, 0)], 0.25, 0.01);
  EXPECT_NEAR(f[cell_at(3, 1)], 0.125, 0.01);
  EXPECT_NEAR(f[cell_at(3, 0)], 0.625, 0.01);
}

TEST(TagProblem, TheLikelihoodMatchesStepsFrequencies) {
  const auto problem = test::make_problem("tag");
  // Robot (3,0) moving east onto (4,0), where the opponent stands: judged from (3,0), the opponent steps
  // east to (5,0) with 0.4, north to (4,1) with 0.2, stays with 0.4 (0.2 of it the south wall): seen with
  // probability 0.4.
  const TagState start = at(3, 0, 4, 0);
  Rng rng(9);
  auto observation = problem->make_observation();
  const int count = 40000;
  double seen = 0.0;
  for (int i = 0; i < count; ++i) {
    TagState s = start;
    problem->step(s, east, rng, *observation);
    const auto& o = static_cast<const TagObservation&>(*observation);
    ASSERT_EQ(o.robot, cell_at(4, 0));
    seen += o.seen / double(count);
    // The observation made has likelihood 1 in the state made; every other observation 0.
    ASSERT_EQ(problem->observation_likelihood(start, east, s, o), 1.0);
    ASSERT_EQ(problem->observation_likelihood(start, east, s, observed(4, 0, !o.seen)), 0.0);
    ASSERT_EQ(problem->observation_likelihood(start, east, s, observed(3, 0, o.seen)), 0.0);
  }
  EXPECT_NEAR(seen, 0.4, 0.01);
  // The likelihood, summed over the opponent's outcomes weighted as published, gives the same 0.4.
  const std::vector<std::pair<std::pair<int, int>, double>> outcomes{{{5, 0}, 0.4}, {{4, 1}, 0.2}, {{4, 0}, 0.4}};
  double p_seen = 0.0, p_unseen = 0.0;
  for (const auto& [cell, p] : outcomes) {
    const TagState next = at(4, 0, cell.first, cell.second);
    p_seen += p * problem->observation_likelihood(start, east, next, observed(4, 0, true));
    p_unseen += p * problem->observation_likelihood(start, east, next, observed(4, 0, false));
  }
  EXPECT_DOUBLE_EQ(p_seen, 0.4);
  EXPECT_DOUBLE_EQ(p_unseen, 0.6);
  EXPECT_THROW(problem->observation_likelihood(start, 7, start, observed(3, 0, false)), Error);
}

TEST(TagProblem, ObservationsCompareByCellAndSeen) {
  const TagObservation a = observed(3, 0, false), b = observed(3, 0, true), c = observed(4, 0, false);
  EXPECT_TRUE(a.equals(*a.clone()));
  EXPECT_EQ(a.hash(), a.clone()->hash());
  EXPECT_FALSE(a.equals(b));
  EXPECT_FALSE(a.equals(c));
  EXPECT_NE(a.hash(), b.hash());
  EXPECT_NE(a.hash(), c.hash());
}

// Distances on the map are Manhattan distances (the bound's proof and the preferred moves rely on it):
// checked through the preferred actions, which shorten the distance by one each.
TEST(TagProblem, ShortestPathsAreManhattanDistances) {
  const auto problem = test::make_problem("tag");
  const auto frozen = test::make_problem("tag", {"move_away_probability=0"});
  Rng rng(10);
  auto observation = problem->make_observation();
  for (int r = 0; r < cell_count; ++r)
    for (int p = 0; p < cell_count; ++p) {
      TagState s = in_cells(r, p);
      const tag::Coord a = coordinates(r), b = coordinates(p);
      const int manhattan = std::abs(a.x - b.x) + std::abs(a.y - b.y);
      // Following a preferred move with the opponent frozen (p = 0) reaches it in exactly `manhattan` moves.
      int steps = 0;
      while (s.robot != s.opponent && steps < 40) {
        std::vector<Action> moves;
        frozen->preferred_actions(s, moves);
        ASSERT_FALSE(moves.empty());
        frozen->step(s, moves[0], rng, *observation);
        ++steps;
      }
      ASSERT_EQ(steps, manhattan) << r << " -> " << p;
    }
}

TEST(TagProblem, TheBoundsAreExactAgainstAStandingOpponentAndOrdered) {
  // U(d) = -(1 - 0.95^d) / 0.05 + 10 * 0.95^d: 10 at d = 0, -1 + 9.5 = 8.5 at d = 1, -1.95 + 9.025 =
  // 7.075 at d = 2.
  EXPECT_DOUBLE_EQ(shortest_path_value(0), 10.0);
  EXPECT_NEAR(shortest_path_value(1), 8.5, 1e-12);
  EXPECT_NEAR(shortest_path_value(2), 7.075, 1e-12);
  const auto sp = test::make_problem("tag", {"upper_bound=shortest_path"});
  const auto mdp = test::make_problem("tag");
  const auto& sp_bound = require_problem_interface<ValueBound>(*sp, "test");
  const auto& mdp_bound = require_problem_interface<ValueBound>(*mdp, "test");
  EXPECT_DOUBLE_EQ(sp_bound.upper_bound(at(0, 0, 0, 0)), 10.0);
  EXPECT_NEAR(sp_bound.upper_bound(at(0, 0, 1, 0)), 8.5, 1e-12);
  EXPECT_NEAR(sp_bound.upper_bound(at(0, 0, 7, 4)), shortest_path_value(11), 1e-12);  // 7 east, 4 north
  TagState done = at(3, 0, 3, 0);
  done.tagged = true;
  EXPECT_EQ(sp_bound.upper_bound(done), 0.0);
  EXPECT_EQ(mdp_bound.upper_bound(done), 0.0);

  // With the opponent standing still (p = 0), walking the shortest path and tagging returns exactly U(d),
  // and both bounds say so (the fully observed optimum is that walk).
  const auto still = test::make_problem("tag", {"move_away_probability=0"});
  const auto still_sp = test::make_problem("tag", {"move_away_probability=0", "upper_bound=shortest_path"});
  Rng rng(11);
  auto observation = still->make_observation();
  for (int r = 0; r < cell_count; ++r)
    for (int p = 0; p < cell_count; ++p) {
      TagState s = in_cells(r, p);
      const double sp_value = require_problem_interface<ValueBound>(*still_sp, "test").upper_bound(s);
      const double mdp_value = require_problem_interface<ValueBound>(*still, "test").upper_bound(s);
      double ret = 0.0, discount = 1.0;
      while (!s.tagged) {
        std::vector<Action> chase;
        still->preferred_actions(s, chase);
        ret += discount * still->step(s, chase[0], rng, *observation);
        discount *= discount_factor;
      }
      EXPECT_NEAR(ret, sp_value, 1e-9) << r << " -> " << p;
      EXPECT_NEAR(mdp_value, sp_value, 1e-8) << r << " -> " << p;
      // The published opponent runs: the MDP bound is at most the shortest-path one.
      const TagState t = in_cells(r, p);
      EXPECT_LE(mdp_bound.upper_bound(t), sp_bound.upper_bound(t) + 1e-9) << r << " -> " << p;
      EXPECT_NEAR(sp_bound.upper_bound(t), sp_value, 1e-12);
    }
}

// Against the running opponent: the MDP bound is at least what the greedy chase of the fully observed
// problem collects (a policy that knows the state), from a few states; 4000 runs each, a standard error
// of about 0.1 at most.
TEST(TagProblem, TheMdpBoundIsAtLeastTheGreedyChasesReturn) {
  const auto problem = test::make_problem("tag");
  const auto& bound = require_problem_interface<ValueBound>(*problem, "test");
  const auto sp = test::make_problem("tag", {"upper_bound=shortest_path"});
  const auto& sp_bound = require_problem_interface<ValueBound>(*sp, "test");
  Rng rng(12);
  auto observation = problem->make_observation();
  for (const TagState& start : {at(0, 0, 9, 1), at(5, 1, 6, 4), at(9, 0, 0, 1), at(4, 0, 5, 0)}) {
    const int runs = 4000;
    double total = 0.0;
    for (int i = 0; i < runs; ++i) {
      TagState s = start;
      double discount = 1.0;
      for (int t = 0; t < 300 && !s.tagged; ++t) {
        std::vector<Action> chase;
        problem->preferred_actions(s, chase);
        total += discount * problem->step(s, chase[rng.uniform_int(static_cast<int>(chase.size()))], rng, *observation);
        discount *= discount_factor;
      }
    }
    const double chase_value = total / runs;
    EXPECT_GE(bound.upper_bound(start) + 0.3, chase_value);
    EXPECT_LT(bound.upper_bound(start), sp_bound.upper_bound(start));  // strictly: the opponent runs
  }
}

TEST(TagProblem, ReinvigorationMakesAStateConsistentWithTheObservation) {
  const auto problem = test::make_problem("tag");
  const auto& hook = require_problem_interface<ParticleReinvigoration>(*problem, "test");
  Rng rng(13);
  // Seen at (6,2) after a move north: a particle with the robot elsewhere and the opponent far away gets
  // both moved there.
  const TagState far = at(1, 0, 9, 1);
  auto made = hook.consistent_state(far, north, observed(6, 2, true), rng);
  ASSERT_TRUE(made);
  auto s = static_cast<const TagState&>(*made);
  EXPECT_EQ(coordinates(s.robot), (tag::Coord{6, 2}));
  EXPECT_EQ(coordinates(s.opponent), (tag::Coord{6, 2}));
  EXPECT_FALSE(s.tagged);
  EXPECT_TRUE(s.observed);
  EXPECT_EQ(s.last_action, north);
  EXPECT_EQ(problem->observation_likelihood(far, north, s, observed(6, 2, true)), 1.0);
  // Seen after a tag: the tag succeeded.
  made = hook.consistent_state(far, tag_action, observed(1, 0, true), rng);
  EXPECT_TRUE(static_cast<const TagState&>(*made).tagged);
  // Not seen, but the particle has the opponent in the robot's cell: the opponent goes to a neighbour of
  // (6,2), one of (6,3), (6,1), (7,2), (5,2), each drawn.
  std::set<int> neighbours;
  for (int i = 0; i < 200; ++i) {
    TagState both = at(6, 2, 6, 2);
    both.tagged = true;  // even a particle that had tagged
    made = hook.consistent_state(both, tag_action, observed(6, 2, false), rng);
    ASSERT_TRUE(made);
    s = static_cast<const TagState&>(*made);
    EXPECT_FALSE(s.tagged);
    EXPECT_EQ(problem->observation_likelihood(both, tag_action, s, observed(6, 2, false)), 1.0);
    neighbours.insert(s.opponent);
  }
  EXPECT_EQ(neighbours, (std::set<int>{cell_at(6, 3), cell_at(6, 1), cell_at(7, 2), cell_at(5, 2)}));
  // Not seen, the particle's opponent elsewhere: kept.
  made = hook.consistent_state(at(2, 0, 8, 1), east, observed(3, 0, false), rng);
  EXPECT_EQ(coordinates(static_cast<const TagState&>(*made).opponent), (tag::Coord{8, 1}));
}

TEST(TagProblem, PreferredActionsChaseTheOpponentOfTheSampledState) {
  const auto problem = test::make_problem("tag");
  using V = std::vector<std::string>;
  EXPECT_EQ(test::preferred_names(*problem, at(3, 1, 3, 1)), V{"tag"});
  EXPECT_EQ(test::preferred_names(*problem, at(0, 0, 3, 1)), (V{"north", "east"}));
  EXPECT_EQ(test::preferred_names(*problem, at(5, 4, 0, 0)), V{"south"});  // west of (5,4) is a wall
  EXPECT_EQ(test::preferred_names(*problem, at(9, 0, 9, 1)), V{"north"});
  EXPECT_EQ(test::preferred_names(*problem, at(6, 3, 6, 1)), V{"south"});
  TagState done = at(3, 0, 3, 0);
  done.tagged = true;
  EXPECT_EQ(test::preferred_names(*problem, done), V{});
}

// The default policy played as the agent's policy from the uniform start, `runs` episodes of at most 300
// steps: the mean discounted return.
double default_policy_value(const Problem& problem, int runs, std::uint64_t seed) {
  const auto& policy = require_problem_interface<DefaultPolicy>(problem, "test");
  Rng rng(seed);
  auto observation = problem.make_observation();
  double total = 0.0;
  for (int i = 0; i < runs; ++i) {
    auto state = problem.initial_state(rng);
    double discount = 1.0;
    for (int t = 0; t < 300 && !problem.is_terminal(*state); ++t) {
      total += discount * problem.step(*state, policy.default_action(*state, rng), rng, *observation);
      discount *= discount_factor;
    }
  }
  return total / runs;
}

TEST(TagProblem, TheSweepIsALoopThatHerdsTheOpponent) {
  const auto problem = test::make_problem("tag");
  const auto& policy = require_problem_interface<DefaultPolicy>(*problem, "test");
  Rng rng(15);
  auto observation = problem->make_observation();
  // From (0,0), the loop of the top of tag.cpp, 26 cells, back to (0,0), the opponent never met: it waits
  // at (6,2), which the loop passes by, with move_away_probability = 0.
  const auto still = test::make_problem("tag", {"move_away_probability=0"});
  TagState s = at(0, 0, 6, 2);
  std::vector<tag::Coord> loop;
  for (int t = 0; t < 26; ++t) {
    still->step(s, policy.default_action(s, rng), rng, *observation);
    loop.push_back(coordinates(s.robot));
  }
  const std::vector<tag::Coord> expected{{0, 1}, {1, 1}, {2, 1}, {3, 1}, {4, 1}, {5, 1}, {5, 2}, {5, 3}, {5, 4},
                                         {6, 4}, {7, 4}, {7, 3}, {7, 2}, {7, 1}, {8, 1}, {9, 1}, {9, 0}, {8, 0},
                                         {7, 0}, {6, 0}, {5, 0}, {4, 0}, {3, 0}, {2, 0}, {1, 0}, {0, 0}};
  EXPECT_EQ(loop, expected);
  // The cells off the loop join it: (6,1) east, (6,2) and (6,3) west.
  EXPECT_EQ(policy.default_action(at(6, 1, 0, 0), rng), east);
  EXPECT_EQ(policy.default_action(at(6, 2, 0, 0), rng), west);
  EXPECT_EQ(policy.default_action(at(6, 3, 0, 0), rng), west);
  // Seen: tag; before the first step: a random move, never a tag.
  EXPECT_EQ(policy.default_action(at(6, 3, 6, 3), rng), tag_action);
  std::set<Action> first;
  for (int i = 0; i < 200; ++i) first.insert(policy.default_action(at(3, 0, 3, 0, false), rng));
  EXPECT_EQ(first, (std::set<Action>{north, south, east, west}));
  // Its value from the uniform start: about -6.7 (an independent simulation of the published model gave
  // -6.68 +- 0.10 over 4000 episodes); the random walk's about -13.4 (-13.45 +- 0.09 over 8000). 4000
  // episodes here, a standard error near 0.1 for the sweep and 0.13 for the walk.
  EXPECT_NEAR(default_policy_value(*problem, 4000, 16), -6.7, 0.4);
  EXPECT_NEAR(default_policy_value(*test::make_problem("tag", {"default_policy=random_walk"}), 4000, 17), -13.4, 0.6);
}

TEST(TagProblem, TheRandomWalkReadsOnlyWhatTheAgentObserved) {
  const auto problem = test::make_problem("tag", {"default_policy=random_walk"});
  const auto& policy = require_problem_interface<DefaultPolicy>(*problem, "test");
  Rng rng(14);
  // Before the first step: a move, never a tag, even where the opponent stands (unobserved).
  std::set<Action> first;
  for (int i = 0; i < 200; ++i) first.insert(policy.default_action(at(3, 0, 3, 0, false), rng));
  EXPECT_EQ(first, (std::set<Action>{north, south, east, west}));
  // The opponent seen: tag.
  EXPECT_EQ(policy.default_action(at(3, 0, 3, 0), rng), tag_action);
  // Not seen: open cells only, without undoing the last move, whatever the opponent's cell. At (0,0)
  // after west the open cells are north and east, and east undoes west: north.
  for (int i = 0; i < 50; ++i) {
    TagState s = at(0, 0, 9, 1);
    s.last_action = west;
    EXPECT_EQ(policy.default_action(s, rng), north);
    s.opponent = static_cast<std::int8_t>(cell_at(1, 0));
    EXPECT_EQ(policy.default_action(s, rng), north);
    s.last_action = tag_action;  // after a tag nothing is undone: north or east
    const Action a = policy.default_action(s, rng);
    EXPECT_TRUE(a == north || a == east) << a;
  }
  // In the middle of the tower (6,3) after north: north, east, west (not south), each drawn.
  std::set<Action> middle;
  for (int i = 0; i < 300; ++i) {
    TagState s = at(6, 3, 0, 0);
    s.last_action = north;
    middle.insert(policy.default_action(s, rng));
  }
  EXPECT_EQ(middle, (std::set<Action>{north, east, west}));
}

TEST(TagProblem, SuggestsDepthRolloutExplorationAndEpisodeCap) {
  ASSERT_TRUE(descriptor().suggest);
  const ProblemSuggestions suggestions = descriptor().suggest(ParamValues(descriptor().parameters));
  using Settings = std::vector<std::pair<std::string, ParamValue>>;
  EXPECT_EQ(suggestions.settings, (Settings{{"max_depth", std::int64_t{90}},
                                            {"rollout", std::string("problem")},
                                            {"exploration", 20.0}}));
  EXPECT_EQ(suggestions.max_steps, 200);
}

TEST(TagProblem, RefusesParametersOutOfRangeNamingThePlugin) {
  for (const auto& bad : std::vector<std::string>{"move_away_probability=1.5", "move_away_probability=-0.1",
                                                  "upper_bound=exact", "default_policy=chase"}) {
    const std::string message = test::problem_creation_error("tag", {bad});
    EXPECT_NE(message.find("tag"), std::string::npos) << bad << ": " << message;
  }
  EXPECT_EQ(test::problem_creation_error("tag", {"move_away_probability=1"}), "");
}

}  // namespace
}  // namespace aippms
