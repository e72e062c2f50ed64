// The `discrete` belief plugin: Bayes updates per cell worked out by hand. What every belief must do is in
// belief_conformance_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "support/interfaces.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "plugins/belief_test_problem.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

std::shared_ptr<const FieldBelief> discrete_belief(const std::shared_ptr<const FieldProblem>& problem) {
  auto model = make_belief_model(test::component("discrete"));
  Rng rng(1);  // the discrete belief draws nothing from it
  return std::dynamic_pointer_cast<const FieldBelief>(model->initial_belief(problem, rng));
}

// Location 0 is known to be 0 (a single support value), 1 and 2 are ISRS-like rocks over {0, 1}, the rest
// have the default {0, 0.5, 1}.
std::shared_ptr<const FieldProblem> mixed_grid() {
  test::GridTestOptions options;
  options.supports.assign(9, {0.0, 0.5, 1.0});
  options.supports[0] = {0.0};
  options.supports[1] = {0.0, 1.0};
  options.supports[2] = {0.0, 1.0};
  return std::make_shared<test::GridTestProblem>(options);
}

std::vector<double> probabilities(const FieldBelief& b, int v) {
  auto p = b.probabilities(v);
  return {p.begin(), p.end()};
}

std::shared_ptr<const FieldBelief> read(const std::shared_ptr<const FieldBelief>& b, std::vector<Measurement> ms) {
  return b->conditioned(b->agent(), ms);
}

TEST(DiscreteBelief, IsABeliefPluginWhoseOnlyParameterIsThePrior) {
  const auto& d = test::plugins().require("discrete", PluginKind::belief).descriptor;
  EXPECT_EQ(d.kind, PluginKind::belief);
  ASSERT_EQ(d.parameters.size(), 1U);
  EXPECT_EQ(d.parameters[0].name, "prior");
  EXPECT_EQ(d.parameters[0].choices, (std::vector<std::string>{"uniform", "problem"}));
}

TEST(DiscreteBelief, StartsUniform) {
  auto b = discrete_belief(std::make_shared<test::GridTestProblem>());
  for (int v = 0; v < 9; ++v) {
    ASSERT_EQ(probabilities(*b, v).size(), 3u);
    for (double p : probabilities(*b, v)) EXPECT_DOUBLE_EQ(p, 1.0 / 3.0);
    EXPECT_DOUBLE_EQ(b->mean(v), 0.5);
    EXPECT_DOUBLE_EQ(b->variance(v), 1.0 / 6.0);  // (0.25 + 0 + 0.25) / 3
  }
  EXPECT_NEAR(b->total_variance(), 1.5, 1e-15);
}

TEST(DiscreteBelief, GaussianReadingIsABayesUpdate) {
  auto b = discrete_belief(std::make_shared<test::GridTestProblem>());
  // Reading 0.4 with variance 0.25 at location 3: weights exp(-(0.4 - v)^2 / 0.5) for v = 0, 0.5, 1 are
  // exp(-0.32) = 0.7261490370736908, exp(-0.02) = 0.9801986733067554, exp(-0.72) = 0.4867522559599717,
  // which sum to 2.1931; normalised: 0.3311062186943541, 0.4469466455477602, 0.2219471357578859.
  auto post = read(b, {Measurement::point(3, 0.4, SensorNoise::gaussian(0.25))});
  const auto p = probabilities(*post, 3);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_NEAR(p[0], 0.3311062186943541, 1e-14);
  EXPECT_NEAR(p[1], 0.4469466455477602, 1e-14);
  EXPECT_NEAR(p[2], 0.2219471357578859, 1e-14);
  EXPECT_NEAR(post->mean(3), 0.445420458531766, 1e-14);      // 0.5 p1 + p2
  EXPECT_NEAR(post->variance(3), 0.13528441226617732, 1e-14);  // sum p (v - mean)^2
  EXPECT_NEAR(post->total_variance(), 8.0 / 6.0 + 0.13528441226617732, 1e-14);
  // Only location 3 changed.
  for (int v = 0; v < 9; ++v) {
    if (v == 3) continue;
    EXPECT_EQ(probabilities(*post, v), probabilities(*b, v)) << v;
  }
}

TEST(DiscreteBelief, BinaryFlipReadingsAreBayesUpdates) {
  auto b = discrete_belief(mixed_grid());
  EXPECT_DOUBLE_EQ(b->mean(1), 0.5);
  EXPECT_DOUBLE_EQ(b->variance(1), 0.25);
  // Read good with p = 0.8: P(good) 0.5 -> 0.5 * 0.8 / (0.5 * 0.8 + 0.5 * 0.2) = 0.8.
  auto good = read(b, {Measurement::point(1, 1.0, test::binary_flip(0.8))});
  EXPECT_NEAR(probabilities(*good, 1)[1], 0.8, 1e-15);
  EXPECT_NEAR(probabilities(*good, 1)[0], 0.2, 1e-15);
  EXPECT_NEAR(good->mean(1), 0.8, 1e-15);
  EXPECT_NEAR(good->variance(1), 0.16, 1e-15);
  // Then read bad with p = 0.6: 0.8 * 0.4 / (0.8 * 0.4 + 0.2 * 0.6) = 0.32 / 0.44 = 0.727272...
  auto bad = read(good, {Measurement::point(1, 0.0, test::binary_flip(0.6))});
  EXPECT_NEAR(bad->mean(1), 0.32 / 0.44, 1e-15);
  EXPECT_NEAR(bad->variance(1), (0.32 / 0.44) * (0.12 / 0.44), 1e-15);
  // An ISRS sensing action reads every rock at once: each cell is updated and renormalised on its own
  // (the reference renormalised the previously updated cell instead).
  auto both = read(b, {Measurement::point(1, 1.0, test::binary_flip(0.8)), Measurement::point(2, 0.0, test::binary_flip(0.9))});
  EXPECT_NEAR(both->mean(1), 0.8, 1e-15);
  EXPECT_NEAR(both->mean(2), 0.1, 1e-15);
  for (int v : {1, 2}) EXPECT_NEAR(probabilities(*both, v)[0] + probabilities(*both, v)[1], 1.0, 1e-15);
  EXPECT_NEAR(both->total_variance(), 0.16 + 0.09 + 6.0 / 6.0, 1e-14);
}

TEST(DiscreteBelief, ExactReadingCollapsesTheCell) {
  auto b = discrete_belief(std::make_shared<test::GridTestProblem>());
  auto drilled = read(b, {Measurement::point(4, 0.5, SensorNoise::exact())});
  EXPECT_EQ(probabilities(*drilled, 4), (std::vector<double>{0.0, 1.0, 0.0}));
  EXPECT_EQ(drilled->mean(4), 0.5);
  EXPECT_EQ(drilled->variance(4), 0.0);
  EXPECT_NEAR(drilled->total_variance(), 8.0 / 6.0, 1e-15);
  // A reading off the support collapses onto the nearest value.
  auto near = read(b, {Measurement::point(4, 0.93, SensorNoise::exact())});
  EXPECT_EQ(near->mean(4), 1.0);
  EXPECT_EQ(read(b, {Measurement::point(4, -3.0, SensorNoise::exact())})->mean(4), 0.0);
  // After a collapse, a later noisy reading cannot move the cell.
  auto after = read(drilled, {Measurement::point(4, 1.0, SensorNoise::gaussian(0.01))});
  EXPECT_EQ(after->mean(4), 0.5);
  EXPECT_EQ(after->variance(4), 0.0);
  // Entering an ISRS rock: P(good) = 0.
  auto entered = read(discrete_belief(mixed_grid()), {Measurement::point(2, 0.0, SensorNoise::exact())});
  EXPECT_EQ(entered->mean(2), 0.0);
  EXPECT_EQ(probabilities(*entered, 2), (std::vector<double>{1.0, 0.0}));
}

TEST(DiscreteBelief, SingleSupportValueIsKnown) {
  auto b = discrete_belief(mixed_grid());
  EXPECT_EQ(b->mean(0), 0.0);
  EXPECT_EQ(b->variance(0), 0.0);
  EXPECT_EQ(probabilities(*b, 0), std::vector<double>{1.0});
  EXPECT_NEAR(b->total_variance(), 2 * 0.25 + 6.0 / 6.0, 1e-15);
  // Readings there change nothing and draw nothing.
  auto after = read(b, {Measurement::point(0, 1.0, test::binary_flip(0.9)), Measurement::point(0, 0.7, SensorNoise::exact())});
  EXPECT_EQ(after->mean(0), 0.0);
  EXPECT_EQ(after->total_variance(), b->total_variance());
  Rng r1(5), r2(5);
  std::vector<int> known{0, 0, 0};
  std::vector<double> out(3);
  after->sample_field(known, r1, out);
  EXPECT_EQ(out, (std::vector<double>{0.0, 0.0, 0.0}));
  EXPECT_EQ(r1.next(), r2.next());
}

TEST(DiscreteBelief, ImpossibleReadingLeavesTheCellUnchanged) {
  auto b = discrete_belief(mixed_grid());
  // The rock at 1 is known bad; a perfect sensor (p = 1) reading good is impossible.
  auto bad = read(b, {Measurement::point(1, 0.0, SensorNoise::exact())});
  auto after = read(bad, {Measurement::point(1, 1.0, test::binary_flip(1.0))});
  EXPECT_EQ(probabilities(*after, 1), probabilities(*bad, 1));
  EXPECT_EQ(after->total_variance(), bad->total_variance());
  // A possible perfect reading collapses the cell.
  auto good = read(b, {Measurement::point(2, 1.0, test::binary_flip(1.0))});
  EXPECT_EQ(probabilities(*good, 2), (std::vector<double>{0.0, 1.0}));
}

TEST(DiscreteBelief, FarGaussianReadingDoesNotUnderflow) {
  // exp(-(100 - v)^2 / 0.02) underflows to 0 for every v; the update is relative, so the cell goes to 1.
  auto b = discrete_belief(std::make_shared<test::GridTestProblem>());
  auto post = read(b, {Measurement::point(6, 100.0, SensorNoise::gaussian(0.01))});
  const auto p = probabilities(*post, 6);
  for (double x : p) EXPECT_TRUE(std::isfinite(x));
  EXPECT_NEAR(p[2], 1.0, 1e-12);
  EXPECT_NEAR(post->mean(6), 1.0, 1e-12);
  // Variance 0 behaves as an exact reading.
  EXPECT_EQ(read(b, {Measurement::point(6, 0.4, SensorNoise::gaussian(0.0))})->mean(6), 0.5);
}

TEST(DiscreteBelief, RepeatedReadingsAccumulate) {
  // Two readings 0.4 (variance 0.25) equal one reading 0.4 with variance 0.125.
  auto b = discrete_belief(std::make_shared<test::GridTestProblem>());
  auto twice = read(b, {Measurement::point(5, 0.4, SensorNoise::gaussian(0.25)), Measurement::point(5, 0.4, SensorNoise::gaussian(0.25))});
  auto once = read(b, {Measurement::point(5, 0.4, SensorNoise::gaussian(0.125))});
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(probabilities(*twice, 5)[j], probabilities(*once, 5)[j], 1e-14);
}

TEST(DiscreteBelief, SampleFrequenciesMatchTheProbabilities) {
  auto b = read(discrete_belief(std::make_shared<test::GridTestProblem>()), {Measurement::point(3, 0.4, SensorNoise::gaussian(0.25))});
  const auto p = probabilities(*b, 3);
  std::vector<int> counts(3, 0);
  Rng rng(2024);
  const std::vector<int> where{3};
  std::vector<double> out(1);
  constexpr int draws = 20000;
  for (int d = 0; d < draws; ++d) {
    b->sample_field(where, rng, out);
    counts[static_cast<int>(std::lround(out[0] * 2))]++;
  }
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(counts[j] / double(draws), p[j], 0.015) << j;
}

// ---- Footprints: one reading of a weighted sum of cells ----
//
// The discrete belief keeps one independent distribution per cell, which cannot hold the coupling a
// footprint reading creates. Each covered cell c is updated by its marginal under a Gaussian view of the
// rest of the footprint (plugins/discrete/discrete_belief.cpp): the reading given c = v is
// w_c v + sum_{j != c} w_j mean_j with noise variance s2 + sum_{j != c} w_j^2 var_j. That is exact when
// the other cells of the footprint are known (variance 0), and an approximation otherwise.

Measurement footprint(std::vector<MeasurementTerm> terms, double reading, SensorNoise noise) {
  Measurement m;
  for (const auto& t : terms) m.terms.push_back(t);
  m.reading = reading;
  m.noise = noise;
  return m;
}

// The posterior marginal of `cell` after a Gaussian reading of sum_i w_i f(c_i) with noise variance s2, by
// enumerating the joint values of the footprint's cells under `b` (independent cells).
std::vector<double> brute_force_marginal(const FieldBelief& b, const std::vector<MeasurementTerm>& terms,
                                         double reading, double s2, int cell) {
  const FieldProblem& problem = b.problem();
  const auto target_support = discrete_field(problem).value_support(cell);
  std::vector<double> marginal(target_support.size(), 0.0);
  std::vector<std::size_t> index(terms.size(), 0);
  for (;;) {
    double value = 0.0, prior = 1.0;
    std::size_t target = 0;
    for (std::size_t i = 0; i < terms.size(); ++i) {
      const int c = terms[i].location;
      value += terms[i].weight * discrete_field(problem).value_support(c)[index[i]];
      prior *= b.probabilities(c)[index[i]];
      if (c == cell) target = index[i];
    }
    marginal[target] += prior * std::exp(-0.5 * (reading - value) * (reading - value) / s2);
    std::size_t i = 0;
    while (i < terms.size() && ++index[i] == discrete_field(problem).value_support(terms[i].location).size()) index[i++] = 0;
    if (i == terms.size()) break;
  }
  double total = 0.0;
  for (double p : marginal) total += p;
  for (double& p : marginal) p /= total;
  return marginal;
}

TEST(DiscreteBelief, ExactFootprintOverKnownOtherCellsCollapsesTheCell) {
  // Location 0 is known to be 0 (its support is {0}); location 4 is uniform over {0, 0.5, 1}. An exact
  // reading 0.25 of their average says 0.5 f(4) = 0.25: f(4) = 0.5.
  auto b = discrete_belief(mixed_grid());
  auto post = read(b, {footprint({{0, 0.5}, {4, 0.5}}, 0.25, SensorNoise::exact())});
  EXPECT_EQ(probabilities(*post, 4), (std::vector<double>{0.0, 1.0, 0.0}));
  EXPECT_EQ(post->mean(4), 0.5);
  EXPECT_EQ(post->variance(4), 0.0);
  EXPECT_EQ(post->mean(0), 0.0);
  EXPECT_NEAR(post->total_variance(), b->total_variance() - 1.0 / 6.0, 1e-15);
  for (int v = 1; v < 9; ++v) {
    if (v == 4) continue;
    EXPECT_EQ(probabilities(*post, v), probabilities(*b, v)) << v;
  }

  // A cell known from an earlier exact reading counts the same: f(3) = 1 read exactly, then the average
  // of 3 and 5 read exactly as 0.75: f(5) = 0.5. The known cell stays as it was.
  auto known = read(discrete_belief(std::make_shared<test::GridTestProblem>()),
                    {Measurement::point(3, 1.0, SensorNoise::exact())});
  auto both = read(known, {footprint({{3, 0.5}, {5, 0.5}}, 0.75, SensorNoise::exact())});
  EXPECT_EQ(probabilities(*both, 5), (std::vector<double>{0.0, 1.0, 0.0}));
  EXPECT_EQ(probabilities(*both, 3), (std::vector<double>{0.0, 0.0, 1.0}));
  EXPECT_NEAR(both->total_variance(), known->total_variance() - 1.0 / 6.0, 1e-15);

  // A difference: f(4) - f(0) read exactly as 1: f(4) = 1.
  auto difference = read(b, {footprint({{4, 1.0}, {0, -1.0}}, 1.0, SensorNoise::exact())});
  EXPECT_EQ(probabilities(*difference, 4), (std::vector<double>{0.0, 0.0, 1.0}));
}

TEST(DiscreteBelief, GaussianFootprintOverKnownOtherCellsIsTheExactPosterior) {
  // The average of three cells with Gaussian noise: location 0 known by its support (0), location 1 (a
  // rock over {0, 1}) known from an exact reading (1), location 4 uniform over {0, 0.5, 1}. With the rest
  // known the Gaussian view is the exact likelihood, so cell 4 gets the exact posterior marginal.
  auto b = read(discrete_belief(mixed_grid()), {Measurement::point(1, 1.0, SensorNoise::exact())});
  ASSERT_EQ(b->variance(1), 0.0);
  const std::vector<MeasurementTerm> terms{{0, 1.0 / 3.0}, {1, 1.0 / 3.0}, {4, 1.0 / 3.0}};
  for (double reading : {0.3, 0.5, 0.61, 0.9}) {
    auto post = read(b, {footprint(terms, reading, SensorNoise::gaussian(0.01))});
    const auto exact = brute_force_marginal(*b, terms, reading, 0.01, 4);
    const auto p = probabilities(*post, 4);
    ASSERT_EQ(p.size(), 3u);
    for (std::size_t j = 0; j < 3; ++j) EXPECT_NEAR(p[j], exact[j], 1e-14) << "reading " << reading << " value " << j;
    // By hand for 0.5: the footprint reads 1/3 + f(4)/3, i.e. 1/3, 1/2, 2/3; weights exp(-(0.5 - x)^2 / 0.02).
    if (reading == 0.5) {
      const double a = std::exp(-(1.0 / 6.0) * (1.0 / 6.0) / 0.02), c = 1.0;
      EXPECT_NEAR(p[0], a / (2 * a + c), 1e-14);
      EXPECT_NEAR(p[1], c / (2 * a + c), 1e-14);
    }
    // The known cells are untouched.
    EXPECT_EQ(probabilities(*post, 1), (std::vector<double>{0.0, 1.0}));
    EXPECT_EQ(post->mean(0), 0.0);
  }
  // Two terms, one of them known: a difference f(5) - f(1) = f(5) - 1 read as -0.4 with variance 0.05.
  const std::vector<MeasurementTerm> pair{{5, 1.0}, {1, -1.0}};
  auto post = read(b, {footprint(pair, -0.4, SensorNoise::gaussian(0.05))});
  const auto exact = brute_force_marginal(*b, pair, -0.4, 0.05, 5);
  for (std::size_t j = 0; j < 3; ++j) EXPECT_NEAR(probabilities(*post, 5)[j], exact[j], 1e-14) << j;
}

TEST(DiscreteBelief, GaussianFootprintOverUncertainCellsIsTheDocumentedApproximation) {
  // Both cells of an average uncertain (uniform over {0, 0.5, 1}): each is updated from the reading
  // 0.5 f(3) + 0.5 f(5) = 0.6 (variance 0.04) with the other seen as Gaussian (mean 0.5, variance 1/6):
  // p(v) proportional to exp(-(0.6 - 0.5 v - 0.25)^2 / (2 (0.04 + 0.25 / 6))). Not the exact marginal (which
  // couples the two cells: 0.2343, 0.3914, 0.3743 against 0.2068, 0.4118, 0.3814 here), but close to it.
  auto b = discrete_belief(std::make_shared<test::GridTestProblem>());
  const std::vector<MeasurementTerm> terms{{3, 0.5}, {5, 0.5}};
  auto post = read(b, {footprint(terms, 0.6, SensorNoise::gaussian(0.04))});
  const double s2 = 0.04 + 0.25 / 6.0;
  std::vector<double> view;
  for (double v : {0.0, 0.5, 1.0}) view.push_back(std::exp(-0.5 * (0.6 - 0.5 * v - 0.25) * (0.6 - 0.5 * v - 0.25) / s2));
  const double total = view[0] + view[1] + view[2];
  const auto exact = brute_force_marginal(*b, terms, 0.6, 0.04, 3);
  for (int cell : {3, 5}) {
    const auto p = probabilities(*post, cell);
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_NEAR(p[j], view[j] / total, 1e-14) << "cell " << cell << " value " << j;
      EXPECT_NEAR(p[j], exact[j], 0.05) << "cell " << cell << " value " << j;
    }
  }
  EXPECT_NEAR(exact[0], 0.2343406245428551, 1e-12);
  EXPECT_NEAR(view[0] / total, 0.20678916268620828, 1e-12);
}

TEST(DiscreteBelief, OnTheRover) {
  if (!test::plugins().find("rover")) GTEST_SKIP() << "the rover plugin is not built";
  auto rover = test::make_field_problem("rover");
  ASSERT_TRUE(rover);
  auto b = discrete_belief(rover);
  // Sample types 0, 0.1, ..., 0.9 uniform: mean 0.45, variance (beta^2 - 1) / (12 beta^2) = 0.0825.
  for (int v = 0; v < rover->graph().size(); ++v) {
    EXPECT_NEAR(b->mean(v), 0.45, 1e-12);
    EXPECT_NEAR(b->variance(v), 0.0825, 1e-12);
    ASSERT_EQ(probabilities(*b, v).size(), 10u);
  }
  EXPECT_NEAR(b->total_variance(), 8.25, 1e-10);
  // A drill at the start collapses it; a spectrometer reading narrows a neighbour.
  auto post = read(b, {Measurement::point(0, 0.0, SensorNoise::exact()), Measurement::point(1, 0.31, SensorNoise::gaussian(0.01))});
  EXPECT_EQ(post->variance(0), 0.0);
  EXPECT_LT(post->variance(1), 0.01);
  EXPECT_NEAR(post->mean(1), 0.3, 0.03);
}

// `prior = problem`: the belief starts from the rover's exact marginal of its field generator. Worked by
// hand for 10 types: the start (1,1) holds 0.0; a corner has 2 neighbours, so P(0.0) = 0.05 + 0.95 x
// P(both initial types 0) = 0.05 + 0.95 / 100; an edge cell has 3, and its rounded mean is 0.0 for a sum of
// 0 or 1 (4 of 1000 triples): 0.05 + 0.95 x 0.004; an interior cell reads 0.9 for a sum of 34..36 of 4
// types (10 + 4 + 1 of 10^4): 0.95 x 0.0015.
TEST(DiscreteBelief, ProblemPriorIsTheRoversExactMarginal) {
  const auto problem = test::make_field_problem("rover", {});
  auto model = make_belief_model(test::component("discrete", {"prior=problem"}));
  Rng rng(1);
  const auto b = std::dynamic_pointer_cast<const FieldBelief>(model->initial_belief(problem, rng));
  ASSERT_TRUE(b);
  const auto start = probabilities(*b, 0);
  EXPECT_DOUBLE_EQ(start[0], 1.0);
  EXPECT_DOUBLE_EQ(b->variance(0), 0.0);
  EXPECT_NEAR(probabilities(*b, 9)[0], 0.05 + 0.95 / 100.0, 1e-12);   // (10,1): a corner
  EXPECT_NEAR(probabilities(*b, 5)[0], 0.05 + 0.95 * 0.004, 1e-12);   // (6,1): an edge
  EXPECT_NEAR(probabilities(*b, 55)[9], 0.95 * 0.0015, 1e-12);        // (6,6): interior
  for (int v = 0; v < 100; ++v) {
    double total = 0.0;
    for (double p : probabilities(*b, v)) total += p;
    EXPECT_NEAR(total, 1.0, 1e-12) << "location " << v;
  }
  // The default is still uniform.
  EXPECT_DOUBLE_EQ(probabilities(*discrete_belief(problem), 55)[9], 0.1);
}

// The second method: the frequencies of the rover's own generator over many fields agree with the prior.
TEST(DiscreteBelief, ProblemPriorMatchesTheGeneratorsFrequencies) {
  const auto problem = test::make_field_problem("rover", {});
  auto model = make_belief_model(test::component("discrete", {"prior=problem"}));
  Rng rng(1);
  const auto b = std::dynamic_pointer_cast<const FieldBelief>(model->initial_belief(problem, rng));
  constexpr int fields = 20000;
  const std::vector<int> cells{9, 5, 55};
  std::vector<std::vector<int>> counts(cells.size(), std::vector<int>(10, 0));
  Rng world_rng(7);
  for (int f = 0; f < fields; ++f) {
    const auto world = problem->initial_state(world_rng);
    for (std::size_t c = 0; c < cells.size(); ++c)
      ++counts[c][static_cast<int>(std::lround(10.0 * as_field_state(*world).field[cells[c]]))];
  }
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (int k = 0; k < 10; ++k) {
      const double p = probabilities(*b, cells[c])[k];
      const double se = std::sqrt(p * (1.0 - p) / fields);
      EXPECT_NEAR(counts[c][k] / static_cast<double>(fields), p, 5.0 * se + 1e-12)
          << "location " << cells[c] << ", type " << k << " (seed 7)";
    }
}

// A problem that states no prior is refused with one clear line.
TEST(DiscreteBelief, ProblemPriorIsRefusedWhereTheProblemHasNone) {
  auto model = make_belief_model(test::component("discrete", {"prior=problem"}));
  Rng rng(1);
  EXPECT_THROW(model->initial_belief(mixed_grid(), rng), UsageError);
}

}  // namespace
}  // namespace aippms
