// `aippms experiment` end to end: the table, --resume after a killed run, refusing to overwrite.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "support/command.hpp"
#include "support/trials.hpp"

namespace aippms::test {
namespace {

const std::string experiment = std::string(AIPPMS_SOURCE_DIR) + "/tests/fixtures/experiments/small_rover.toml";

std::filesystem::path fresh_dir(const std::string& name) { return aippms::test::fresh_dir("experiment_test", name); }

TEST(CliExperiment, RunsTheSweepAndPrintsThePaperShapedTable) {
  const auto dir = fresh_dir("table");
  const auto r = run_cli("experiment " + experiment + " --jobs 2 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_contains(r.out, {"| budget | MCTS-DPW | Random rollouts only |", "| 12 | ", " [1.50] |", "**"});
  EXPECT_EQ(lines_of(dir / "trials.jsonl").size(), 12u);
  EXPECT_NE(read_file(dir / "table.md").find("| budget | MCTS-DPW |"), std::string::npos);
  // A second run into the same folder must say what to do rather than overwrite.
  const auto again = run_cli("experiment " + experiment + " --out " + dir.string());
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.err.find("exists: add --resume to continue that run, or --fresh to start over"), std::string::npos)
      << again.err;
  std::filesystem::remove_all(dir);
}

TEST(CliExperiment, ResumingAKilledSweepEndsWithExactlyTheTrialsOfAnUninterruptedRun) {
  const auto whole = fresh_dir("whole"), killed = fresh_dir("killed");
  ASSERT_EQ(run_cli("experiment " + experiment + " --jobs 2 --out " + whole.string()).exit_code, 0);
  ASSERT_EQ(run_cli("experiment " + experiment + " --jobs 1 --out " + killed.string()).exit_code, 0);
  // What a kill leaves: the first five finished lines and a line cut in the middle.
  auto lines = lines_of(killed / "trials.jsonl");
  ASSERT_EQ(lines.size(), 12u);
  {
    std::ofstream out(killed / "trials.jsonl");
    for (int i = 0; i < 5; ++i) out << lines[i] << "\n";
    out << lines[5].substr(0, lines[5].size() / 2);
  }
  const auto resumed = run_cli("experiment " + experiment + " --jobs 2 --resume --out " + killed.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("resuming: 5 of 12 trials already done"), std::string::npos) << resumed.err;
  const auto a = outcomes(whole / "trials.jsonl"), b = outcomes(killed / "trials.jsonl");
  EXPECT_EQ(a.size(), 12u);
  EXPECT_EQ(a, b);
  // Resuming a finished run runs nothing and changes nothing.
  const auto nothing = run_cli("experiment " + experiment + " --resume --out " + killed.string());
  EXPECT_NE(nothing.err.find("resuming: 12 of 12 trials already done"), std::string::npos) << nothing.err;
  EXPECT_EQ(outcomes(killed / "trials.jsonl"), a);
  std::filesystem::remove_all(whole);
  std::filesystem::remove_all(killed);
}

TEST(CliExperiment, ABrokenFileIsOneLineWithItsLineNumberAndExitCode2) {
  const auto file = std::filesystem::temp_directory_path() / "aippms_broken_experiment.toml";
  std::ofstream(file) << "problem = \"rover\"\n[[configuration]]\nname = \"A\"\nbelief = \"gp\"\nsolver = \"nosuch\"\n";
  const auto r = run_cli("experiment " + file.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(file.string() + ":2: configuration 'A' (): unknown solver 'nosuch'"), std::string::npos) << r.err;
  const auto missing = run_cli("experiment /no/such.toml");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("/no/such.toml: no such file"), std::string::npos) << missing.err;
}

// A full disk (a 16 kB tmpfs, smaller than the sweep's results) stops the sweep with one line and exit 1,
// with no table printed or written from the partial data; with room again, --resume completes it and
// the results equal an uninterrupted run's. Mounting needs root: elsewhere the test is skipped.
TEST(CliExperiment, AFullDiskStopsTheSweepWithOneLineAndResumeCompletesIt) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to mount a small tmpfs";
  const auto mount_point = fresh_dir("full_disk");
  std::filesystem::create_directories(mount_point);
  if (std::system(("mount -t tmpfs -o size=16k tmpfs " + mount_point.string() + " 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here";
  const auto out = mount_point / "results";
  const auto full = run_cli("experiment " + experiment + " --jobs 2 --out " + out.string());
  EXPECT_EQ(full.exit_code, 1);
  EXPECT_EQ(line_count(full.err.substr(full.err.find("aippms: error"))), 1) << full.err;
  EXPECT_NE(full.err.find("No space left on device"), std::string::npos) << full.err;
  EXPECT_EQ(full.out.find("MCTS-DPW"), std::string::npos) << "a table from partial data:\n" << full.out;
  EXPECT_FALSE(std::filesystem::exists(out / "table.md"));

  ASSERT_EQ(std::system(("mount -o remount,size=4m " + mount_point.string()).c_str()), 0);
  const auto resumed = run_cli("experiment " + experiment + " --jobs 2 --resume --out " + out.string());
  EXPECT_EQ(resumed.exit_code, 0) << resumed.err;
  const auto reference = fresh_dir("full_disk_reference");
  ASSERT_EQ(run_cli("experiment " + experiment + " --jobs 2 --out " + reference.string()).exit_code, 0);
  EXPECT_EQ(outcomes(out / "trials.jsonl"), outcomes(reference / "trials.jsonl"));
  EXPECT_EQ(std::system(("umount " + mount_point.string()).c_str()), 0);
  std::filesystem::remove_all(mount_point);
  std::filesystem::remove_all(reference);
}

}  // namespace
}  // namespace aippms::test
