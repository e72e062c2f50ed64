// `aippms experiment --shard`, `--collect` and `--slurm`, checked against a single-machine run of the
// same file: the shards together hold exactly its trials, and the collected table is its table.
#include <gtest/gtest.h>

#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

#include "support/command.hpp"
#include "support/trials.hpp"

namespace aippms::test {
namespace {

const std::string experiment = std::string(AIPPMS_SOURCE_DIR) + "/tests/fixtures/experiments/small_rover.toml";
// Every variable --shard auto reads, unset, so that the environment ctest runs in cannot pick a shard.
const std::string no_shard_environment =
    "env -u AIPPMS_SHARD -u SLURM_ARRAY_TASK_ID -u SLURM_ARRAY_TASK_MIN -u SLURM_ARRAY_TASK_MAX "
    "-u SLURM_ARRAY_TASK_COUNT -u SLURM_ARRAY_TASK_STEP";

std::filesystem::path fresh_dir(const std::string& name) { return aippms::test::fresh_dir("shard_test", name); }

std::string shard_file(const std::filesystem::path& dir, int index, int count) {
  return (dir / ("trials.shard-" + std::to_string(index) + "-of-" + std::to_string(count) + ".jsonl")).string();
}

// A folder removed when the test process ends.
struct RemovedAtExit {
  std::filesystem::path dir;
  ~RemovedAtExit() {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
};

// The single-machine run every test compares with, made once per test process (and removed after it).
const std::filesystem::path& plain_run() {
  static const RemovedAtExit made{[] {
    auto d = fresh_dir("plain");
    const auto r = run_cli("experiment " + experiment + " --jobs 2 --out " + d.string());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return d;
  }()};
  return made.dir;
}

void run_shards(const std::filesystem::path& dir, int count) {
  for (int i = 1; i <= count; ++i) {
    const auto r = run_cli("experiment " + experiment + " --jobs 1 --shard " + std::to_string(i) + "/" +
                           std::to_string(count) + " --out " + dir.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("--collect --out"), std::string::npos) << r.out;
  }
}

void rewrite(const std::string& file, const std::vector<std::string>& lines, const std::string& last = "") {
  std::ofstream out(file, std::ios::trunc);
  for (const auto& l : lines) out << l << "\n";
  out << last;
}

// One line on stderr, exit code 2, naming `names`.
void expect_refused(const CommandResult& r, const std::string& names) {
  expect_one_line_error(r, 2, names);
}

TEST(CliShards, TheCollectedShardsAreTheSingleMachineRunTrialForTrialAndItsTable) {
  const auto dir = fresh_dir("three");
  run_shards(dir, 3);
  // Each shard's file starts with its header, and holds only its part.
  const auto first = lines_of(shard_file(dir, 1, 3));
  ASSERT_FALSE(first.empty());
  EXPECT_NE(first[0].find("\"aippms_shard\":\"1/3\""), std::string::npos) << first[0];
  EXPECT_NE(first[0].find("\"experiment_hash\":\"fnv1a64:"), std::string::npos) << first[0];
  EXPECT_NE(first[0].find("\"abi\":"), std::string::npos) << first[0];
  EXPECT_FALSE(std::filesystem::exists(dir / "trials.jsonl"));
  EXPECT_FALSE(std::filesystem::exists(dir / "table.md"));

  const auto collected = run_cli("experiment " + experiment + " --collect --out " + dir.string());
  ASSERT_EQ(collected.exit_code, 0) << collected.err;
  EXPECT_EQ(outcomes(dir / "trials.jsonl"), outcomes(plain_run() / "trials.jsonl"));
  EXPECT_EQ(outcomes(dir / "trials.jsonl").size(), 12u);
  EXPECT_EQ(without_planning_times(read_file(dir / "table.md")), without_planning_times(read_file(plain_run() / "table.md")));
  EXPECT_NE(collected.out.find(read_file(dir / "table.md").substr(read_file(dir / "table.md").find("| budget"))),
            std::string::npos) << collected.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "summary.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "figures/trajectory.dat"));

  // Byte for byte, planning times included: a single-machine run's own table from the collected trials
  // (its --resume of a finished run runs nothing and prints the table of the file).
  const auto copy = fresh_dir("three_copy");
  std::filesystem::create_directories(copy);
  std::filesystem::copy_file(dir / "trials.jsonl", copy / "trials.jsonl");
  const auto single = run_cli("experiment " + experiment + " --resume --out " + copy.string());
  ASSERT_EQ(single.exit_code, 0) << single.err;
  EXPECT_EQ(read_file(copy / "table.md"), read_file(dir / "table.md"));
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(copy);
}

TEST(CliShards, AutoTakesTheShardFromASlurmArrayOrAippmsShard) {
  const auto dir = fresh_dir("auto");
  // --array=0-3 (ids from 0), --array=1-4 given by count, and the generic variable.
  const auto a = run_cli("experiment " + experiment + " --shard auto --jobs 1 --out " + dir.string(),
                         no_shard_environment + " SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_MAX=3");
  EXPECT_EQ(a.exit_code, 0) << a.err;
  EXPECT_TRUE(std::filesystem::exists(shard_file(dir, 1, 4)));
  const auto b = run_cli("experiment " + experiment + " --shard auto --jobs 1 --out " + dir.string(),
                         no_shard_environment + " SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_COUNT=4");
  EXPECT_EQ(b.exit_code, 0) << b.err;
  EXPECT_TRUE(std::filesystem::exists(shard_file(dir, 2, 4)));
  for (const char* shard : {"3/4", "4/4"}) {
    const auto c = run_cli("experiment " + experiment + " --shard auto --jobs 1 --out " + dir.string(),
                           no_shard_environment + " AIPPMS_SHARD=" + shard);
    EXPECT_EQ(c.exit_code, 0) << c.err;
  }
  ASSERT_EQ(run_cli("experiment " + experiment + " --collect --out " + dir.string()).exit_code, 0);
  EXPECT_EQ(outcomes(dir / "trials.jsonl"), outcomes(plain_run() / "trials.jsonl"));
  std::filesystem::remove_all(dir);
}

TEST(CliShards, AKilledShardResumesToItsOwnTrialsAndTheCollectIsComplete) {
  const auto dir = fresh_dir("resume");
  run_shards(dir, 2);
  // What a SIGKILL leaves: the header, one finished line and a line cut in the middle.
  const auto lines = lines_of(shard_file(dir, 2, 2));
  ASSERT_GE(lines.size(), 4u);
  rewrite(shard_file(dir, 2, 2), {lines[0], lines[1]}, lines[2].substr(0, lines[2].size() / 2));

  // The collect names the file and line and says how to finish it; --partial collects what is there.
  const auto cut = run_cli("experiment " + experiment + " --collect --out " + dir.string());
  expect_refused(cut, shard_file(dir, 2, 2) + ":3: a line cut short");
  EXPECT_NE(cut.err.find("--shard 2/2 --resume"), std::string::npos) << cut.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "table.md"));
  const auto partial = run_cli("experiment " + experiment + " --collect --partial --out " + dir.string());
  ASSERT_EQ(partial.exit_code, 0) << partial.err;
  const std::size_t kept = lines_of(shard_file(dir, 1, 2)).size() - 1 + 1;
  EXPECT_NE(partial.out.find("(partial: " + std::to_string(kept) + " of 12 trials)"), std::string::npos) << partial.out;
  EXPECT_NE(partial.out.find("- MCTS-DPW (budget=12): "), std::string::npos) << partial.out;
  EXPECT_NE(read_file(dir / "table.md").find("(partial: "), std::string::npos);

  const auto resumed = run_cli("experiment " + experiment + " --shard 2/2 --resume --jobs 2 --out " + dir.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("shard 2/2: resuming: 1 of " + std::to_string(lines.size() - 1) + " trials already done"),
            std::string::npos) << resumed.err;
  EXPECT_EQ(lines_of(shard_file(dir, 2, 2))[0].find("\"aippms_shard\":\"2/2\"") != std::string::npos, true);
  ASSERT_EQ(run_cli("experiment " + experiment + " --collect --out " + dir.string()).exit_code, 0);
  EXPECT_EQ(outcomes(dir / "trials.jsonl"), outcomes(plain_run() / "trials.jsonl"));
  EXPECT_EQ(read_file(dir / "table.md").find("partial"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(CliShards, MissingTrialsAreListedWithTheCommandsThatRunThemAndNoTableIsMade) {
  const auto dir = fresh_dir("missing");
  ASSERT_EQ(run_cli("experiment " + experiment + " --shard 1/3 --jobs 2 --out " + dir.string()).exit_code, 0);
  const auto r = run_cli("experiment " + experiment + " --collect --out " + dir.string());
  EXPECT_EQ(r.exit_code, 2);
  expect_contains(r.err, {
      "aippms: missing: 'MCTS-DPW'", "--shard 2/3 --resume --out " + dir.string(),
      "--shard 3/3 --resume --out " + dir.string()});
  EXPECT_EQ(r.err.find("--shard 1/3 --resume"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("trials are missing from " + dir.string()), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_FALSE(std::filesystem::exists(dir / "table.md"));
  EXPECT_FALSE(std::filesystem::exists(dir / "trials.jsonl"));
  std::filesystem::remove_all(dir);
}

TEST(CliShards, BadShardsAreOneLineAndExitCode2) {
  const auto dir = fresh_dir("bad");
  for (const char* bad : {"0/0", "3/2", "a/b", "0/4", "1/0", "2", "1/100001"}) {
    const auto r = run_cli("experiment " + experiment + " --shard " + bad + " --out " + dir.string());
    expect_refused(r, std::string("--shard ") + bad + " is not allowed: expected I/N with 1 <= I <= N");
  }
  expect_refused(run_cli("experiment " + experiment + " --shard auto --out " + dir.string(), no_shard_environment),
                 "--shard auto: no shard in the environment");
  expect_refused(run_cli("experiment " + experiment + " --shard auto --out " + dir.string(),
                         no_shard_environment + " SLURM_ARRAY_TASK_ID=5"),
                 "neither SLURM_ARRAY_TASK_COUNT nor");
  expect_refused(run_cli("experiment " + experiment + " --shard auto --out " + dir.string(),
                         no_shard_environment + " SLURM_ARRAY_TASK_ID=9 SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX=4"),
                 "--shard auto (SLURM_ARRAY_TASK_ID=9): 9/4 is not allowed");
  expect_refused(run_cli("experiment " + experiment + " --shard auto --out " + dir.string(),
                         no_shard_environment + " AIPPMS_SHARD=5/4"),
                 "AIPPMS_SHARD=5/4 is not allowed");
  expect_refused(run_cli("experiment " + experiment + " --collect --shard 1/2 --out " + dir.string()),
                 "--collect and --shard exclude each other");
  expect_refused(run_cli("experiment " + experiment + " --partial --out " + dir.string()), "--partial goes with --collect");
  expect_refused(run_cli("experiment " + experiment + " --collect --out " + dir.string()), "has no shard files");
  EXPECT_FALSE(std::filesystem::exists(dir / "trials.jsonl"));
  std::filesystem::remove_all(dir);
}

TEST(CliShards, ShardFilesOfAnotherFileOrBuildOrTwiceTheSameShardAreRefusedByName) {
  const auto dir = fresh_dir("mixed");
  run_shards(dir, 2);
  const auto one = shard_file(dir, 1, 2), two = shard_file(dir, 2, 2);
  const auto original = lines_of(two);

  // Shard 2 made from another experiment file (one byte more: a comment) into the same folder.
  const auto other = dir.parent_path() / ("aippms_shard_test_other_" + std::to_string(::getpid()) + ".toml");
  std::filesystem::copy_file(experiment, other, std::filesystem::copy_options::overwrite_existing);
  std::ofstream(other, std::ios::app) << "#\n";
  ASSERT_EQ(run_cli("experiment " + other.string() + " --shard 2/2 --fresh --jobs 2 --out " + dir.string()).exit_code, 0);
  expect_refused(run_cli("experiment " + experiment + " --collect --out " + dir.string()),
                 two + ": from another experiment file");
  // ... nor does --resume keep its trials.
  expect_refused(run_cli("experiment " + experiment + " --shard 2/2 --resume --out " + dir.string()),
                 two + ": from another experiment file");
  std::filesystem::remove(other);

  // A shard written by another build.
  auto header = original[0];
  header.replace(header.find("\"version\":\""), 11, "\"version\":\"0.0.0-other");
  auto lines = original;
  lines[0] = header;
  rewrite(two, lines);
  expect_refused(run_cli("experiment " + experiment + " --collect --out " + dir.string()),
                 two + ": written by another build of aippms (version 0.0.0-other");

  // Two files of one shard.
  rewrite(two, original);
  std::filesystem::copy_file(one, dir / "trials.shard-1-of-2.copy.jsonl");
  expect_refused(run_cli("experiment " + experiment + " --collect --out " + dir.string()), "shard 1/2 again (also in");
  std::filesystem::remove(dir / "trials.shard-1-of-2.copy.jsonl");

  // A file that is not a shard's, and shards of two splits.
  rewrite(dir / "trials.shard-x.jsonl", {"{\"label\":\"A\"}"});
  expect_refused(run_cli("experiment " + experiment + " --collect --out " + dir.string()),
                 (dir / "trials.shard-x.jsonl").string() + ":1: not a shard file");
  std::filesystem::remove(dir / "trials.shard-x.jsonl");
  ASSERT_EQ(run_cli("experiment " + experiment + " --shard 1/3 --jobs 2 --out " + dir.string()).exit_code, 0);
  expect_refused(run_cli("experiment " + experiment + " --collect --out " + dir.string()), "collect one split at a time");
  std::filesystem::remove(shard_file(dir, 1, 3));

  // With every file right again, the collect is the single-machine run.
  ASSERT_EQ(run_cli("experiment " + experiment + " --collect --out " + dir.string()).exit_code, 0);
  EXPECT_EQ(outcomes(dir / "trials.jsonl"), outcomes(plain_run() / "trials.jsonl"));
  std::filesystem::remove_all(dir);
}

// A scheduler's time limit (SIGTERM) stops a shard like a run: exit 143, its finished trials kept under
// its header, and its --resume runs only the rest. A collect meanwhile is refused while a shard holds its
// lock (here flock(1) holds it).
TEST(CliShards, ASignalledShardKeepsItsTrialsAndACollectWaitsForNoRunningShard) {
  const std::string crash = std::string(AIPPMS_SOURCE_DIR) + "/tests/fixtures/experiments/crash_rover.toml";
  const auto dir = fresh_dir("signal");
  std::filesystem::create_directories(dir);
  const std::string file = shard_file(dir, 1, 2);
  // SIGTERM once two trials are written (the header and two lines), waiting at most 30 s for them.
  const std::string script = std::string(AIPPMS_CLI_PATH) + " experiment " + crash + " --shard 1/2 --jobs 1 --out " +
                             dir.string() + " 2>" + dir.string() + "/err & pid=$!; for i in $(seq 3000); do [ \"$(cat " +
                             file + " 2>/dev/null | wc -l)\" -ge 3 ] && break; sleep 0.01; done; kill -TERM $pid; wait $pid";
  const int status = std::system(("bash -c '" + script + "'").c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 143) << read_file(dir / "err");
  EXPECT_NE(read_file(dir / "err").find("trials of shard 1/2 finished"), std::string::npos) << read_file(dir / "err");
  EXPECT_NE(read_file(dir / "err").find("--shard 1/2 --resume"), std::string::npos) << read_file(dir / "err");
  const auto kept = lines_of(file);
  ASSERT_GE(kept.size(), 3u);
  EXPECT_NE(kept[0].find("\"aippms_shard\":\"1/2\""), std::string::npos);

  const std::string lock = (dir / ".aippms.shard-1-of-2.lock").string();
  expect_refused(run_cli("experiment " + crash + " --collect --partial --out " + dir.string(), "flock -o " + lock),
                 "'" + file + "' is in use by process");

  const auto resumed = run_cli("experiment " + crash + " --shard 1/2 --resume --jobs 2 --out " + dir.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("shard 1/2: resuming: " + std::to_string(kept.size() - 1) + " of 20 trials already done"),
            std::string::npos) << resumed.err;
  ASSERT_EQ(run_cli("experiment " + crash + " --shard 2/2 --jobs 2 --out " + dir.string()).exit_code, 0);
  const auto whole = fresh_dir("signal_whole");
  ASSERT_EQ(run_cli("experiment " + crash + " --jobs 2 --out " + whole.string()).exit_code, 0);
  ASSERT_EQ(run_cli("experiment " + crash + " --collect --out " + dir.string()).exit_code, 0);
  EXPECT_EQ(outcomes(dir / "trials.jsonl"), outcomes(whole / "trials.jsonl"));
  EXPECT_EQ(outcomes(dir / "trials.jsonl").size(), 40u);
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(whole);
}

// The generated scripts, run by bash with the variables Slurm would set (#SBATCH lines are comments to
// bash): the tasks and then the collect give the single-machine run. The real Slurm is slurm_test.cpp.
TEST(CliShards, TheSlurmScriptsRunTheShardsAndTheCollect) {
  const auto dir = fresh_dir("slurm_scripts");
  const auto r = run_cli("experiment " + experiment + " --slurm --shards 3 --cpus 2 --partition batch --time 0:10:00 "
                         "--out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("submit with: bash " + (dir / "slurm/submit.sh").string()), std::string::npos) << r.out;
  const std::string shards = read_file(dir / "slurm/shards.sbatch"), collect = read_file(dir / "slurm/collect.sbatch"),
                    submit = read_file(dir / "slurm/submit.sh");
  for (const char* expected : {"#SBATCH --array=1-3\n", "#SBATCH --cpus-per-task=2\n", "#SBATCH --partition=batch\n",
                               "#SBATCH --time=0:10:00\n", "--shard auto --resume --jobs \"${SLURM_CPUS_PER_TASK:-1}\""})
    EXPECT_NE(shards.find(expected), std::string::npos) << expected << " not in\n" << shards;
  EXPECT_NE(collect.find("--collect --out " + dir.string()), std::string::npos) << collect;
  EXPECT_NE(submit.find("--dependency=afterok:$shards collect.sbatch"), std::string::npos) << submit;
  // Task 2 as if resubmitted alone (sbatch --array=2): Slurm then says the array is 2-2, yet it is shard 2/3.
  for (int task = 1; task <= 3; ++task) {
    const std::string range = task == 2 ? "2 SLURM_ARRAY_TASK_MAX=2" : "1 SLURM_ARRAY_TASK_MAX=3";
    const std::string environment = no_shard_environment + " SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
                                    " SLURM_ARRAY_TASK_MIN=" + range + " SLURM_CPUS_PER_TASK=1";
    ASSERT_EQ(std::system((environment + " bash " + (dir / "slurm/shards.sbatch").string() + " >/dev/null 2>&1").c_str()), 0);
  }
  for (int task = 1; task <= 3; ++task) EXPECT_TRUE(std::filesystem::exists(shard_file(dir, task, 3))) << task;
  ASSERT_EQ(std::system(("bash " + (dir / "slurm/collect.sbatch").string() + " >/dev/null 2>&1").c_str()), 0);
  EXPECT_EQ(outcomes(dir / "trials.jsonl"), outcomes(plain_run() / "trials.jsonl"));

  expect_refused(run_cli("experiment " + experiment + " --slurm --shards 13 --out " + dir.string()),
                 "--shards 13 is more than the 12 trials of " + experiment);
  expect_refused(run_cli("experiment " + experiment + " --slurm --time soon --out " + dir.string()), "--time soon");
  expect_refused(run_cli("experiment " + experiment + " --slurm --partition 'a b' --out " + dir.string()),
                 "--partition 'a b'");
  expect_refused(run_cli("experiment " + experiment + " --shards 3 --out " + dir.string()), "--shards goes with --slurm");
  // Without sbatch on PATH, --submit says so (the scripts are still written).
  expect_refused(run_cli("experiment " + experiment + " --slurm --submit --shards 2 --out " + dir.string(),
                         "PATH=/nonexistent"), "--submit: sbatch is not on PATH");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aippms::test
