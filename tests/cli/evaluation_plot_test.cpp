// `aippms plot` on a run whose evaluation skipped steps (evaluation_every): the trajectory figure's data
// has the measured steps only, each with the trials measured there.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "support/command.hpp"

namespace aippms::test {
namespace {

TEST(CliPlot, StepsTheEvaluationSkippedAreLeftOutOfTheTrajectory) {
  const auto dir = fresh_dir("evaluation_plot_test", "every");
  const auto run = run_cli("run --problem rover --set size=5 --set budget=14 --set iterations=20 --evaluation-every 3 "
                           "--trials 1 --jobs 1 --out " + dir.string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto plot = run_cli("plot " + dir.string() + " --no-render");
  ASSERT_EQ(plot.exit_code, 0) << plot.err;
  std::ifstream in(dir / "figures" / "trajectory.dat");
  std::vector<int> steps;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    int step = -1;
    words >> step;
    steps.push_back(step);
  }
  ASSERT_GE(steps.size(), 3u);
  // Step 0 (before the first action), then every third step, and the last one whatever its number.
  EXPECT_EQ(steps[0], 0);
  for (std::size_t i = 1; i + 1 < steps.size(); ++i) EXPECT_EQ(steps[i], static_cast<int>(3 * i)) << i;
  EXPECT_GT(steps.back(), steps[steps.size() - 2]);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aippms::test
