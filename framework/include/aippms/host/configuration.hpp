#pragma once
// Resolving a run's components and parameters: which plugins are selected (problem, belief, solver and,
// if the solver takes one, its rollout policy) and the value of every declared parameter (the types they
// resolve to are run/component.hpp's).
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "aippms/host/registry.hpp"
#include "aippms/run/component.hpp"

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

// The run's parameter schema (planner_model, max_steps, evaluation_grid, evaluation_every, record_world), for --set,
// `aippms describe run` and errors.
AIPPMS_API const std::vector<ParamSpec>& run_parameters();

// The belief a problem gets when none is named: gp for a field problem, particles for any other.
AIPPMS_API std::string default_belief(const PluginRecord& problem);
// The problem of `aippms run` without --problem (the build's AIPPMS_DEFAULT_PROBLEM, rover).
AIPPMS_API std::string default_problem();
// The solver when none is named: the build's AIPPMS_DEFAULT_SOLVER (mcts_dpw) for a field problem with a
// belief MDP (capability belief_mdp), pomcp for any other.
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

// What a session (or a run) is made of, as `aippms run` takes it: names (empty: the defaults, as for
// `aippms run`) and settings.
struct SessionRequest {
  std::string problem;  // empty: default_problem()
  std::string belief;   // empty: default_belief(problem)
  std::string solver;   // empty: default_solver(problem)
  std::vector<Setting> settings;
};

// Resolves a request exactly as `aippms run` does: defaults, the problem's suggestions, every refusal
// before any trial (resolve_configuration, then check_before_trials for one trial). Throws UsageError
// with the same one-line messages.
AIPPMS_API RunConfiguration configure_run(const Registry& registry, const SessionRequest& request);

}  // namespace aippms
