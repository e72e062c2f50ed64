// `posterior_rollout`: a one-step lookahead over rollouts of posterior sampling, an honest non-myopic
// planner that values information.
//
// At each step it draws `samples` worlds w from the belief. In each, every feasible action a is stepped
// (its reward and its observation o in w), the belief is updated with (a, o), a second world w' is drawn
// from that posterior, and the perfect-information plan of w' (PerfectInformation::perfect_information_plan at
// PlanEffort::fast) is replayed in w to the end of the episode. Q(a) is the mean return, the rewards
// after the first discounted by `time_discount` per step (so that of two actions whose plans collect the
// same the sooner wins, and the agent does not dither while the budget is slack); the highest Q wins,
// ties to the earliest feasible action. All actions share each world and its random stream.
//
// On a field problem that is also a BeliefMdpModel and a DiscreteField (it says which locations an action
// reads and which values they hold), with a belief that holds per-location probabilities (`discrete`), the
// continuation may also read (`readings`, see reading_continuation): before a reward its plan counts on but its belief
// doubts, it takes the most telling reading feasible where it stands and replans if the posterior now
// disagrees. A plan that only walks makes every state that still needs a reading look worse than it is.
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
  WorldBatches worlds{.samples = 64};  // max_time_ms 0: one batch of `samples` worlds
  double time_discount = 0.995;
  int readings = 4;                 // readings the continuation may take (field problems, see below)
  double reading_confidence = 0.9;  // it reads before a reward whose value its belief holds below this
  double reading_ratio = 2.0;       // ... with the action whose likelihood ratio for that value is largest, if >= this
};

class PosteriorRolloutPlanner final : public Planner {
 public:
  PosteriorRolloutPlanner(Settings settings, std::shared_ptr<const Problem> problem, std::uint64_t seed)
      : settings_(settings),
        problem_(std::move(problem)),
        perfect_(require_problem_interface<PerfectInformation>(*problem_, "posterior_rollout")),
        observation_(problem_->make_observation()),
        rng_(seed) {
    if (field_problem_) {
      mdp_ = problem_interface<BeliefMdpModel>(*field_problem_);
      values_ = problem_interface<DiscreteField>(*field_problem_);
    }
  }

  Plan plan(const Belief& belief, const State* /*world: never read, see the header*/) override {
    const PlanningClock clock;
    require_feasible_actions("posterior_rollout", belief, actions_);
    sum_.assign(actions_.size(), 0.0);
    const long worlds = draw_world_batches(settings_.worlds, clock, [&] {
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
    return world_batches_plan(actions_[best], worlds, clock, {{"q_best", sum_[best] / n}});
  }

 private:
  // The return of `action` in a copy of `world`, then of the plan of a world drawn from the posterior.
  double rollout_return(const Belief& belief, const State& world, Action action, Rng& rng) {
    const std::unique_ptr<State> state = world.clone();
    double total = problem_->step(*state, action, rng, *observation_);
    if (problem_->is_terminal(*state)) return total;
    const auto posterior = belief.update(action, *observation_, rng);
    if (settings_.readings > 0 && mdp_ && values_) {
      const auto* field_belief = dynamic_cast<const FieldBelief*>(posterior.get());
      if (field_belief && !field_belief->probabilities(field_belief->agent().location).empty())
        return total + reading_continuation(std::static_pointer_cast<const FieldBelief>(posterior),
                                            as_field_state(*state), rng);
    }
    const std::unique_ptr<State> believed = posterior->sample(rng);
    const auto plan = perfect_.perfect_information_plan(*believed, PlanEffort::fast);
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

  // The continuation that may read (`readings` > 0, a field problem and a belief with per-location
  // probabilities): it follows the plan of a world w' drawn from its belief, but before a step where
  // that plan collects a reward at a location whose w' value the belief holds with probability below
  // `reading_confidence`, it takes the most telling reading of that location feasible where it stands
  // (likelihood ratio between the location's values at least `reading_ratio`, judged on w' so that the
  // choice never sees w), conditions on what `state` shows, and draws a world from the posterior: if it
  // holds the same value there the plan goes on, else the agent replans in that world. At most
  // `readings` readings per rollout; a plan whose w' holds no reward takes none. The discounted return
  // from `state` on.
  double reading_continuation(std::shared_ptr<const FieldBelief> belief, FieldState& state, Rng& rng) {
    const FieldProblem& problem = *field_problem_;
    const double per_step = problem.discount() * settings_.time_discount;
    double discount = 1.0, total = 0.0;
    int readings_left = settings_.readings;
    std::vector<Measurement> pending;  // what the steps since the last reading showed
    std::unique_ptr<State> believed;  // w', drawn from `belief`
    while (!problem.is_terminal(state)) {
      if (!believed) believed = belief->sample(rng);
      FieldState& imagined = as_field_state(*believed);
      const auto plan = perfect_.perfect_information_plan(imagined, PlanEffort::fast);
      if (!plan) throw UsageError(fmt::format("posterior_rollout: problem '{}' has no perfect-information plan",
                                              problem.name()));
      if (plan->actions.empty()) break;
      // Where, and from which step on, the plan expects its next reward in w'.
      const std::size_t length = plan->actions.size();
      reward_location_.assign(length, -1);
      {
        FieldState replay = imagined;
        Rng replay_rng(rng.next());
        for (std::size_t i = 0; i < length && !problem.is_terminal(replay); ++i) {
          mdp_->observed_locations(replay.agent, plan->actions[i], locations_);
          if (problem.step(replay, plan->actions[i], replay_rng, *observation_) > 0.0 && !locations_.empty())
            reward_location_[i] = locations_.front();
        }
        for (std::size_t i = length; i-- > 1;)
          if (reward_location_[i - 1] < 0) reward_location_[i - 1] = reward_location_[i];
      }
      std::unique_ptr<State> next_believed;
      std::size_t i = 0;
      while (i < length && !next_believed && !problem.is_terminal(state)) {
        const int target = reward_location_[i];
        Action action = plan->actions[i];
        bool reads = false;
        if (readings_left > 0 && target >= 0 &&
            belief_of_value(*belief, target, imagined.field[target]) < settings_.reading_confidence) {
          const Action reading = most_telling_reading(imagined, state.agent, target, action);
          if (reading != no_action) {
            action = reading;
            --readings_left;
            reads = true;
          }
        }
        discount *= per_step;
        total += discount * problem.step(state, action, rng, *observation_);
        const FieldObservation& seen = as_field_observation(*observation_);
        pending.insert(pending.end(), seen.measurements.begin(), seen.measurements.end());
        if (!reads) {
          problem.step(imagined, action, rng, *observation_);  // keeps w' where the agent is
          ++i;
          continue;
        }
        // After a reading, a world from the posterior. If it agrees with w' at the location read for, the
        // plan stays (replanning is what a reading costs: requiring agreement on every reward the plan
        // counts on doubled the CPU time with 25 rocks and collected no more; docs/results.md).
        belief = belief->conditioned(state.agent, pending);
        pending.clear();
        std::unique_ptr<State> drawn = belief->sample(rng);
        const FieldState& fresh = as_field_state(*drawn);
        if (std::abs(fresh.field[target] - imagined.field[target]) <= 1e-9)
          imagined.agent = state.agent;
        else
          next_believed = std::move(drawn);
      }
      // A plan runs to the end of the episode; one that stops short ends the rollout there, as without
      // readings (replanning then could loop forever on a problem with free actions).
      if (problem.is_terminal(state) || !next_believed) break;
      believed = std::move(next_believed);
    }
    return total;
  }

  // The belief's probability that `location` holds `value` (one of the problem's values there).
  double belief_of_value(const FieldBelief& belief, int location, double value) const {
    const std::span<const double> probabilities = belief.probabilities(location);
    const std::span<const double> support = values_->value_support(location);
    for (std::size_t v = 0; v < support.size() && v < probabilities.size(); ++v)
      if (std::abs(support[v] - value) <= 1e-9) return probabilities[v];
    return 0.0;
  }

  // The feasible action other than `planned` that reads `target` with the largest likelihood ratio
  // between the target's values (at least reading_ratio) and collects nothing in w', or no_action.
  Action most_telling_reading(const FieldState& imagined, const AgentState& agent, int target, Action planned) {
    const FieldProblem& problem = *field_problem_;
    const std::span<const double> support = values_->value_support(target);
    problem.feasible_actions(agent, candidates_);
    Action best = no_action;
    double best_ratio = settings_.reading_ratio;
    for (const Action a : candidates_) {
      if (a == planned) continue;
      mdp_->observed_locations(agent, a, locations_);
      if (std::find(locations_.begin(), locations_.end(), target) == locations_.end()) continue;
      FieldState probe = imagined;
      probe.agent = agent;
      Rng probe_rng(0);
      if (problem.step(probe, a, probe_rng, *observation_) > 0.0) continue;
      for (const Measurement& m : as_field_observation(*observation_).measurements) {
        if (m.terms.size() != 1 || m.location() != target) continue;
        double most = 0.0, least = 1e300;
        for (const double v : support) {
          const double likelihood = problem.reading_likelihood(m, v);
          most = std::max(most, likelihood);
          least = std::min(least, likelihood);
        }
        const double ratio = most / std::max(least, 1e-300);
        if (ratio > best_ratio) {
          best_ratio = ratio;
          best = a;
        }
      }
    }
    return best;
  }

  Settings settings_;
  std::shared_ptr<const Problem> problem_;
  const PerfectInformation& perfect_;
  std::unique_ptr<Observation> observation_;
  Rng rng_;
  std::shared_ptr<const FieldProblem> field_problem_ = std::dynamic_pointer_cast<const FieldProblem>(problem_);
  const BeliefMdpModel* mdp_ = nullptr;    // both set: the continuation may read (see the top of this file)
  const DiscreteField* values_ = nullptr;
  std::vector<Action> actions_, candidates_;
  std::vector<double> sum_;
  std::vector<int> locations_, reward_location_;
};

// The parameters, each bound to its field of Settings (core/settings_schema.hpp).
void bind_parameters(SettingsSchema<Settings>& s) {
  bind_world_batches(s, &Settings::worlds);
  s.bind("time_discount", &Settings::time_discount,
         "the rollouts' own discount per step, on top of the problem's: of two actions whose plans "
         "collect the same, the one that collects sooner wins (1 = none)")
      .at_least(0.0)
      .at_most(1.0);
  s.bind("readings", &Settings::readings,
         "readings the continuation may take per rollout before the rewards its plan counts on "
         "(field problems with a per-location belief such as `discrete`; 0 = it never reads)")
      .at_least(0)
      .at_most(1000);
  s.bind_probability("reading_confidence", &Settings::reading_confidence,
                     "the continuation reads before a reward whose value the belief holds with less than this");
  s.bind("reading_ratio", &Settings::reading_ratio,
         "a reading it takes must tell the location's values apart by at least this likelihood ratio")
      .at_least(1.0);
}

PluginDescriptor describe() {
  return planner_descriptor<PosteriorRolloutPlanner>(
      "posterior_rollout",
      "one-step lookahead over rollouts of posterior sampling: each action, then the "
      "perfect-information plan of a world drawn from the posterior, replayed in worlds drawn "
      "from the belief, with readings before the rewards the belief doubts (honest: never "
      "reads the true world)",
      bind_parameters, Requirements{.perfect_information = true});
}

}  // namespace

AIPPMS_PLUGIN(describe)
