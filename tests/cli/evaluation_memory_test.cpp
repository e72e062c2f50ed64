// `aippms experiment` checks memory for the trials it runs at once (--jobs), as `aippms run` does.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "support/command.hpp"

namespace aippms::test {
namespace {

TEST(CliExperiment, TheMemoryEstimateCountsTheTrialsRunAtOnce) {
  const auto dir = fresh_dir("evaluation_memory_test", "jobs");
  std::filesystem::create_directories(dir);
  const auto file = dir / "big.toml";
  std::ofstream(file) << "problem = \"rover\"\ntrials = 8\nseed = 1\nfigures = false\n"
                         "[set]\nsize = 200\nbudget = 400\nevaluation_grid = \"fine\"\n"
                         "[[configuration]]\nname = \"MCTS-DPW\"\nsolver = \"mcts_dpw\"\n";
  // 424 MB a trial on the fine grid (CliRun.TheMemoryEstimateCountsTrialsRunAtOnce): 8 at once do not fit
  // in 1.5 GB.
  const std::string limit = "ulimit -v 1500000;";
  const auto r = run_cli("experiment " + file.string() + " --jobs 8 --out " + (dir / "out").string(), limit);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("8 trials at once (424 MB each)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("fewer --jobs"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "trials.jsonl"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aippms::test
