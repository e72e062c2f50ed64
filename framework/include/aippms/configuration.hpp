#pragma once
// Resolving a run's components and parameters: which plugins are selected (problem, belief, solver and,
// if the solver takes one, its rollout policy) and the value of every declared parameter.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "aippms/registry.hpp"

namespace aippms {

// One `key=value` or `component.key=value`, from the command line or an experiment file.
struct Setting {
  std::string component;  // empty: whichever selected component declares the key
  std::string key;
  ParamValue value;       // a string is parsed by the parameter's type; typed values are checked
  bool from_text = true;  // true: `value` holds the text as typed (command line)
  std::string origin;     // "--set" or "file.toml:12", for messages
};
// Parses "key=value" or "component.key=value"; throws UsageError for a malformed setting.
AIPPMS_API Setting parse_setting(const std::string& text, const std::string& origin = "--set");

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
  std::string planner_model_origin = "default", max_steps_origin = "default";
};
// The run's parameter schema (planner_model, max_steps, evaluation_grid, evaluation_every, record_world), for --set,
// `aippms describe run` and errors.
AIPPMS_API const std::vector<ParamSpec>& run_parameters();

struct AIPPMS_API RunConfiguration {
  Component problem, belief, solver;
  std::optional<Component> rollout;
  RunSettings run;
  std::vector<const Component*> selected() const;
  // "rover+gp+mcts_dpw(random)", for summaries.
  std::string label() const;
};

// The belief a problem gets when none is named: gp for a field problem, particles for any other.
AIPPMS_API std::string default_belief(const PluginRecord& problem);
// The problem of `aippms run` without --problem (the build's AIPPMS_DEFAULT_PROBLEM, rover).
AIPPMS_API std::string default_problem();
// The solver when none is named: the build's AIPPMS_DEFAULT_SOLVER (mcts_dpw) for a field problem, pomcp
// for any other.
AIPPMS_API std::string default_solver(const PluginRecord& problem);

// Selects the plugins and applies the settings, then the problem's suggestions for keys nobody set.
// A setting's component may be a plugin's name or its role (problem, belief, solver, rollout, run).
// A key declared by no selected component, or by two without qualification, a malformed value, a value
// out of range: UsageError naming component and key. Also refuses, before any trial, a combination
// whose requirements are not met (a solver's, the belief's, the rollout's), naming what is missing.
// `belief` empty: default_belief(problem).
AIPPMS_API RunConfiguration resolve_configuration(const Registry& registry, const std::string& problem,
                                                  const std::string& belief, const std::string& solver,
                                                  const std::vector<Setting>& settings);

}  // namespace aippms

namespace aippms {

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
