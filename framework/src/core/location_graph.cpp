#include "aippms/core/location_graph.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/dijkstra_shortest_paths.hpp>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>
#include <utility>

#include "aippms/core/error.hpp"

namespace aippms {

namespace {

using BoostGraph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS, boost::no_property,
                                         boost::property<boost::edge_weight_t, double>>;
using DistanceSlot = std::atomic<const std::vector<double>*>;

constexpr double infinity = std::numeric_limits<double>::infinity();
// Largest n with n*n representable as an int vertex id.
constexpr int largest_grid_size = 46340;

}  // namespace

struct LocationGraph::Impl {
  BoostGraph graph;

  // Distance cache. A target's slot is set once its vector is complete (release), so a reader that sees a
  // non-null slot (acquire) sees finished distances without taking the mutex.
  std::mutex distance_mutex;
  std::unique_ptr<DistanceSlot[]> slots;  // one per vertex, value-initialised to nullptr
  std::size_t slot_capacity = 0;
  std::vector<std::unique_ptr<const std::vector<double>>> computed;  // owns what the slots point at

  // Only called by mutating members, which are not concurrent with readers.
  void reserve_slots(std::size_t vertex_count) {
    if (vertex_count <= slot_capacity) return;
    // Geometric growth keeps add_location amortised O(1).
    const std::size_t capacity = std::max({vertex_count, 2 * slot_capacity, std::size_t{16}});
    auto grown = std::make_unique<DistanceSlot[]>(capacity);
    for (std::size_t i = 0; i < slot_capacity; ++i) grown[i].store(slots[i].load());
    slots = std::move(grown);
    slot_capacity = capacity;
  }

  // Caller holds distance_mutex or is the only user of the graph.
  const std::vector<double>& publish(int target, std::vector<double> distances) {
    computed.push_back(std::make_unique<const std::vector<double>>(std::move(distances)));
    const std::vector<double>* published = computed.back().get();
    slots[static_cast<std::size_t>(target)].store(published, std::memory_order_release);
    return *published;
  }

  void discard_distances() {
    if (computed.empty()) return;  // keeps building a large graph edge by edge linear
    for (std::size_t i = 0; i < slot_capacity; ++i) slots[i].store(nullptr);
    computed.clear();
  }
};

LocationGraph::LocationGraph() : impl_(std::make_unique<Impl>()) {}

LocationGraph::LocationGraph(const LocationGraph& other)
    : adjacency_(other.adjacency_),
      coordinates_(other.coordinates_),
      grid_size_(other.grid_size_),
      impl_(std::make_unique<Impl>()) {
  impl_->graph = other.impl_->graph;
  impl_->reserve_slots(adjacency_.size());
  // Keep the distances already computed: problems typically prepare them once and then copy the graph.
  std::lock_guard lock(other.impl_->distance_mutex);
  for (int v = 0; v < size(); ++v) {
    if (const auto* distances = other.impl_->slots[static_cast<std::size_t>(v)].load()) {
      impl_->publish(v, *distances);
    }
  }
}

LocationGraph::LocationGraph(LocationGraph&& other)
    : adjacency_(std::exchange(other.adjacency_, {})),
      coordinates_(std::exchange(other.coordinates_, {})),
      grid_size_(std::exchange(other.grid_size_, 0)),
      impl_(std::exchange(other.impl_, std::make_unique<Impl>())) {}

LocationGraph& LocationGraph::operator=(const LocationGraph& other) {
  if (this != &other) *this = LocationGraph(other);
  return *this;
}

LocationGraph& LocationGraph::operator=(LocationGraph&& other) {
  if (this == &other) return *this;
  auto empty = std::make_unique<Impl>();  // before any change, so a failed allocation changes nothing
  adjacency_ = std::exchange(other.adjacency_, {});
  coordinates_ = std::exchange(other.coordinates_, {});
  grid_size_ = std::exchange(other.grid_size_, 0);
  impl_ = std::exchange(other.impl_, std::move(empty));
  return *this;
}

LocationGraph::~LocationGraph() = default;

LocationGraph LocationGraph::grid(int n, GridConnectivity connectivity) {
  if (n < 1) throw UsageError(fmt::format("grid size must be at least 1, got {}", n));
  if (n > largest_grid_size) {
    throw UsageError(fmt::format("grid size {} is too large (at most {})", n, largest_grid_size));
  }
  LocationGraph graph;
  const auto vertex_count = static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
  graph.adjacency_.reserve(vertex_count);
  graph.coordinates_.reserve(vertex_count);
  // Row by row from the bottom, so that cell (x, y) becomes vertex (y-1)*n + (x-1).
  for (int y = 1; y <= n; ++y) {
    for (int x = 1; x <= n; ++x) graph.add_location({static_cast<double>(x), static_cast<double>(y)});
  }
  // Each edge once: to the right, up, and (eight-connected) the two upper diagonals.
  for (int y = 1; y <= n; ++y) {
    for (int x = 1; x <= n; ++x) {
      const int v = (y - 1) * n + (x - 1);
      if (x < n) graph.add_edge(v, v + 1, 1.0);
      if (y < n) graph.add_edge(v, v + n, 1.0);
      if (connectivity == GridConnectivity::eight && y < n) {
        if (x < n) graph.add_edge(v, v + n + 1, std::numbers::sqrt2);
        if (x > 1) graph.add_edge(v, v + n - 1, std::numbers::sqrt2);
      }
    }
  }
  graph.grid_size_ = n;
  return graph;
}

int LocationGraph::add_location(Point2 coordinates) {
  if (adjacency_.size() >= static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw UsageError("too many locations for int vertex ids");
  }
  discard_distances();  // a new vertex needs a distance in every cached vector
  impl_->reserve_slots(adjacency_.size() + 1);
  adjacency_.emplace_back();
  coordinates_.push_back(coordinates);
  boost::add_vertex(impl_->graph);
  grid_size_ = 0;
  return size() - 1;
}

void LocationGraph::add_edge(int a, int b, double cost) {
  for (int v : {a, b}) {
    if (v < 0 || v >= size()) {
      throw UsageError(fmt::format("edge {}-{}: vertex {} does not exist (graph has {} locations)", a, b, v,
                                   size()));
    }
  }
  // A self-loop or a second edge between the same pair would only duplicate move actions.
  if (a == b) throw UsageError(fmt::format("edge {}-{}: self-loops are not allowed", a, b));
  if (!(cost >= 0.0) || !std::isfinite(cost)) {
    throw UsageError(fmt::format("edge {}-{}: cost must be finite and non-negative, got {}", a, b, cost));
  }
  if (edge_cost(a, b) != infinity) throw UsageError(fmt::format("edge {}-{} already exists", a, b));
  discard_distances();
  adjacency_[static_cast<std::size_t>(a)].push_back({b, cost});
  adjacency_[static_cast<std::size_t>(b)].push_back({a, cost});
  boost::add_edge(static_cast<std::size_t>(a), static_cast<std::size_t>(b), cost, impl_->graph);
}

Point2 LocationGraph::coordinates(int v) const {
  check_vertex(v);
  return coordinates_[static_cast<std::size_t>(v)];
}

int LocationGraph::grid_size() const {
  if (!is_grid()) throw Error("grid_size: this location graph is not a grid");
  return grid_size_;
}

int LocationGraph::vertex_at(int x, int y) const {
  const int n = grid_size();
  if (x < 1 || x > n || y < 1 || y > n) return -1;
  return (y - 1) * n + (x - 1);
}

double LocationGraph::edge_cost(int a, int b) const {
  check_vertex(b);
  for (const Edge& edge : neighbours(a)) {
    if (edge.to == b) return edge.cost;
  }
  return infinity;
}

const std::vector<double>& LocationGraph::distances_to(int target) const {
  check_vertex(target);
  DistanceSlot& slot = impl_->slots[static_cast<std::size_t>(target)];
  if (const auto* distances = slot.load(std::memory_order_acquire)) return *distances;

  std::lock_guard lock(impl_->distance_mutex);
  // Another thread may have computed it while we waited.
  if (const auto* distances = slot.load(std::memory_order_relaxed)) return *distances;
  std::vector<double> distances(adjacency_.size());
  // The graph is undirected, so distances from the target are the distances to it.
  boost::dijkstra_shortest_paths(
      impl_->graph, static_cast<BoostGraph::vertex_descriptor>(target),
      boost::distance_map(boost::make_iterator_property_map(distances.begin(),
                                                            boost::get(boost::vertex_index, impl_->graph)))
          .distance_inf(infinity));
  return impl_->publish(target, std::move(distances));
}

double LocationGraph::distance(int from, int to) const {
  check_vertex(from);
  return distances_to(to)[static_cast<std::size_t>(from)];
}

void LocationGraph::throw_bad_vertex(int v) const {
  throw Error(fmt::format("vertex {} does not exist (graph has {} locations)", v, size()));
}

void LocationGraph::discard_distances() { impl_->discard_distances(); }

bool within_budget(double spent, double action_cost, double distance_to_goal, double budget, BudgetRule rule) {
  // Absolute tolerance: budgets and costs are O(1)..O(1000), rounding of a few hundred additions is ~1e-13.
  constexpr double tolerance = 1e-9;
  const double total = spent + action_cost + distance_to_goal;
  switch (rule) {
    case BudgetRule::strict:
      return total < budget - tolerance;
    case BudgetRule::inclusive:
      return total <= budget + tolerance;
  }
  return false;
}

}  // namespace aippms
