#pragma once
// What a plugin exports: one descriptor (kind, name, summary, parameter schema, create function),
// returned by a single factory symbol, plus a plain data symbol holding the ABI tag, which the registry
// compares before any plugin code runs.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <boost/config.hpp>
#include <boost/dll/alias.hpp>
#include <Eigen/Core>

#include "aippms/parameters.hpp"
#include "aippms/pomdp.hpp"
#include "aippms/version.hpp"

#define AIPPMS_STRINGIFY_INNER(x) #x
#define AIPPMS_STRINGIFY(x) AIPPMS_STRINGIFY_INNER(x)
// Host and plugins must agree on the framework version, the compiler, the C++ standard and Eigen's
// alignment, or objects crossing the boundary would not mean the same thing.
#define AIPPMS_ABI_TAG                                                                                 \
  "aippms-" AIPPMS_STRINGIFY(AIPPMS_VERSION_MAJOR) "." AIPPMS_STRINGIFY(AIPPMS_VERSION_MINOR) "|" \
  BOOST_COMPILER "|cxx" AIPPMS_STRINGIFY(__cplusplus) "|eigen" AIPPMS_STRINGIFY(EIGEN_WORLD_VERSION) "." \
  AIPPMS_STRINGIFY(EIGEN_MAJOR_VERSION) "|align" AIPPMS_STRINGIFY(EIGEN_MAX_ALIGN_BYTES)

namespace aippms {

enum class PluginKind { problem, belief, solver, rollout };
AIPPMS_API const char* to_string(PluginKind kind);

// Capabilities a solver needs from the problem and the belief, checked before a run starts.
struct SolverRequirements {
  bool field_problem = false;           // an AIPPMS FieldProblem
  bool belief_reward = false;           // the problem's belief-dependent reward (belief MDP)
  bool observation_likelihood = false;  // POMCPOW
  bool sweep = false;                   // raster
  bool rollout = false;                 // takes a rollout policy (named by its `rollout` parameter)
};

struct PluginDescriptor {
  PluginKind kind = PluginKind::problem;
  std::string name;
  std::string summary;
  std::vector<ParamSpec> parameters;
  ProblemCapabilities capabilities;  // problems only
  SolverRequirements requirements;   // solvers only
  // Exactly the one matching `kind` is set.
  std::function<std::shared_ptr<Problem>(const ParamValues&, std::uint64_t instance_seed)> create_problem;
  std::function<std::shared_ptr<BeliefModel>(const ParamValues&)> create_belief;
  std::function<std::shared_ptr<Solver>(const ParamValues&)> create_solver;
  std::function<std::shared_ptr<RolloutPolicy>(const ParamValues&)> create_rollout;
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
