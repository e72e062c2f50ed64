#pragma once
// Running many trials: in parallel on a pool of threads, each trial's result a function of (root seed,
// trial index) only; results written one JSON line per trial as each finishes, so an interrupted run
// loses no finished trial.
#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include "aippms/simulator.hpp"

namespace aippms {

// One trial of one configuration, identified by (configuration label, seed, trial).
struct TrialJob {
  const RunConfiguration* config = nullptr;
  std::string label;  // configuration name in summaries ("MCTS-DPW", or RunConfiguration::label())
  std::string cell;   // the experiment grid cell ("budget=30 sigma_s=0.1"); empty for a single run
  std::uint64_t seed = 0;
  int trial = 0;
};

struct Progress {
  std::size_t done = 0, total = 0;
  double elapsed_seconds = 0.0;
};

struct RunOptions {
  int jobs = 1;
  std::function<void(const TrialJob&, const TrialResult&)> on_result;  // called under a lock, in finish order
  std::function<void(const Progress&)> on_progress;                    // likewise
  const std::atomic<bool>* stop = nullptr;                             // set: take no further trials
};

// Runs the jobs; results[i] belongs to jobs[i] (unfinished ones keep status "not run"). An exception
// from a callback (on_result's write, say) stops the run and is rethrown here.
AIPPMS_API std::vector<TrialResult> run_jobs(const std::vector<TrialJob>& jobs, const RunOptions& options);

// The JSON line of a finished trial (no newline): configuration, fully resolved parameters, seed, trial,
// the totals and the per-step arrays.
AIPPMS_API std::string trial_json_line(const TrialJob& job, const TrialResult& result);

struct Summary {
  std::string label;
  std::string cell;
  std::string configuration;  // RunConfiguration::label()
  int trials = 0, errors = 0, failures = 0;
  double reward_mean = 0.0, reward_standard_error = 0.0;          // the plain sum of rewards
  double discounted_mean = 0.0, discounted_standard_error = 0.0;  // sum_t discount^t r_t
  double discount = 1.0;                                          // the problem's (of the first finished trial)
  double success_rate = 0.0, steps_mean = 0.0, planning_ms_mean = 0.0;
};
// Summaries per (label, cell), in the order they first appear in `jobs`; only finished trials count.
AIPPMS_API std::vector<Summary> summarize(const std::vector<TrialJob>& jobs, const std::vector<TrialResult>& results);
AIPPMS_API std::string summary_json(const std::vector<Summary>& summaries);

// Which return a table shows: the plain sum, or the discounted return. By default a problem with a
// discount below 1 is scored by its discounted return, any other by the sum.
enum class Score { total, discounted };
AIPPMS_API Score default_score(double discount);
AIPPMS_API const char* to_string(Score score);
// "sum of rewards" or "discounted return (gamma 0.95)", for table headers.
AIPPMS_API std::string score_description(Score score, double discount);
// The score's mean and standard error from a summary.
AIPPMS_API std::pair<double, double> score_of(const Summary& summary, Score score);
AIPPMS_API std::string summary_table(const std::vector<Summary>& summaries, std::optional<Score> score = std::nullopt);

// Appends lines to a file, flushing each one (thread-safe through RunOptions::on_result's lock). A
// write that fails (a full disk) throws Error naming the file; run_jobs then stops every worker and
// rethrows it, so a run never goes on as if its results were on disk.
class AIPPMS_API JsonLinesWriter {
 public:
  JsonLinesWriter(const std::filesystem::path& file, bool append);
  ~JsonLinesWriter();
  JsonLinesWriter(const JsonLinesWriter&) = delete;
  JsonLinesWriter& operator=(const JsonLinesWriter&) = delete;
  void write(const std::string& line);
  void sync();  // flush and fsync: what was written survives a crash of the machine

 private:
  std::FILE* file_;
  std::filesystem::path path_;
};

// Writes `text` as the whole of `file` atomically: a temporary file beside it, fsync, rename. A reader
// (or a kill at any moment) sees the old file or the new one, never a part. Throws Error on failure.
AIPPMS_API void write_whole_file(const std::filesystem::path& file, const std::string& text);

}  // namespace aippms
