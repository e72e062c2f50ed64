// A problem's capabilities follow from the interfaces its type implements (core/descriptors.hpp), and
// every problem in the registry shows capabilities its objects have.
#include <gtest/gtest.h>

#include "support/interfaces.hpp"
#include "aippms/core/descriptors.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/latent_field.hpp"
#include "aippms/core/observation_text.hpp"
#include "aippms/host/configuration.hpp"
#include "support/plugins.hpp"
#include "support/required_settings.hpp"
#include "support/tiger.hpp"

namespace aippms::test {
namespace {

// The least a field problem writes: the eight functions every field problem has, nothing optional.
class PlainField : public FieldProblem {
 public:
  PlainField() : FieldProblem(LocationGraph::grid(2, GridConnectivity::four), 0, 3, 10.0, BudgetRule::inclusive) {}
  std::unique_ptr<State> initial_state(Rng&) const override { return std::make_unique<FieldState>(); }
  double step(State&, Action, Rng&, Observation&) const override { return 0.0; }
  int action_count() const override { return 1; }
  std::string action_name(Action) const override { return "stay"; }
  std::string name() const override { return "plain"; }
  void feasible_actions(const AgentState&, std::vector<Action>& out) const override { out.clear(); }
  double action_cost(const AgentState&, Action) const override { return 1.0; }
  void advance(AgentState&, Action, const FieldObservation&) const override {}
};

// Every optional interface at once.
class RichField final : public PlainField,
                        public BeliefMdpModel,
                        public DiscreteField,
                        public PerfectInformation,
                        public GridSweep,
                        public FigureHints,
                        public LatentFieldModel {
 public:
  void observed_locations(const AgentState&, Action, std::vector<int>& out) const override { out.clear(); }
  double belief_reward(const FieldBelief&, Action, const FieldBelief&) const override { return 0.0; }
  std::span<const double> value_support(int) const override { return {}; }
  double observation_likelihood(const State&, Action, const State&, const Observation&) const override { return 1; }
  void preferred_actions(const State&, std::vector<Action>& out) const override { out.clear(); }
  std::optional<PerfectInformationPlan> perfect_information_plan(const State&, PlanEffort) const override {
    return std::nullopt;
  }
  SweepActions sweep_actions() const override { return {}; }
  int latent_count() const override { return 0; }
  int latent_values() const override { return 1; }
  std::span<const int> latent_parents(int) const override { return {}; }
  void value_given_latents(int, std::span<const int>, std::span<double>) const override {}
};

// A generic POMDP whose observations cross as JSON.
class TextTiger final : public TigerProblem, public ObservationText {
 public:
  nlohmann::json observation_to_json(const Observation&) const override { return nullptr; }
  void observation_from_json(const nlohmann::json&, const State&, Action, Observation&) const override {}
};

TEST(Descriptors, AFieldProblemHasWhatEveryFieldProblemHasAndNoMore) {
  constexpr ProblemCapabilities c = capabilities_of<PlainField>();
  EXPECT_TRUE(c.field);
  EXPECT_FALSE(c.belief_mdp);
  EXPECT_FALSE(c.discrete_field);
  EXPECT_TRUE(c.observation_text);
  EXPECT_FALSE(c.observation_likelihood);
  EXPECT_FALSE(c.observation_equality);
  EXPECT_FALSE(c.preferred_actions);
  EXPECT_FALSE(c.perfect_information);
  EXPECT_FALSE(c.sweep);
  EXPECT_FALSE(c.latent_field);
}

TEST(Descriptors, EachOverriddenInterfaceIsACapability) {
  constexpr ProblemCapabilities c = capabilities_of<RichField>(ProblemTraits{.observation_equality = true});
  EXPECT_TRUE(c.field);
  EXPECT_TRUE(c.belief_mdp);
  EXPECT_TRUE(c.discrete_field);
  EXPECT_TRUE(c.observation_likelihood);
  EXPECT_TRUE(c.observation_equality);
  EXPECT_TRUE(c.preferred_actions);
  EXPECT_TRUE(c.perfect_information);
  EXPECT_TRUE(c.sweep);
  EXPECT_TRUE(c.latent_field);
}

TEST(Descriptors, AGenericProblemHasNoFieldCapabilities) {
  // support/tiger.hpp's Tiger overrides observation_likelihood and nothing else optional.
  constexpr ProblemCapabilities c = capabilities_of<TigerProblem>();
  EXPECT_FALSE(c.field);
  EXPECT_FALSE(c.belief_mdp);
  EXPECT_FALSE(c.discrete_field);
  EXPECT_FALSE(c.sweep);
  EXPECT_FALSE(c.observation_text);
  EXPECT_EQ(c.observation_likelihood, true);
  EXPECT_TRUE(capabilities_of<TextTiger>().observation_text);
}

TEST(Descriptors, ProblemDescriptorReadsTheCapabilitiesOfWhatItsFactoryMakes) {
  const PluginDescriptor d = problem_descriptor(
      "rich", "every interface", {}, [](const ParamValues&, std::uint64_t) { return std::make_shared<RichField>(); });
  EXPECT_EQ(d.kind, PluginKind::problem);
  EXPECT_TRUE(d.capabilities.sweep);
  EXPECT_TRUE(d.capabilities.latent_field);
  const auto made = d.create_problem(ParamValues(std::vector<ParamSpec>{}), 1);
  EXPECT_NE(dynamic_cast<const RichField*>(made.get()), nullptr);
}

// What each in-tree problem offers, in one table (the capabilities themselves are read from the types;
// this pins which interfaces each problem implements).
TEST(Descriptors, EachInTreeProblemHasItsCapabilities) {
  const std::vector<std::pair<std::string, std::string>> expected{
      {"rover", "field, belief_mdp, discrete_field, observation_likelihood, sweep, perfect_information, latent_field, "
                "observation_text"},
      {"isrs", "field, belief_mdp, discrete_field, observation_likelihood, perfect_information, observation_text"},
      {"survey", "field, belief_mdp, discrete_field, observation_likelihood, observation_text"},
      {"tiger", "observation_likelihood, observation_equality, preferred_actions, value_bound, default_policy, "
                "observation_text, reinvigoration, enumerable"},
      {"rocksample", "observation_likelihood, observation_equality, preferred_actions, value_bound, default_policy, "
                     "observation_text, reinvigoration, history_knowledge"},
      {"light_dark", "observation_likelihood, preferred_actions, value_bound, default_policy, observation_text, "
                     "reinvigoration"},
      {"tag", "observation_likelihood, observation_equality, preferred_actions, value_bound, default_policy, "
              "observation_text, reinvigoration"},
  };
  for (const auto& [name, capabilities] : expected) {
    const auto names = capability_names(plugins().require(name, PluginKind::problem).descriptor.capabilities);
    std::string joined;
    for (const auto& n : names) joined += (joined.empty() ? "" : ", ") + n;
    EXPECT_EQ(joined, capabilities) << name;
  }
}

// Registry-driven: what each problem plugin declares, its objects have.
TEST(Descriptors, EveryProblemInTheRegistryHasTheCapabilitiesItShows) {
  int problems = 0;
  for (const PluginRecord* record : plugins().of_kind(PluginKind::problem)) {
    SCOPED_TRACE(record->descriptor.name);
    const ProblemCapabilities& c = record->descriptor.capabilities;
    const auto problem = make_problem(record->descriptor.name, required_settings(record->descriptor.name));
    EXPECT_EQ(c.field, dynamic_cast<const FieldProblem*>(problem.get()) != nullptr);
    EXPECT_EQ(c.latent_field, problem_interface<LatentFieldModel>(*problem) != nullptr);
    EXPECT_EQ(c.belief_mdp, problem_interface<BeliefMdpModel>(*problem) != nullptr);
    EXPECT_EQ(c.discrete_field, problem_interface<DiscreteField>(*problem) != nullptr);
    EXPECT_EQ(c.perfect_information, problem_interface<PerfectInformation>(*problem) != nullptr);
    EXPECT_EQ(c.sweep, problem_interface<GridSweep>(*problem) != nullptr);
    EXPECT_EQ(c.reinvigoration, problem_interface<ParticleReinvigoration>(*problem) != nullptr);
    EXPECT_EQ(c.value_bound, problem_interface<ValueBound>(*problem) != nullptr);
    EXPECT_EQ(c.default_policy, problem_interface<DefaultPolicy>(*problem) != nullptr);
    EXPECT_EQ(c.enumerable, problem_interface<EnumerableModel>(*problem) != nullptr);
    EXPECT_EQ(c.history_knowledge, problem_interface<HistoryKnowledge>(*problem) != nullptr);
    EXPECT_EQ(c.observation_text, has_observation_text(*problem));
    if (c.perfect_information) {
      Rng rng(1);
      EXPECT_TRUE(perfect_information(*problem).perfect_information_plan(*problem->initial_state(rng)).has_value());
    }
    ++problems;
  }
  EXPECT_GE(problems, 5);
}

}  // namespace
}  // namespace aippms::test
