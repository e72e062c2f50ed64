// The perfect-information programmes of perfect_information.hpp: the forward DP (and the greedy plan
// beyond it) for one plan, the backward DP for every first action.
#include "perfect_information.hpp"

#include <algorithm>
#include <bit>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace aippms::rover {

DrillPlan best_drill_plan(const FieldProblem& problem, double drill_cost, const AgentState& agent,
                          const std::vector<int>& value_of, int value_count) {
  const int cells = problem.graph().size();
  std::vector<int> sites;  // the drill sites in order
  double bound = value_count;
  const double infinity = std::numeric_limits<double>::infinity();
  auto dist = [&](int from, int to) { return problem.graph().distances_to(to)[from]; };
  auto drill_fits = [&](double spent_before, int site) {
    return aippms::within_budget(spent_before, drill_cost, problem.distance_to_goal(site), problem.budget(),
                                 problem.budget_rule());
  };
  if (value_count <= max_exact_values) {
    const std::size_t masks = std::size_t{1} << value_count;
    // least[mask * cells + v]: the least spent after drilling at v with `mask` the new values drilled.
    std::vector<double> least(masks * cells, infinity);
    std::vector<int> parent(masks * cells, -1);
    for (int v = 0; v < cells; ++v) {
      if (value_of[v] < 0) continue;
      const double before = agent.spent + dist(agent.location, v);
      if (!drill_fits(before, v)) continue;
      least[(std::size_t{1} << value_of[v]) * cells + v] = before + drill_cost;
    }
    int best_count = 0;
    std::size_t best_mask = 0;
    int best_site = -1;
    double best_spent = infinity;
    for (std::size_t mask = 1; mask < masks; ++mask) {
      const int count = std::popcount(mask);
      for (int v = 0; v < cells; ++v) {
        const double spent = least[mask * cells + v];
        if (spent == infinity) continue;
        if (count > best_count || (count == best_count && spent < best_spent)) {
          best_count = count;
          best_mask = mask;
          best_site = v;
          best_spent = spent;
        }
        const std::vector<double>& from_v = problem.graph().distances_to(v);
        for (int w = 0; w < cells; ++w) {
          const int t = value_of[w];
          if (t < 0 || (mask >> t) & 1U) continue;
          const double before = spent + from_v[w];
          if (!drill_fits(before, w)) continue;
          const std::size_t next = (mask | (std::size_t{1} << t)) * cells + w;
          if (before + drill_cost < least[next]) {
            least[next] = before + drill_cost;
            parent[next] = v;
          }
        }
      }
    }
    // Walk the parents back: each step removes the site's own value from the mask.
    for (std::size_t mask = best_mask; best_site >= 0;) {
      sites.push_back(best_site);
      const int previous = parent[mask * cells + best_site];
      mask &= ~(std::size_t{1} << value_of[best_site]);
      best_site = previous;
    }
    std::reverse(sites.begin(), sites.end());
    bound = best_count;
  } else {
    // Greedy: the nearest cell of a new value whose drill still fits, until none does.
    std::vector<bool> taken(static_cast<std::size_t>(value_count), false);
    int here = agent.location;
    double spent = agent.spent;
    for (;;) {
      int next = -1;
      for (int w = 0; w < cells; ++w)
        if (value_of[w] >= 0 && !taken[value_of[w]] && drill_fits(spent + dist(here, w), w) &&
            (next < 0 || dist(here, w) < dist(here, next)))
          next = w;
      if (next < 0) break;
      taken[value_of[next]] = true;
      spent += dist(here, next) + drill_cost;
      here = next;
      sites.push_back(next);
    }
  }
  return {std::move(sites), bound};
}

DrillValueTable::DrillValueTable(const FieldProblem& problem, double drill_cost, const AgentState& agent,
                                 const std::vector<int>& value_of, int value_count)
    : problem_(problem),
      cells_(problem.graph().size()),
      value_count_(value_count),
      sites_(static_cast<std::size_t>(value_count)) {
  const double infinity = std::numeric_limits<double>::infinity();
  const std::vector<double>& from_here = problem_.graph().distances_to(agent.location);
  for (int v = 0; v < cells_; ++v)
    if (value_of[v] >= 0 && aippms::within_budget(agent.spent + from_here[v], drill_cost, problem_.distance_to_goal(v),
                                                  problem_.budget(), problem_.budget_rule()))
      sites_[value_of[v]].push_back(v);
  const std::size_t masks = std::size_t{1} << value_count_;
  least_.assign(masks * cells_, infinity);
  for (std::size_t mask = 1; mask < masks; ++mask)
    for (int t = 0; t < value_count_; ++t) {
      if (!((mask >> t) & 1U)) continue;
      const std::size_t rest = mask & ~(std::size_t{1} << t);
      for (int w : sites_[t]) {
        double best = rest == 0 ? problem_.distance_to_goal(w) : infinity;
        if (rest != 0) {
          const std::vector<double>& from_w = problem_.graph().distances_to(w);
          for (int u = 0; u < value_count_; ++u) {
            if (!((rest >> u) & 1U)) continue;
            for (int x : sites_[u]) best = std::min(best, from_w[x] + least_[rest * cells_ + x]);
          }
        }
        least_[mask * cells_ + w] = drill_cost + best;
      }
    }
}

DrillValueTable::MostNewValues DrillValueTable::most_new_values(int location, double spent, int drilled) const {
  const double infinity = std::numeric_limits<double>::infinity();
  const std::size_t masks = std::size_t{1} << value_count_;
  std::size_t allowed = masks - 1;
  if (drilled >= 0) allowed &= ~(std::size_t{1} << drilled);
  const std::vector<double>& from_next = problem_.graph().distances_to(location);
  int best_count = 0;
  double best_cost = problem_.distance_to_goal(location);
  for (std::size_t mask = 1; mask < masks; ++mask) {
    if ((mask & allowed) != mask) continue;
    const int count = std::popcount(mask);
    if (count < best_count) continue;
    double cost = infinity;
    for (int t = 0; t < value_count_; ++t)
      if ((mask >> t) & 1U)
        for (int w : sites_[t]) cost = std::min(cost, from_next[w] + least_[mask * cells_ + w]);
    if (!aippms::within_budget(spent, 0.0, cost, problem_.budget(), problem_.budget_rule())) continue;
    if (count > best_count || cost < best_cost) {
      best_count = count;
      best_cost = cost;
    }
  }
  return {best_count, best_cost};
}

}  // namespace aippms::rover
