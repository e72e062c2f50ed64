#pragma once
// Test access to the in-tree plugins: every test goes through the registry and the public interfaces,
// as a user's run does.
#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/host/registry.hpp"
#include "support/usage_error.hpp"

namespace aippms::test {

// The registry over the build's plugin folder (loaded once).
inline const Registry& plugins() {
  static const Registry registry(std::vector<std::filesystem::path>{AIPPMS_TEST_PLUGIN_DIR});
  return registry;
}

inline std::vector<Setting> settings(const std::vector<std::string>& texts) {
  std::vector<Setting> out;
  for (const auto& t : texts) out.push_back(parse_setting(t, "test"));
  return out;
}

// A resolved configuration of the given components with `key=value` settings.
inline RunConfiguration configure(const std::string& problem, const std::string& belief, const std::string& solver,
                                  const std::vector<std::string>& texts = {}) {
  return resolve_configuration(plugins(), problem, belief, solver, settings(texts));
}

// The registry's refusal of a combination: the message resolve_configuration throws when a requirement
// check fails ("solver 'x' cannot run on problem 'y' with belief 'z': why", likewise for the belief and
// the rollout), or nullopt if the combination resolves. Any other UsageError (a bad setting) propagates.
inline std::optional<std::string> refusal(const std::string& problem, const std::string& belief,
                                          const std::string& solver, const std::vector<std::string>& texts = {}) {
  try {
    configure(problem, belief, solver, texts);
  } catch (const UsageError& e) {
    const std::string what = e.what();
    if (what.find(" cannot run on problem '") == std::string::npos) throw;
    return what;
  }
  return std::nullopt;
}

// The parameter `name` that plugin `plugin` declares (a runtime_error if it declares none).
inline const ParamSpec& parameter_of(const std::string& plugin, const std::string& name) {
  for (const auto& spec : plugins().require(plugin).descriptor.parameters)
    if (spec.name == name) return spec;
  throw std::runtime_error(plugin + " has no parameter " + name);
}

// A text for one of a plugin's parameters, in checks of what the parameter accepts.
struct ParameterText {
  std::string parameter, text;
};

// Each text is refused (a UsageError) by plugin's parameter.
inline void expect_refused(const std::string& plugin, const std::vector<ParameterText>& texts) {
  for (const auto& [parameter, text] : texts)
    EXPECT_THROW(parameter_of(plugin, parameter).parse(plugin, text), UsageError) << parameter << " = " << text;
}

// Each text is accepted by plugin's parameter.
inline void expect_accepted(const std::string& plugin, const std::vector<ParameterText>& texts) {
  for (const auto& [parameter, text] : texts)
    EXPECT_NO_THROW(parameter_of(plugin, parameter).parse(plugin, text)) << parameter << " = " << text;
}

// A problem plugin alone, with its own parameters set from `key=value` texts.
inline std::shared_ptr<Problem> make_problem(const std::string& name, const std::vector<std::string>& texts = {},
                                             std::uint64_t instance_seed = 1) {
  const PluginRecord& record = plugins().require(name, PluginKind::problem);
  Component component{&record, ParamValues(record.descriptor.parameters), {}};
  for (const auto& s : settings(texts)) {
    for (const auto& spec : record.descriptor.parameters)
      if (spec.name == s.key) component.values.set(s.key, spec.parse(name, std::get<std::string>(s.value)));
  }
  return aippms::make_problem(component, instance_seed);
}

// The UsageError message of making problem `name` with `texts`, or "" if it was made.
inline std::string problem_creation_error(const std::string& name, const std::vector<std::string>& texts) {
  return usage_error_of([&] { make_problem(name, texts); });
}

inline std::shared_ptr<const FieldProblem> make_field_problem(const std::string& name,
                                                              const std::vector<std::string>& texts = {},
                                                              std::uint64_t instance_seed = 1) {
  return std::dynamic_pointer_cast<const FieldProblem>(make_problem(name, texts, instance_seed));
}

// A component of any other kind with `key=value` texts applied to it.
inline Component component(const std::string& name, const std::vector<std::string>& texts = {}) {
  const PluginRecord& record = plugins().require(name);
  Component c{&record, ParamValues(record.descriptor.parameters), {}};
  for (const auto& s : settings(texts)) {
    bool found = false;
    for (const auto& spec : record.descriptor.parameters)
      if (spec.name == s.key) {
        c.values.set(s.key, spec.parse(name, std::get<std::string>(s.value)));
        found = true;
      }
    if (!found) throw UsageError("test: " + name + " has no parameter " + s.key);
  }
  return c;
}

// The initial belief of belief plugin `belief`, with its default settings, on `problem` (its stream
// seeded with 1: the gp and discrete beliefs draw nothing from it).
inline std::shared_ptr<const FieldBelief> initial_field_belief(const std::string& belief,
                                                               const std::shared_ptr<const FieldProblem>& problem) {
  Rng rng(1);
  return std::dynamic_pointer_cast<const FieldBelief>(make_belief_model(component(belief))->initial_belief(problem, rng));
}

// The action of `problem` with this name (a test failure and no_action if there is none).
inline Action action_named(const Problem& problem, const std::string& name) {
  for (Action a = 0; a < problem.action_count(); ++a)
    if (problem.action_name(a) == name) return a;
  ADD_FAILURE() << "no action " << name;
  return no_action;
}

// The names of these actions of `problem`, in order.
inline std::vector<std::string> action_names(const Problem& problem, const std::vector<Action>& actions) {
  std::vector<std::string> names;
  for (Action a : actions) names.push_back(problem.action_name(a));
  return names;
}

// The problem's actions are exactly `names`, in order: action_count() is their number, action_name(a) is
// names[a], and the numbers just outside them (-1 and the count) name no action (an Error).
inline void expect_action_names(const Problem& problem, const std::vector<std::string>& names) {
  const int count = static_cast<int>(names.size());
  ASSERT_EQ(problem.action_count(), count);
  for (Action a = 0; a < count; ++a) EXPECT_EQ(problem.action_name(a), names[static_cast<std::size_t>(a)]);
  EXPECT_THROW(problem.action_name(count), Error);
  EXPECT_THROW(problem.action_name(-1), Error);
}

// The GP prior the field problem suggests to the beliefs: its kernel, length scale and prior mean.
inline void expect_suggested_gp_prior(const FieldProblem& problem, const std::string& kernel, double length_scale,
                                      double prior_mean) {
  const GaussianProcessSuggestion prior = problem.suggested_gp_prior();
  EXPECT_EQ(prior.kernel, kernel);
  EXPECT_DOUBLE_EQ(prior.length_scale, length_scale);
  EXPECT_DOUBLE_EQ(prior.prior_mean, prior_mean);
}

// Where the field problem's agent starts and must end, and its budget: the rule and the amount.
inline void expect_route_and_budget(const FieldProblem& problem, int start, int goal, BudgetRule rule, double budget) {
  EXPECT_EQ(problem.start(), start);
  EXPECT_EQ(problem.goal(), goal);
  EXPECT_EQ(problem.budget_rule(), rule);
  EXPECT_DOUBLE_EQ(problem.budget(), budget);
}

// The names of the actions feasible for `agent`, in the problem's order.
inline std::vector<std::string> feasible_names(const FieldProblem& problem, const AgentState& agent) {
  std::vector<Action> actions;
  problem.feasible_actions(agent, actions);
  return action_names(problem, actions);
}

// The names of the actions feasible in `state` (Problem::actions), in the problem's order.
inline std::vector<std::string> feasible_names(const Problem& problem, const State& state) {
  std::vector<Action> actions;
  problem.actions(state, actions);
  return action_names(problem, actions);
}

// The names of the problem's preferred actions in `state` (Problem::preferred_actions), in its order.
inline std::vector<std::string> preferred_names(const Problem& problem, const State& state) {
  std::vector<Action> actions;
  problem.preferred_actions(state, actions);
  return action_names(problem, actions);
}

}  // namespace aippms::test
