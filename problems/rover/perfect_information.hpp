#pragma once
// The rover's perfect-information dynamic programme (rover.cpp): with the field known, the most rock
// types not drilled yet that a walk can drill within the budget, and where to drill them. Only first
// drills of a value pay (+1), so the optimum is a sequence of drill sites with distinct new values,
// reached along shortest paths; a site sequence is feasible iff its last drill leaves dist(site, goal)
// within the budget (moves along shortest paths then stay feasible by the triangle inequality). It is
// an optimiser over the problem's graph and budget, not a rule of the problem: perfect_information_plan
// replays its sites through step(), perfect_information_action_values values first actions by it.
#include <cstddef>
#include <vector>

#include "aippms/core/field.hpp"

namespace aippms::rover {

// The exact programmes keep 2^values x cells entries.
constexpr int max_exact_values = 12;

// The drill sites of the best plan in order, and the most first drills any plan makes (an upper bound on
// its value).
struct DrillPlan {
  std::vector<int> sites;
  double upper_bound = 0.0;
};

// From `agent`, with value_of: per cell, the number 0..value_count-1 of its value among the values not
// drilled yet, or -1 where drilling repeats one. A label-setting DP over (set of new values, last site)
// keeps the least spent for each (Held-Karp in the values): exact for up to max_exact_values new values
// (the generator makes at most 11); beyond that, a greedy plan with the count of new values as the
// bound. The DP is what it is at either effort (a few tenths of a ms on the 10 x 10 map).
DrillPlan best_drill_plan(const FieldProblem& problem, double drill_cost, const AgentState& agent,
                          const std::vector<int>& value_of, int value_count);

// The same optimum for every first action at once (hindsight planners ask on many sampled fields): a
// backward DP, least[mask][w] = the least cost of drilling at w (whose value is in mask), then the other
// values of mask in the best order, then reaching the goal, over the sites that a plan from `agent` (or
// from a successor) can drill. value_of and value_count as for best_drill_plan; at most max_exact_values.
class DrillValueTable {
 public:
  DrillValueTable(const FieldProblem& problem, double drill_cost, const AgentState& agent,
                  const std::vector<int>& value_of, int value_count);

  // The most values a mask holds whose cheapest start from `location` fits the budget left after
  // `spent` (the problem's rule), without value `drilled` (-1: none, else the value just drilled); and
  // what that plan costs (with none: the way to the goal).
  struct MostNewValues {
    int count = 0;
    double cost = 0.0;
  };
  MostNewValues most_new_values(int location, double spent, int drilled) const;

 private:
  const FieldProblem& problem_;
  int cells_;
  int value_count_;
  std::vector<std::vector<int>> sites_;  // per new value, the cells holding it that a plan can drill
  std::vector<double> least_;            // [mask * cells + w], see above
};

}  // namespace aippms::rover
