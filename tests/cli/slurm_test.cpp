// A real Slurm: scripts/slurm_local.sh starts munged, slurmctld and slurmd on this machine (installing
// slurm-wlm and munge from Debian if they are missing), `aippms experiment --slurm --submit` queues a small
// experiment as a 4-task array and its collect job, and the collected trials must be a single-machine
// run's, trial for trial, with the same table; a bare `sbatch --array=0-1` of `--shard auto` checks the
// shards that Slurm's own array variables give. Starting Slurm needs root: elsewhere the test is skipped.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <regex>
#include <thread>
#include <unistd.h>

#include "support/command.hpp"
#include "support/trials.hpp"

namespace aippms::test {
namespace {

const std::string experiment = std::string(AIPPMS_SOURCE_DIR) + "/tests/fixtures/experiments/small_rover.toml";
const std::string slurm_local = std::string(AIPPMS_SOURCE_DIR) + "/scripts/slurm_local.sh";
// Bounds for a loaded 2-core machine; the whole test takes about 15 s once the packages are installed.
constexpr auto job_limit = std::chrono::seconds(300);

std::filesystem::path fresh_dir(const std::string& name) { return aippms::test::fresh_dir("slurm_test", name); }

// stdout of a shell command (stderr to stdout).
std::string output_of(const std::string& command) {
  std::string out;
  if (std::FILE* pipe = ::popen((command + " 2>&1").c_str(), "r")) {
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) out.append(buffer, n);
    ::pclose(pipe);
  }
  return out;
}

// Stops the private Slurm when the test ends, however it ends (a failed ASSERT returns early; a killed
// test process is covered by the watchdog that `start --owner` leaves).
struct LocalSlurm {
  std::filesystem::path state;
  ~LocalSlurm() {
    std::system((slurm_local + " stop " + state.string() + " >/dev/null 2>&1").c_str());
    std::error_code ignored;
    std::filesystem::remove_all(state, ignored);
  }
};

std::string field(const std::string& text, const std::string& key) {
  std::smatch m;
  return std::regex_search(text, m, std::regex(key + "=([^ \n]*)")) ? m[1].str() : std::string();
}

TEST(CliSlurm, ASmallExperimentAsAFourTaskArrayAndACollectJobGivesTheSingleMachineRun) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to start a private Slurm (slurmd runs jobs as their user)";
  const auto started = std::chrono::steady_clock::now();
  const LocalSlurm slurm{fresh_dir("state")};
  const auto log = slurm.state.string() + ".start";
  const int status = std::system((slurm_local + " start " + slurm.state.string() + " --owner " +
                                  std::to_string(::getpid()) + " >" + log + " 2>&1").c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code == 77) GTEST_SKIP() << "Slurm cannot start here: " << read_file(log);
  ASSERT_EQ(code, 0) << "scripts/slurm_local.sh start failed:\n" << read_file(log);
  const std::string conf = "SLURM_CONF=" + (slurm.state / "slurm.conf").string();

  const auto plain = fresh_dir("plain"), sharded = fresh_dir("sharded");
  ASSERT_EQ(run_cli("experiment " + experiment + " --jobs 2 --out " + plain.string()).exit_code, 0);
  const auto submitted = run_cli("experiment " + experiment + " --slurm --shards 4 --cpus 1 --time 10 --submit --out " +
                                 sharded.string(), conf);
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err << submitted.out;
  std::smatch ids;
  ASSERT_TRUE(std::regex_search(submitted.out, ids, std::regex(R"(shards: job (\d+) \(array 1-4\); collect: job (\d+))")))
      << submitted.out;
  const std::string array = ids[1].str(), collect = ids[2].str();
  // And --shard auto from the variables a real Slurm sets, on an array numbered from 0 (no AIPPMS_SHARD).
  const auto bare = fresh_dir("bare");
  std::filesystem::create_directories(bare);
  const std::string bare_job = output_of(
      conf + " sbatch --parsable --array=0-1 --cpus-per-task=1 --output=" + bare.string() + "/task-%a.out --wrap '" +
      std::string(AIPPMS_CLI_PATH) + " experiment " + experiment + " --shard auto --jobs 1 --out " + bare.string() + "'");
  ASSERT_TRUE(std::regex_match(bare_job, std::regex(R"(\d+\n?)"))) << bare_job;

  // Until the collect job has ended, or can no longer run (a shard failed: its dependency is never met).
  std::string state, reason, job;
  for (const auto deadline = std::chrono::steady_clock::now() + job_limit; std::chrono::steady_clock::now() < deadline;) {
    job = output_of(conf + " scontrol show job -o " + collect);
    state = field(job, "JobState");
    reason = field(job, "Reason");
    if (state != "PENDING" && state != "RUNNING" && state != "CONFIGURING" && state != "COMPLETING") break;
    if (reason == "DependencyNeverSatisfied") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  const auto logs = [&] {
    std::string text = "collect job: " + job + "\nshards: " + output_of(conf + " scontrol show job -o " + array);
    for (const auto& entry : std::filesystem::directory_iterator(sharded / "slurm"))
      if (entry.path().extension() == ".out") text += "\n--- " + entry.path().string() + "\n" + read_file(entry.path());
    return text;
  };
  ASSERT_EQ(state, "COMPLETED") << logs();
  for (const auto deadline = std::chrono::steady_clock::now() + job_limit;
       std::chrono::steady_clock::now() < deadline &&
       !output_of(conf + " squeue -h -j " + bare_job.substr(0, bare_job.find('\n'))).empty();)
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  const auto bare_collect = run_cli("experiment " + experiment + " --collect --out " + bare.string());
  ASSERT_EQ(bare_collect.exit_code, 0) << bare_collect.err << read_file(bare / "task-0.out") << read_file(bare / "task-1.out");
  EXPECT_TRUE(std::filesystem::exists(bare / "trials.shard-1-of-2.jsonl"));
  EXPECT_TRUE(std::filesystem::exists(bare / "trials.shard-2-of-2.jsonl"));
  EXPECT_EQ(outcomes(bare / "trials.jsonl"), outcomes(plain / "trials.jsonl"));
  // Each of the four tasks ran its own shard; the collect merged them.
  for (int i = 1; i <= 4; ++i)
    EXPECT_TRUE(std::filesystem::exists(sharded / ("trials.shard-" + std::to_string(i) + "-of-4.jsonl"))) << i;
  EXPECT_NE(read_file(sharded / "slurm/collect.out").find("collected 12 trials from 4 shard files of 4"),
            std::string::npos) << logs();

  // Trial for trial: same configurations, seeds, actions, rewards and trajectories.
  const auto a = outcomes(plain / "trials.jsonl"), b = outcomes(sharded / "trials.jsonl");
  EXPECT_EQ(a.size(), 12u);
  EXPECT_EQ(a, b);
  // The table: the same but for the measured planning times; and byte for byte the table a single-machine
  // run makes from the collected trials (its --resume of a finished run only prints the table).
  EXPECT_EQ(without_planning_times(read_file(sharded / "table.md")), without_planning_times(read_file(plain / "table.md")));
  const auto copy = fresh_dir("copy");
  std::filesystem::create_directories(copy);
  std::filesystem::copy_file(sharded / "trials.jsonl", copy / "trials.jsonl");
  ASSERT_EQ(run_cli("experiment " + experiment + " --resume --out " + copy.string()).exit_code, 0);
  EXPECT_EQ(read_file(copy / "table.md"), read_file(sharded / "table.md"));

  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  RecordProperty("seconds", std::to_string(seconds));
  std::printf("real Slurm: started, ran the 4 shards and the collect, and checked in %.1f s\n", seconds);
  for (const auto& dir : {plain, sharded, copy, bare}) std::filesystem::remove_all(dir);
  std::filesystem::remove(log);
}

}  // namespace
}  // namespace aippms::test
