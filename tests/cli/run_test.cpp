// `aippms run` end to end: reproducibility across --jobs, the results files, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <sys/file.h>
#include <unistd.h>

#include "support/command.hpp"

namespace aippms::test {
namespace {

const std::string small_rover = "run --problem rover --belief gp --solver mcts_dpw --set size=5 --set budget=14 "
                                "--set iterations=20 --trials 4 --seed 3";

std::vector<nlohmann::json> read_lines(const std::filesystem::path& file) {
  std::vector<nlohmann::json> lines;
  std::stringstream in(read_file(file));
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  std::sort(lines.begin(), lines.end(), [](auto& a, auto& b) { return a["trial"] < b["trial"]; });
  return lines;
}

std::filesystem::path fresh_dir(const std::string& name) { return aippms::test::fresh_dir("run_test", name); }

// `<arguments> --out DIR`, run after `shell_prefix` (a memory limit, say), which must be refused before any
// trial: one line that names `message`, exit 2, and no trials.jsonl. Its stderr, for the test's own checks.
std::string refusal_before_any_trial(const std::string& name, const std::string& arguments, const std::string& message,
                                     const std::string& shell_prefix = "") {
  SCOPED_TRACE(arguments);
  const auto dir = fresh_dir(name);
  const auto r = run_cli(arguments + " --out " + dir.string(), shell_prefix);
  expect_one_line_error(r, 2, message);
  EXPECT_FALSE(std::filesystem::exists(dir / "trials.jsonl"));
  std::filesystem::remove_all(dir);
  return r.err;
}

TEST(CliRun, ResultsAreIdenticalWithOneAndTwoJobs) {
  const auto one = fresh_dir("one"), two = fresh_dir("two");
  const auto a = run_cli(small_rover + " --jobs 1 --out " + one.string());
  const auto b = run_cli(small_rover + " --jobs 2 --out " + two.string());
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  auto x = read_lines(one / "trials.jsonl"), y = read_lines(two / "trials.jsonl");
  ASSERT_EQ(x.size(), 4u);
  ASSERT_EQ(y.size(), 4u);
  for (std::size_t i = 0; i < x.size(); ++i) {
    for (const char* key : {"actions", "locations", "rewards", "total_reward", "trace_sigma", "rmse", "seed", "trial"})
      EXPECT_EQ(x[i][key], y[i][key]) << key << " of trial " << i;
  }
  // Different trials are different instances.
  EXPECT_NE(x[0]["actions"], x[1]["actions"]);
  // The summary is the same too, but for the planning times.
  EXPECT_EQ(a.out.substr(0, 40), b.out.substr(0, 40));
  std::filesystem::remove_all(one);
  std::filesystem::remove_all(two);
}

TEST(CliRun, TrialLinesHoldTheConfigurationAndTheTrajectory) {
  const auto dir = fresh_dir("lines");
  const auto r = run_cli(small_rover + " --jobs 2 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = read_lines(dir / "trials.jsonl");
  ASSERT_EQ(lines.size(), 4u);
  const auto& t = lines[0];
  EXPECT_EQ(t["problem"], "rover");
  EXPECT_EQ(t["belief"], "gp");
  EXPECT_EQ(t["solver"], "mcts_dpw");
  EXPECT_EQ(t["rollout"], "random");
  EXPECT_EQ(t["params"]["problem"]["budget"], 14.0);
  EXPECT_EQ(t["params"]["solver"]["iterations"], 20);
  EXPECT_EQ(t["params"]["solver"]["depth"], 5);  // defaults are recorded, fully resolved
  EXPECT_EQ(t["planner_model"], "belief");
  EXPECT_EQ(t["seed"], 3);
  EXPECT_EQ(t["trial"], 1);
  EXPECT_EQ(t["status"], "ok");
  EXPECT_TRUE(t["success"].get<bool>());
  const std::size_t steps = t["steps"];
  EXPECT_EQ(t["actions"].size(), steps);
  EXPECT_EQ(t["locations"].size(), steps);
  EXPECT_EQ(t["rewards"].size(), steps);
  EXPECT_EQ(t["planning_ms"].size(), steps);
  // The planner's statistics per step: MCTS-DPW's tree holds the root and more, no deeper than depth 5.
  ASSERT_EQ(t["nodes"].size(), steps);
  ASSERT_EQ(t["max_depth"].size(), steps);
  for (std::size_t i = 0; i < steps; ++i) {
    EXPECT_GE(t["nodes"][i].get<long>(), 1);
    EXPECT_LE(t["max_depth"][i].get<int>(), 5);
  }
  // Keyed values per step: the step's CPU time and the root's action values (tree_out_test.cpp checks them).
  ASSERT_EQ(t["planner_values"].size(), steps);
  EXPECT_TRUE(t["planner_values"][0].contains("cpu_ms"));
  EXPECT_EQ(t["trace_sigma"].size(), steps + 1);
  EXPECT_EQ(t["rmse"].size(), steps + 1);
  EXPECT_EQ(t["locations"].back(), 24);  // the goal (5,5) of a 5 x 5 grid
  double total = 0;
  for (const auto& reward : t["rewards"]) total += reward.get<double>();
  EXPECT_DOUBLE_EQ(total, t["total_reward"].get<double>());
  // The evaluation GP only loses variance as measurements come in.
  for (std::size_t i = 1; i < t["trace_sigma"].size(); ++i)
    EXPECT_LE(t["trace_sigma"][i].get<double>(), t["trace_sigma"][i - 1].get<double>() + 1e-9);
  const auto summary = nlohmann::json::parse(read_file(dir / "summary.json"));
  ASSERT_EQ(summary.size(), 1u);
  EXPECT_EQ(summary[0]["trials"], 4);
  EXPECT_EQ(summary[0]["success_rate"], 1.0);
  EXPECT_NE(r.out.find("rover+gp+mcts_dpw(random)"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

// run.record_world writes the true world and the readings after the trial, and changes nothing else: the
// rover's rewards recompute from the recorded world (a drill reads its cell's value exactly and pays +1
// for a value not drilled before, -1 for a repeat), and every spectrometer reading is the value plus a
// noise rounded to 0.1.
TEST(CliRun, RecordWorldWritesTheWorldTheRewardsRecomputeFrom) {
  const auto dir = fresh_dir("record_world"), plain_dir = fresh_dir("record_world_plain");
  const std::string run = "run --problem rover --belief discrete --set prior=problem --solver rollout_lookahead "
                          "--set samples=0 --set size=5 --set budget=24 --trials 4 --seed 3 --jobs 2";
  const auto r = run_cli(run + " --set run.record_world=true --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto plain = run_cli(run + " --out " + plain_dir.string());
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  const auto lines = read_lines(dir / "trials.jsonl"), plain_lines = read_lines(plain_dir / "trials.jsonl");
  ASSERT_EQ(lines.size(), 4u);
  ASSERT_EQ(plain_lines.size(), 4u);
  int drills = 0;
  for (std::size_t t = 0; t < lines.size(); ++t) {
    const auto& line = lines[t];
    EXPECT_FALSE(plain_lines[t].contains("world"));
    EXPECT_FALSE(plain_lines[t].contains("readings"));
    EXPECT_EQ(line["actions"], plain_lines[t]["actions"]);
    EXPECT_EQ(line["rewards"], plain_lines[t]["rewards"]);
    const auto& world = line.at("world");
    ASSERT_EQ(world.size(), 25u);
    EXPECT_EQ(world[0].get<double>(), 0.0);  // the start holds 0.0
    const std::size_t steps = line["steps"];
    ASSERT_EQ(line.at("readings").size(), steps);
    std::vector<double> drilled;
    double total = 0.0;
    for (std::size_t i = 0; i < steps; ++i) {
      const int at = line["locations"][i];
      ASSERT_EQ(line["readings"][i].size(), 1u);
      const double reading = line["readings"][i][0], value = world[static_cast<std::size_t>(at)];
      if (line["actions"][i] == "drill") {
        ++drills;
        EXPECT_EQ(reading, value);
        const bool repeat = std::find(drilled.begin(), drilled.end(), value) != drilled.end();
        total += repeat ? -1.0 : 1.0;
        drilled.push_back(value);
      } else {
        const double tenths = 10.0 * (reading - value);
        EXPECT_NEAR(tenths, std::round(tenths), 1e-6) << reading << " at a cell of " << value;
      }
    }
    EXPECT_DOUBLE_EQ(total, line["total_reward"].get<double>());
  }
  EXPECT_GE(drills, 4);  // at least the sure drill at the start in each trial
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(plain_dir);
}

// An oracle run records itself as one, and the clairvoyant's bound and its proof per step.
TEST(CliRun, TheClairvoyantsTrialsSayOracleAndCarryTheirBound) {
  const auto dir = fresh_dir("clairvoyant");
  const auto r = run_cli("run --solver clairvoyant --planner-model oracle --set size=5 --set budget=14 --trials 1 --out " +
                         dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = read_lines(dir / "trials.jsonl");
  ASSERT_EQ(lines.size(), 1u);
  const auto& t = lines[0];
  EXPECT_EQ(t["planner_model"], "oracle");
  ASSERT_EQ(t["planner_values"].size(), t["steps"].get<std::size_t>());
  EXPECT_EQ(t["planner_values"][0]["exact"], 1.0);
  EXPECT_EQ(t["planner_values"][0]["bound_value"], t["total_reward"]);
  // Without the oracle setting the run is refused before any trial.
  const auto refused = run_cli("run --solver clairvoyant --set size=5 --set budget=14 --trials 1 --out " +
                               (dir / "refused").string());
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("planner_model = oracle"), std::string::npos) << refused.err;
  std::filesystem::remove_all(dir);
}

TEST(CliRun, RasterFailsTheMissionAtBudget30) {
  const auto dir = fresh_dir("raster");
  const auto r = run_cli("run --solver raster --set budget=30 --trials 2 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = read_lines(dir / "trials.jsonl");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_FALSE(lines[0]["success"].get<bool>());
  EXPECT_NE(lines[0]["failure"].get<std::string>().find("mission failure"), std::string::npos);
  // The summary does not average the partial rewards of failed missions.
  EXPECT_NE(r.out.find(" fails "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("± 0"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

TEST(CliRun, AThrowingTrialIsRecordedAsAnErrorAndTheRunGoesOn) {
  const auto dir = fresh_dir("error");
  const auto r = run_cli(small_rover + " --set rollout=fixture_failing_rollout --plugin-path " +
                         std::string(AIPPMS_TEST_FIXTURE_DIR) + "/good --out " + dir.string());
  EXPECT_EQ(r.exit_code, 1);
  const auto lines = read_lines(dir / "trials.jsonl");
  ASSERT_EQ(lines.size(), 4u);
  for (const auto& t : lines) {
    EXPECT_EQ(t["status"], "error");
    EXPECT_NE(t["error"].get<std::string>().find("fixture_failing_rollout: failing as designed"), std::string::npos);
    EXPECT_NE(t["error"].get<std::string>().find("plugin 'mcts_dpw' failed in plan"), std::string::npos);
  }
  EXPECT_NE(r.out.find("4 trials failed with an error"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

TEST(CliRun, ImpossibleParametersAndBadFlagsAreOneLineWithExitCode2) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--set budget=0", "rover: parameter 'budget' = '0' is not allowed"},
      {"--set budget=-5", "rover: parameter 'budget' = '-5' is not allowed"},
      {"--set size=0", "rover: parameter 'size' = '0' is not allowed"},
      {"--set sigma_s=-0.1", "rover: parameter 'sigma_s' = '-0.1' is not allowed"},
      {"--set budget=5", "cannot reach the goal"},
      {"--solver nosuch", "unknown solver 'nosuch'"},
      {"--set nosuch=1", "unknown parameter 'nosuch'"},
      {"--set iterations=many", "mcts_dpw: parameter 'iterations' = 'many' is not allowed"},
      {"--trials 0", "--trials 0 is not allowed"},
      {"--jobs 0", "--jobs 0 is not allowed"},
      {"--trials abc", "--trials"},
      // Past int: refused with the range, never wrapped (4294967297 would be 1) or allocated (bad_alloc).
      {"--trials 4294967297", "--trials 4294967297 is not allowed: expected an integer in [1, 2147483647]"},
      {"--trials 2147483648", "--trials 2147483648 is not allowed: expected an integer in [1, 2147483647]"},
      {"--trials -1", "--trials -1 is not allowed"},
      {"--jobs 99999", "--jobs 99999 is not allowed: expected an integer in [1, 4096]"},
      {"--set rollout_depth=3000000000", "expected remaining or an integer in [0, 2147483647]"},
      {"--frobnicate", "frobnicate"},
  };
  for (const auto& [args, message] : cases) {
    const auto r = run_cli("run " + args + " --out " + fresh_dir("bad").string());
    SCOPED_TRACE(args);
    expect_one_line_error(r, 2, message);
  }
  std::filesystem::remove_all(fresh_dir("bad"));
}


// Any POMDP runs with no flag beyond its name: the belief (particles), the solver (pomcp) and the
// planning settings follow the problem, and the records carry the discounted return but no field columns.
TEST(CliRun, TigerRunsWithNoOtherFlag) {
  const auto dir = fresh_dir("tiger");
  const auto r = run_cli("run --problem tiger --trials 3 --jobs 2 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("discounted"), std::string::npos) << r.out;
  const auto lines = read_lines(dir / "trials.jsonl");
  ASSERT_EQ(lines.size(), 3u);
  for (const auto& t : lines) {
    EXPECT_EQ(t["status"], "ok");
    EXPECT_EQ(t["belief"], "particles");
    EXPECT_EQ(t["solver"], "pomcp");
    EXPECT_EQ(t["rollout"], "preferred");
    EXPECT_EQ(t["steps"], 10);  // the horizon, suggested as the episode cap
    EXPECT_EQ(t["discount"], 0.95);
    EXPECT_EQ(t["origins"]["pomcp.max_depth"], "suggested by tiger");
    double discounted = 0.0, weight = 1.0, total = 0.0;
    for (const auto& reward : t["rewards"]) {
      discounted += weight * reward.get<double>();
      total += reward.get<double>();
      weight *= 0.95;
    }
    EXPECT_NEAR(t["discounted_reward"].get<double>(), discounted, 1e-9);
    EXPECT_NEAR(t["total_reward"].get<double>(), total, 1e-9);
    for (const char* field_only : {"locations", "spent", "trace_sigma", "rmse"}) EXPECT_FALSE(t.contains(field_only)) << field_only;
  }
  std::filesystem::remove_all(dir);
}

TEST(CliRun, MaxStepsCapsTheEpisodeAsTruncated) {
  const auto dir = fresh_dir("cap");
  const auto r = run_cli("run --problem tiger --set horizon=0 --max-steps 4 --trials 2 --jobs 1 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& t : read_lines(dir / "trials.jsonl")) {
    EXPECT_EQ(t["steps"], 4);
    EXPECT_EQ(t["truncated"], true);
    EXPECT_EQ(t["max_steps"], 4);
  }
  std::filesystem::remove_all(dir);
}

TEST(CliRun, ImpossibleCombinationsAreRefusedBeforeAnyTrial) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"run --problem tiger --solver mcts_dpw", "needs a field problem"},
      {"run --problem tiger --belief gp", "belief 'gp' cannot run on problem 'tiger'"},
      {"run --problem tiger --solver pomcpow --set rollout=gcb", "rollout 'gcb'"},
      {"run --problem rover --belief particles --solver mcts_dpw", "needs a field belief"},
      {"run --problem survey --solver raster", "sweep"},
      {"run --problem tiger --max-steps 0", "--max-steps 0"},
      {"run --problem tiger --max-steps -3", "--max-steps -3"},
      {"run --problem tiger --set problem.horizon=-1", "horizon"},
  };
  for (const auto& [args, says] : cases) refusal_before_any_trial("refused", args + " --trials 2", says);
}

TEST(CliRun, RoleQualifiersWorkBesideThePluginName) {
  const auto a = fresh_dir("role"), b = fresh_dir("name");
  const auto x = run_cli("run --problem tiger --set problem.horizon=3 --set solver.tree_queries=50 --trials 2 --out " +
                         a.string());
  const auto y = run_cli("run --problem tiger --set tiger.horizon=3 --set pomcp.tree_queries=50 --trials 2 --out " +
                         b.string());
  ASSERT_EQ(x.exit_code, 0) << x.err;
  ASSERT_EQ(y.exit_code, 0) << y.err;
  const auto p = read_lines(a / "trials.jsonl"), q = read_lines(b / "trials.jsonl");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0]["params"]["problem"]["horizon"], 3);
  EXPECT_EQ(p[0]["steps"], 3);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(p[i]["actions"], q[i]["actions"]);
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}


TEST(CliRun, AnEarlierRunIsNeverReplacedWithoutAWord) {
  const auto dir = fresh_dir("again");
  const std::string args = "run --problem tiger --trials 2 --jobs 1 --out " + dir.string();
  ASSERT_EQ(run_cli(args).exit_code, 0);
  const std::string before = read_file(dir / "trials.jsonl");
  const auto again = run_cli(args);
  expect_one_line_error(again, 2, "--fresh");
  EXPECT_EQ(read_file(dir / "trials.jsonl"), before);
  EXPECT_EQ(run_cli(args + " --fresh").exit_code, 0);
  std::filesystem::remove_all(dir);
}

// A full disk (here /dev/full, whose every write fails with ENOSPC) stops the run with one line and a
// non-zero exit; no summary is printed as if the results were complete.
TEST(CliRun, AFailedWriteStopsTheRun) {
  const auto dir = fresh_dir("full");
  std::filesystem::create_directories(dir);
  std::filesystem::create_symlink("/dev/full", dir / "trials.jsonl");
  const auto r = run_cli("run --problem tiger --trials 3 --jobs 2 --fresh --out " + dir.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("cannot write"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("trials"), std::string::npos) << r.out;  // no summary table
  std::filesystem::remove_all(dir);
}

// One process per results folder: a held lock refuses the run naming the holder; a lock file left by a
// process that is gone is taken over with a note.
TEST(CliRun, AResultsFolderHasOneWriterAtATime) {
  const auto dir = fresh_dir("locked");
  std::filesystem::create_directories(dir);
  const std::string args = "run --problem tiger --trials 1 --jobs 1 --out " + dir.string();
  {
    const int fd = ::open((dir / ".aippms.lock").c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    const std::string pid = std::to_string(::getpid()) + "\n";
    ASSERT_EQ(::write(fd, pid.data(), pid.size()), static_cast<ssize_t>(pid.size()));
    const auto refused = run_cli(args);
    expect_one_line_error(refused, 2, "in use by process " + std::to_string(::getpid()));
    EXPECT_FALSE(std::filesystem::exists(dir / "trials.jsonl"));
    ::close(fd);  // releases the lock, leaving our pid in the file as a dead holder would
  }
  {
    std::ofstream(dir / ".aippms.lock") << "999999999\n";  // no such process
    const auto taken = run_cli(args);
    EXPECT_EQ(taken.exit_code, 0) << taken.err;
    EXPECT_NE(taken.err.find("taking over the lock of process 999999999"), std::string::npos) << taken.err;
  }
  std::filesystem::remove_all(dir);
}

TEST(CliRun, ASeedOutsideItsRangeIsRefused) {
  for (const char* seed : {"-1", "18446744073709551616", "1.5", "x"}) {
    const auto r = run_cli(std::string("run --problem tiger --trials 1 --seed ") + seed);
    EXPECT_EQ(r.exit_code, 2) << seed << ": " << r.err;
    EXPECT_NE(r.err.find("--seed"), std::string::npos) << r.err;
  }
}


TEST(CliRun, AResultsFileThatIsAFolderIsNamedAsSuch) {
  const auto dir = fresh_dir("folder");
  std::filesystem::create_directories(dir / "trials.jsonl");
  for (const std::string& command :
       {small_rover + " --out " + dir.string(),
        "experiment " AIPPMS_SOURCE_DIR "/tests/fixtures/experiments/small_rover.toml --out " + dir.string() + " --resume"}) {
    const auto r = run_cli(command);
    SCOPED_TRACE(command);
    expect_one_line_error(r, 2, "trials.jsonl is a folder, not a results file");
  }
  std::filesystem::remove_all(dir);
}

// A map whose trial cannot fit in the memory the process may have: one line with the estimate and what
// lowers it, exit 2, and no trial started. The address-space limit stands in for a small machine: at
// 1.5 GB a 600 x 600 rover evaluated on the fine grid (36 million points at 72 bytes, 2.6 GB, and a
// window of 161 x 161 points per reading, 0.4 GB over 1801 readings) is refused, while on the cells
// grid (the default at that size) it runs, and so does a 200 x 200 one.
TEST(CliRun, ASizeTheMemoryCannotHoldIsRefusedBeforeAnyTrial) {
  const std::string err = refusal_before_any_trial(
      "memory", "run --problem rover --set size=600 --set budget=1800 --evaluation-grid fine --trials 3 --jobs 1",
      "a trial needs about 3.2 GB", "ulimit -v 1500000;");
  expect_contains(err, {"evaluation GP 3.0 GB", "ulimit -v", "--set size=", "--evaluation-grid cells or none"});
  // The belief is local at 600 x 600 already (auto): nothing to suggest there.
  EXPECT_EQ(err.find("conditioning=local"), std::string::npos) << err;

  const auto dir = fresh_dir("memory_fits");
  for (const std::string map : {"--set size=600 --set budget=1800", "--set size=200 --set budget=400"}) {
    const auto fits = run_cli("run --problem rover " + map + " --set max_steps=2 --set iterations=20 --trials 1 "
                              "--jobs 1 --fresh --out " + dir.string(), "ulimit -v 1500000;");
    EXPECT_EQ(fits.exit_code, 0) << map << ": " << fits.err;
  }
  std::filesystem::remove_all(dir);
}

// Trials run at once multiply the estimate, and the message says so.
TEST(CliRun, TheMemoryEstimateCountsTrialsRunAtOnce) {
  // 0.42 GB a trial on the fine grid: one fits in 1.5 GB, eight at once do not.
  const std::string err = refusal_before_any_trial(
      "memory_jobs", "run --problem rover --set size=200 --set budget=400 --evaluation-grid fine --trials 8 --jobs 8",
      "8 trials at once (424 MB each)", "ulimit -v 1500000;");
  EXPECT_NE(err.find("fewer --jobs"), std::string::npos) << err;
}

// An exact belief on a large map: its rows (10,000 values per reading) are the larger term, and the line
// names local conditioning first.
TEST(CliRun, TheRefusalNamesLocalConditioningWhenTheExactBeliefIsTheLargerTerm) {
  const std::string err = refusal_before_any_trial("memory_belief",
                                                   "run --problem rover --set size=100 --set budget=3000 --set "
                                                   "conditioning=exact --evaluation-grid none --trials 1 --jobs 1",
                                                   "evaluation GP 0 MB", "ulimit -v 200000;");
  EXPECT_NE(err.find("or --set belief.conditioning=local"), std::string::npos) << err;
  EXPECT_EQ(err.find("--evaluation-grid"), std::string::npos) << err;  // none already
}

// The run's evaluation options in trials.jsonl: every third step measured, the others null, and the
// record says which evaluation made them; the default at 10 x 10 adds no key.
TEST(CliRun, SkippedEvaluationStepsAreNullAndTheRecordNamesTheEvaluation) {
  const auto dir = fresh_dir("evaluation_every");
  const auto r = run_cli("run --problem rover --set size=5 --set budget=14 --set iterations=20 --evaluation-every 3 "
                         "--evaluation-grid cells --trials 1 --jobs 1 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir / "trials.jsonl");
  std::string text;
  std::getline(in, text);
  const auto line = nlohmann::json::parse(text);
  EXPECT_EQ(line.at("evaluation"), nlohmann::json({{"grid", "cells"}, {"points", 25}, {"every", 3}}));
  const auto& trace = line.at("trace_sigma");
  const std::size_t steps = line.at("steps").get<std::size_t>();
  ASSERT_EQ(trace.size(), steps + 1);
  EXPECT_EQ(trace[0].get<double>(), 25.0);  // the prior: 25 cells of variance 1
  for (std::size_t i = 1; i <= steps; ++i)
    EXPECT_EQ(trace[i].is_number(), i % 3 == 0 || i == steps) << i << ": " << trace.dump();

  const auto plain = run_cli("run --problem rover --set size=5 --set budget=14 --set iterations=20 --trials 1 --jobs 1 "
                             "--fresh --out " + dir.string());
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  std::ifstream again(dir / "trials.jsonl");
  std::getline(again, text);
  EXPECT_FALSE(nlohmann::json::parse(text).contains("evaluation"));
  const auto bad = run_cli("run --problem survey --evaluation-grid cells --trials 1 --out " + dir.string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("evaluation_grid = cells needs a grid problem"), std::string::npos) << bad.err;
  std::filesystem::remove_all(dir);
}

// A belief model that cannot represent the problem (local conditioning needs a grid) is refused up front,
// not once per trial in trials.jsonl.
TEST(CliRun, LocalConditioningOnAProblemThatIsNotAGridIsRefusedBeforeAnyTrial) {
  refusal_before_any_trial("local_survey", "run --problem survey --set gp.conditioning=local --trials 2 --jobs 1",
                           "conditioning = local needs a grid problem");
}

}  // namespace
}  // namespace aippms::test
