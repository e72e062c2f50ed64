#pragma once
// How long a tree search may plan (iterations, wall and CPU time, stop requests) and the root sampling
// loop of a particle tree search. Part of the tree-search kit (tree_search.hpp).
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/core/export.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/core/stop.hpp"

namespace aippms {

// ---- Budget and clock ----

// How long one planning call may search: at most `iterations` iterations (queries), and fewer when a
// time limit is reached or a stop is requested. Limits are checked after each iteration, so at least one
// always runs.
struct PlanningBudget {
  long iterations = 100;
  double max_wall_ms = 0.0;  // 0: no limit
  double max_cpu_ms = 0.0;   // this thread's CPU time; 0: no limit
};

// The wall and CPU time of one planning call, from construction.
class AIPPMS_API PlanningClock {
 public:
  PlanningClock();
  double wall_ms() const;
  double cpu_ms() const;
  // After an iteration: whether the call must stop (a time limit reached, or a stop request).
  bool must_stop(const PlanningBudget& budget) const;

 private:
  std::chrono::steady_clock::time_point wall_start_;
  double cpu_start_ms_ = 0.0;
};

// Runs iteration(i) for i = 0, 1, ... within the budget; returns how many ran.
template <class Iteration>
long run_iterations(const PlanningBudget& budget, const PlanningClock& clock, Iteration&& iteration) {
  long done = 0;
  while (done < budget.iterations) {
    iteration(done);
    ++done;
    if (clock.must_stop(budget)) break;
  }
  return done;
}

// Terminal root samples in a row before a planning call gives up.
inline constexpr int max_terminal_samples = 1000;

// The root sampling loop of a particle tree search: each query starts from its own state, drawn from
// `belief`, or a copy of the true `world` when the run plans with it (planner_model = oracle). Terminal
// samples are skipped; max_terminal_samples of them in a row is an Error naming `solver`. query(state, i)
// runs query i and may step `state` in place. Returns the number of queries run.
template <class Query>
long run_root_queries(std::string_view solver, const Problem& problem, const Belief& belief, const State* world,
                      Rng& rng, const PlanningBudget& budget, const PlanningClock& clock, Query&& query) {
  long done = 0;
  int terminal_in_a_row = 0;
  while (done < budget.iterations) {
    std::unique_ptr<State> state = world ? world->clone() : belief.sample(rng);
    if (problem.is_terminal(*state)) {
      if (++terminal_in_a_row >= max_terminal_samples)
        throw Error(fmt::format("{}: {} root samples in a row were terminal states of '{}' although the belief is "
                                "not terminal",
                                solver, max_terminal_samples, problem.name()));
      continue;
    }
    terminal_in_a_row = 0;
    query(*state, done);
    ++done;
    if (clock.must_stop(budget)) break;
  }
  return done;
}

}  // namespace aippms
