#include "aippms/run/world.hpp"

#include <algorithm>
#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/core/random.hpp"

namespace aippms {


SimulatedWorld::SimulatedWorld(const RunConfiguration& config, std::shared_ptr<const Problem> problem,
                               std::uint64_t seed, int trial)
    : config_(config), problem_(std::move(problem)), rng_(derive_seed(seed, trial, SeedStream::world)) {
  if (!problem_) problem_ = make_problem(config.problem, derive_seed(seed, trial, SeedStream::instance));
  const std::string& name = config.problem.name();
  state_ = call_plugin(name, "initial_state", [&] { return problem_->initial_state(rng_); });
  field_ = dynamic_cast<const FieldProblem*>(problem_.get());
  if (!field_) return;
  const FieldState& world = as_field_state(*state_);
  if (config.run.record_world) initial_field_ = world.field;
  if (const auto grid = evaluation_grid_for(*field_, config.run.evaluation_grid)) {
    evaluation_.emplace(*field_, *grid);
    initial_trace_sigma_ = evaluation_->trace_sigma();
    initial_rmse_ = evaluation_->rmse(world);
  }
}

SimulatedWorld::~SimulatedWorld() = default;

bool SimulatedWorld::done() const { return problem_->is_terminal(*state_) || steps_ >= config_.run.max_steps; }

void SimulatedWorld::require_feasible(Action action) const {
  problem_->actions(*state_, feasible_);
  aippms::require_feasible(*problem_, action, feasible_);
}

std::string SimulatedWorld::evaluation_grid() const { return evaluation_ ? to_string(evaluation_->grid()) : "none"; }

WorldStep SimulatedWorld::step(Action action, Observation& out) {
  if (done()) throw UsageError("the episode is over: the world takes no more actions");
  require_feasible(action);
  const std::string& name = config_.problem.name();
  WorldStep step;
  step.reward = call_plugin(name, "step", [&] { return problem_->step(*state_, action, rng_, out); });
  ++steps_;
  if (!field_) return step;
  // The core checks what it can of the problem's readings before any belief sees them.
  const auto& measurements = as_field_observation(out).measurements;
  for (const auto& m : measurements) {
    check_measurement(m, field_->graph().size(), name);
    if (config_.run.record_world) step.readings.push_back(m.reading);
  }
  const auto& agent = as_field_state(*state_).agent;
  step.location = agent.location;
  step.spent = agent.spent;
  if (evaluation_) {
    // Conditioned on every step's readings; measured only every k-th step, and after the last.
    evaluation_->add(measurements);
    const int every = config_.run.evaluation_every;
    last_measured_ = (every > 0 && steps_ % every == 0) || done();
    if (last_measured_) measure(step);
  }
  return step;
}

void SimulatedWorld::measure(WorldStep& step) {
  step.trace_sigma = evaluation_->trace_sigma();
  step.rmse = evaluation_->rmse(as_field_state(*state_));
}

WorldOutcome SimulatedWorld::finish(bool mission_failure) {
  WorldOutcome outcome;
  if (evaluation_ && steps_ > 0 && !last_measured_) {
    WorldStep last;
    measure(last);
    outcome.trace_sigma = last.trace_sigma;
    outcome.rmse = last.rmse;
    last_measured_ = true;
  }
  outcome.truncated = !mission_failure && !problem_->is_terminal(*state_) && steps_ >= config_.run.max_steps;
  if (mission_failure) {
    outcome.failure = "mission failure: the policy cannot reach the goal within the budget";
    return outcome;
  }
  if (!field_) {
    outcome.success = true;  // a generic POMDP has no mission to fail; its score is its return
    return outcome;
  }
  const auto& agent = as_field_state(*state_).agent;
  const bool within = agent.spent <= field_->budget() + 1e-9;
  outcome.success = agent.location == field_->goal() && within && !outcome.truncated;
  if (agent.location != field_->goal()) outcome.failure = "ended away from the goal";
  else if (!within) outcome.failure = "over budget";
  else if (outcome.truncated) outcome.failure = "stopped at max_steps";
  return outcome;
}

}  // namespace aippms
