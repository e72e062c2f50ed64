#pragma once
// Splitting an experiment's plan over several machines (a Slurm array, HTCondor, GNU parallel): which
// shard runs which job, the shard's results file and the header line that ties it to its experiment
// file and build. The CLI side (--shard, --collect, --slurm) is described in docs/experiments.md.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "aippms/host/experiment.hpp"

namespace aippms {

// Shard `index` of `count`, 1-based: "2/4" is the second of four.
struct AIPPMS_API ShardSpec {
  int index = 1, count = 1;
  std::string text() const;  // "2/4"
  friend bool operator==(const ShardSpec&, const ShardSpec&) = default;
};
// The most shards a plan may be split into.
inline constexpr int max_shards = 100000;

// "I/N" with 1 <= I <= N <= max_shards; anything else is a UsageError naming `option` and what is allowed.
AIPPMS_API ShardSpec parse_shard(const std::string& text, const std::string& option = "--shard");
// The shard a job scheduler gave this process: AIPPMS_SHARD=I/N if set, else a Slurm array task
// (SLURM_ARRAY_TASK_ID with SLURM_ARRAY_TASK_COUNT or SLURM_ARRAY_TASK_MIN/MAX, and _STEP if the
// array has one). `environment` looks a variable up (nullptr: unset). UsageError when none is set or
// the values do not make a shard.
AIPPMS_API ShardSpec shard_from_environment(const std::function<const char*(const char*)>& environment);

// The expected cost of one trial of `config` in arbitrary units, for balancing shards: (locations + 100)
// (a simulated step's time grows about linearly with the locations, from a fixed part) x steps (the
// budget, or the run's max_steps) x the simulations per step (1 + iterations x depth of the solver,
// where it has them). Only its ratios matter. Deterministic: every factor is an integer.
AIPPMS_API double expected_trial_cost(const RunConfiguration& config);

// The shard (0-based) of every job of `plan`: longest expected cost first, each to the least loaded
// shard (the lowest on a tie), so that shards differ by at most one job's cost. Deterministic for a
// plan and a count, whatever the machine.
AIPPMS_API std::vector<int> assign_shards(const ExperimentPlan& plan, int count);

// "trials.shard-2-of-4.jsonl".
AIPPMS_API std::string shard_file_name(const ShardSpec& shard);
// Whether a file name looks like a shard's results file (trials.shard-*.jsonl).
AIPPMS_API bool is_shard_file_name(const std::string& name);

// The content hash of an experiment file ("fnv1a64:" and 16 hex digits): shards of one sweep must come
// from the same text. UsageError if the file cannot be read.
AIPPMS_API std::string experiment_hash(const std::filesystem::path& file);

// The first line of a shard's results file.
struct ShardHeader {
  ShardSpec shard;
  std::string experiment;  // the experiment file as it was given (for messages only)
  std::string hash;        // experiment_hash of its content
  std::string version;     // the build that ran it: AIPPMS_VERSION_STRING and AIPPMS_ABI_TAG
  std::string abi;
  std::size_t trials = 0;  // jobs in the shard
};
// The header of this build (no newline).
AIPPMS_API std::string shard_header_line(const ShardSpec& shard, const std::filesystem::path& experiment_file,
                                         const std::string& hash, std::size_t trials);
// The header in `line`, or nullopt if it is not one.
AIPPMS_API std::optional<ShardHeader> parse_shard_header(const std::string& line);
// Why a header does not belong to this experiment file and build ("from another experiment file ...",
// "written by another build ..."), or nullopt if it does.
AIPPMS_API std::optional<std::string> shard_header_mismatch(const ShardHeader& header, const std::string& hash);

}  // namespace aippms
