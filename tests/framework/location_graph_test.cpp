#include "aippms/core/location_graph.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <thread>
#include <utility>
#include <vector>

#include "aippms/core/error.hpp"

namespace aippms {
namespace {

constexpr double sqrt2 = std::numbers::sqrt2;
constexpr double infinity = std::numeric_limits<double>::infinity();

// Shortest path on an 8-connected grid with unit cardinal and sqrt(2) diagonal moves.
double octile(int dx, int dy) {
  const int low = std::min(std::abs(dx), std::abs(dy));
  const int high = std::max(std::abs(dx), std::abs(dy));
  return (high - low) + sqrt2 * low;
}

TEST(LocationGraph, EightGridDistancesWorkedByHand) {
  const auto grid = LocationGraph::grid(10, GridConnectivity::eight);
  const int corner = grid.vertex_at(1, 1);
  EXPECT_NEAR(grid.distance(corner, grid.vertex_at(10, 10)), 9 * sqrt2, 1e-12);
  EXPECT_NEAR(grid.distance(corner, grid.vertex_at(4, 2)), 2 + sqrt2, 1e-12);
  EXPECT_NEAR(grid.distance(grid.vertex_at(4, 2), corner), 2 + sqrt2, 1e-12);
  EXPECT_EQ(grid.distance(corner, corner), 0.0);
}

TEST(LocationGraph, EightGridDistancesAreOctile) {
  const int n = 6;
  const auto grid = LocationGraph::grid(n, GridConnectivity::eight);
  for (int target = 0; target < grid.size(); ++target) {
    const auto& distances = grid.distances_to(target);
    ASSERT_EQ(distances.size(), static_cast<std::size_t>(grid.size()));
    const Point2 goal = grid.coordinates(target);
    for (int v = 0; v < grid.size(); ++v) {
      const Point2 at = grid.coordinates(v);
      const double expected = octile(static_cast<int>(at.x - goal.x), static_cast<int>(at.y - goal.y));
      EXPECT_NEAR(distances[static_cast<std::size_t>(v)], expected, 1e-12) << "from " << v << " to " << target;
    }
  }
}

TEST(LocationGraph, FourGridDistancesAreManhattan) {
  const int n = 6;
  const auto grid = LocationGraph::grid(n, GridConnectivity::four);
  for (int target = 0; target < grid.size(); ++target) {
    const auto& distances = grid.distances_to(target);
    const Point2 goal = grid.coordinates(target);
    for (int v = 0; v < grid.size(); ++v) {
      const Point2 at = grid.coordinates(v);
      EXPECT_EQ(distances[static_cast<std::size_t>(v)], std::abs(at.x - goal.x) + std::abs(at.y - goal.y))
          << "from " << v << " to " << target;
    }
  }
}

TEST(LocationGraph, GridNumberingAndCoordinates) {
  const int n = 7;
  const auto grid = LocationGraph::grid(n, GridConnectivity::four);
  EXPECT_TRUE(grid.is_grid());
  EXPECT_EQ(grid.grid_size(), n);
  EXPECT_EQ(grid.size(), n * n);
  for (int y = 1; y <= n; ++y) {
    for (int x = 1; x <= n; ++x) {
      const int v = grid.vertex_at(x, y);
      EXPECT_EQ(v, (y - 1) * n + (x - 1));
      EXPECT_EQ(grid.coordinates(v), (Point2{static_cast<double>(x), static_cast<double>(y)}));
    }
  }
  EXPECT_EQ(grid.vertex_at(1, 1), 0);
  EXPECT_EQ(grid.vertex_at(n, n), n * n - 1);
  EXPECT_EQ(grid.vertex_at(0, 1), -1);
  EXPECT_EQ(grid.vertex_at(1, 0), -1);
  EXPECT_EQ(grid.vertex_at(n + 1, 1), -1);
  EXPECT_EQ(grid.vertex_at(1, n + 1), -1);
  EXPECT_EQ(grid.vertex_at(-3, -3), -1);
}

TEST(LocationGraph, NeighbourCounts) {
  const auto eight = LocationGraph::grid(5, GridConnectivity::eight);
  const auto four = LocationGraph::grid(5, GridConnectivity::four);
  auto degree = [](const LocationGraph& graph, int x, int y) {
    return graph.neighbours(graph.vertex_at(x, y)).size();
  };
  for (auto [x, y] : {std::pair{1, 1}, {5, 1}, {1, 5}, {5, 5}}) {
    EXPECT_EQ(degree(eight, x, y), 3u) << x << "," << y;
    EXPECT_EQ(degree(four, x, y), 2u) << x << "," << y;
  }
  for (auto [x, y] : {std::pair{3, 1}, {1, 3}, {5, 2}, {4, 5}}) {
    EXPECT_EQ(degree(eight, x, y), 5u) << x << "," << y;
    EXPECT_EQ(degree(four, x, y), 3u) << x << "," << y;
  }
  EXPECT_EQ(degree(eight, 3, 3), 8u);
  EXPECT_EQ(degree(four, 3, 3), 4u);
}

TEST(LocationGraph, NeighbourCostsAndEdgeCost) {
  const auto grid = LocationGraph::grid(4, GridConnectivity::eight);
  const int centre = grid.vertex_at(2, 2);
  for (const auto& edge : grid.neighbours(centre)) {
    const Point2 a = grid.coordinates(centre);
    const Point2 b = grid.coordinates(edge.to);
    const bool diagonal = a.x != b.x && a.y != b.y;
    EXPECT_EQ(edge.cost, diagonal ? sqrt2 : 1.0);
    EXPECT_EQ(grid.edge_cost(centre, edge.to), edge.cost);
    EXPECT_EQ(grid.edge_cost(edge.to, centre), edge.cost);
  }
  EXPECT_EQ(grid.edge_cost(centre, grid.vertex_at(4, 4)), infinity);
  EXPECT_EQ(grid.edge_cost(centre, centre), infinity);
}

TEST(LocationGraph, BudgetBoundaryStrictAndInclusive) {
  // spent 10 + cost 3 + distance 17 == 30.
  EXPECT_FALSE(within_budget(10, 3, 17, 30, BudgetRule::strict));
  EXPECT_TRUE(within_budget(10, 3, 17, 30.01, BudgetRule::strict));
  EXPECT_TRUE(within_budget(10, 3, 16.99, 30, BudgetRule::strict));
  EXPECT_TRUE(within_budget(10, 3, 17, 30, BudgetRule::inclusive));
  EXPECT_FALSE(within_budget(10, 3, 17.01, 30, BudgetRule::inclusive));
  EXPECT_FALSE(within_budget(10, 3, 17, 29.99, BudgetRule::inclusive));
}

TEST(LocationGraph, BudgetBoundaryWithSqrtTwoSums) {
  // Mathematically 3 sqrt2 + sqrt2 + 0 == 4 sqrt2; rounding must not decide the outcome.
  EXPECT_FALSE(within_budget(3 * sqrt2, sqrt2, 0, 4 * sqrt2, BudgetRule::strict));
  EXPECT_TRUE(within_budget(3 * sqrt2, sqrt2, 0, 4 * sqrt2, BudgetRule::inclusive));
  // A sum built edge by edge, as a planner accumulates it: ten diagonals against 10 sqrt2. In doubles this
  // sum exceeds 10 sqrt2 by ~3.6e-15, so without the tolerance inclusive would reject it.
  double spent = 0;
  for (int i = 0; i < 9; ++i) spent += sqrt2;
  EXPECT_FALSE(within_budget(spent, sqrt2, 0, 10 * sqrt2, BudgetRule::strict));
  EXPECT_TRUE(within_budget(spent, sqrt2, 0, 10 * sqrt2, BudgetRule::inclusive));
}

TEST(LocationGraph, BudgetWithUnreachableGoal) {
  EXPECT_FALSE(within_budget(0, 1, infinity, 100, BudgetRule::strict));
  EXPECT_FALSE(within_budget(0, 1, infinity, 100, BudgetRule::inclusive));
}

TEST(LocationGraph, BudgetMatchesRoverGridFeasibility) {
  // 10x10 rover: from (1,1) the diagonal to the goal costs 9 sqrt2 (~12.73). With B = 9 sqrt2 + 1 a
  // first diagonal step (spent 0 + sqrt2 + 8 sqrt2) fits strictly; with B = 9 sqrt2 it does not.
  const auto grid = LocationGraph::grid(10, GridConnectivity::eight);
  const int goal = grid.vertex_at(10, 10);
  const int next = grid.vertex_at(2, 2);
  const double cost = grid.edge_cost(grid.vertex_at(1, 1), next);
  EXPECT_TRUE(within_budget(0, cost, grid.distance(next, goal), 9 * sqrt2 + 1, BudgetRule::strict));
  EXPECT_FALSE(within_budget(0, cost, grid.distance(next, goal), 9 * sqrt2, BudgetRule::strict));
  EXPECT_TRUE(within_budget(0, cost, grid.distance(next, goal), 9 * sqrt2, BudgetRule::inclusive));
}

TEST(LocationGraph, RejectsImpossibleValues) {
  EXPECT_THROW(LocationGraph::grid(0, GridConnectivity::four), UsageError);
  EXPECT_THROW(LocationGraph::grid(-2, GridConnectivity::eight), UsageError);
  LocationGraph graph;
  const int a = graph.add_location({0, 0});
  const int b = graph.add_location({1, 0});
  EXPECT_THROW(graph.add_edge(a, b, -1.0), UsageError);
  EXPECT_THROW(graph.add_edge(a, b, std::nan("")), UsageError);
  EXPECT_THROW(graph.add_edge(a, b, infinity), UsageError);
  EXPECT_THROW(graph.add_edge(a, 2, 1.0), UsageError);
  EXPECT_THROW(graph.add_edge(-1, b, 1.0), UsageError);
  EXPECT_THROW(graph.add_edge(a, a, 1.0), UsageError);
  graph.add_edge(a, b, 0.0);  // zero cost is allowed
  EXPECT_THROW(graph.add_edge(b, a, 1.0), UsageError);
}

TEST(LocationGraph, MisuseOfQueriesIsAnError) {
  LocationGraph graph;
  graph.add_location({0, 0});
  EXPECT_FALSE(graph.is_grid());
  EXPECT_THROW(graph.grid_size(), Error);
  EXPECT_THROW(graph.vertex_at(1, 1), Error);
  EXPECT_THROW(graph.coordinates(1), Error);
  EXPECT_THROW(graph.neighbours(-1), Error);
  EXPECT_THROW(graph.distances_to(1), Error);
  EXPECT_THROW(graph.distance(1, 0), Error);
  // Adding a location to a grid ends its grid numbering.
  auto grid = LocationGraph::grid(2, GridConnectivity::four);
  grid.add_location({5, 5});
  EXPECT_FALSE(grid.is_grid());
}

TEST(LocationGraph, CustomPathGraph) {
  LocationGraph graph;
  const int first = graph.add_location({0, 0});
  const int middle = graph.add_location({2, 0});
  const int last = graph.add_location({5, 0});
  EXPECT_EQ(first, 0);
  EXPECT_EQ(middle, 1);
  EXPECT_EQ(last, 2);
  graph.add_edge(first, middle, 2.0);
  graph.add_edge(middle, last, 3.0);
  EXPECT_EQ(graph.size(), 3);
  EXPECT_EQ(graph.distances_to(last), (std::vector<double>{5, 3, 0}));
  EXPECT_EQ(graph.distance(last, first), 5.0);
  EXPECT_EQ(graph.coordinates(last), (Point2{5, 0}));
  EXPECT_EQ(graph.neighbours(middle).size(), 2u);
}

TEST(LocationGraph, DisconnectedVertexIsInfinitelyFar) {
  LocationGraph graph;
  graph.add_location({0, 0});
  graph.add_location({1, 0});
  graph.add_location({9, 9});
  graph.add_edge(0, 1, 1.0);
  EXPECT_EQ(graph.distances_to(1), (std::vector<double>{1, 0, infinity}));
  EXPECT_EQ(graph.distance(2, 0), infinity);
  EXPECT_EQ(graph.distance(2, 2), 0.0);
  EXPECT_TRUE(graph.neighbours(2).empty());
}

TEST(LocationGraph, MutationDiscardsCachedDistances) {
  LocationGraph graph;
  for (int i = 0; i < 3; ++i) graph.add_location({static_cast<double>(i), 0});
  graph.add_edge(0, 1, 1.0);
  graph.add_edge(1, 2, 1.0);
  EXPECT_EQ(graph.distance(0, 2), 2.0);
  graph.add_edge(0, 2, 0.5);  // a shortcut
  EXPECT_EQ(graph.distance(0, 2), 0.5);
  graph.add_location({7, 7});
  EXPECT_EQ(graph.distances_to(2), (std::vector<double>{0.5, 1, 0, infinity}));
}

TEST(LocationGraph, CopiesAndMovesAreIndependent) {
  auto original = LocationGraph::grid(3, GridConnectivity::four);
  original.prepare_distances_to(8);
  LocationGraph copy = original;
  EXPECT_EQ(copy.distances_to(8), original.distances_to(8));
  EXPECT_NE(&copy.distances_to(8), &original.distances_to(8));
  copy.add_edge(0, 8, 0.25);
  EXPECT_EQ(copy.distance(0, 8), 0.25);
  EXPECT_EQ(original.distance(0, 8), 4.0);

  LocationGraph moved = std::move(original);
  EXPECT_EQ(moved.distance(0, 8), 4.0);
  EXPECT_EQ(moved.grid_size(), 3);
  EXPECT_EQ(original.size(), 0);  // NOLINT(bugprone-use-after-move): moved-from is a valid empty graph
  EXPECT_FALSE(original.is_grid());
  original = copy;
  EXPECT_EQ(original.distance(0, 8), 0.25);
}

TEST(LocationGraph, ConcurrentFirstUseComputesOnce) {
  const auto grid = LocationGraph::grid(20, GridConnectivity::eight);
  const int target_count = 8;
  std::vector<std::vector<const std::vector<double>*>> seen(4);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < seen.size(); ++t) {
    threads.emplace_back([&grid, &seen, t] {
      for (int target = 0; target < target_count; ++target) seen[t].push_back(&grid.distances_to(target * 7));
    });
  }
  for (auto& thread : threads) thread.join();
  for (int target = 0; target < target_count; ++target) {
    for (std::size_t t = 1; t < seen.size(); ++t) {
      EXPECT_EQ(seen[t][static_cast<std::size_t>(target)], seen[0][static_cast<std::size_t>(target)]);
    }
    const Point2 goal = grid.coordinates(target * 7);
    const Point2 corner = grid.coordinates(0);
    EXPECT_NEAR((*seen[0][static_cast<std::size_t>(target)])[0],
                octile(static_cast<int>(corner.x - goal.x), static_cast<int>(corner.y - goal.y)), 1e-12);
  }
}

}  // namespace
}  // namespace aippms
