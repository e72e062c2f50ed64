#include "aippms/search/solver_support.hpp"

#include <algorithm>
#include <ctime>
#include <utility>

#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"

namespace aippms {

const std::shared_ptr<const Problem>& require_problem(std::string_view solver, const PlanningContext& context) {
  if (!context.problem) throw UsageError(fmt::format("{}: no problem given", solver));
  return context.problem;
}

std::shared_ptr<const FieldProblem> require_field_problem(std::string_view solver, const PlanningContext& context) {
  auto field = std::dynamic_pointer_cast<const FieldProblem>(context.problem);
  if (!field) throw UsageError(fmt::format("{}: it plans on a field problem (location graph + hidden field)", solver));
  return field;
}

void require_feasible_actions(std::string_view solver, const Belief& belief, std::vector<Action>& actions) {
  if (belief.is_terminal())
    throw Error(fmt::format("{}: called on a terminal belief (no feasible action remains)", solver));
  belief.actions(actions);
  if (actions.empty()) throw Error(fmt::format("{}: no feasible action at the belief", solver));
}

double thread_cpu_ms() {
  timespec t{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

ParamSpec batch_time_parameter() {
  return ParamSpec::real("max_time_ms", 0.0,
                         "if > 0: keep drawing batches of `samples` worlds while the step's CPU time is below this")
      .at_least(0.0);
}

WorldBatches world_batches_from(const ParamValues& values) {
  return WorldBatches{.samples = values.integer("samples"), .max_time_ms = values.real("max_time_ms")};
}

Plan world_batches_plan(Action action, long worlds, const PlanningClock& clock,
                        std::vector<std::pair<std::string, double>> values) {
  Plan result;
  result.action = action;
  result.statistics.iterations = std::max(worlds, 1L);
  result.statistics.values.reserve(values.size() + 1);
  result.statistics.values.emplace_back("cpu_ms", clock.cpu_ms());
  for (auto& value : values) result.statistics.values.push_back(std::move(value));
  result.statistics.wall_ms = clock.wall_ms();
  return result;
}

}  // namespace aippms
