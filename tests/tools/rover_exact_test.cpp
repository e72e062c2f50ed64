// tools/rover_exact: the exact Bayes-optimal value of small rovers, against values worked out by hand
// and by a direct formula.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "support/interfaces.hpp"
#include "aippms/core/field.hpp"
#include "support/command.hpp"
#include "support/plugins.hpp"

namespace aippms::test {
namespace {

// The value the tool prints ("Bayes-optimal value: V (exact within [L, U]) ...").
double printed_value(const CommandResult& r) {
  const auto at = r.out.find("Bayes-optimal value: ");
  EXPECT_NE(at, std::string::npos) << r.out << r.err;
  return at == std::string::npos ? NAN : std::stod(r.out.substr(at + 21));
}

CommandResult exact(const std::string& arguments) { return run_program(AIPPMS_ROVER_EXACT_PATH, arguments); }

// A 2 x 2 rover: start (1,1) holds 0.0, the goal (2,2) is a diagonal move (sqrt 2) away, a drill costs 3.
// With B = 5 only one drill fits, the start's sure +1.
TEST(RoverExact, OneDrillFitsAndTheStartPaysForSure) {
  const auto r = exact("--size 2 --budget 5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(printed_value(r), 1.0, 1e-12);
}

// With B = 8 the only second drill is at the goal after the diagonal (3 + sqrt 2 + 3 < 8; a corner on the
// way costs 8, not below it, and there is no budget to read twice). Noise-free, the move's reading names
// the goal's value, and the drill pays unless it is 0.0 again: V = 1 + 1 - P(goal = 0.0), with P(goal =
// 0.0) = 0.05 + 0.95 P(both of its two parents' initial types are 0) = 0.05 + 0.95 / 100.
TEST(RoverExact, NoiseFreeReadingsNameTheValue) {
  const auto r = exact("--size 2 --budget 8 --sigma-s 0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(printed_value(r), 2.0 - (0.05 + 0.95 / 100.0), 1e-12);
}

// With noise the agent drills the goal after its one reading r when the posterior expected reward is
// positive: V = 1 + sum_r max(0, sum_v prior(v) w(r - v) (v != 0 ? 1 : -1)), w the discretized noise law
// in tenths, w(k) proportional to exp(-k^2 / (2 (10 sigma_s)^2)).
TEST(RoverExact, OneNoisyReadingAgreesWithTheDirectFormula) {
  const double sigma_s = 0.1;
  const auto problem = make_field_problem("rover", {"size=2", "budget=8", "field=independent", "noise=discretized"});
  const auto prior = discrete_field(*problem).value_prior(3);
  std::vector<double> w;
  double total = 0.0;
  for (int k = -12; k <= 12; ++k) total += w.emplace_back(std::exp(-0.5 * k * k / (100.0 * sigma_s * sigma_s)));
  double expected = 1.0;
  for (int r = -12; r <= 9 + 12; ++r) {
    double gain = 0.0;
    for (int v = 0; v < 10; ++v)
      if (std::abs(r - v) <= 12) gain += prior[v] * w[r - v + 12] / total * (v != 0 ? 1.0 : -1.0);
    expected += std::max(0.0, gain);
  }
  const auto r = exact("--size 2 --budget 8 --sigma-s 0.1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(printed_value(r), expected, 1e-9);
  EXPECT_LT(expected, 2.0 - (0.05 + 0.95 / 100.0));  // the noise costs something
}

TEST(RoverExact, BadOptionsAreOneLineWithExitCode2) {
  for (const std::string bad : {"--prune 2", "--size 1", "--budget 1", "--no-such-flag"}) {
    const auto r = exact(bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.out << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << bad << ": " << r.err;
  }
}

}  // namespace
}  // namespace aippms::test
