// What solver plugins share (aippms/search/solver_support.hpp): the descriptor and its Solver, the context
// checks, and the world batches of hindsight and rollout_lookahead.
#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <string>

#include "aippms/core/error.hpp"
#include "aippms/search/solver_support.hpp"
#include "aippms/core/stop.hpp"
#include "support/field_fixture.hpp"
#include "support/tiger.hpp"
#include "support/usage_error.hpp"

namespace {

using namespace aippms;

// A planner that only says what it was made with: its action is the setting plus the seed.
class EchoPlanner final : public Planner {
 public:
  EchoPlanner(long setting, std::uint64_t seed) : action_(static_cast<Action>(setting + static_cast<long>(seed))) {}
  Plan plan(const Belief&, const State*) override {
    Plan p;
    p.action = action_;
    return p;
  }

 private:
  Action action_;
};

struct EchoSettings {
  long setting = 0;
};

PluginDescriptor echo_descriptor() {
  return solver_descriptor(
      "echo", "a test", {ParamSpec::integer("setting", 3, "added to the seed")}, Requirements{.world = true},
      [](const ParamValues& values) { return EchoSettings{.setting = values.integer("setting")}; },
      [](const EchoSettings& settings, const PlanningContext& context) {
        require_problem("echo", context);
        return std::make_unique<EchoPlanner>(settings.setting, context.seed);
      });
}

TEST(SolverSupport, TheDescriptorSaysWhatItWasGiven) {
  const PluginDescriptor d = echo_descriptor();
  EXPECT_EQ(d.kind, PluginKind::solver);
  EXPECT_EQ(d.name, "echo");
  EXPECT_EQ(d.summary, "a test");
  ASSERT_EQ(d.parameters.size(), 1u);
  EXPECT_EQ(d.parameters[0].name, "setting");
  EXPECT_TRUE(d.requirements.world);
  EXPECT_FALSE(d.requirements.rollout);
  EXPECT_TRUE(d.create_solver);
}

TEST(SolverSupport, EachPlannerIsMadeFromTheSettingsAndTheContext) {
  const PluginDescriptor d = echo_descriptor();
  ParamValues values(d.parameters);
  values.set("setting", std::int64_t{40});
  const auto solver = d.create_solver(values);
  const auto tiger = std::make_shared<test::TigerProblem>();
  const test::TigerBelief belief;
  PlanningContext context;
  context.problem = tiger;
  for (std::uint64_t seed : {0u, 2u}) {
    context.seed = seed;
    EXPECT_EQ(solver->planner(context)->plan(belief, nullptr).action, static_cast<Action>(40 + seed));
  }
  EXPECT_EQ(test::usage_error_of([&] { solver->planner(PlanningContext{}); }), "echo: no problem given");
}

TEST(SolverSupport, TheContextChecksNameTheSolver) {
  PlanningContext none;
  EXPECT_EQ(test::usage_error_of([&] { require_problem("x", none); }), "x: no problem given");
  EXPECT_EQ(test::usage_error_of([&] { require_field_problem("x", none); }),
            "x: it plans on a field problem (location graph + hidden field)");
  PlanningContext tiger;
  tiger.problem = std::make_shared<test::TigerProblem>();
  EXPECT_EQ(require_problem("x", tiger).get(), tiger.problem.get());
  EXPECT_EQ(test::usage_error_of([&] { require_field_problem("x", tiger); }),
            "x: it plans on a field problem (location graph + hidden field)");
  PlanningContext field;
  field.problem = std::make_shared<test::FixtureProblem>();
  EXPECT_EQ(require_field_problem("x", field).get(), field.problem.get());
}

TEST(SolverSupport, WorldBatchesComeFromSamplesAndMaxTime) {
  const ParamSpec time = batch_time_parameter();
  EXPECT_EQ(time.name, "max_time_ms");
  EXPECT_EQ(std::get<double>(time.default_value), 0.0);
  EXPECT_EQ(time.min, 0.0);
  ParamValues values({ParamSpec::integer("samples", 16, ""), time});
  values.set("samples", std::int64_t{5});
  values.set("max_time_ms", 2.5);
  const WorldBatches b = world_batches_from(values);
  EXPECT_EQ(b.samples, 5);
  EXPECT_EQ(b.max_time_ms, 2.5);
}

TEST(SolverSupport, WithoutATimeLimitOneBatchIsDrawn) {
  long draws = 0;
  EXPECT_EQ(draw_world_batches(WorldBatches{.samples = 7, .max_time_ms = 0.0}, PlanningClock{}, [&] { ++draws; }), 7);
  EXPECT_EQ(draws, 7);
}

TEST(SolverSupport, ATimeLimitDrawsWholeBatchesUntilTheCpuTimeIsSpent) {
  // Each draw burns CPU, so that 3 ms take several batches of 4.
  volatile double sink = 0.0;
  const PlanningClock clock;
  const long worlds = draw_world_batches(WorldBatches{.samples = 4, .max_time_ms = 3.0}, clock, [&] {
    for (int i = 0; i < 20000; ++i) sink = sink + 1e-9 * i;
  });
  EXPECT_GE(clock.cpu_ms(), 3.0);
  EXPECT_GT(worlds, 4);
  EXPECT_EQ(worlds % 4, 0) << worlds;
}

TEST(SolverSupport, AStopRequestEndsTheBatches) {
  request_stop();
  long draws = 0;
  EXPECT_EQ(draw_world_batches(WorldBatches{.samples = 7, .max_time_ms = 1000.0}, PlanningClock{}, [&] { ++draws; }), 0);
  clear_stop();
  EXPECT_EQ(draws, 0);
}

}  // namespace
