// The `posterior_rollout` solver: with a belief that knows the field it collects the perfect-information
// optimum (its rollouts are then the world's own plan); on a two-door problem worked out by hand it
// pays to look before it walks, where a continuation that knows the world (hindsight's) would not; and
// on a gamble worked out by hand its continuation's readings (`readings`) make a walk to a sensor pay.
#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "aippms/core/problem_interfaces.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "support/field_fixture.hpp"
#include "support/honest.hpp"
#include "support/known_field.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

std::unique_ptr<Planner> posterior_rollout(const std::shared_ptr<const Problem>& problem,
                                           const std::vector<std::string>& settings, std::uint64_t seed = 5) {
  return make_solver(test::component("posterior_rollout", settings))->planner({problem, nullptr, nullptr, seed});
}

// Its rollouts are then the world's own plan after each action, so the best Q is the optimum's.
TEST(PosteriorRollout, WithAKnownFieldItCollectsThePerfectInformationOptimum) {
  test::expect_perfect_information_optimum("posterior_rollout", {"samples=1", "time_discount=1"});
}

// Two doors. A hidden side c (0: the treasure is at -2, 1: at +2, equally likely); the agent starts at 0
// on the line -2..2 with a budget of 4, every action costs 1, and reaching the treasure pays 10 and ends
// the episode. `peek` reads c exactly. By hand: peek, then two steps, always finds it (10); a step first
// (say left) leaves 3 at -1, where the right door is 3 steps away, so the agent finds it only if c = 0
// (5). In a known world both first actions get there in time, so hindsight's values tie them (10 each)
// and it would step; the posterior rollout values the step at about 5 (the plan of a world drawn from the
// prior goes the right way half the time) and the peek at 10.
enum DoorAction : Action { door_left, door_right, peek };

struct DoorState final : State {
  int position = 0;
  int budget = 4;
  int side = 0;  // c
  bool done = false;
  std::unique_ptr<State> clone() const override { return std::make_unique<DoorState>(*this); }
};

struct DoorObservation final : Observation {
  int seen = -1;  // c after a peek, else -1
  std::unique_ptr<Observation> clone() const override { return std::make_unique<DoorObservation>(*this); }
  std::size_t hash() const override { return static_cast<std::size_t>(seen + 1); }
  bool equals(const Observation& other) const override {
    return seen == dynamic_cast<const DoorObservation&>(other).seen;
  }
};

class DoorProblem final : public Problem, public PerfectInformation {
 public:
  static const DoorState& as_door(const State& s) { return dynamic_cast<const DoorState&>(s); }
  std::unique_ptr<State> initial_state(Rng& rng) const override {
    auto s = std::make_unique<DoorState>();
    s->side = static_cast<int>(rng.below(2));
    return s;
  }
  void actions(const State& state, std::vector<Action>& out) const override {
    out.clear();
    if (!is_terminal(state)) out = {door_left, door_right, peek};
  }
  double step(State& state, Action action, Rng&, Observation& observation) const override {
    auto& s = dynamic_cast<DoorState&>(state);
    auto& o = dynamic_cast<DoorObservation&>(observation);
    o.seen = action == peek ? s.side : -1;
    s.budget -= 1;
    if (action == door_left) s.position = std::max(s.position - 1, -2);
    if (action == door_right) s.position = std::min(s.position + 1, 2);
    if (s.position == (s.side == 0 ? -2 : 2)) {
      s.done = true;
      return 10.0;
    }
    return 0.0;
  }
  std::unique_ptr<Observation> make_observation() const override { return std::make_unique<DoorObservation>(); }
  bool is_terminal(const State& state) const override { return as_door(state).done || as_door(state).budget <= 0; }
  int action_count() const override { return 3; }
  std::string action_name(Action a) const override { return a == peek ? "peek" : a == door_left ? "left" : "right"; }
  std::string name() const override { return "doors"; }
  // Walk straight to the treasure if it is within the budget, else nothing.
  std::optional<PerfectInformationPlan> perfect_information_plan(const State& state, PlanEffort) const override {
    const DoorState& s = as_door(state);
    const int target = s.side == 0 ? -2 : 2;
    const int steps = std::abs(target - s.position);
    PerfectInformationPlan plan;
    if (steps <= s.budget) {
      plan.actions.assign(static_cast<std::size_t>(steps), target < s.position ? door_left : door_right);
      plan.value = plan.upper_bound = 10.0;
    }
    return plan;
  }
};

// Exact: the agent's position and budget, and P(c = 1) in {0, 1/2, 1}.
class DoorBelief final : public Belief {
 public:
  DoorBelief(DoorState agent, double right) : agent_(agent), right_(right) {}
  std::unique_ptr<State> sample(Rng& rng) const override {
    auto s = std::make_unique<DoorState>(agent_);
    s->side = rng.uniform() < right_ ? 1 : 0;
    return s;
  }
  std::shared_ptr<const Belief> update(Action action, const Observation& observation, Rng&) const override {
    DoorState next = agent_;
    next.budget -= 1;
    if (action == door_left) next.position = std::max(next.position - 1, -2);
    if (action == door_right) next.position = std::min(next.position + 1, 2);
    const int seen = dynamic_cast<const DoorObservation&>(observation).seen;
    return std::make_shared<DoorBelief>(next, seen < 0 ? right_ : seen);
  }
  void actions(std::vector<Action>& out) const override {
    out.clear();
    if (!is_terminal()) out = {door_left, door_right, peek};
  }
  bool is_terminal() const override { return agent_.budget <= 0; }

 private:
  DoorState agent_;
  double right_;
};

TEST(PosteriorRollout, LooksBeforeItWalksWhereTheInformationDecidesTheWay) {
  const auto problem = std::make_shared<DoorProblem>();
  const DoorBelief belief(DoorState{}, 0.5);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    auto planner = posterior_rollout(problem, {"samples=32"}, seed);
    const Plan plan = planner->plan(belief, nullptr);
    EXPECT_EQ(plan.action, peek) << "seed " << seed;
    double q_best = 0.0;
    for (const auto& [key, value] : plan.statistics.values)
      if (key == "q_best") q_best = value;
    // 10 after two steps, discounted twice by the default time_discount 0.995 (the peek itself pays 0).
    EXPECT_NEAR(q_best, 10.0 * 0.995 * 0.995, 1e-9);
  }
  // And the whole episode: peek, then straight to the treasure, in every world.
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    Rng rng(seed);
    auto world = problem->initial_state(rng);
    std::shared_ptr<const Belief> b = std::make_shared<DoorBelief>(DoorState{}, 0.5);
    auto planner = posterior_rollout(problem, {"samples=32"}, seed);
    auto observation = problem->make_observation();
    double total = 0.0;
    while (!problem->is_terminal(*world)) {
      const Action a = planner->plan(*b, nullptr).action;
      total += problem->step(*world, a, rng, *observation);
      b = b->update(a, *observation, rng);
    }
    EXPECT_EQ(total, 10.0) << "seed " << seed;
  }
}

// A gamble behind a sensor. The path L0 - L1 - L2, budget 3. At L0 `cash` pays a sure 1 and spends the
// whole budget; `right` moves on (cost 1). At L1 `read` (cost 1) reads L2's hidden value exactly. Entering
// L2 pays +10 if it holds 1 and -10 if 0 (prior 1/2 each), and the episode ends there.
// By hand, with time_discount d = 0.995: without readings the continuation after `right` follows the plan
// of a world w' from the unchanged belief, which enters L2 when w' holds 1: +10 or -10 alike, so
// Q(right) = 0 and `cash` (1) wins. With readings, that plan's reward at L2 is held with probability 1/2
// (< reading_confidence), so the continuation reads at L1 first and enters only if L2 holds 1; when w'
// holds 0 its plan has no reward and it stops. Q(right) = P(w' 1) P(w 1) 10 d^2 = 2.5 d^2 > 1.
class GambleProblem final : public FieldProblem,
                            public BeliefMdpModel,
                            public DiscreteField,
                            public PerfectInformation {
 public:
  enum : Action { right = 0, read = 1, cash = 2 };
  GambleProblem() : FieldProblem(path(), 0, 2, 3.0, BudgetRule::inclusive) {}

  std::unique_ptr<State> initial_state(Rng& rng) const override {
    auto state = std::make_unique<FieldState>();
    state->agent = initial_agent();
    state->field = {0.0, 0.0, static_cast<double>(rng.uniform_int(2))};
    return state;
  }
  double step(State& state, Action action, Rng&, Observation& observation) const override {
    auto& s = as_field_state(state);
    auto& o = as_field_observation(observation);
    o.measurements.clear();
    if (action == read) o.measurements.push_back(Measurement::point(2, s.field[2], SensorNoise::exact()));
    const bool enters = action == right && s.agent.location == 1;
    advance(s.agent, action, o);
    o.location = s.agent.location;
    if (action == cash) return 1.0;
    return enters ? (s.field[2] > 0.5 ? 10.0 : -10.0) : 0.0;
  }
  int action_count() const override { return 3; }
  std::string action_name(Action a) const override { return a == right ? "right" : a == read ? "read" : "cash"; }
  std::string name() const override { return "gamble"; }
  void feasible_actions(const AgentState& agent, std::vector<Action>& out) const override {
    out.clear();
    const double left = 3.0 - agent.spent;
    if (agent.location == 2) return;
    if (left >= 1.0) out.push_back(right);
    if (agent.location == 1 && left >= 1.0) out.push_back(read);
    if (agent.location == 0 && left >= 3.0) out.push_back(cash);
  }
  double action_cost(const AgentState&, Action action) const override { return action == cash ? 3.0 : 1.0; }
  void advance(AgentState& agent, Action action, const FieldObservation&) const override {
    agent.spent += action_cost(agent, action);
    agent.steps += 1;
    if (action == right) agent.location += 1;
  }
  void observed_locations(const AgentState& agent, Action action, std::vector<int>& out) const override {
    out.clear();
    if (action == read || (action == right && agent.location == 1)) out.push_back(2);
  }
  std::span<const double> value_support(int) const override { return support_; }
  double belief_reward(const FieldBelief&, Action, const FieldBelief&) const override { return 0.0; }
  // Known L2: walk in where it holds 1, else cash at L0 (and nothing from L1).
  std::optional<PerfectInformationPlan> perfect_information_plan(const State& state, PlanEffort) const override {
    const FieldState& s = as_field_state(state);
    PerfectInformationPlan plan;
    if (s.field[2] > 0.5) {
      plan.actions.assign(static_cast<std::size_t>(2 - s.agent.location), right);
      plan.value = 10.0;
    } else if (s.agent.location == 0) {
      plan.actions = {cash};
      plan.value = 1.0;
    }
    plan.upper_bound = plan.value;
    return plan;
  }

 private:
  static LocationGraph path() {
    LocationGraph g;
    for (int i = 0; i < 3; ++i) g.add_location(Point2{static_cast<double>(i + 1), 1.0});
    for (int i = 0; i < 2; ++i) g.add_edge(i, i + 1, 1.0);
    return g;
  }
  std::array<double, 2> support_{0.0, 1.0};
};

TEST(PosteriorRollout, ItsContinuationReadsBeforeTheRewardItsPlanCountsOn) {
  const auto problem = std::make_shared<GambleProblem>();
  const auto prior = std::make_shared<test::FixtureBelief>(problem, problem->initial_agent(),
                                                           std::vector<test::FixtureBelief::Cell>(3));
  auto q_best_of = [](const Plan& plan) {
    for (const auto& [key, value] : plan.statistics.values)
      if (key == "q_best") return value;
    return -1e9;
  };
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const Plan without = posterior_rollout(problem, {"samples=4096", "readings=0"}, seed)->plan(*prior, nullptr);
    EXPECT_EQ(without.action, GambleProblem::cash) << "seed " << seed;
    EXPECT_NEAR(q_best_of(without), 1.0, 1e-12);
    const Plan with = posterior_rollout(problem, {"samples=4096", "readings=1"}, seed)->plan(*prior, nullptr);
    EXPECT_EQ(with.action, GambleProblem::right) << "seed " << seed;
    // 2.5 d^2 = 2.475; the standard error of the mean over 4096 worlds is 0.068.
    EXPECT_NEAR(q_best_of(with), 2.5 * 0.995 * 0.995, 0.3) << "seed " << seed;
  }
  // A reading must tell the values apart by at least reading_ratio: an exact one always does.
  const Plan strict =
      posterior_rollout(problem, {"samples=4096", "readings=1", "reading_ratio=1e12"}, 1)->plan(*prior, nullptr);
  EXPECT_EQ(strict.action, GambleProblem::right);
  // And it reads only below reading_confidence: at 0.4 the even prior is confident enough, so no reading.
  const Plan confident =
      posterior_rollout(problem, {"samples=4096", "readings=1", "reading_confidence=0.4"}, 1)->plan(*prior, nullptr);
  EXPECT_EQ(confident.action, GambleProblem::cash);
}

TEST(PosteriorRollout, NeverReadsTheWorldAndIsReproducible) {
  test::expect_ignores_the_world("isrs", "discrete", "posterior_rollout",
                                 {"size=6", "rocks=4", "beacons=2", "budget=20", "samples=4", "readings=0"}, 4);
  test::expect_ignores_the_world("isrs", "discrete", "posterior_rollout",
                                 {"size=6", "rocks=4", "beacons=3", "budget=20", "samples=4", "readings=4"}, 4);
}

TEST(PosteriorRollout, IsRefusedWhereTheProblemHasNoPerfectInformationPlan) {
  const auto why = test::refusal("tiger", "particles", "posterior_rollout");
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("perfect"), std::string::npos) << *why;
}

}  // namespace
}  // namespace aippms
