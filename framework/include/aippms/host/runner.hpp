#pragma once
// Running many trials: in parallel on a pool of threads, each trial's result a function of (root seed,
// trial index) only; results written one JSON line per trial as each finishes, so an interrupted run
// loses no finished trial.
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "aippms/host/configuration.hpp"
#include "aippms/run/simulator.hpp"
#include "aippms/core/stop.hpp"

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

// The jobs of a run, made on demand: a run of any length holds only the trials in flight.
struct JobSource {
  std::size_t count = 0;
  std::function<TrialJob(std::size_t)> job;  // job(i) for i in [0, count); called from worker threads
};
// A view of `jobs`, which must outlive it.
AIPPMS_API JobSource job_source(const std::vector<TrialJob>& jobs);
// Trials 1 to `trials` of `first`'s configuration and seed (`aippms run`); first.config must outlive it.
AIPPMS_API JobSource trial_series(const TrialJob& first, int trials);

struct RunOptions {
  int jobs = 1;
  // Called under a lock, in finish order, for every trial that ended (status ok or error); never for
  // one cut short by a stop request (stop.hpp), which did not finish.
  std::function<void(const TrialJob&, const TrialResult&)> on_result;
  std::function<void(const Progress&)> on_progress;  // likewise
  TrialOptions trial;  // for every trial (its after_plan hook is called from the trial's worker thread)
};

struct RunOutcome {
  std::size_t finished = 0;  // trials handed to on_result
  std::size_t errors = 0;    // of which status "error"
  bool interrupted = false;  // a stop request ended the run before every job had finished
  int threads = 0;           // worker threads that ran
  std::string thread_note;   // why fewer threads ran than RunOptions::jobs asked, if they did
};

// Runs the jobs on RunOptions::jobs threads (fewer if the system refuses to create more; at least the
// caller's). Workers take no new trial once stop_requested(). An exception from a callback (on_result's
// write, say) stops the run and is rethrown here.
AIPPMS_API RunOutcome run_jobs(const JobSource& jobs, const RunOptions& options);

// The JSON line of a finished trial (no newline): configuration, fully resolved parameters, seed, trial,
// the totals and the per-step arrays.
AIPPMS_API std::string trial_json_line(const TrialJob& job, const TrialResult& result);
// The part of a trial's line that the configuration fixes: label (RunConfiguration::label()), problem,
// belief, solver, rollout, params, origins, planner_model, max_steps, version, abi. A session reports it
// so that a loop outside can write the lines `aippms run` writes.
AIPPMS_API nlohmann::json configuration_record(const RunConfiguration& config);

struct Summary {
  std::string label;
  std::string cell;
  std::string configuration;  // RunConfiguration::label()
  int planned = 0;            // trials the run meant to finish
  int trials = 0, errors = 0, failures = 0;
  double reward_mean = 0.0, reward_standard_error = 0.0;          // the plain sum of rewards
  double discounted_mean = 0.0, discounted_standard_error = 0.0;  // sum_t discount^t r_t
  double discount = 1.0;                                          // the problem's (of the first finished trial)
  double success_rate = 0.0, steps_mean = 0.0, planning_ms_mean = 0.0;
  bool partial() const { return trials + errors < planned; }
};

// Summaries per (label, cell), built as trials finish, in memory independent of the number of trials.
// Their order is that of the first declare (or add) of each (label, cell).
class AIPPMS_API SummaryBuilder {
 public:
  SummaryBuilder();
  ~SummaryBuilder();
  SummaryBuilder(SummaryBuilder&&) noexcept;
  SummaryBuilder& operator=(SummaryBuilder&&) noexcept;
  // Counts `count` trials of job's (label, cell) as planned.
  void declare(const TrialJob& job, int count = 1);
  // A trial that ended: status ok counts in the scores, error in `errors`; others are ignored.
  void add(const TrialJob& job, const TrialResult& result);
  // A trial's JSON line (trial_json_line), counted as add() would; false (and nothing counted) when the
  // line is not valid JSON or its (label, cell) was never declared.
  bool add_line(const std::string& line);
  std::vector<Summary> summaries() const;

 private:
  struct Group;
  Group& group(const TrialJob& job);
  static void count(Group& group, const std::string& status, double total, double discounted, double discount,
                    bool success, double steps, double planning_ms_mean);
  std::vector<Group> groups_;
};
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

// Replaces `file` atomically: lines go to a temporary file beside it, and commit() fsyncs it and renames
// it over `file`. A reader (or a kill at any moment) sees the old file or the new one, never a part;
// without commit() the temporary file is removed and `file` is untouched. Throws Error on failure.
class AIPPMS_API AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::filesystem::path& file);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  void write(std::string_view text);
  void commit();

 private:
  std::FILE* out_;
  std::filesystem::path file_, temporary_;
};

// Writes `text` as the whole of `file` with an AtomicFileWriter.
AIPPMS_API void write_whole_file(const std::filesystem::path& file, const std::string& text);

}  // namespace aippms
