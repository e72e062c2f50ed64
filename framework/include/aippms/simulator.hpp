#pragma once
// One trial: a seeded instance, the true world, a belief, a planner. Loop plan -> act in the true world
// -> observe -> update, until the end, recording what the spec's metrics need.
#include <cstdint>
#include <string>
#include <vector>

#include "aippms/configuration.hpp"

namespace aippms {

struct StepRecord {
  Action action = no_action;
  std::string action_name;
  int location = -1;      // after the step (field problems; -1 otherwise)
  double spent = 0.0;     // cost spent after the step
  double reward = 0.0;    // true reward
  double planning_ms = 0.0;
  double trace_sigma = 0.0;  // evaluation GP after the step (field problems)
  double rmse = 0.0;
  PlanStatistics statistics;
};

struct TrialResult {
  std::string status = "ok";  // ok | error
  std::string error;          // the message when status is error
  std::uint64_t seed = 0;     // the root seed of the run
  int trial = 0;
  bool oracle = false;        // planner_model = oracle
  double total_reward = 0.0;
  bool success = false;       // reached the goal within the budget (field problems) / reached the end
  std::string failure;        // why success is false, when it is
  double initial_trace_sigma = 0.0;
  double initial_rmse = 0.0;
  std::vector<StepRecord> steps;
  double planning_ms_mean() const;
};

struct TrialOptions {
  int max_steps = 100000;  // a guard against a planner that never ends an episode
};

// Never throws for a failure inside the trial: it is recorded as status "error" with the message
// (naming the plugin that threw).
AIPPMS_API TrialResult run_trial(const RunConfiguration& config, std::uint64_t root_seed, int trial,
                                 const TrialOptions& options = {});

}  // namespace aippms
