// The `latent` belief plugin: its Gibbs posterior against exact enumeration on a 2 x 2 rover, its prior
// against the rover's exact marginal, exact readings, and its refusals. What every belief must do is in
// belief_conformance_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "support/interfaces.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/latent_field.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

std::shared_ptr<const FieldBelief> latent_belief(const std::shared_ptr<const FieldProblem>& problem,
                                                 const std::vector<std::string>& settings = {}) {
  auto model = make_belief_model(test::component("latent", settings));
  Rng rng(3);
  return std::dynamic_pointer_cast<const FieldBelief>(model->initial_belief(problem, rng));
}

std::vector<double> probabilities(const FieldBelief& b, int v) {
  auto p = b.probabilities(v);
  return {p.begin(), p.end()};
}

class LatentBelief : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::plugins().find("rover")) GTEST_SKIP() << "the rover plugin is not built";
  }
};

// The second method: on a 2 x 2 rover (cells 0 = (1,1) the start, 1 = (2,1), 2 = (1,2), 3 = (2,2); cells 1
// and 2 both have the latents of cells 0 and 3 as parents, cell 3 those of 1 and 2), the posterior after two
// spectrometer readings, summed over all 10^4 latent values with the problem's own value_given_latents.
TEST_F(LatentBelief, MatchesExactEnumerationOnATwoByTwoRover) {
  const auto rover = test::make_field_problem("rover", {"size=2"});
  ASSERT_TRUE(rover);
  const LatentFieldModel* model = latent_field_model(*rover);
  ASSERT_NE(model, nullptr);
  ASSERT_EQ(model->latent_count(), 4);
  const std::vector<Measurement> readings{Measurement::point(1, 0.8, SensorNoise::gaussian(0.01)),
                                          Measurement::point(3, 0.3, SensorNoise::gaussian(0.01))};
  const auto b = latent_belief(rover, {"sweeps=40000", "burn_in=200"});
  const auto post = b->conditioned(b->agent(), readings);

  // evidence[c][j]: the readings' likelihood at cell c's value j.
  std::array<std::array<double, 10>, 4> evidence{};
  for (auto& e : evidence) e.fill(1.0);
  for (const Measurement& m : readings)
    for (int j = 0; j < 10; ++j) evidence[m.location()][j] *= rover->reading_likelihood(m, j / 10.0);
  std::array<std::array<double, 10>, 4> exact{};
  double total = 0.0;
  std::array<int, 4> z{};
  std::vector<int> parent_values;
  std::array<std::array<double, 10>, 4> given{};
  for (int code = 0; code < 10000; ++code) {
    for (int l = 0, c = code; l < 4; ++l, c /= 10) z[l] = c % 10;
    double weight = 1.0;
    std::array<double, 4> explained{};
    for (int c = 0; c < 4; ++c) {
      parent_values.clear();
      for (int p : model->latent_parents(c)) parent_values.push_back(z[p]);
      model->value_given_latents(c, parent_values, given[c]);
      explained[c] = 0.0;
      for (int j = 0; j < 10; ++j) explained[c] += given[c][j] * evidence[c][j];
      weight *= explained[c];
    }
    total += weight;
    for (int c = 0; c < 4; ++c)
      for (int j = 0; j < 10; ++j) exact[c][j] += weight * given[c][j] * evidence[c][j] / explained[c];
  }
  for (int c = 0; c < 4; ++c)
    for (int j = 0; j < 10; ++j)
      EXPECT_NEAR(probabilities(*post, c)[j], exact[c][j] / total, 0.01) << "cell " << c << ", value " << j;
  // Cell 2 was never read, yet it shares both parents with cell 1: its posterior is not its prior (a
  // per-cell belief would leave it there).
  double moved = 0.0;
  for (int j = 0; j < 10; ++j) moved += std::abs(exact[2][j] / total - discrete_field(*rover).value_prior(2)[j]);
  EXPECT_GT(moved, 0.2);
}

// With no reading, the marginals are the generator's: the rover's exact value_prior, within the Monte Carlo
// error of the kept sweeps.
TEST_F(LatentBelief, StartsAtTheRoversExactMarginal) {
  const auto rover = test::make_field_problem("rover");
  const auto b = latent_belief(rover, {"sweeps=4000"});
  for (int v : {0, 5, 9, 55, 99})
    for (int j = 0; j < 10; ++j)
      EXPECT_NEAR(probabilities(*b, v)[j], discrete_field(*rover).value_prior(v)[j], 0.02) << "location " << v << ", value " << j;
  EXPECT_DOUBLE_EQ(b->variance(0), 0.0);  // the start holds 0.0
}

// A drill is exact: the cell is certain, and every sample holds the drilled value.
TEST_F(LatentBelief, ExactReadingIsCertainAndSampled) {
  const auto rover = test::make_field_problem("rover");
  const auto b = latent_belief(rover);
  const auto post = b->conditioned(b->agent(), std::vector{Measurement::point(44, 0.7, SensorNoise::exact())});
  EXPECT_NEAR(probabilities(*post, 44)[7], 1.0, 1e-12);
  EXPECT_NEAR(post->mean(44), 0.7, 1e-12);
  Rng rng(5);
  std::vector<double> out(1);
  for (int d = 0; d < 200; ++d) {
    post->sample_field(std::vector{44}, rng, out);
    EXPECT_DOUBLE_EQ(out[0], 0.7);
  }
  // The diagonal neighbour (6,6) shares two generating cells with (5,5): a high value there raises it.
  EXPECT_GT(post->mean(55), b->mean(55) + 0.02);
}

// The second method on the real generator: over rover fields drawn by the problem itself, with readings
// of 35 cells (1 to 3 each, the rover's rounded noise) and 5 drills, the joint posterior gives the true
// values of the read cells a better log score than the per-cell belief with the exact prior, which
// ignores what neighbouring readings say (measured: about -0.73 against -0.76 per cell on 30 fields).
TEST_F(LatentBelief, ScoresTheTruthBetterThanThePerCellBelief) {
  const auto rover = test::make_field_problem("rover");
  auto latent = make_belief_model(test::component("latent"));
  auto per_cell = make_belief_model(test::component("discrete", {"prior=problem"}));
  double score[2] = {0.0, 0.0};
  for (int w = 0; w < 15; ++w) {
    Rng rng(100 + w);
    const auto world = rover->initial_state(rng);
    const auto& field = as_field_state(*world).field;
    std::vector<Measurement> ms;
    std::vector<int> read;
    for (int i = 0; i < 35; ++i) {
      const int c = rng.uniform_int(100);
      for (int r = 1 + rng.uniform_int(3); r > 0; --r)
        ms.push_back(Measurement::point(c, field[c] + std::round(10.0 * rng.normal(0.0, 0.1)) / 10.0,
                                        SensorNoise::gaussian(0.01)));
      read.push_back(c);
    }
    for (int i = 0; i < 5; ++i) ms.push_back(Measurement::point(read[i], field[read[i]], SensorNoise::exact()));
    Rng r1(1), r2(1);
    const auto a = std::dynamic_pointer_cast<const FieldBelief>(latent->initial_belief(rover, r1));
    const auto b = std::dynamic_pointer_cast<const FieldBelief>(per_cell->initial_belief(rover, r2));
    const std::shared_ptr<const FieldBelief> posterior[2] = {a->conditioned(a->agent(), ms), b->conditioned(b->agent(), ms)};
    std::sort(read.begin(), read.end());
    read.erase(std::unique(read.begin(), read.end()), read.end());
    for (int c : read)
      for (int m = 0; m < 2; ++m)
        score[m] += std::log(std::max(posterior[m]->probabilities(c)[std::lround(10.0 * field[c])], 1e-12));
  }
  EXPECT_GT(score[0], score[1] + 5.0) << "latent " << score[0] << ", per cell " << score[1];
}

// The same readings give the same belief, whatever the calls that brought them.
TEST_F(LatentBelief, DependsOnlyOnTheReadings) {
  const auto rover = test::make_field_problem("rover");
  const auto b = latent_belief(rover);
  const std::vector<Measurement> ms{Measurement::point(11, 0.6, SensorNoise::gaussian(0.01)),
                                    Measurement::point(22, 0.2, SensorNoise::gaussian(0.01))};
  const auto once = b->conditioned(b->agent(), ms);
  const auto twice = b->conditioned(b->agent(), std::span(ms).first(1))->conditioned(b->agent(), std::span(ms).last(1));
  for (int v = 0; v < 100; ++v) EXPECT_EQ(probabilities(*once, v), probabilities(*twice, v)) << v;
}

// Problems without a latent model: the registry refuses them before a run, and the belief itself refuses
// an instance whose generator has none (5 rock types: rounded means such as 0.1 are no sample type).
TEST_F(LatentBelief, RefusesProblemsWithoutALatentModel) {
  if (test::plugins().find("isrs")) {
    const auto why = test::refusal("isrs", "latent", "hindsight");
    ASSERT_TRUE(why);
    EXPECT_NE(why->find("latent field"), std::string::npos) << *why;
  }
  const auto rover5 = test::make_field_problem("rover", {"sample_types=5"});
  auto model = make_belief_model(test::component("latent"));
  Rng rng(1);
  try {
    model->initial_belief(rover5, rng);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("latent"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aippms
