#pragma once
// What solver plugins share, tree search or not: the descriptor with its Solver (settings read once from
// the parameters, one planner per trial made from them), the checks of the planning context that name
// the solver, this thread's CPU clock, and the budget of a planner that draws worlds from the belief in
// batches (hindsight, rollout_lookahead). The tree-search counterparts are in tree_search.hpp.
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "aippms/core/export.hpp"
#include "aippms/core/parameters.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/core/settings_schema.hpp"
#include "aippms/core/stop.hpp"
#include "aippms/search/planning_budget.hpp"

namespace aippms {

class FieldProblem;

// The Solver of a plugin: the settings read from its parameters, and make(settings, context), which
// checks that the context suits the solver (the problem's kind, a rollout policy) and makes the planner
// of one trial.
template <class Settings, class Make>
class SettingsSolver final : public Solver {
 public:
  SettingsSolver(Settings settings, Make make) : settings_(std::move(settings)), make_(std::move(make)) {}
  std::unique_ptr<Planner> planner(const PlanningContext& context) const override { return make_(settings_, context); }

 private:
  Settings settings_;
  Make make_;
};

// The descriptor of a solver plugin: settings_from(values) reads the resolved parameters into the
// settings, and make(settings, context) makes each trial's planner (see SettingsSolver).
template <class SettingsFrom, class Make>
PluginDescriptor solver_descriptor(std::string name, std::string summary, std::vector<ParamSpec> parameters,
                                   Requirements requirements, SettingsFrom settings_from, Make make) {
  PluginDescriptor d =
      descriptor_of(PluginKind::solver, std::move(name), std::move(summary), std::move(parameters), requirements);
  using Settings = decltype(settings_from(std::declval<const ParamValues&>()));
  if constexpr (requires(const Settings& s) { s.effort(); })
    d.search_effort = [settings_from](const ParamValues& values) { return settings_from(values).effort(); };
  d.create_solver = [settings_from, make](const ParamValues& values) -> std::shared_ptr<Solver> {
    using Settings = decltype(settings_from(values));
    return std::make_shared<SettingsSolver<Settings, Make>>(settings_from(values), make);
  };
  return d;
}

// The same with the settings read by the schema that `bind` makes (once, with the descriptor).
template <class Settings, class Make>
PluginDescriptor solver_descriptor(std::string name, std::string summary, BindParameters<Settings> bind,
                                   Requirements requirements, Make make) {
  auto schema = shared_schema(bind);
  auto parameters = schema->parameters();
  return solver_descriptor(
      std::move(name), std::move(summary), std::move(parameters), requirements,
      [schema](const ParamValues& values) { return schema->read(values); }, std::move(make));
}

// The context's problem; a UsageError "<solver>: no problem given" if it has none.
AIPPMS_API const std::shared_ptr<const Problem>& require_problem(std::string_view solver,
                                                                 const PlanningContext& context);
// The context's problem as a field problem; a UsageError naming `solver` if it is not one (or there is none).
AIPPMS_API std::shared_ptr<const FieldProblem> require_field_problem(std::string_view solver,
                                                                     const PlanningContext& context);

// The descriptor of a solver plugin whose trial's planner is PlannerType(settings, problem, seed), the
// settings read by the schema `bind` makes and the problem the context's: require_field_problem's if
// PlannerType takes a FieldProblem, else require_problem's. (tree_search_descriptor is the same for the
// tree searches, which also take a rollout policy.)
template <class PlannerType, class Settings>
PluginDescriptor planner_descriptor(std::string name, std::string summary, BindParameters<Settings> bind,
                                    Requirements requirements) {
  auto make = [name](const Settings& settings, const PlanningContext& context) -> std::unique_ptr<Planner> {
    if constexpr (std::is_constructible_v<PlannerType, const Settings&, std::shared_ptr<const Problem>, std::uint64_t>)
      return std::make_unique<PlannerType>(settings, require_problem(name, context), context.seed);
    else
      return std::make_unique<PlannerType>(settings, require_field_problem(name, context), context.seed);
  };
  return solver_descriptor(std::move(name), std::move(summary), bind, requirements, std::move(make));
}

// The feasible actions at the belief a planner is asked to plan from, into `actions`; an Error naming
// `solver` if the belief is terminal or has none (the simulator never asks there).
AIPPMS_API void require_feasible_actions(std::string_view solver, const Belief& belief, std::vector<Action>& actions);

// This thread's CPU time in milliseconds (CLOCK_THREAD_CPUTIME_ID).
AIPPMS_API double thread_cpu_ms();

// The budget of a planner that draws worlds from the belief in batches: `samples` worlds per planning
// step, and with max_time_ms > 0 more batches while the step's thread CPU time is below it (so more time
// buys more worlds, while results at max_time_ms = 0 do not depend on speed).
struct WorldBatches {
  long samples = 16;
  double max_time_ms = 0.0;
};
// The parameter `max_time_ms` of WorldBatches (the solver declares its own `samples`).
AIPPMS_API ParamSpec batch_time_parameter();
// The two parameters of WorldBatches, bound to a solver's settings field `worlds`, whose defaults are
// theirs: `samples` (at least `least`, at most 10^6, with `samples_help`) and batch_time_parameter()'s
// `max_time_ms`.
template <class Settings, class Owner>
void bind_world_batches(SettingsSchema<Settings>& schema, WorldBatches Owner::*worlds,
                        std::string samples_help = "worlds drawn from the belief per planning step (the primary budget)",
                        double least = 1) {
  const WorldBatches defaults = Settings{}.*worlds;
  schema
      .add(ParamSpec::integer("samples", defaults.samples, std::move(samples_help)),
           [worlds](const ParamValues& values, Settings& s) { (s.*worlds).samples = values.integer("samples"); })
      .at_least(least)
      .at_most(1000000);
  ParamSpec time = batch_time_parameter();
  time.default_value = defaults.max_time_ms;
  schema.add(std::move(time),
             [worlds](const ParamValues& values, Settings& s) { (s.*worlds).max_time_ms = values.real("max_time_ms"); });
}
// WorldBatches from the resolved parameters `samples` and `max_time_ms`.
AIPPMS_API WorldBatches world_batches_from(const ParamValues& values);

// Runs draw() once per world within `batches`, the step's time kept by `clock`: one batch, then more
// while the time limit allows; a stop request ends it early. Returns the worlds drawn.
template <class Draw>
long draw_world_batches(const WorldBatches& batches, const PlanningClock& clock, Draw&& draw) {
  long worlds = 0;
  do {
    for (long k = 0; k < batches.samples && !stop_requested(); ++k) {
      draw();
      ++worlds;
    }
  } while (batches.max_time_ms > 0.0 && clock.cpu_ms() < batches.max_time_ms && !stop_requested());
  return worlds;
}

// The Plan of a planner that drew `worlds` worlds (draw_world_batches) to choose `action`: iterations =
// the worlds (at least 1: a stop before the first still made a choice), planner_values cpu_ms (the step's,
// from `clock`) followed by `values`, and the step's wall time.
AIPPMS_API Plan world_batches_plan(Action action, long worlds, const PlanningClock& clock,
                                   std::vector<std::pair<std::string, double>> values);

}  // namespace aippms
