// What every field belief plugin must do, checked for each belief plugin in the registry on the small grid
// problem of belief_test_problem.hpp and, when its plugin is built, on a 3 x 3 rover: updates leave the
// parent as it was, siblings are independent, one-at-a-time conditioning equals all-at-once, samples
// follow the marginals, TrSigma is the sum of the variances and the child carries the agent part it was
// given. A belief plugin that makes no FieldBeliefs (descriptor.field_belief false, such as a particle
// filter) is skipped, as is a combination the registry's requirement check refuses (with its refusal).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Dense>

#include "support/interfaces.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "plugins/belief_test_problem.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

std::shared_ptr<const FieldBelief> initial_belief(const std::string& belief,
                                                  const std::shared_ptr<const FieldProblem>& problem) {
  auto model = make_belief_model(test::component(belief));
  Rng rng(1);
  auto b = std::dynamic_pointer_cast<const FieldBelief>(model->initial_belief(problem, rng));
  EXPECT_TRUE(b) << belief << " did not make a FieldBelief";
  return b;
}

// Everything a FieldBelief shows about its field.
struct Snapshot {
  std::vector<double> means, variances;
  std::vector<std::vector<double>> probabilities;
  double total = 0.0;
};
Snapshot snapshot(const FieldBelief& b) {
  Snapshot s;
  const int n = b.problem().graph().size();
  for (int v = 0; v < n; ++v) {
    s.means.push_back(b.mean(v));
    s.variances.push_back(b.variance(v));
    auto p = b.probabilities(v);
    s.probabilities.emplace_back(p.begin(), p.end());
  }
  s.total = b.total_variance();
  return s;
}
void expect_same(const Snapshot& a, const Snapshot& b, double tolerance, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(a.means.size(), b.means.size());
  for (std::size_t v = 0; v < a.means.size(); ++v) {
    EXPECT_NEAR(a.means[v], b.means[v], tolerance) << "mean at " << v;
    EXPECT_NEAR(a.variances[v], b.variances[v], tolerance) << "variance at " << v;
    ASSERT_EQ(a.probabilities[v].size(), b.probabilities[v].size()) << "probabilities at " << v;
    for (std::size_t j = 0; j < a.probabilities[v].size(); ++j)
      EXPECT_NEAR(a.probabilities[v][j], b.probabilities[v][j], tolerance) << "probability " << j << " at " << v;
  }
  EXPECT_NEAR(a.total, b.total, tolerance) << "total variance";
}

// An agent part with some history, including the problem's own bookkeeping (opaque to beliefs, which
// must carry it as it is).
struct Bookkeeping {
  std::vector<double> values{0.3, 0.7};
};
AgentState some_agent() {
  AgentState agent;
  agent.location = 4;
  agent.spent = 2.5;
  agent.steps = 3;
  static const auto part = std::make_shared<const Bookkeeping>();
  agent.problem_part = part;
  return agent;
}

// Whether the problem has a sensor of its own (FieldProblem::sensor_likelihood; the default throws).
bool has_own_sensor(const FieldProblem& problem) {
  try {
    (void)problem.sensor_likelihood(Measurement::point(0, 1.0, test::binary_flip(0.8)), 1.0);
    return true;
  } catch (const Error&) {
    return false;
  }
}

// The skip reason for `belief` on `problem`, if any: it makes no FieldBeliefs, or (for a registry problem)
// the registry refuses the combination with every solver.
std::optional<std::string> not_applicable(const std::string& belief, const std::string& problem,
                                          const std::vector<std::string>& settings) {
  if (!test::plugins().require(belief, PluginKind::belief).descriptor.field_belief)
    return "belief '" + belief + "' makes no FieldBeliefs (descriptor.field_belief is false): this suite is "
           "about field beliefs";
  if (problem == "grid3") {
    if (test::plugins().require(belief, PluginKind::belief).descriptor.requirements.latent_field)
      return "belief '" + belief + "' needs a latent field model, and grid3 states none";
    return std::nullopt;
  }
  std::optional<std::string> why;
  for (const PluginRecord* solver : test::plugins().of_kind(PluginKind::solver)) {
    why = test::refusal(problem, belief, solver->descriptor.name, settings);
    if (!why) return std::nullopt;
  }
  return why;
}

class BeliefConformance : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {
 protected:
  void SetUp() override {
    const auto& [belief, problem] = GetParam();
    belief_name = belief;
    if (problem != "grid3" && !test::plugins().find(problem))
      GTEST_SKIP() << "problem plugin '" << problem << "' is not built";
    if (auto why = not_applicable(belief, problem, {"size=3"})) GTEST_SKIP() << *why;
    if (problem == "grid3") {
      this->problem = std::make_shared<test::GridTestProblem>();
    } else {
      this->problem = test::make_field_problem(problem, {"size=3"});
      ASSERT_TRUE(this->problem) << problem << " is not a field problem";
    }
    prior = initial_belief(belief_name, this->problem);
    ASSERT_TRUE(prior);
  }

  // A support value of `location` other than the first (for exact readings that the discrete belief keeps).
  double support_value(int location, std::size_t j = 1) const {
    auto s = discrete_field(*problem).value_support(location);
    return s[std::min(j, s.size() - 1)];
  }

  // A mix of sensors, a repeated location and an exact reading. The binary reading is the problem's own
  // sensor (grid3's sensor_likelihood); a problem without one (the rover) gets the Gaussian reading a GP
  // would see it as instead.
  std::vector<Measurement> measurements() const {
    const SensorNoise binary = has_own_sensor(*problem) ? test::binary_flip(0.8) : SensorNoise::gaussian(0.2);
    return {
        Measurement::point(0, 0.3, SensorNoise::gaussian(0.25)),
        Measurement::point(4, 0.8, SensorNoise::gaussian(0.1)),
        Measurement::point(0, 0.5, SensorNoise::gaussian(0.25)),
        Measurement::point(2, 1.0, binary),
        Measurement::point(8, support_value(8), SensorNoise::exact()),
    };
  }

  std::string belief_name;
  std::shared_ptr<const FieldProblem> problem;
  std::shared_ptr<const FieldBelief> prior;
};

TEST_P(BeliefConformance, UpdateNeverMutatesTheParent) {
  // A parent with some history, so that shared parts (GP rows, discrete weights) exist.
  const auto ms = measurements();
  auto parent = prior->conditioned(prior->agent(), std::span(ms).first(2));
  const Snapshot prior_before = snapshot(*prior);
  const Snapshot parent_before = snapshot(*parent);
  std::vector<std::shared_ptr<const FieldBelief>> children;
  for (const auto& m : ms) children.push_back(parent->conditioned(some_agent(), std::span(&m, 1)));
  children.push_back(parent->conditioned(some_agent(), ms));
  children.push_back(prior->conditioned(some_agent(), ms));
  expect_same(prior_before, snapshot(*prior), 0.0, "prior after children");
  expect_same(parent_before, snapshot(*parent), 0.0, "parent after children");
  // And the parent differs from its children (conditioning did something).
  EXPECT_LT(children.back()->total_variance(), prior->total_variance());
}

TEST_P(BeliefConformance, SiblingsAreIndependent) {
  // Location 1, not the start: a belief may know the start's value (the latent belief knows the rover's).
  const std::vector<Measurement> a_ms{Measurement::point(1, 0.9, SensorNoise::gaussian(0.1))};
  const std::vector<Measurement> b_ms{Measurement::point(8, 0.1, SensorNoise::gaussian(0.1)), Measurement::point(4, support_value(4), SensorNoise::exact())};
  auto a = prior->conditioned(prior->agent(), a_ms);
  const Snapshot a_alone = snapshot(*a);
  auto b = prior->conditioned(prior->agent(), b_ms);
  // Making b, and conditioning b further, does not touch a.
  auto b2 = b->conditioned(b->agent(), a_ms);
  expect_same(a_alone, snapshot(*a), 0.0, "a after its siblings");
  // A fresh a from a fresh prior is the same belief: a owes nothing to b.
  auto fresh = initial_belief(belief_name, problem)->conditioned(prior->agent(), a_ms);
  expect_same(snapshot(*fresh), snapshot(*a), 1e-12, "a versus a fresh a");
  // b2 = prior + b + a, in any order.
  std::vector<Measurement> all = b_ms;
  all.insert(all.end(), a_ms.begin(), a_ms.end());
  expect_same(snapshot(*prior->conditioned(prior->agent(), all)), snapshot(*b2), 1e-12, "b then a");
  EXPECT_NE(a->mean(1), b->mean(1));
}

TEST_P(BeliefConformance, OneAtATimeEqualsAllAtOnce) {
  const auto ms = measurements();
  auto chained = prior;
  for (const auto& m : ms) chained = chained->conditioned(chained->agent(), std::span(&m, 1));
  auto batch = prior->conditioned(prior->agent(), ms);
  expect_same(snapshot(*batch), snapshot(*chained), 1e-12, "chained versus one call");
}

TEST_P(BeliefConformance, TotalVarianceIsTheSumOfTheVariances) {
  const auto ms = measurements();
  std::vector<std::shared_ptr<const FieldBelief>> beliefs{prior};
  for (const auto& m : ms) beliefs.push_back(beliefs.back()->conditioned(some_agent(), std::span(&m, 1)));
  for (std::size_t i = 0; i < beliefs.size(); ++i) {
    double sum = 0.0;
    for (int v = 0; v < problem->graph().size(); ++v) {
      EXPECT_GE(beliefs[i]->variance(v), 0.0);
      sum += beliefs[i]->variance(v);
    }
    EXPECT_NEAR(beliefs[i]->total_variance(), sum, 1e-12) << "after " << i << " measurements";
  }
  // Each measurement removes variance (or, at worst, none).
  for (std::size_t i = 1; i < beliefs.size(); ++i)
    EXPECT_LE(beliefs[i]->total_variance(), beliefs[i - 1]->total_variance() + 1e-12) << i;
}

TEST_P(BeliefConformance, ChildCarriesTheAgentItWasGiven) {
  const AgentState agent = some_agent();
  const auto ms = measurements();
  auto child = prior->conditioned(agent, ms);
  EXPECT_EQ(child->agent().location, agent.location);
  EXPECT_EQ(child->agent().spent, agent.spent);
  EXPECT_EQ(child->agent().steps, agent.steps);
  EXPECT_EQ(child->agent().problem_part, agent.problem_part);  // the problem's bookkeeping, carried as it is
  EXPECT_EQ(static_cast<const Bookkeeping*>(child->agent().problem_part.get())->values, (std::vector<double>{0.3, 0.7}));
  EXPECT_EQ(&child->problem(), problem.get());
  // The prior sits at the problem's start, untouched.
  EXPECT_EQ(prior->agent().location, problem->start());
  EXPECT_EQ(prior->agent().spent, 0.0);
  EXPECT_EQ(prior->agent().problem_part, problem->initial_agent().problem_part);
  // Belief::update goes through the problem's advance.
  FieldObservation o;
  o.location = problem->start();
  o.measurements = {ms[0]};
  Rng rng(2);
  auto updated = std::dynamic_pointer_cast<const FieldBelief>(prior->update(0, o, rng));
  ASSERT_TRUE(updated);
  EXPECT_EQ(updated->agent().steps, 1);
  expect_same(snapshot(*prior->conditioned(updated->agent(), o.measurements)), snapshot(*updated), 0.0, "update");
}

TEST_P(BeliefConformance, SamplesFollowTheMarginals) {
  const auto ms = measurements();
  auto b = prior->conditioned(prior->agent(), std::span(ms).first(4));
  const std::vector<int> joint{0, 4, 7, 8};
  const std::vector<int> single{5};
  constexpr int draws = 20000;
  Rng rng(12345);
  std::vector<double> sum(joint.size() + 1, 0.0), sum_sq(joint.size() + 1, 0.0);
  std::vector<double> out(joint.size()), one(1);
  for (int d = 0; d < draws; ++d) {
    b->sample_field(joint, rng, out);
    b->sample_field(single, rng, one);
    out.push_back(one[0]);
    for (std::size_t i = 0; i < out.size(); ++i) {
      ASSERT_TRUE(std::isfinite(out[i]));
      sum[i] += out[i];
      sum_sq[i] += out[i] * out[i];
    }
    out.pop_back();
  }
  std::vector<int> locations = joint;
  locations.push_back(single[0]);
  for (std::size_t i = 0; i < locations.size(); ++i) {
    const double mean = sum[i] / draws;
    const double variance = sum_sq[i] / draws - mean * mean;
    EXPECT_NEAR(mean, b->mean(locations[i]), 0.02) << "location " << locations[i];
    EXPECT_NEAR(variance, b->variance(locations[i]), 0.02) << "location " << locations[i];
  }
  // Belief::sample gives a whole state with the agent part and a finite field.
  auto state = b->sample(rng);
  const auto& s = as_field_state(*state);
  EXPECT_EQ(s.agent.location, b->agent().location);
  ASSERT_EQ(static_cast<int>(s.field.size()), problem->graph().size());
  for (double v : s.field) EXPECT_TRUE(std::isfinite(v));
}

TEST_P(BeliefConformance, SameSeedSameSample) {
  auto b = prior->conditioned(prior->agent(), measurements());
  const std::vector<int> all{0, 1, 2, 3, 4, 5, 6, 7, 8};
  std::vector<double> x(all.size()), y(all.size());
  Rng r1(7), r2(7);
  b->sample_field(all, r1, x);
  b->sample_field(all, r2, y);
  EXPECT_EQ(x, y);
}

TEST_P(BeliefConformance, RejectsANonFieldProblem) {
  auto model = make_belief_model(test::component(belief_name));
  try {
    Rng rng(1);
    model->initial_belief(std::make_shared<test::NotAFieldProblem>(), rng);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("'" + belief_name + "'"), std::string::npos) << e.what();
  }
}

std::string case_name(const ::testing::TestParamInfo<BeliefConformance::ParamType>& info) {
  return std::get<0>(info.param) + "_" + std::get<1>(info.param);
}
// Every belief plugin in the registry (read when the tests are registered).
std::vector<std::string> belief_plugins() {
  std::vector<std::string> out;
  for (const PluginRecord* record : test::plugins().of_kind(PluginKind::belief)) out.push_back(record->descriptor.name);
  return out;
}
INSTANTIATE_TEST_SUITE_P(BeliefConformance, BeliefConformance,
                         ::testing::Combine(::testing::ValuesIn(belief_plugins()), ::testing::Values("grid3", "rover")),
                         case_name);

// The GP's posterior against the textbook batch formula, on both problems.
class BeliefConformanceGpBatch : public ::testing::TestWithParam<std::string> {};

TEST_P(BeliefConformanceGpBatch, IncrementalEqualsTheBatchFormula) {
  std::shared_ptr<const FieldProblem> problem;
  if (GetParam() == "grid3") {
    problem = std::make_shared<test::GridTestProblem>();
  } else {
    if (!test::plugins().find(GetParam())) GTEST_SKIP() << "problem plugin '" << GetParam() << "' is not built";
    problem = test::make_field_problem(GetParam(), {"size=3"});
  }
  const GaussianProcessSuggestion suggestion = problem->suggested_gp_prior();
  ASSERT_EQ(suggestion.kernel, "squared_exponential");
  auto prior = initial_belief("gp", problem);
  const std::vector<Measurement> ms{
      Measurement::point(0, 0.3, SensorNoise::gaussian(0.25)), Measurement::point(4, 0.8, SensorNoise::gaussian(0.1)),
      Measurement::point(0, 0.5, SensorNoise::gaussian(0.25)), Measurement::point(2, 1.0, test::binary_flip(0.8)),
      Measurement::point(8, 0.6, SensorNoise::exact()),
  };
  auto b = prior->conditioned(prior->agent(), ms);

  const int n = problem->graph().size();
  const int m = static_cast<int>(ms.size());
  auto k = [&](int i, int j) {
    const Point2 a = problem->graph().coordinates(i), c = problem->graph().coordinates(j);
    const double r2 = (a.x - c.x) * (a.x - c.x) + (a.y - c.y) * (a.y - c.y);
    return std::exp(-r2 / (2.0 * suggestion.length_scale * suggestion.length_scale));
  };
  Eigen::MatrixXd kmm(m, m), kqm(n, m), kqq(n, n);
  Eigen::VectorXd y(m);
  for (int a = 0; a < m; ++a) {
    y[a] = ms[a].reading - suggestion.prior_mean;
    for (int c = 0; c < m; ++c) kmm(a, c) = k(ms[a].location(), ms[c].location());
    kmm(a, a) += ms[a].noise.gaussian_variance();
    for (int q = 0; q < n; ++q) kqm(q, a) = k(q, ms[a].location());
  }
  for (int q = 0; q < n; ++q)
    for (int r = 0; r < n; ++r) kqq(q, r) = k(q, r);
  const Eigen::LDLT<Eigen::MatrixXd> solver(kmm);
  const Eigen::VectorXd mean = kqm * solver.solve(y);
  const Eigen::MatrixXd covariance = kqq - kqm * solver.solve(kqm.transpose());
  for (int q = 0; q < n; ++q) {
    EXPECT_NEAR(b->mean(q), suggestion.prior_mean + mean[q], 1e-9) << q;
    EXPECT_NEAR(b->variance(q), covariance(q, q), 1e-9) << q;
  }
  EXPECT_NEAR(b->total_variance(), covariance.trace(), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(BeliefConformance, BeliefConformanceGpBatch, ::testing::Values("grid3", "rover"));

}  // namespace
}  // namespace aippms
