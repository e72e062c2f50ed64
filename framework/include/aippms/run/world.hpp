#pragma once
// The framework's own world: the true state of one trial, its random stream, and (for field problems) the
// evaluation GP that scores what the agent learned. Kept apart from the planner's side (session.hpp), as
// DESPOT keeps its World apart from its model, so that `aippms run` (simulator.cpp) and a loop outside
// (`aippms serve`'s world role) play the same world: trial `trial` of root seed `seed` is the instance of
// derive_seed(seed, trial, instance) and the state and draws of derive_seed(seed, trial, world).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "aippms/run/component.hpp"
#include "aippms/run/evaluation.hpp"
#include "aippms/core/field.hpp"

namespace aippms {

// What one step of the world did, beyond its reward and observation.
struct WorldStep {
  double reward = 0.0;
  int location = -1;   // field problems: the agent's location after the step
  double spent = 0.0;  // field problems: the cost spent after the step
  // The evaluation GP after the step, on the steps it is measured (RunSettings::evaluation_every, and the
  // last step of an episode that ended in the world: terminal or max_steps).
  std::optional<double> trace_sigma, rmse;
  std::vector<double> readings;  // the measurements' readings (RunSettings::record_world)
};

// How an episode ended, seen from the world.
struct WorldOutcome {
  bool success = false;    // field problems: at the goal within the budget; other POMDPs: always
  bool truncated = false;  // max_steps reached before the problem ended
  std::string failure;     // why success is false
  // The evaluation after the last step if that step's was skipped (evaluation_every); else empty.
  std::optional<double> trace_sigma, rmse;
};

class AIPPMS_API SimulatedWorld {
 public:
  // `problem`: the instance of (seed, trial) when the caller has it (a session's), else null and the world
  // makes it from config.problem.
  SimulatedWorld(const RunConfiguration& config, std::shared_ptr<const Problem> problem, std::uint64_t seed,
                 int trial = 1);
  ~SimulatedWorld();

  const Problem& problem() const { return *problem_; }
  const std::shared_ptr<const Problem>& problem_pointer() const { return problem_; }
  const FieldProblem* field_problem() const { return field_; }
  const State& state() const { return *state_; }
  int steps() const { return steps_; }
  // The problem has ended (terminal), or max_steps steps were taken.
  bool done() const;
  // Takes `action` (feasible in the true state, else UsageError) and writes the observation into `out`
  // (from problem().make_observation()). A field problem's measurements are checked (check_measurement).
  WorldStep step(Action action, Observation& out);
  // UsageError naming the feasible actions unless `action` is one of them in the true state.
  void require_feasible(Action action) const;
  // The outcome of the episode as it stands; `mission_failure`: the planner gave up (PlanStatus).
  WorldOutcome finish(bool mission_failure = false);

  // Field problems with an evaluation: before the first step, and what the evaluation is.
  std::optional<double> initial_trace_sigma() const { return initial_trace_sigma_; }
  std::optional<double> initial_rmse() const { return initial_rmse_; }
  const EvaluationGp* evaluation() const { return evaluation_ ? &*evaluation_ : nullptr; }
  std::string evaluation_grid() const;  // fine, cells or none
  // The true field before the first step (field problems), for RunSettings::record_world.
  const std::vector<double>& initial_field() const { return initial_field_; }

 private:
  void measure(WorldStep& step);
  const RunConfiguration& config_;
  std::shared_ptr<const Problem> problem_;
  const FieldProblem* field_ = nullptr;
  Rng rng_;
  std::unique_ptr<State> state_;
  int steps_ = 0;
  bool last_measured_ = true;
  std::optional<EvaluationGp> evaluation_;
  std::optional<double> initial_trace_sigma_, initial_rmse_;
  std::vector<double> initial_field_;
  mutable std::vector<Action> feasible_;  // require_feasible's scratch
};

}  // namespace aippms
