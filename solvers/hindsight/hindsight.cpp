// `hindsight`: hindsight optimisation (determinisation) on the belief, an honest non-myopic planner.
//
// At each step it draws `samples` worlds from the belief (FieldBelief::sample: a joint field sample
// mapped onto the problem's values by field_from_sample), and scores every feasible action a by
//   Q(a) = mean over the sampled worlds w of [ r_w(a) + V*_w(after a) ],
// V*_w the perfect-information value of the world w from the state a leads to, as the problem computes
// it (PerfectInformation::perfect_information_action_values: the rover's exact DP over drill sites, ISRS's best
// tour through good rocks). So it plans to the end of the budget in every sampled world, not a few steps.
// It picks the action with the highest Q + slack_weight x (mean slack: the budget the best continuation
// leaves unused), ties to the earliest feasible action. With `information_weight` > 0 the actions
// whose value is information (BeliefMdpModel::expected_reward gives none: moves, sensing) also earn
// information_weight times the problem's belief reward after one reading drawn from the belief (what MCTS-DPW
// maximises), a term hindsight alone never values (in a known world there is nothing to learn).
// It never reads the true world: `world` is ignored even when the run is an oracle run.
//
// Compute: `samples` worlds per step (the primary budget, so results do not depend on speed); with
// `max_time_ms` > 0 it keeps drawing worlds, in batches of `samples`, while the step's CPU time is
// under that (at least one batch), so more time buys more worlds. Statistics: iterations = worlds
// drawn; planner_values: cpu_ms (this thread's CPU time for the step), q_best (the chosen action's Q).
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/settings_schema.hpp"
#include "aippms/search/solver_support.hpp"

namespace {

using namespace aippms;

struct Settings {
  WorldBatches worlds{.samples = 16};  // max_time_ms 0: one batch of `samples` worlds
  double information_weight = 0.0;
  double slack_weight = 0.01;
};

class HindsightPlanner final : public Planner {
 public:
  HindsightPlanner(Settings settings, std::shared_ptr<const FieldProblem> problem, std::uint64_t seed)
      : settings_(settings),
        problem_(std::move(problem)),
        perfect_(require_problem_interface<PerfectInformation>(*problem_, "hindsight")),
        mdp_(require_problem_interface<BeliefMdpModel>(*problem_, "hindsight")),
        rng_(seed) {}

  Plan plan(const Belief& belief, const State* /*world: never read, see the header*/) override {
    const PlanningClock clock;
    const FieldBelief& b = as_field_belief(belief);
    require_feasible_actions("hindsight", b, actions_);
    sum_.assign(actions_.size(), 0.0);
    slack_.assign(actions_.size(), 0.0);
    const long worlds = draw_world_batches(settings_.worlds, clock, [&] {
      const std::unique_ptr<State> world = b.sample(rng_);
      if (!perfect_.perfect_information_action_values(*world, actions_, values_))
        throw UsageError(fmt::format("hindsight: problem '{}' has no perfect-information plan to plan with",
                                     problem_->name()));
      for (std::size_t i = 0; i < actions_.size(); ++i) {
        sum_[i] += values_[i].value;
        slack_[i] += values_[i].slack;
      }
    });
    std::vector<double> q(actions_.size());
    for (std::size_t i = 0; i < actions_.size(); ++i) q[i] = sum_[i] / static_cast<double>(std::max(worlds, 1L));
    if (settings_.information_weight > 0.0) add_information(b, q);
    // The score: Q plus slack_weight x the mean slack, so that of two actions promising about the same
    // reward the one that wastes less budget wins (without it, sampling noise between near-equal Q
    // values makes the agent wait and step back and forth).
    std::size_t best = 0;
    std::vector<double> score(actions_.size());
    for (std::size_t i = 0; i < actions_.size(); ++i)
      score[i] = q[i] + settings_.slack_weight * slack_[i] / static_cast<double>(std::max(worlds, 1L));
    for (std::size_t i = 1; i < actions_.size(); ++i)
      if (score[i] > score[best] + 1e-12) best = i;
    return world_batches_plan(actions_[best], worlds, clock, {{"q_best", q[best]}});
  }

 private:
  // information_weight x the belief reward of one simulated reading, for the actions that collect no reward.
  void add_information(const FieldBelief& b, std::vector<double>& q) {
    auto observation = problem_->make_observation();
    for (std::size_t i = 0; i < actions_.size(); ++i) {
      if (mdp_.expected_reward(b, actions_[i])) continue;
      std::unique_ptr<State> world = b.sample(rng_);
      problem_->step(*world, actions_[i], rng_, *observation);
      const auto after = b.update(actions_[i], *observation, rng_);
      q[i] += settings_.information_weight * mdp_.belief_reward(b, actions_[i], as_field_belief(*after));
    }
  }

  Settings settings_;
  std::shared_ptr<const FieldProblem> problem_;
  const PerfectInformation& perfect_;
  const BeliefMdpModel& mdp_;
  Rng rng_;
  std::vector<Action> actions_;
  std::vector<PerfectInformationValue> values_;
  std::vector<double> sum_, slack_;
};

// The parameters, each bound to its field of Settings (core/settings_schema.hpp).
void bind_parameters(SettingsSchema<Settings>& s) {
  bind_world_batches(s, &Settings::worlds);
  s.bind("information_weight", &Settings::information_weight,
         "weight of the problem's belief reward (after one simulated reading) added to actions that "
         "collect no reward (moves, sensing); 0 = pure hindsight")
      .at_least(0.0);
  s.bind("slack_weight", &Settings::slack_weight,
         "weight of the mean slack (budget the best continuation leaves unused) added to Q")
      .at_least(0.0);
}

PluginDescriptor describe() {
  return planner_descriptor<HindsightPlanner>(
      "hindsight",
      "hindsight optimisation: the action best on average over worlds sampled from the belief, "
      "each solved to the end of the budget with the problem's perfect-information plan "
      "(honest: never reads the true world)",
      bind_parameters,
      Requirements{.field_problem = true, .field_belief = true, .belief_mdp = true, .perfect_information = true});
}

}  // namespace

AIPPMS_PLUGIN(describe)
