#pragma once
// What a plugin exports: one descriptor (kind, name, summary, parameter schema, create function),
// returned by a single factory symbol, plus a plain data symbol holding the ABI tag, which the registry
// compares before any plugin code runs.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include <boost/config.hpp>
#include <boost/dll/alias.hpp>
#include <Eigen/Core>

#include "aippms/core/parameters.hpp"
#include "aippms/core/pomdp.hpp"
#include "aippms/core/version.hpp"

#define AIPPMS_STRINGIFY_INNER(x) #x
#define AIPPMS_STRINGIFY(x) AIPPMS_STRINGIFY_INNER(x)
// Host and plugins must agree on the framework version, the compiler, the C++ standard and Eigen's
// alignment, or objects crossing the boundary would not mean the same thing. The revision counts changes
// of the plugin-facing headers within one minor version: 0.6.0 was 0.6 (FieldProblem with every optional
// function in it); 0.6.1's opt-in problem interfaces are r2; 0.6.2's are r3 (Capabilities and
// Requirements gained enumerable and history_knowledge, the history searches' settings max_cpu_ms);
// 0.6.3's are r4 (rollout policies and DefaultPolicy may keep a RolloutMemory of the history).
#define AIPPMS_ABI_REVISION 4
#define AIPPMS_ABI_TAG                                                                                 \
  "aippms-" AIPPMS_STRINGIFY(AIPPMS_VERSION_MAJOR) "." AIPPMS_STRINGIFY(AIPPMS_VERSION_MINOR) "r"  \
  AIPPMS_STRINGIFY(AIPPMS_ABI_REVISION) "|" \
  BOOST_COMPILER "|cxx" AIPPMS_STRINGIFY(__cplusplus) "|eigen" AIPPMS_STRINGIFY(EIGEN_WORLD_VERSION) "." \
  AIPPMS_STRINGIFY(EIGEN_MAJOR_VERSION) "|align" AIPPMS_STRINGIFY(EIGEN_MAX_ALIGN_BYTES)

namespace aippms {

enum class PluginKind { problem, belief, solver, rollout };
AIPPMS_API const char* to_string(PluginKind kind);

// What a solver, a belief model or a rollout policy needs from the problem and the belief, checked
// before a run starts (resolve_configuration), so that an impossible combination is one clear line.
struct Requirements {
  bool field_problem = false;           // an AIPPMS FieldProblem
  bool field_belief = false;            // a belief model that makes FieldBeliefs (gp, discrete)
  bool belief_mdp = false;              // the problem's BeliefMdpModel (belief reward, locations a step reads)
  bool discrete_field = false;          // the problem's DiscreteField (the values each location can hold)
  bool observation_likelihood = false;  // the problem's observation_likelihood (POMCPOW)
  bool observation_model = false;       // an observation likelihood or observation equality (particle filters)
  bool sweep = false;                   // the problem's GridSweep (raster)
  bool rollout = false;                 // solvers: takes a rollout policy (named by its `rollout` parameter)
  bool perfect_information = false;     // the problem's PerfectInformation (clairvoyant, hindsight)
  bool world = false;                   // solvers: plans with the true world, so only planner_model = oracle
  bool latent_field = false;            // the problem's LatentFieldModel (the `latent` belief)
  bool default_policy = false;          // the problem's DefaultPolicy (the `problem` rollout)
  bool enumerable = false;              // the problem's EnumerableModel (the `exact` belief)
};
using SolverRequirements = Requirements;

// What a problem suggests for the planning of a run, given its resolved parameters: settings for any
// other selected component that declares the key (applied unless the user set it), and an episode cap.
struct ProblemSuggestions {
  std::vector<std::pair<std::string, ParamValue>> settings;  // {"max_depth", 10}, {"rollout", "random"}
  std::optional<int> max_steps;                              // the episode cap the problem's horizon implies
};

// What a problem planned by tree search suggests (the classic POMDPs do): the search depth `max_depth`
// (none: no suggestion), the `rollout` policy, the UCB `exploration` constant on the scale of its returns,
// and the episode cap. A problem adds its own settings after these.
inline ProblemSuggestions tree_search_suggestions(std::optional<std::int64_t> max_depth, std::string rollout,
                                                  double exploration, std::optional<int> max_steps) {
  ProblemSuggestions suggestions;
  if (max_depth) suggestions.settings.emplace_back("max_depth", *max_depth);
  suggestions.settings.emplace_back("rollout", std::move(rollout));
  suggestions.settings.emplace_back("exploration", exploration);
  suggestions.max_steps = max_steps;
  return suggestions;
}

// What one planning step of a solver costs, for the estimates made before a run (the beliefs a search
// tree holds at once, a shard's share of a sweep): its simulations and how many steps deep they go.
struct SearchEffort {
  double simulations = 0.0;
  double depth = 1.0;
};

// What a trial loads a belief with, for a belief model's memory estimate: its real readings over the
// episode, and the beliefs a planner's tree holds at once, at most `depth` steps below the root.
struct BeliefLoad {
  double readings = 0.0;
  double tree_beliefs = 1.0;
  double depth = 1.0;
};

class FieldProblem;

struct PluginDescriptor {
  PluginKind kind = PluginKind::problem;
  std::string name;
  std::string summary;
  std::vector<ParamSpec> parameters;
  ProblemCapabilities capabilities;  // problems only
  Requirements requirements;         // solvers, beliefs and rollouts
  bool field_belief = false;         // beliefs only: the model makes FieldBeliefs
  // Problems only, optional: planning settings the problem suggests (see ProblemSuggestions).
  std::function<ProblemSuggestions(const ParamValues&)> suggest;
  // Solvers only, optional: a planning step's effort at these parameters (search/solver_support.hpp sets
  // it from the settings' effort()). Unset: a solver whose planning costs nothing beyond its step.
  std::function<SearchEffort(const ParamValues&)> search_effort;
  // Beliefs only, optional: the bytes one trial's belief (and the planner's tree of them) holds at its
  // peak on `problem` under `load`. Unset: counted as nothing beside the graph and the evaluation.
  std::function<double(const ParamValues&, const FieldProblem& problem, const BeliefLoad& load)> belief_bytes;
  // Exactly the one matching `kind` is set.
  std::function<std::shared_ptr<Problem>(const ParamValues&, std::uint64_t instance_seed)> create_problem;
  std::function<std::shared_ptr<BeliefModel>(const ParamValues&)> create_belief;
  std::function<std::shared_ptr<Solver>(const ParamValues&)> create_solver;
  std::function<std::shared_ptr<RolloutPolicy>(const ParamValues&)> create_rollout;
};

// The fields every descriptor has; the helpers that make a kind's descriptor (core/descriptors.hpp,
// search/solver_support.hpp) start from it.
inline PluginDescriptor descriptor_of(PluginKind kind, std::string name, std::string summary,
                                      std::vector<ParamSpec> parameters, Requirements requirements = {}) {
  PluginDescriptor d;
  d.kind = kind;
  d.name = std::move(name);
  d.summary = std::move(summary);
  d.parameters = std::move(parameters);
  d.requirements = requirements;
  return d;
}

// A loaded plugin: its descriptor and the file it came from (host/registry.hpp loads them).
struct PluginRecord {
  PluginDescriptor descriptor;
  std::filesystem::path file;
};

}  // namespace aippms

// In exactly one source file of a plugin:  AIPPMS_PLUGIN(function) where `function` is
// `aippms::PluginDescriptor function()`. Exports the descriptor factory as the Boost.DLL alias
// `aippms_plugin` and the ABI tag as the data symbol `aippms_abi_tag`.
#define AIPPMS_PLUGIN(function)                                                                   \
  extern "C" __attribute__((visibility("default"))) const char aippms_abi_tag[] = AIPPMS_ABI_TAG; \
  namespace aippms_plugin_entry {                                                                 \
  inline aippms::PluginDescriptor descriptor() { return function(); }                            \
  BOOST_DLL_ALIAS(aippms_plugin_entry::descriptor, aippms_plugin)                                 \
  }
