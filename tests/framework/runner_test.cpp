// The runner: summaries built as trials finish (checked against hand-computed numbers), a stop request
// that ends a run with its finished trials, jobs made on demand, atomic file replacement.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <atomic>
#include <cmath>

#include "aippms/host/runner.hpp"
#include "aippms/core/stop.hpp"
#include "support/command.hpp"
#include "support/plugins.hpp"

namespace aippms::test {
namespace {

namespace fs = std::filesystem;

TrialResult finished(double total, double discounted, bool success, int steps) {
  TrialResult r;
  r.total_reward = total;
  r.discounted_reward = discounted;
  r.discount = 0.9;
  r.success = success;
  r.steps.resize(static_cast<std::size_t>(steps));
  for (auto& s : r.steps) s.planning_ms = 2.0;
  return r;
}

TEST(SummaryBuilder, MeansAndStandardErrorsAreThoseOfTheFinishedTrials) {
  const RunConfiguration config = configure("tiger", "particles", "pomcp");
  const TrialJob a{&config, "A", "", 1, 1}, b{&config, "B", "x=1", 1, 1};
  SummaryBuilder builder;
  builder.declare(a, 4);
  builder.declare(b, 1);
  // Rewards 1, 2, 6: mean 3, sample variance ((-2)^2 + (-1)^2 + 3^2) / 2 = 7, standard error sqrt(7 / 3).
  builder.add(a, finished(1, 0.5, true, 2));
  builder.add(a, finished(2, 1.5, false, 4));
  builder.add(a, finished(6, 4.0, true, 6));
  TrialResult error;
  error.status = "error";
  builder.add(a, error);
  TrialResult interrupted;
  interrupted.status = "interrupted";
  builder.add(b, interrupted);  // not a finished trial: not counted

  const auto summaries = builder.summaries();
  ASSERT_EQ(summaries.size(), 2u);
  const Summary& s = summaries[0];
  EXPECT_EQ(s.label, "A");
  EXPECT_EQ(s.trials, 3);
  EXPECT_EQ(s.errors, 1);
  EXPECT_EQ(s.failures, 1);
  EXPECT_FALSE(s.partial());
  EXPECT_DOUBLE_EQ(s.reward_mean, 3.0);
  EXPECT_NEAR(s.reward_standard_error, std::sqrt(7.0 / 3.0), 1e-12);
  EXPECT_DOUBLE_EQ(s.discounted_mean, 2.0);
  // Discounted 0.5, 1.5, 4: deviations -1.5, -0.5, 2; variance (2.25 + 0.25 + 4) / 2 = 3.25.
  EXPECT_NEAR(s.discounted_standard_error, std::sqrt(3.25 / 3.0), 1e-12);
  EXPECT_DOUBLE_EQ(s.discount, 0.9);
  EXPECT_DOUBLE_EQ(s.success_rate, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.steps_mean, 4.0);
  EXPECT_DOUBLE_EQ(s.planning_ms_mean, 2.0);
  EXPECT_EQ(summaries[1].trials, 0);
  EXPECT_TRUE(summaries[1].partial());
  EXPECT_NE(summary_table(summaries).find("0/1"), std::string::npos) << summary_table(summaries);
}

TEST(SummaryBuilder, ATrialLineCountsAsItsResultDoes) {
  const RunConfiguration config = configure("tiger", "particles", "pomcp");
  const TrialJob job{&config, "A", "cell", 5, 1};
  SummaryBuilder from_results, from_lines;
  from_results.declare(job, 2);
  from_lines.declare(job, 2);
  for (const auto& r : {finished(1.25, 1.0, true, 3), finished(-4, -3.5, false, 5)}) {
    from_results.add(job, r);
    EXPECT_TRUE(from_lines.add_line(trial_json_line(job, r)));
  }
  const Summary x = from_results.summaries()[0], y = from_lines.summaries()[0];
  EXPECT_EQ(x.trials, y.trials);
  EXPECT_EQ(x.failures, y.failures);
  EXPECT_DOUBLE_EQ(x.reward_mean, y.reward_mean);
  EXPECT_DOUBLE_EQ(x.reward_standard_error, y.reward_standard_error);
  EXPECT_DOUBLE_EQ(x.discounted_mean, y.discounted_mean);
  EXPECT_DOUBLE_EQ(x.steps_mean, y.steps_mean);
  EXPECT_DOUBLE_EQ(x.planning_ms_mean, y.planning_ms_mean);
  // A line of a configuration the builder does not know, or a cut line, counts nothing.
  TrialJob other = job;
  other.label = "B";
  EXPECT_FALSE(from_lines.add_line(trial_json_line(other, finished(1, 1, true, 1))));
  EXPECT_FALSE(from_lines.add_line("{\"label\":\"A\",\"cell\":\"ce"));
  EXPECT_EQ(from_lines.summaries()[0].trials, 2);
}

// Planner values are written compactly: integral ones (counts, flags) as integers, others with 6
// significant digits, non-finite ones as null; the text is checked, not only what it parses to.
TEST(TrialJsonLine, PlannerValuesAreIntegersOrSixSignificantDigits) {
  const RunConfiguration config = configure("tiger", "particles", "pomcp");
  const TrialJob job{&config, "A", "", 1, 1};
  TrialResult r = finished(1, 1, true, 2);
  r.steps[0].statistics.values = {{"N:listen", 12.0},
                                  {"Q:listen", 0.7431737595694663},
                                  {"Q:open", -98.76543219},
                                  {"cpu_ms", 1.555617999999999},
                                  {"tiny", 1.234567891e-7},
                                  {"big", 123456789.5},
                                  {"exact", 1.0},
                                  {"none", std::nan("")}};
  r.steps[1].statistics.values = {{"N:listen", 0.0}, {"Q:listen", -2.0}};
  const std::string line = trial_json_line(job, r);
  const std::string expected =
      R"("planner_values":[{"N:listen":12,"Q:listen":0.743174,"Q:open":-98.7654,"big":123457000.0,"cpu_ms":1.55562,)"
      R"("exact":1,"none":null,"tiny":1.23457e-07},{"N:listen":0,"Q:listen":-2}])";
  EXPECT_NE(line.find(expected), std::string::npos) << line;
}

TEST(RunJobs, AStopRequestEndsTheRunWithTheFinishedTrialsOnly) {
  const RunConfiguration config = configure("tiger", "particles", "pomcp", {"tree_queries=50"});
  std::atomic<std::size_t> made{0};
  const JobSource jobs{1000, [&](std::size_t i) {
                         ++made;
                         return TrialJob{&config, "tiger", "", 7, static_cast<int>(i) + 1};
                       }};
  RunOptions options;
  options.jobs = 2;
  std::size_t seen = 0;
  options.on_result = [&](const TrialJob&, const TrialResult& result) {
    EXPECT_EQ(result.status, "ok");
    if (++seen == 5) request_stop();
  };
  const RunOutcome outcome = run_jobs(jobs, options);
  clear_stop();
  EXPECT_TRUE(outcome.interrupted);
  EXPECT_EQ(outcome.finished, seen);
  EXPECT_GE(seen, 5u);
  EXPECT_LE(seen, 6u);  // the other worker's trial may have finished before it saw the request
  EXPECT_EQ(outcome.threads, 2);
  // Jobs are made as workers take them, not all up front.
  EXPECT_LE(made.load(), seen + 2);
}

TEST(RunTrial, ABeliefThatCannotTakeAnObservationFailsTheTrialNamingTheStepAndKeepsTheSteps) {
  // One particle and an exact listen: the particle's tiger is behind the wrong door in some trials, and
  // the first listen then kills it. The trial fails there, its steps up to and with that listen recorded.
  const RunConfiguration config = configure(
      "tiger", "particles", "pomcp", {"listen_accuracy=1", "particles=1", "tree_queries=20", "depletion=fail"});
  int failed = 0;
  for (int trial = 1; trial <= 10; ++trial) {
    const TrialResult result = run_trial(config, 1, trial);
    if (result.status != "error") continue;
    ++failed;
    ASSERT_FALSE(result.steps.empty());
    EXPECT_EQ(result.steps.back().action_name, "listen");
    EXPECT_NE(result.error.find(fmt::format("step {}: the belief could not take observation \"", result.steps.size())),
              std::string::npos)
        << result.error;
    EXPECT_NE(result.error.find("after action 'listen'"), std::string::npos) << result.error;
    EXPECT_NE(result.error.find("every particle was inconsistent"), std::string::npos) << result.error;
  }
  EXPECT_GT(failed, 0);
  // With Tiger's reinvigoration (depletion = auto, the default) the same trials recover: the tiger is put
  // behind the door heard, and every trial finishes.
  const RunConfiguration recovering =
      configure("tiger", "particles", "pomcp", {"listen_accuracy=1", "particles=1", "tree_queries=20"});
  for (int trial = 1; trial <= 10; ++trial) EXPECT_EQ(run_trial(recovering, 1, trial).status, "ok") << trial;
}

TEST(RunJobs, AStopRequestEndsATrialInFlightAsInterrupted) {
  const RunConfiguration config = configure("tiger", "particles", "pomcp", {"tree_queries=50"});
  request_stop();
  const TrialResult result = run_trial(config, 1, 1);
  clear_stop();
  EXPECT_EQ(result.status, "interrupted");
  EXPECT_EQ(run_trial(config, 1, 1).status, "ok");
}

TEST(AtomicFileWriter, TheFileChangesOnlyOnCommit) {
  const fs::path file = fs::temp_directory_path() / ("aippms_atomic_" + std::to_string(::getpid()));
  write_whole_file(file, "old\n");
  {
    AtomicFileWriter writer(file);
    writer.write("new\n");
    EXPECT_EQ(read_file(file), "old\n");
  }  // no commit: nothing changes, and no temporary file is left
  EXPECT_EQ(read_file(file), "old\n");
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
  {
    AtomicFileWriter writer(file);
    writer.write("new\n");
    writer.commit();
  }
  EXPECT_EQ(read_file(file), "new\n");
  fs::remove(file);
}

}  // namespace
}  // namespace aippms::test
