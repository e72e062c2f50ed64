#pragma once
// Playing a whole episode with a planner, as the solver tests do: plan -> step the true world -> update
// the belief, until the belief is terminal or max_steps. Every planned action must be feasible.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <vector>

#include "aippms/core/pomdp.hpp"

namespace aippms::test {

inline bool contains(const std::vector<Action>& actions, Action a) {
  return std::find(actions.begin(), actions.end(), a) != actions.end();
}

struct Episode {
  std::vector<Action> actions;
  std::vector<PlanStatistics> statistics;
  std::shared_ptr<const Belief> final_belief;
  bool terminal = false;
};

struct EpisodeOptions {
  bool world_from_problem = false;  // the true world from problem.initial_state (else sampled from the belief)
  bool oracle = false;              // hand the planner the true world (planner_model = oracle)
  std::function<void(const Belief& belief, const State& world)> after_step;  // extra checks per step
};

inline Episode run_episode(const Problem& problem, std::shared_ptr<const Belief> belief, Planner& planner,
                           std::uint64_t world_seed, int max_steps, const EpisodeOptions& options = {}) {
  Episode episode;
  Rng world_rng(world_seed);
  Rng belief_rng(derive_seed(world_seed, 0, SeedStream::belief));  // the belief's own stream (exact beliefs ignore it)
  auto world = options.world_from_problem ? problem.initial_state(world_rng) : belief->sample(world_rng);
  auto observation = problem.make_observation();
  std::vector<Action> feasible;
  for (int step = 0; step < max_steps && !belief->is_terminal(); ++step) {
    const Plan plan = planner.plan(*belief, options.oracle ? world.get() : nullptr);
    belief->actions(feasible);
    EXPECT_EQ(plan.status, PlanStatus::ok);
    EXPECT_TRUE(contains(feasible, plan.action))
        << "step " << step << ": action " << plan.action << " is not feasible (world seed " << world_seed << ")";
    if (!contains(feasible, plan.action)) break;
    episode.actions.push_back(plan.action);
    episode.statistics.push_back(plan.statistics);
    problem.step(*world, plan.action, world_rng, *observation);
    belief = belief->update(plan.action, *observation, belief_rng);
    if (options.after_step) options.after_step(*belief, *world);
  }
  episode.terminal = belief->is_terminal();
  episode.final_belief = std::move(belief);
  return episode;
}

inline double mean_wall_ms(const Episode& episode) {
  double sum = 0.0;
  for (const auto& s : episode.statistics) sum += s.wall_ms;
  return episode.statistics.empty() ? 0.0 : sum / static_cast<double>(episode.statistics.size());
}

}  // namespace aippms::test
