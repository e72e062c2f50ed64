#pragma once
// The perfect-information tour search of `isrs` (isrs.cpp): with every rock's goodness known, the best
// tour from the agent through good rocks and back to the start within the budget, over legs that enter
// no bad rock, or the fewest (Held-Karp for a few good rocks, a heuristic order beyond), and the most
// good rocks any tour could visit (the plan's upper bound). It is an optimiser over the instance's
// layout, not a rule of the problem: the problem replays a tour through step() and values actions by it.
#include <algorithm>
#include <cstddef>
#include <limits>
#include <numeric>
#include <span>
#include <vector>

#include "aippms/core/field.hpp"

namespace aippms::isrs {

constexpr int move_count = 4;  // up, down, left, right: the action ids and next[cell * move_count + move]
constexpr double good_reward = 10.0;
constexpr double bad_reward = -10.0;

// What a field value at a rock cell says about the rock. The world holds 0 or 1; a belief-sampled state
// may hold 0.5 (no rock); anything else (NaN: a location nobody sampled) counts as no rock.
enum class Rock { bad, good, none };
inline Rock rock_state(double value) {
  if (value > 0.75) return Rock::good;
  if (value < 0.25) return Rock::bad;
  return Rock::none;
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

struct TourBounds;  // tour_search.cpp

// The tour search over one instance: views of the problem's tables, made for a call and not kept
// (they live as long as the problem).
class TourSearch {
 public:
  // next[cell * move_count + move]: the cell a move reaches (-1: off the grid); rocks: the rock cells;
  // rock_index: per cell, the index into rocks or -1; burnable: per cell, whether spare budget can be
  // burned there for nothing; start_walled: the start is not burnable.
  TourSearch(const LocationGraph& graph, int start, std::span<const int> next, std::span<const int> rocks,
             std::span<const int> rock_index, const std::vector<bool>& burnable, bool start_walled,
             double cheapest_start_edge);

  // The best tour (tour_better) from the agent through some of the good rocks (cells `good`) and home
  // within the remaining budget: Held-Karp (exact_tour) for up to exact_limit good rocks, else the
  // heuristic order. Rock-free legs, or where no rock-free tour gets home legs entering up to
  // max_tour_entries (tour_search.cpp) bad rocks in all. `legs` (reused between calls) holds the
  // tour's legs afterwards.
  Tour best_tour(const FieldState& world, const std::vector<int>& good, double remaining, int exact_limit,
                 TourLegs& legs) const;

  // The most good rocks (cells `good`) a tour from `agent` visits within `allowed`, on plain grid
  // distances without the penalties: Held-Karp, for the plan's upper bound (any walk that first enters
  // the rocks S in some order is at least as long as that tour).
  std::size_t most_rocks(int agent, const std::vector<int>& good, double allowed) const;

 private:
  const LocationGraph& graph() const { return graph_; }
  int start() const { return start_; }

  void tour_legs(const FieldState& world, const std::vector<int>& good, int max_entries, TourLegs& legs) const;
  TourBounds tour_bounds(const std::vector<int>& cells, bool visit_all) const;

  const LocationGraph& graph_;
  int start_;
  std::span<const int> next_;
  std::span<const int> rocks_;
  std::span<const int> rock_index_;
  const std::vector<bool>& burnable_;
  bool start_walled_;
  double cheapest_start_edge_;
};

}  // namespace aippms::isrs
