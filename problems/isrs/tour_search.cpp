// The tour search of tour_search.hpp: the legs' breadth-first searches, Held-Karp over the good rocks and
// the heuristic order for more rocks than Held-Karp takes.
#include "tour_search.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace aippms::isrs {

// Grid distances between a tour's points (0 the agent, then the good rocks) and from each to the
// start: no walk between them is shorter.
struct TourBounds {
  std::vector<double> home, distance;
  int points = 0;
  bool visit_all = false;  // the best tour takes every good rock
  double between(int p, int q) const { return distance[static_cast<std::size_t>(p) * points + q]; }
};

namespace {

// A tour may enter this many bad rocks in all (-10 each), e.g. the rock that walls in the start, twice.
constexpr int max_tour_entries = 2;

// Of two tours (value, bad rocks entered, length; infinite for none), the first is better: it exists,
// then collects more, then enters fewer bad rocks, then is shorter.
bool tour_better(double value, int entries, double length, double other_value, int other_entries,
                 double other_length) {
  if (!std::isfinite(other_length)) return std::isfinite(length);
  if (!std::isfinite(length)) return false;
  if (value != other_value) return value > other_value;
  if (entries != other_entries) return entries < other_entries;
  return length < other_length;
}
bool tour_better(const Tour& a, const Tour& b) {
  return tour_better(a.value(), a.total_entries(), a.length, b.value(), b.total_entries(), b.length);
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
constexpr std::size_t kept_table_states = std::size_t{1} << 17;
// Out of line so that a search looks the thread's tables up once, not at every use in its lambdas.
[[gnu::noinline]] HeldKarpTables& held_karp_tables() {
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
                const ArrivesDone& arrives_done) {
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
std::vector<int> heuristic_rock_order(int g, double allowed, const Distance& distance, bool through_all = false) {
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

}  // namespace

TourSearch::TourSearch(const LocationGraph& graph, int start, std::span<const int> next, std::span<const int> rocks,
                       std::span<const int> rock_index, const std::vector<bool>& burnable, bool start_walled,
                       double cheapest_start_edge)
    : graph_(graph),
      start_(start),
      next_(next),
      rocks_(rocks),
      rock_index_(rock_index),
      burnable_(burnable),
      start_walled_(start_walled),
      cheapest_start_edge_(cheapest_start_edge) {}

// The legs with at most max_entries bad rocks each (0: the rock-free ones).
void TourSearch::tour_legs(const aippms::FieldState& world, const std::vector<int>& good, int max_entries,
                           TourLegs& legs) const {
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

// The distances between the points only with `visit_all` (no other search reads them).
TourBounds TourSearch::tour_bounds(const std::vector<int>& cells, bool visit_all) const {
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

// Legs that enter bad rocks are searched for only where no rock-free tour gets home (a walled-in start
// or agent): elsewhere they could only add rocks worth what their entries cost, or less, and searching
// them everywhere made hindsight's steps 2.3 to 3.3 times slower on Table I.
Tour TourSearch::best_tour(const aippms::FieldState& world, const std::vector<int>& good, double remaining,
                           int exact_limit, TourLegs& legs) const {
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

std::size_t TourSearch::most_rocks(int agent, const std::vector<int>& good, double allowed) const {
  const int g = static_cast<int>(good.size());
  auto plain = [&](int p, int q) {
    const int from = p == 0 ? agent : good[p - 1];
    const int to = q == 0 ? start() : good[q - 1];
    return graph().distances_to(to)[from];
  };
  std::vector<int> points{agent};
  points.insert(points.end(), good.begin(), good.end());
  const Tour most = exact_tour(g, 0, 1, allowed, tour_bounds(points, false),
                               [&](int p, int q, bool) { return Leg{plain(p, q)}; }, [](double) { return true; });
  return most.order.size();
}

}  // namespace aippms::isrs
