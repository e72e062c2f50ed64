// `uniform`: the solver that plans by picking a uniformly random feasible action of the belief
// (Belief::actions). An out-of-tree solver plugin, written against the installed aippms headers only (it
// links libaippms, the SDK, and nothing of the host).
//
// It is the floor every planner should beat: it uses neither the belief's distribution nor the problem's
// model, only which actions are feasible. It works with any problem and any belief, needs no rollout, never
// reads the true world (even in an oracle run), and has no parameters (its Settings are empty).
// Randomness: one Rng per trial, seeded from PlanningContext::seed (the trial's planner stream), so a trial
// makes the same choices whatever --jobs is; each plan() draws one Rng::uniform_int. Statistics:
// iterations = 1 (one choice), nodes = 0, max_depth = 0, and the call's wall time.
//
// Build it against an installed aippms (CMakeLists.txt next to this file):
//   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=/path/to/aippms/prefix && cmake --build build
// then run, for instance,
//   aippms run --plugin-path build/plugins --problem tiger --solver uniform
#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

#include <aippms/core/error.hpp>
#include <aippms/core/plugin.hpp>
#include <aippms/search/solver_support.hpp>

namespace {

using aippms::Action;

// Nothing to tune: a uniform choice among the feasible actions has no parameter.
struct Settings {};

class UniformPlanner final : public aippms::Planner {
 public:
  explicit UniformPlanner(std::uint64_t seed) : rng_(seed) {}

  aippms::Plan plan(const aippms::Belief& belief, const aippms::State* /*world: never read*/) override {
    const auto started = std::chrono::steady_clock::now();
    belief.actions(feasible_);
    // The run never asks at a terminal belief; a caller that does gets a clear error, not no_action.
    if (feasible_.empty()) throw aippms::Error("uniform: called on a belief with no feasible action");
    aippms::Plan plan;
    plan.action = feasible_[rng_.uniform_int(static_cast<int>(feasible_.size()))];
    plan.statistics.iterations = 1;
    plan.statistics.wall_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
    return plan;
  }

 private:
  aippms::Rng rng_;
  std::vector<Action> feasible_;  // reused between calls
};

aippms::PluginDescriptor describe() {
  return aippms::solver_descriptor(
      "uniform", "a uniformly random feasible action of the belief (a baseline; out-of-tree example)", {},
      /*requirements: none*/ {}, [](const aippms::ParamValues&) { return Settings{}; },
      [](const Settings&, const aippms::PlanningContext& context) -> std::unique_ptr<aippms::Planner> {
        // The problem is not read, but a context without one is a caller's mistake worth naming.
        aippms::require_problem("uniform", context);
        return std::make_unique<UniformPlanner>(context.seed);
      });
}

}  // namespace

AIPPMS_PLUGIN(describe)
