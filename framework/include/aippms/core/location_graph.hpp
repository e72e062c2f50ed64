#pragma once
// The locations an agent moves between: a weighted undirected graph with 2-D coordinates, shortest-path
// distances to a target, and the feasibility test ("action pruning").
//
// The graph is kept twice: as a Boost.Graph adjacency_list (behind a pimpl, so that this header does not
// pull Boost.Graph into every translation unit) for Dijkstra, and as plain adjacency vectors for
// neighbours(), which planners call millions of times.
//
// Thread safety: every const member may be called from several threads at once. distances_to(target)
// computes the distances on first use under a mutex and publishes them through an atomic pointer, so later
// reads take no lock. prepare_distances_to(target) does the same work eagerly, e.g. before trials start.
// Mutating members (add_location, add_edge, assignment) are not thread-safe and discard the cached
// distances, which invalidates references previously returned by distances_to.
#include <memory>
#include <vector>

#include "aippms/core/export.hpp"

namespace aippms {

enum class GridConnectivity { four, eight };

// How the feasibility test compares against the budget: rover uses strict (<), isrs inclusive (<=).
enum class BudgetRule { strict, inclusive };

struct Point2 {
  double x, y;
  bool operator==(const Point2&) const = default;
};

class AIPPMS_API LocationGraph {
 public:
  struct Edge {
    int to;
    double cost;
  };

  // Empty graph; add_location and add_edge build arbitrary graphs (for problems that are not grids).
  LocationGraph();
  LocationGraph(const LocationGraph& other);
  // Leaves `other` a valid empty graph.
  LocationGraph(LocationGraph&& other);
  LocationGraph& operator=(const LocationGraph& other);
  LocationGraph& operator=(LocationGraph&& other);
  ~LocationGraph();

  // n x n grid with 1-based coordinates (x, y) in 1..n; cell (x, y) is vertex (y-1)*n + (x-1).
  // Four-connected edges cost 1; eight-connected adds the diagonals at cost sqrt(2).
  // Throws UsageError unless n >= 1 (and n*n fits in an int).
  static LocationGraph grid(int n, GridConnectivity connectivity);

  // Returns the new vertex id (ids are 0..size()-1 in insertion order). A graph built by grid() stops
  // being a grid once a location is added, since vertex_at() could no longer reach every vertex.
  int add_location(Point2 coordinates);
  // Undirected edge. Throws UsageError for an unknown vertex, a self-loop, an edge that already exists,
  // or a cost that is negative or not finite.
  void add_edge(int a, int b, double cost);

  int size() const { return static_cast<int>(adjacency_.size()); }
  // Query members throw aippms::Error for a vertex id outside 0..size()-1 (a programming error).
  Point2 coordinates(int v) const;

  // Grid helpers: grid_size() throws aippms::Error unless the graph was built by grid().
  bool is_grid() const { return grid_size_ > 0; }
  int grid_size() const;
  // Vertex of cell (x, y), or -1 if the cell is outside the grid. Throws aippms::Error if not a grid.
  int vertex_at(int x, int y) const;

  // Neighbours of v with the edge costs, in the order the edges were added.
  const std::vector<Edge>& neighbours(int v) const {
    check_vertex(v);
    return adjacency_[static_cast<std::size_t>(v)];
  }
  // Cost of edge a-b; +infinity if there is none.
  double edge_cost(int a, int b) const;

  // Shortest-path cost from every vertex to target (Dijkstra, Boost.Graph); unreachable = +infinity.
  // Computed once per target and cached; see the thread-safety note at the top of this file.
  const std::vector<double>& distances_to(int target) const;
  void prepare_distances_to(int target) const { distances_to(target); }
  double distance(int from, int to) const;

 private:
  struct Impl;  // Boost graph and distance cache

  void check_vertex(int v) const {
    if (v < 0 || v >= size()) throw_bad_vertex(v);
  }
  [[noreturn]] void throw_bad_vertex(int v) const;
  void discard_distances();

  std::vector<std::vector<Edge>> adjacency_;
  std::vector<Point2> coordinates_;
  int grid_size_ = 0;  // 0: not a grid
  std::unique_ptr<Impl> impl_;
};

// The feasibility test: spent + action_cost + distance_to_goal against budget.
// Costs are sums of 1, sqrt(2), 0.5, ... that can equal the budget mathematically yet differ from it by
// rounding, so the comparison allows 1e-9: strict means total < budget - 1e-9, inclusive
// total <= budget + 1e-9. An infinite distance (goal unreachable) is never within a finite budget.
AIPPMS_API bool within_budget(double spent, double action_cost, double distance_to_goal, double budget,
                              BudgetRule rule);

}  // namespace aippms
