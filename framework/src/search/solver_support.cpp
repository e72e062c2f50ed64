#include "aippms/search/solver_support.hpp"

#include <ctime>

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

}  // namespace aippms
