// The `hindsight` solver and the rover's fast perfect-information action values: with a belief that
// knows the field, hindsight is the clairvoyant optimum (checked against the exhaustive search of
// clairvoyant_test.cpp's kind, here on the problem's own plan, which that test checks); the rover's
// backward DP equals stepping each action and solving the successor with the forward DP.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aippms/configuration.hpp"
#include "aippms/error.hpp"
#include "aippms/field.hpp"
#include "aippms/simulator.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

// Certain of a given field: mean = the field, variance 0, samples = the field (then the problem's
// field_from_sample, an identity on values the world holds).
class KnownFieldBelief final : public FieldBelief {
 public:
  KnownFieldBelief(std::shared_ptr<const FieldProblem> problem, AgentState agent, std::vector<double> field)
      : FieldBelief(std::move(problem), std::move(agent)), field_(std::move(field)) {}
  double mean(int location) const override { return field_[location]; }
  double variance(int) const override { return 0.0; }
  double total_variance() const override { return 0.0; }
  void sample_field(std::span<const int> locations, Rng&, std::span<double> out) const override {
    for (std::size_t i = 0; i < locations.size(); ++i) out[i] = field_[locations[i]];
  }
  std::shared_ptr<const FieldBelief> conditioned(AgentState next_agent, std::span<const Measurement> m) const override {
    std::vector<double> field = field_;
    for (const auto& x : m) field[x.location()] = x.reading;  // ISRS: an entered rock reads 0 (now bad)
    return std::make_shared<KnownFieldBelief>(problem_pointer(), std::move(next_agent), std::move(field));
  }

 private:
  std::vector<double> field_;
};

std::unique_ptr<Planner> hindsight(const std::shared_ptr<const FieldProblem>& problem,
                                   const std::vector<std::string>& settings = {}, std::uint64_t seed = 5) {
  return make_solver(test::component("hindsight", settings))->planner({problem, nullptr, nullptr, seed});
}

// Plays an episode on `world` with a belief that knows it; returns the total reward.
double known_field_episode(const std::shared_ptr<const FieldProblem>& problem, FieldState world) {
  auto planner = hindsight(problem, {"samples=1"});
  std::shared_ptr<const Belief> belief = std::make_shared<KnownFieldBelief>(problem, world.agent, world.field);
  auto observation = problem->make_observation();
  Rng rng(1);
  double total = 0.0;
  while (!problem->is_terminal(world)) {
    const Action a = planner->plan(*belief, nullptr).action;
    total += problem->step(world, a, rng, *observation);
    // A known field learns only from exact readings (a drill, an entered rock); noisy ones would move it.
    auto& o = as_field_observation(*observation);
    std::erase_if(o.measurements, [](const Measurement& m) { return m.noise.kind != NoiseKind::exact; });
    belief = belief->update(a, o, rng);
  }
  return total;
}

FieldState world_of(const FieldProblem& problem, std::uint64_t seed) {
  Rng rng(seed);
  return as_field_state(*problem.initial_state(rng));
}

TEST(Hindsight, WithAKnownFieldItCollectsThePerfectInformationOptimum) {
  for (const std::string budget : {"budget=12", "budget=20", "budget=30"}) {
    const auto problem = test::make_field_problem("rover", {"size=5", budget});
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const FieldState world = world_of(*problem, seed);
      const auto plan = problem->perfect_information_plan(world);
      ASSERT_TRUE(plan && plan->exact());
      EXPECT_DOUBLE_EQ(known_field_episode(problem, world), plan->value) << budget << " seed " << seed;
    }
  }
  for (std::uint64_t instance = 1; instance <= 3; ++instance) {
    const auto problem =
        test::make_field_problem("isrs", {"size=6", "rocks=5", "beacons=2", "budget=24"}, instance);
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const FieldState world = world_of(*problem, seed);
      const auto plan = problem->perfect_information_plan(world);
      ASSERT_TRUE(plan);
      EXPECT_DOUBLE_EQ(known_field_episode(problem, world), plan->value) << "instance " << instance << " seed " << seed;
    }
  }
}

TEST(Hindsight, RoverActionValuesEqualSteppingAndSolvingEachSuccessor) {
  for (const std::string budget : {"budget=9", "budget=16", "budget=40"}) {
    const auto problem = test::make_field_problem("rover", {"size=5", budget});
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      FieldState world = world_of(*problem, seed);
      Rng rng(seed);
      auto observation = problem->make_observation();
      std::vector<Action> actions;
      // Along a random walk, so that the drilled set and the spent cost vary.
      for (int step = 0; step < 6 && !problem->is_terminal(world); ++step) {
        problem->actions(world, actions);
        std::vector<PerfectInformationValue> fast, slow;
        ASSERT_TRUE(problem->perfect_information_action_values(world, actions, fast));
        ASSERT_TRUE(problem->Problem::perfect_information_action_values(world, actions, slow));
        ASSERT_EQ(fast.size(), actions.size());
        for (std::size_t i = 0; i < actions.size(); ++i)
          EXPECT_DOUBLE_EQ(fast[i].value, slow[i].value)
              << budget << " seed " << seed << " step " << step << " action " << problem->action_name(actions[i]);
        problem->step(world, actions[rng.below(actions.size())], rng, *observation);
      }
    }
  }
}

TEST(Hindsight, NeverReadsTheWorldAndIsReproducible) {
  const RunConfiguration config = test::configure("rover", "gp", "hindsight", {"size=5", "budget=20", "samples=4"});
  const auto problem = std::dynamic_pointer_cast<const FieldProblem>(make_problem(config.problem, 0));
  const auto model = make_belief_model(config.belief);
  Rng belief_rng(2);
  const auto belief = model->initial_belief(problem, belief_rng);
  const FieldState world = world_of(*problem, 3);
  auto a = make_solver(config.solver)->planner({problem, model, nullptr, 9});
  auto b = make_solver(config.solver)->planner({problem, model, nullptr, 9});
  const Plan with_world = a->plan(*belief, &world);
  const Plan without = b->plan(*belief, nullptr);
  EXPECT_EQ(with_world.action, without.action);
  EXPECT_EQ(with_world.statistics.iterations, 4);
}

// With a CPU-time budget it draws batches of `samples` worlds until the step has used that much CPU.
TEST(Hindsight, AnyCpuTimeBudgetBuysWholeBatchesOfWorlds) {
  const RunConfiguration config =
      test::configure("rover", "gp", "hindsight", {"budget=60", "samples=3", "max_time_ms=20"});
  const auto problem = std::dynamic_pointer_cast<const FieldProblem>(make_problem(config.problem, 0));
  const auto model = make_belief_model(config.belief);
  Rng belief_rng(2);
  const auto belief = model->initial_belief(problem, belief_rng);
  auto planner = make_solver(config.solver)->planner({problem, model, nullptr, 9});
  const Plan plan = planner->plan(*belief, nullptr);
  // One world on 10 x 10 takes well under 20 ms of CPU, so more than one batch runs, in whole batches.
  EXPECT_GT(plan.statistics.iterations, 3);
  EXPECT_EQ(plan.statistics.iterations % 3, 0);
  double cpu = 0.0;
  for (const auto& [key, value] : plan.statistics.values)
    if (key == "cpu_ms") cpu = value;
  EXPECT_GE(cpu, 20.0);
}

TEST(Hindsight, IsRefusedWhereTheProblemHasNoPerfectInformationPlan) {
  try {
    test::configure("tiger", "particles", "hindsight");
    FAIL() << "hindsight on tiger must be refused";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot run on problem 'tiger'"), std::string::npos) << e.what();
  }
}

// Sampled drills read a sample type, and readings that are equal as numbers are equal as doubles.
TEST(Hindsight, RoverSnapsSampledValuesAndCanonicalisesReadings) {
  const auto problem = test::make_field_problem("rover", {"size=4", "sigma_s=0.5"});
  std::vector<double> values{-0.7, 0.04, 0.06, 0.449, 0.451, 0.86, 3.0};
  std::vector<int> locations(values.size(), 0);
  problem->field_from_sample(locations, values);
  EXPECT_EQ(values, (std::vector<double>{0.0, 0.0, 0.1, 0.4, 0.5, 0.9, 0.9}));
  Rng rng(4);
  auto observation = problem->make_observation();
  for (int i = 0; i < 200; ++i) {
    FieldState world = world_of(*problem, 1 + i % 5);
    std::vector<Action> actions;
    problem->actions(world, actions);
    problem->step(world, actions.front(), rng, *observation);
    const double reading = as_field_observation(*observation).measurements.at(0).reading;
    // The world's values and the rounded noise are multiples of 0.1, so the reading is one too.
    EXPECT_EQ(reading, std::round(reading * 10.0) / 10.0) << fmt::format("{:.17g}", reading);
  }
}

}  // namespace
}  // namespace aippms
