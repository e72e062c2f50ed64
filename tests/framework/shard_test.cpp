#include "aippms/host/shard.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "aippms/core/error.hpp"
#include "support/plugins.hpp"
#include "support/scratch_file.hpp"

namespace aippms {
namespace {

using test::write_scratch_file;

TEST(Shards, ASpecIsIOfNWithIFromOneToN) {
  EXPECT_EQ(parse_shard("1/1"), (ShardSpec{1, 1}));
  EXPECT_EQ(parse_shard("3/4"), (ShardSpec{3, 4}));
  EXPECT_EQ(parse_shard("3/4").text(), "3/4");
  for (const char* bad : {"0/0", "3/2", "a/b", "0/4", "-1/4", "1/", "/4", "1/4/5", "1 /4", "", "1/100001", "99999999999999999999/1"})
    EXPECT_THROW(parse_shard(bad), UsageError) << bad;
}

// The variables of a job scheduler, looked up in a map instead of the process's environment.
ShardSpec from(const std::map<std::string, std::string>& variables) {
  return shard_from_environment([&](const char* name) {
    const auto it = variables.find(name);
    return it == variables.end() ? nullptr : it->second.c_str();
  });
}

TEST(Shards, AutoNumbersASlurmArrayFromOneWhateverItsFirstId) {
  EXPECT_EQ(from({{"SLURM_ARRAY_TASK_ID", "0"}, {"SLURM_ARRAY_TASK_MIN", "0"}, {"SLURM_ARRAY_TASK_MAX", "3"}}), (ShardSpec{1, 4}));
  EXPECT_EQ(from({{"SLURM_ARRAY_TASK_ID", "4"}, {"SLURM_ARRAY_TASK_MIN", "1"}, {"SLURM_ARRAY_TASK_MAX", "4"}}), (ShardSpec{4, 4}));
  EXPECT_EQ(from({{"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_MIN", "1"}, {"SLURM_ARRAY_TASK_COUNT", "5"}}), (ShardSpec{2, 5}));
  // --array=0-12:4 is four tasks, 0 4 8 12.
  EXPECT_EQ(from({{"SLURM_ARRAY_TASK_ID", "8"}, {"SLURM_ARRAY_TASK_MIN", "0"}, {"SLURM_ARRAY_TASK_MAX", "12"},
                  {"SLURM_ARRAY_TASK_STEP", "4"}}), (ShardSpec{3, 4}));
  // The generic variable wins: it is set on purpose.
  EXPECT_EQ(from({{"AIPPMS_SHARD", "2/3"}, {"SLURM_ARRAY_TASK_ID", "1"}, {"SLURM_ARRAY_TASK_COUNT", "9"}}), (ShardSpec{2, 3}));
  EXPECT_THROW(from({}), UsageError);
  EXPECT_THROW(from({{"SLURM_ARRAY_TASK_ID", "1"}}), UsageError);
  EXPECT_THROW(from({{"SLURM_ARRAY_TASK_ID", "x"}, {"SLURM_ARRAY_TASK_COUNT", "2"}}), UsageError);
  EXPECT_THROW(from({{"SLURM_ARRAY_TASK_ID", "5"}, {"SLURM_ARRAY_TASK_MIN", "1"}, {"SLURM_ARRAY_TASK_MAX", "4"}}), UsageError);
  EXPECT_THROW(from({{"SLURM_ARRAY_TASK_ID", "5"}, {"SLURM_ARRAY_TASK_MIN", "0"}, {"SLURM_ARRAY_TASK_MAX", "12"},
                     {"SLURM_ARRAY_TASK_STEP", "4"}}), UsageError);
  EXPECT_THROW(from({{"AIPPMS_SHARD", "4/3"}}), UsageError);
}

// Two map sizes, 5 x 5 and 15 x 15, 8 trials each: a large-map trial costs (225 + 100) / (25 + 100) = 2.6
// small ones.
const char* two_sizes = R"(problem = "rover"
trials = 8
[[grid]]
key = "size"
values = [5, 15]
[[configuration]]
name = "A"
belief = "discrete"
solver = "mcts_dpw"
set = { iterations = 5, budget = 30 }
)";

TEST(Shards, TheSplitIsBalancedByCostAndTheSameEveryTime) {
  const Experiment x = load_experiment(write_scratch_file("aippms_shard_two_sizes.toml", two_sizes));
  const ExperimentPlan plan = plan_experiment(x, test::plugins());
  ASSERT_EQ(plan.jobs.size(), 16u);
  const double small = expected_trial_cost(*plan.jobs.front().config), large = expected_trial_cost(*plan.jobs.back().config);
  EXPECT_DOUBLE_EQ(large / small, 2.6);

  const std::vector<int> shards = assign_shards(plan, 4);
  EXPECT_EQ(shards, assign_shards(plan, 4));
  std::vector<double> load(4, 0.0);
  std::vector<int> large_jobs(4, 0);
  for (std::size_t i = 0; i < plan.jobs.size(); ++i) {
    ASSERT_GE(shards[i], 0);
    ASSERT_LT(shards[i], 4);
    load[shards[i]] += expected_trial_cost(*plan.jobs[i].config);
    large_jobs[shards[i]] += plan.jobs[i].cell == "size=15" ? 1 : 0;
  }
  // A split into consecutive quarters would give two shards all 8 large trials (2.6 times the others'
  // work); by cost, each shard has 2 of them, and the loads differ by at most one job.
  EXPECT_EQ(large_jobs, (std::vector<int>{2, 2, 2, 2}));
  EXPECT_LE(*std::max_element(load.begin(), load.end()) - *std::min_element(load.begin(), load.end()), large);
  // One shard is the whole plan; more shards than jobs leave the extra ones empty.
  EXPECT_EQ(assign_shards(plan, 1), std::vector<int>(16, 0));
  const auto many = assign_shards(plan, 20);
  EXPECT_EQ(std::set<int>(many.begin(), many.end()).size(), 16u);
}

TEST(Shards, TheHeaderTiesAShardToItsFileContentAndBuild) {
  const auto a = write_scratch_file("aippms_shard_hash_a.toml", two_sizes);
  const auto b = write_scratch_file("aippms_shard_hash_b.toml", two_sizes);
  const auto c = write_scratch_file("aippms_shard_hash_c.toml", std::string(two_sizes) + "#\n");
  EXPECT_EQ(experiment_hash(a), experiment_hash(b));  // the content, not the name
  EXPECT_NE(experiment_hash(a), experiment_hash(c));
  EXPECT_EQ(experiment_hash(a).rfind("fnv1a64:", 0), 0u);
  EXPECT_THROW(experiment_hash("/no/such/file.toml"), UsageError);

  const auto header = parse_shard_header(shard_header_line({2, 3}, a, experiment_hash(a), 7));
  ASSERT_TRUE(header);
  EXPECT_EQ(header->shard, (ShardSpec{2, 3}));
  EXPECT_EQ(header->trials, 7u);
  EXPECT_FALSE(shard_header_mismatch(*header, experiment_hash(b)));
  ASSERT_TRUE(shard_header_mismatch(*header, experiment_hash(c)));
  EXPECT_NE(shard_header_mismatch(*header, experiment_hash(c))->find("from another experiment file"), std::string::npos);
  ShardHeader other = *header;
  other.abi = "another ABI";
  ASSERT_TRUE(shard_header_mismatch(other, experiment_hash(a)));
  EXPECT_NE(shard_header_mismatch(other, experiment_hash(a))->find("written by another build"), std::string::npos);
  EXPECT_FALSE(parse_shard_header("{\"label\":\"A\",\"trial\":1}"));
  EXPECT_FALSE(parse_shard_header("{\"aippms_shard\":\"0/3\""));

  EXPECT_EQ(shard_file_name({2, 3}), "trials.shard-2-of-3.jsonl");
  EXPECT_TRUE(is_shard_file_name("trials.shard-2-of-3.jsonl"));
  EXPECT_FALSE(is_shard_file_name("trials.jsonl"));
  EXPECT_FALSE(is_shard_file_name("trials.shard-2-of-3.jsonl.tmp"));
}

}  // namespace
}  // namespace aippms
