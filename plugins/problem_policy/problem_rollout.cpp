// `problem`: the rollout policy that follows the problem's own default policy (DefaultPolicy, in
// aippms/core/problem_interfaces.hpp), for POMCP, POMCPOW and DESPOT alike. The problem's policy reads only
// what the agent observes of the state, so a rollout with it is the return of a policy the agent could run:
// DESPOT's lower bound is then a true lower bound, which the `preferred` rollout (the fully observed greedy
// move in a sampled state) does not give. Refused at configuration for a problem without one.
#include <memory>
#include <span>
#include <typeinfo>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"

namespace {

class ProblemRollout final : public aippms::RolloutPolicy {
 public:
  aippms::Action action(const aippms::RolloutInput& input, aippms::Rng& rng) const override {
    const aippms::State& state = aippms::require_sampled_state(
        input, "problem", "asks the problem's default policy", " (pomcp, pomcpow, despot)");
    if (input.problem.is_terminal(state)) return aippms::no_action;
    return policy_of(input.problem).default_action(state, input.memory, rng);
  }
  std::unique_ptr<aippms::RolloutMemory> remember(const aippms::Problem& problem, const aippms::State& state,
                                                  std::span<const aippms::HistoryStep> history) const override {
    return policy_of(problem).remember(state, history);
  }
  void observe(const aippms::Problem& problem, aippms::RolloutMemory& memory, const aippms::State& state,
               aippms::Action action, const aippms::Observation& observation) const override {
    policy_of(problem).observe(memory, state, action, observation);
  }

 private:
  // The problem's DefaultPolicy, remembered per thread: a rollout asks at every step, and a cross-cast
  // between two plugins' types is slow. The type is compared as well as the address, since a later trial's
  // problem may live where an earlier one did.
  static const aippms::DefaultPolicy& policy_of(const aippms::Problem& problem) {
    thread_local const aippms::Problem* cached_problem = nullptr;
    thread_local const std::type_info* cached_type = nullptr;
    thread_local const aippms::DefaultPolicy* cached_policy = nullptr;
    const std::type_info& type = typeid(problem);
    if (&problem != cached_problem || &type != cached_type) {
      cached_policy = &aippms::require_problem_interface<aippms::DefaultPolicy>(problem, "problem");
      cached_problem = &problem;
      cached_type = &type;
    }
    return *cached_policy;
  }
};

aippms::PluginDescriptor describe() {
  return aippms::rollout_descriptor(
      "problem",
      "rollout policy: the problem's own default policy (capability default_policy), which reads only what the "
      "agent observes; needs a sampled state (pomcp, pomcpow, despot)",
      {}, aippms::Requirements{.default_policy = true},
      [](const aippms::ParamValues&) { return std::make_shared<ProblemRollout>(); });
}

}  // namespace

AIPPMS_PLUGIN(describe)
