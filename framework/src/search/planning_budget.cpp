#include "aippms/search/planning_budget.hpp"

#include "aippms/search/solver_support.hpp"

namespace aippms {

PlanningClock::PlanningClock() : wall_start_(std::chrono::steady_clock::now()), cpu_start_ms_(thread_cpu_ms()) {}

double PlanningClock::wall_ms() const {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall_start_).count();
}

double PlanningClock::cpu_ms() const { return thread_cpu_ms() - cpu_start_ms_; }

bool PlanningClock::must_stop(const PlanningBudget& budget) const {
  if (budget.max_wall_ms > 0.0 && wall_ms() >= budget.max_wall_ms) return true;
  if (budget.max_cpu_ms > 0.0 && cpu_ms() >= budget.max_cpu_ms) return true;
  return stop_requested();  // the simulator then ends the trial as interrupted
}

}  // namespace aippms
