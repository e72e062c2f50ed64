#pragma once
// A run's resolved components (a plugin and the values of its parameters), the simulator's own settings,
// and the safe calls into plugin code. host/configuration.hpp resolves them from names and settings.
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aippms/core/plugin.hpp"

namespace aippms {

struct AIPPMS_API Component {
  const PluginRecord* plugin = nullptr;
  ParamValues values;
  // Where each value came from: "default", "suggested by <problem>", "--set", "file.toml:12".
  std::map<std::string, std::string> origins;
  const std::string& name() const { return plugin->descriptor.name; }
  const std::string& origin(const std::string& key) const;
};

// The simulator's own settings, set like a component's (`--set planner_model=oracle`, `run.max_steps=`).
struct RunSettings {
  bool oracle = false;      // planner_model = oracle: the planner is handed the true world
  int max_steps = 100000;   // episode cap: a trial stops there and is recorded as truncated
  // The evaluation GP of field problems (evaluation.hpp): on which points (auto, fine, cells, none) and
  // after which steps TrSigma and RMSE are recorded (every k-th and the last; 0: the last only).
  std::string evaluation_grid = "auto";
  int evaluation_every = 1;
  // Field problems: the record also holds the true world and every step's readings (for analysis only).
  bool record_world = false;
  // Field problems: the record also holds the belief's mean and variance at every location before the first
  // step and after each step (at most max_recorded_belief_values of each per trial; for `aippms view`);
  // other problems: the most frequent of the states sampled from the belief (simulator.hpp).
  bool record_belief = false;
  std::string planner_model_origin = "default", max_steps_origin = "default";
};
struct AIPPMS_API RunConfiguration {
  Component problem, belief, solver;
  std::optional<Component> rollout;
  RunSettings run;
  std::vector<const Component*> selected() const;
  // "rover+gp+mcts_dpw(random)", for summaries.
  std::string label() const;
};

// Runs `work` (a call into plugin code) so that any exception reaches the caller as the core's own
// error naming the plugin and the operation: a UsageError stays a UsageError, anything else becomes a
// PluginError.
template <class Work>
auto call_plugin(const std::string& plugin, const char* operation, Work&& work) -> decltype(work());
AIPPMS_API [[noreturn]] void rethrow_from_plugin(const std::string& plugin, const char* operation);

template <class Work>
auto call_plugin(const std::string& plugin, const char* operation, Work&& work) -> decltype(work()) {
  try {
    return work();
  } catch (...) {
    rethrow_from_plugin(plugin, operation);
  }
}

AIPPMS_API std::shared_ptr<Problem> make_problem(const Component& component, std::uint64_t instance_seed);
AIPPMS_API std::shared_ptr<BeliefModel> make_belief_model(const Component& component);
AIPPMS_API std::shared_ptr<Solver> make_solver(const Component& component);
AIPPMS_API std::shared_ptr<RolloutPolicy> make_rollout(const Component& component);

}  // namespace aippms
