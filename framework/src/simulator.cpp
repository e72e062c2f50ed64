#include "aippms/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <fmt/format.h>
#include <optional>
#include <sys/resource.h>
#include <unistd.h>

#include "aippms/error.hpp"
#include "aippms/random.hpp"
#include "aippms/evaluation.hpp"
#include "aippms/stop.hpp"

namespace aippms {

double TrialResult::planning_ms_mean() const {
  if (steps.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& s : steps) sum += s.planning_ms;
  return sum / static_cast<double>(steps.size());
}

namespace {

// The fine grid of the evaluation GP: the locations' bounding box at EvaluationGp's default spacing, with
// the same rounding as its constructor (checked against point_count()).
void describe_grid(const FieldProblem& problem, const EvaluationGp& evaluation, FinalField& out) {
  constexpr double spacing = 0.1;
  const LocationGraph& graph = problem.graph();
  double min_x = std::numeric_limits<double>::infinity(), min_y = min_x, max_x = -min_x, max_y = -min_x;
  out.coordinates.resize(static_cast<std::size_t>(graph.size()));
  for (int v = 0; v < graph.size(); ++v) {
    const Point2 p = graph.coordinates(v);
    out.coordinates[v] = p;
    min_x = std::min(min_x, p.x), max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y), max_y = std::max(max_y, p.y);
  }
  out.spacing = spacing;
  out.origin_x = min_x;
  out.origin_y = min_y;
  out.columns = static_cast<int>(std::floor((max_x - min_x) / spacing + 1e-6)) + 1;
  out.rows = static_cast<int>(std::floor((max_y - min_y) / spacing + 1e-6)) + 1;
  if (out.columns * out.rows != evaluation.point_count())
    throw Error(fmt::format("the evaluation grid has {} points, not {} x {}", evaluation.point_count(), out.columns,
                            out.rows));
  out.start = problem.start();
}

void play(const RunConfiguration& config, std::uint64_t root_seed, int trial, const TrialOptions& options,
          TrialResult& result) {
  const std::string& problem_name = config.problem.name();
  const std::string& belief_name = config.belief.name();
  const std::string& solver_name = config.solver.name();

  std::shared_ptr<const Problem> problem = make_problem(config.problem, derive_seed(root_seed, trial, SeedStream::instance));
  auto belief_model = make_belief_model(config.belief);
  std::shared_ptr<const RolloutPolicy> rollout = config.rollout ? make_rollout(*config.rollout) : nullptr;
  auto solver = make_solver(config.solver);

  Rng world_rng(derive_seed(root_seed, trial, SeedStream::world));
  Rng belief_rng(derive_seed(root_seed, trial, SeedStream::belief));
  std::unique_ptr<State> world =
      call_plugin(problem_name, "initial_state", [&] { return problem->initial_state(world_rng); });
  std::shared_ptr<const Belief> belief =
      call_plugin(belief_name, "initial_belief", [&] { return belief_model->initial_belief(problem, belief_rng); });
  result.discount = problem->discount();
  PlanningContext context{problem, belief_model, rollout, derive_seed(root_seed, trial, SeedStream::planner)};
  std::unique_ptr<Planner> planner = call_plugin(solver_name, "planner", [&] { return solver->planner(context); });

  const auto* field_problem = dynamic_cast<const FieldProblem*>(problem.get());
  result.field = field_problem != nullptr;
  std::optional<EvaluationGp> evaluation;
  if (field_problem) {
    evaluation.emplace(*field_problem);
    result.initial_trace_sigma = evaluation->trace_sigma();
    result.initial_rmse = evaluation->rmse(as_field_state(*world));
    if (options.record_final_field) {
      result.final_field.emplace();
      describe_grid(*field_problem, *evaluation, *result.final_field);
      result.final_field->landmarks = call_plugin(problem_name, "landmarks",
                                                   [&] { return field_problem->landmarks(as_field_state(*world)); });
      result.final_field->shows_mean = field_problem->figure_shows_mean();
    }
  }

  // The final field is recorded however the episode ends (a mission failure ends it early).
  auto record_final_field = [&] {
    if (!result.final_field) return;
    result.final_field->means = evaluation->means();
    result.final_field->variances = evaluation->variances();
  };

  std::unique_ptr<Observation> observation = problem->make_observation();
  std::vector<Action> feasible;
  const State* oracle_world = result.oracle ? world.get() : nullptr;
  double weight = 1.0;  // discount^t
  while (!problem->is_terminal(*world)) {
    if (static_cast<int>(result.steps.size()) >= config.run.max_steps) {
      result.truncated = true;
      break;
    }
    if (stop_requested()) throw Interrupted();
    const auto start = std::chrono::steady_clock::now();
    const Plan plan = call_plugin(solver_name, "plan", [&] { return planner->plan(*belief, oracle_world); });
    // A plan cut short by a stop request is not the plan of the configuration: the trial is not finished.
    if (stop_requested()) throw Interrupted();
    const double planning_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (options.after_plan) options.after_plan(static_cast<int>(result.steps.size()) + 1, *planner);
    if (plan.status == PlanStatus::mission_failure) {
      result.failure = "mission failure: the policy cannot reach the goal within the budget";
      record_final_field();
      return;
    }
    problem->actions(*world, feasible);
    if (std::find(feasible.begin(), feasible.end(), plan.action) == feasible.end())
      throw PluginError(fmt::format("plugin '{}' returned action {} , which is not feasible here", solver_name,
                                    plan.action));
    StepRecord step;
    step.action = plan.action;
    step.action_name = problem->action_name(plan.action);
    step.planning_ms = planning_ms;
    step.statistics = plan.statistics;
    step.reward = call_plugin(problem_name, "step", [&] { return problem->step(*world, plan.action, world_rng, *observation); });
    if (field_problem) {
      // The core checks what it can of the problem's readings before any belief sees them.
      for (const auto& m : as_field_observation(*observation).measurements)
        check_measurement(m, field_problem->graph().size(), problem_name);
    }
    belief = call_plugin(belief_name, "update", [&] { return belief->update(plan.action, *observation, belief_rng); });
    result.total_reward += step.reward;
    result.discounted_reward += weight * step.reward;
    weight *= result.discount;
    if (field_problem) {
      const auto& state = as_field_state(*world);
      evaluation->add(as_field_observation(*observation).measurements);
      if (result.final_field) {
        if (auto mark = field_problem->action_mark(plan.action)) {
          const std::pair<int, std::string> entry{state.agent.location, *mark};
          auto& marks = result.final_field->action_marks;
          if (std::find(marks.begin(), marks.end(), entry) == marks.end()) marks.push_back(entry);
        }
      }
      step.location = state.agent.location;
      step.spent = state.agent.spent;
      step.trace_sigma = evaluation->trace_sigma();
      step.rmse = evaluation->rmse(state);
    }
    result.steps.push_back(std::move(step));
  }
  record_final_field();
  if (field_problem) {
    const auto& agent = as_field_state(*world).agent;
    const bool within = agent.spent <= field_problem->budget() + 1e-9;
    result.success = agent.location == field_problem->goal() && within;
    if (!result.success)
      result.failure = agent.location != field_problem->goal() ? "ended away from the goal" : "over budget";
  } else {
    result.success = true;  // a generic POMDP has no mission to fail; its score is its return
  }
  if (result.truncated && result.failure.empty() && field_problem) result.failure = "stopped at max_steps";
  if (result.truncated && field_problem) result.success = false;
}

}  // namespace

TrialResult run_trial(const RunConfiguration& config, std::uint64_t root_seed, int trial, const TrialOptions& options) {
  TrialResult result;
  result.seed = root_seed;
  result.trial = trial;
  result.oracle = config.run.oracle;
  try {
    play(config, root_seed, trial, options, result);
  } catch (const Interrupted&) {
    result.status = "interrupted";
    result.success = false;
  } catch (const std::exception& e) {
    result.status = "error";
    result.error = e.what();
    result.success = false;
  }
  return result;
}

double available_memory() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  double bytes = pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
  rlimit limit{};
  if (::getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY &&
      (bytes == 0.0 || static_cast<double>(limit.rlim_cur) < bytes))
    bytes = static_cast<double>(limit.rlim_cur);
  return bytes;
}

double estimated_trial_bytes(const Problem& problem) {
  const auto* field = dynamic_cast<const FieldProblem*>(&problem);
  if (!field) return 0.0;
  const LocationGraph& graph = field->graph();
  double directed_edges = 0.0;
  for (int v = 0; v < graph.size(); ++v) directed_edges += static_cast<double>(graph.neighbours(v).size());
  return EvaluationGp::estimated_bytes(*field) + 64.0 * (graph.size() + directed_edges);
}

namespace {
std::string gigabytes(double bytes) { return fmt::format("{:.1f} GB", bytes / 1e9); }
}  // namespace

void check_before_trials(const RunConfiguration& config, int parallel_trials) {
  const auto problem = make_problem(config.problem, 0);
  const auto belief_model = make_belief_model(config.belief);
  make_solver(config.solver);
  if (config.rollout) make_rollout(*config.rollout);

  // A trial that allocates past what the machine has fails mid-run (or, with overcommit, is killed or
  // swaps for hours); the sizes known now say so before the first trial.
  const double per_trial = estimated_trial_bytes(*problem);
  const double available = available_memory();
  rlimit limit{};
  const bool by_limit = ::getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY &&
                        static_cast<double>(limit.rlim_cur) == available;
  const double needed = per_trial * std::max(1, parallel_trials);
  if (available > 0.0 && needed > available) {
    const auto* field = dynamic_cast<const FieldProblem*>(problem.get());
    std::string lower = config.problem.values.has("size") ? "a smaller size (--set size=)" : "a smaller problem";
    if (parallel_trials > 1) lower += " or fewer --jobs";
    throw UsageError(fmt::format(
        "{}: {} needs about {} ({} locations, an evaluation grid of {} points), more than the {} {}; use {}",
        config.label(),
        parallel_trials > 1 ? fmt::format("{} trials at once ({} each)", parallel_trials, gigabytes(per_trial))
                            : std::string("a trial"),
        gigabytes(needed), field->graph().size(), EvaluationGp::point_count_for(*field), gigabytes(available),
        by_limit ? "the address-space limit (ulimit -v) allows" : "of physical memory", lower));
  }

  // The trial's belief stream of instance 0 is as good as any: the belief is dropped.
  Rng rng(derive_seed(0, 0, SeedStream::belief));
  call_plugin(config.belief.name(), "initial_belief", [&] { return belief_model->initial_belief(problem, rng); });
}

}  // namespace aippms
