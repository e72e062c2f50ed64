#pragma once
// Resolving a run's components and parameters: which plugins are selected (problem, belief, solver and,
// if the solver takes one, its rollout policy) and the value of every declared parameter (the types they
// resolve to are run/component.hpp's).
#include <cstdint>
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

// `text` as an integer option's value in [min, max], or a UsageError "--NAME TEXT is not allowed: expected an
// integer in [min, max]" (the CLI's --trials, --seed, --jobs; the Python package's arguments of the same names).
AIPPMS_API std::uint64_t integer_in_range(const std::string& name, const std::string& text, std::uint64_t min,
                                          std::uint64_t max);
// The setting run.max_steps=STEPS of --max-steps; UsageError for a cap below 1.
AIPPMS_API Setting max_steps_setting(long steps);

// What a problem can do and what a component needs, as the words `aippms list` and `aippms describe`
// print ("observation_likelihood"; "a field belief").
AIPPMS_API std::vector<std::string> capability_names(const ProblemCapabilities& capabilities);
AIPPMS_API std::vector<std::string> requirement_names(const Requirements& requirements);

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
// The same for a problem that is not one of the registry's plugins: an in-process problem (the Python
// package's, say), described by a record the caller keeps alive as long as the configuration. Its
// capabilities are refused or accepted exactly as a plugin's.
AIPPMS_API RunConfiguration resolve_configuration(const Registry& registry, const PluginRecord& problem,
                                                  const std::string& belief, const std::string& solver,
                                                  const std::vector<Setting>& settings);

// What a session (or a run) is made of, as `aippms run` takes it: names (empty: the defaults, as for
// `aippms run`) and settings.
struct SessionRequest {
  std::string problem;  // empty: default_problem()
  std::string belief;   // empty: default_belief(problem)
  std::string solver;   // empty: default_solver(problem)
  std::vector<Setting> settings;
  // An in-process problem instead of a plugin (`problem` is then ignored); it must outlive the configuration.
  const PluginRecord* problem_record = nullptr;
};

// Resolves a request exactly as `aippms run` does: defaults, the problem's suggestions, every refusal
// before any trial (resolve_configuration, then check_before_trials for one trial). Throws UsageError
// with the same one-line messages.
// `parallel_trials`: the trials that will run at once (check_before_trials' memory estimate).
AIPPMS_API RunConfiguration configure_run(const Registry& registry, const SessionRequest& request,
                                          int parallel_trials = 1);

// The configuration `aippms describe NAME --problem P ...` shows effective values in: the request's, with
// NAME in its own role (a problem, belief or solver NAME replaces the request's one); the problem defaults
// to default_problem(). No check_before_trials: describing never builds a problem.
AIPPMS_API RunConfiguration describe_configuration(const Registry& registry, const std::string& name,
                                                   SessionRequest request);

}  // namespace aippms
