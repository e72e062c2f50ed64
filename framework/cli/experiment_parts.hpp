#pragma once
// The parts of `aippms experiment` shared by a whole run, a shard (--shard), a collect (--collect) and
// the Slurm scripts (--slurm): experiment_command.cpp and experiment_shards.cpp.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "aippms/host/experiment.hpp"
#include "aippms/host/shard.hpp"

namespace aippms::cli {

// What the command line named, for messages and for the commands written into scripts.
struct ExperimentPaths {
  std::filesystem::path file;  // the experiment file as given
  std::filesystem::path out;   // the results folder
  std::vector<std::string> plugin_paths;
  ExperimentFilters filters;  // --only, --cells, --set: repeated in every command written for the sweep
};

// The filters a results folder was made with: OUT/filters.json, written by every run and shard of a
// filtered sweep (absent without filters). `--resume` and `--collect` refuse a folder made with other
// filters (UsageError, one line), so that one folder never mixes two selections of the sweep.
void check_folder_filters(const ExperimentPaths& paths, const char* mode);
void write_folder_filters(const ExperimentPaths& paths);
// The filters as command-line words (" --only A --cells budget=30"), each a shell word.
std::string filter_arguments(const ExperimentFilters& filters);

// The end of a sweep whose trials are all in OUT/trials.jsonl: summary.json, table.md (headed by the
// experiment's name and `title_note`, ending with `after_table`), the table on stdout, then the figures
// unless the file turns them off.
void finish_experiment(const Experiment& experiment, const ExperimentPaths& paths, const Registry& registry,
                       const SummaryBuilder& summary, const std::string& title_note = "",
                       const std::string& after_table = "");

// `aippms experiment FILE --collect [--partial] --out DIR`: checks and merges DIR's shard files into
// DIR/trials.jsonl, then finish_experiment. Returns the exit code.
int collect_shards(const Experiment& experiment, const ExperimentPlan& plan, const Registry& registry,
                   const ExperimentPaths& paths, bool partial);

struct SlurmOptions {
  int shards = 1, cpus = 1;
  std::optional<std::string> partition, time;
  bool submit = false;
};
// `aippms experiment FILE --slurm ...`: writes DIR/slurm/{shards.sbatch,collect.sbatch,submit.sh} and,
// with `submit`, runs submit.sh. Returns the exit code.
int write_slurm_scripts(const Experiment& experiment, const ExperimentPlan& plan, const ExperimentPaths& paths,
                        const SlurmOptions& options);

// A shell word for `text` (single-quoted unless it needs no quotes).
std::string shell_word(const std::string& text);
// The command that (re)runs one shard, as a user would type it.
std::string shard_command(const ExperimentPaths& paths, const ShardSpec& shard);

// The lock file of a shard's results file: shards of one folder each hold their own.
std::string shard_lock_name(const ShardSpec& shard);

}  // namespace aippms::cli
