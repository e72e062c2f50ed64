// `aippms experiment FILE --only / --cells / --set`: a part of the sweep, said in the table, recorded in the
// folder, and refused by --resume and --collect for a folder made with other filters.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/command.hpp"
#include "support/trials.hpp"

namespace aippms::test {
namespace {

const std::string experiment = std::string(AIPPMS_SOURCE_DIR) + "/tests/fixtures/experiments/small_rover.toml";

std::filesystem::path fresh_dir(const std::string& name) {
  return aippms::test::fresh_dir("experiment_filters_test", name);
}

TEST(CliExperimentFilters, OnlyAndCellsRunThatPartAndTheTableSaysSo) {
  const auto dir = fresh_dir("slice");
  const auto r = run_cli("experiment " + experiment + " --only MCTS-DPW --cells budget=16 --jobs 2 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("small rover (filtered: --only MCTS-DPW --cells budget=16)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| budget | MCTS-DPW |\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("| 12 |"), std::string::npos) << r.out;
  // The paper value follows its cell: budget 16's is "fails".
  EXPECT_NE(r.out.find("| 16 | "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[fails] |"), std::string::npos) << r.out;
  const auto lines = lines_of(dir / "trials.jsonl");
  ASSERT_EQ(lines.size(), 3u);
  for (const auto& line : lines) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["label"], "MCTS-DPW");
    EXPECT_EQ(j["cell"], "budget=16");
  }
  const auto record = nlohmann::json::parse(read_file(dir / "filters.json"));
  EXPECT_EQ(record["only"], nlohmann::json::array({"MCTS-DPW"}));
  EXPECT_EQ(record["cells"], nlohmann::json::array({"budget=16"}));
  // The same trials as in the whole sweep: a slice changes no seed.
  const auto whole = fresh_dir("whole");
  ASSERT_EQ(run_cli("experiment " + experiment + " --jobs 2 --out " + whole.string()).exit_code, 0);
  const auto all = outcomes(whole / "trials.jsonl");
  for (const auto& [key, outcome] : outcomes(dir / "trials.jsonl")) EXPECT_EQ(all.at(key), outcome) << key;
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(whole);
}

TEST(CliExperimentFilters, SetOverridesEveryRunAndTheTrialsRecordIt) {
  const auto dir = fresh_dir("set");
  const auto r = run_cli("experiment " + experiment + " --cells budget=12 --set iterations=2 --jobs 2 --out " +
                         dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(filtered: --cells budget=12 --set iterations=2)"), std::string::npos) << r.out;
  for (const auto& line : lines_of(dir / "trials.jsonl")) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["params"]["solver"]["iterations"], 2) << line;
    EXPECT_EQ(j["origins"]["mcts_dpw.iterations"], "--set") << line;
  }
  // --resume with other filters (or none) is refused in one line; with the same ones it runs nothing.
  const auto other = run_cli("experiment " + experiment + " --resume --out " + dir.string());
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_EQ(line_count(other.err), 1) << other.err;
  EXPECT_NE(other.err.find("--resume " + dir.string() + ": the folder was made with --cells budget=12 --set "
                           "iterations=2, not no filters"), std::string::npos) << other.err;
  const auto same = run_cli("experiment " + experiment + " --cells budget=12 --set iterations=2 --resume --out " +
                            dir.string());
  EXPECT_EQ(same.exit_code, 0) << same.err;
  EXPECT_NE(same.err.find("resuming: 6 of 6 trials already done"), std::string::npos) << same.err;
  std::filesystem::remove_all(dir);
}

TEST(CliExperimentFilters, CollectRefusesShardsMadeWithOtherFilters) {
  const auto dir = fresh_dir("collect");
  const std::string filtered = "experiment " + experiment + " --only MCTS-DPW --out " + dir.string();
  ASSERT_EQ(run_cli(filtered + " --shard 1/2").exit_code, 0);
  ASSERT_EQ(run_cli(filtered + " --shard 2/2").exit_code, 0);
  const auto other = run_cli("experiment " + experiment + " --collect --out " + dir.string());
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_EQ(line_count(other.err), 1) << other.err;
  EXPECT_NE(other.err.find("--collect " + dir.string() + ": the folder was made with --only MCTS-DPW, not no filters"),
            std::string::npos) << other.err;
  const auto same = run_cli(filtered + " --collect");
  EXPECT_EQ(same.exit_code, 0) << same.err;
  EXPECT_NE(same.out.find("small rover (filtered: --only MCTS-DPW)"), std::string::npos) << same.out;
  EXPECT_EQ(lines_of(dir / "trials.jsonl").size(), 6u);
  std::filesystem::remove_all(dir);
}

TEST(CliExperimentFilters, UnknownNamesAreOneLineWithTheClosestAndExitCode2) {
  const std::string out = " --out " + fresh_dir("unknown").string();
  const std::pair<std::string, std::string> cases[] = {
      {"--only MCTS-DWP", "--only 'MCTS-DWP': " + experiment + " has no configuration of that name; closest: MCTS-DPW"},
      {"--cells budgt=12", "--cells 'budgt=12': 'budgt' is no grid axis of " + experiment + "; closest: budget"},
      {"--cells budget=13", "--cells 'budget=13': axis 'budget' has no value 13; closest: 12, 16"},
      {"--cells budget", "--cells 'budget': expected key=value"},
      {"--only MCTS-DPW,", "--only 'MCTS-DPW,': an empty name"},
      {"--set budget=20", "--set budget=20: 'budget' is a grid axis of " + experiment + ": choose its values with --cells"},
      {"--set nosuch=1", "unknown parameter 'nosuch'"},
  };
  for (const auto& [arguments, message] : cases) {
    const auto r = run_cli("experiment " + experiment + " " + arguments + out);
    EXPECT_EQ(r.exit_code, 2) << arguments;
    EXPECT_EQ(line_count(r.err), 1) << arguments << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << arguments << ": " << r.err;
  }
  std::filesystem::remove_all(fresh_dir("unknown"));
}

}  // namespace
}  // namespace aippms::test
