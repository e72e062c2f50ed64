// `posterior_rollout`: a one-step lookahead over rollouts of posterior sampling, an honest non-myopic
// planner that values information.
//
// At each step it draws `samples` worlds w from the belief. In each, every feasible action a is stepped
// (its reward and its observation o in w), the belief is updated with (a, o), a second world w' is drawn
// from that posterior, and the perfect-information plan of w' (Problem::perfect_information_plan at
// PlanEffort::fast) is replayed in w to the end of the episode. Q(a) is the mean return, the rewards
// after the first discounted by `time_discount` per step (so that of two actions whose plans collect the
// same the sooner wins, and the agent does not dither while the budget is slack); the highest Q wins,
// ties to the earliest feasible action. All actions share each world and its random stream.
//
// Why this and not hindsight: hindsight scores a continuation that knows the world, so sensing is worth
// nothing to it. Here the continuation is what an agent that acts on its posterior could do (follow the
// best plan of a world it believes possible), so an action that sharpens the posterior makes the
// replayed plan fit w better, and a measurement earns what it is worth to that agent. The agent itself
// replans at every step, so it adapts where the rollouts' plans do not. With worlds from the exact
// posterior (the discrete belief on ISRS, whose rocks are independent) this is a policy-improvement step
// over that continuation, and more worlds only make the choice more accurate.
//
// It never reads the true world. Compute: `samples` worlds per step (the primary budget); with
// `max_time_ms` > 0 more batches while the step's CPU time is below that. Statistics: iterations = worlds
// drawn; planner_values: cpu_ms, q_best (the chosen action's Q).
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aippms/error.hpp"
#include "aippms/plugin.hpp"
#include "aippms/solver_support.hpp"

namespace {

using namespace aippms;

struct Settings {
  WorldBatches worlds;  // samples, max_time_ms
  double time_discount = 0.995;
};

class PosteriorRolloutPlanner final : public Planner {
 public:
  PosteriorRolloutPlanner(Settings settings, std::shared_ptr<const Problem> problem, std::uint64_t seed)
      : settings_(settings), problem_(std::move(problem)), observation_(problem_->make_observation()), rng_(seed) {}

  Plan plan(const Belief& belief, const State* /*world: never read, see the header*/) override {
    const auto started = std::chrono::steady_clock::now();
    const double cpu_started = thread_cpu_ms();
    if (belief.is_terminal())
      throw Error("posterior_rollout: called on a terminal belief (no feasible action remains)");
    belief.actions(actions_);
    if (actions_.empty()) throw Error("posterior_rollout: no feasible action at the belief");
    sum_.assign(actions_.size(), 0.0);
    const long worlds = draw_world_batches(settings_.worlds, cpu_started, [&] {
      const std::unique_ptr<State> world = belief.sample(rng_);
      const std::uint64_t stream = rng_.next();
      for (std::size_t i = 0; i < actions_.size(); ++i) {
        Rng rng(stream);
        sum_[i] += rollout_return(belief, *world, actions_[i], rng);
      }
    });
    const double n = static_cast<double>(std::max(worlds, 1L));
    std::size_t best = 0;
    for (std::size_t i = 1; i < actions_.size(); ++i)
      if (sum_[i] > sum_[best] + 1e-9 * n) best = i;
    Plan result;
    result.action = actions_[best];
    result.statistics.iterations = std::max(worlds, 1L);
    result.statistics.values = {{"cpu_ms", thread_cpu_ms() - cpu_started}, {"q_best", sum_[best] / n}};
    result.statistics.wall_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
    return result;
  }

 private:
  // The return of `action` in a copy of `world`, then of the plan of a world drawn from the posterior.
  double rollout_return(const Belief& belief, const State& world, Action action, Rng& rng) {
    const std::unique_ptr<State> state = world.clone();
    double total = problem_->step(*state, action, rng, *observation_);
    if (problem_->is_terminal(*state)) return total;
    const auto posterior = belief.update(action, *observation_, rng);
    const std::unique_ptr<State> believed = posterior->sample(rng);
    const auto plan = problem_->perfect_information_plan(*believed, PlanEffort::fast);
    if (!plan)
      throw UsageError(fmt::format("posterior_rollout: problem '{}' has no perfect-information plan to plan with",
                                   problem_->name()));
    const double per_step = problem_->discount() * settings_.time_discount;
    double discount = 1.0;
    for (const Action next : plan->actions) {
      if (problem_->is_terminal(*state)) break;
      discount *= per_step;
      total += discount * problem_->step(*state, next, rng, *observation_);
    }
    return total;
  }

  Settings settings_;
  std::shared_ptr<const Problem> problem_;
  std::unique_ptr<Observation> observation_;
  Rng rng_;
  std::vector<Action> actions_;
  std::vector<double> sum_;
};

Settings settings_from(const ParamValues& values) {
  return Settings{.worlds = world_batches_from(values), .time_discount = values.real("time_discount")};
}

std::unique_ptr<Planner> make_planner(const Settings& settings, const PlanningContext& context) {
  return std::make_unique<PosteriorRolloutPlanner>(settings, require_problem("posterior_rollout", context),
                                                   context.seed);
}

PluginDescriptor describe() {
  const std::vector<ParamSpec> parameters = {
      ParamSpec::integer("samples", 64, "worlds drawn from the belief per planning step (the primary budget)")
          .at_least(1)
          .at_most(1000000),
      batch_time_parameter(),
      ParamSpec::real("time_discount", 0.995,
                      "the rollouts' own discount per step, on top of the problem's: of two actions whose plans "
                      "collect the same, the one that collects sooner wins (1 = none)")
          .at_least(0.0)
          .at_most(1.0),
  };
  return solver_descriptor("posterior_rollout",
                           "one-step lookahead over rollouts of posterior sampling: each action, then the "
                           "perfect-information plan of a world drawn from the posterior, replayed in worlds drawn "
                           "from the belief (honest: never reads the true world)",
                           parameters, Requirements{.perfect_information = true}, settings_from, make_planner);
}

}  // namespace

AIPPMS_PLUGIN(describe)
