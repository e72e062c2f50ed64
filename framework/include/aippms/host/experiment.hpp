#pragma once
// Experiment files (TOML): a problem, a grid of parameter values, named solver configurations, trials
// and a root seed; and the paper-shaped table of their results. The format is in docs/experiments.md.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "aippms/host/runner.hpp"

namespace aippms {

struct GridAxis {
  std::string key;  // a parameter of the problem (or `component.key`); `instance` for the instances' axis
  std::vector<ParamValue> values;
  int line = 0;
};

// One row group of an experiment over several problems or problem settings ([[instance]]): a name, the
// problem (the file's `problem` when not given) and settings for its runs. The instances form the grid's
// first axis, `instance`, whose values are their names.
struct ExperimentInstance {
  std::string name;     // "RockSample(7,8)", the row's label
  std::string problem;  // never empty once loaded
  std::vector<Setting> settings;
  // Its own trials per (cell, configuration), for an instance whose returns vary more than the others'
  // (the [[instance]]'s `trials`); nullopt: the experiment's.
  std::optional<int> trials;
  int line = 0;
};

// A paper value for one table cell: a number, or a mission failure ("fails").
struct PaperValue {
  std::optional<double> value;  // nullopt: the paper reports a failure
};

struct ExperimentConfiguration {
  std::string name;  // the column title, e.g. "POMCP-GCB"
  std::string belief;  // empty: the problem's default belief (gp for field problems, particles otherwise)
  std::string solver;
  std::vector<Setting> settings;
  std::vector<PaperValue> paper;  // one per grid cell in row order, or empty
  int line = 0;
  // The experiment's bound (the file's `bound = "SOLVER"`): an oracle solver run on every instance with
  // planner_model = oracle; the table shows every other configuration's mean as a share of its mean.
  bool bound = false;
};

struct AIPPMS_API Experiment {
  std::filesystem::path file;
  std::string name, problem;  // problem: empty when every instance names its own
  int trials = 50;
  std::uint64_t seed = 1;
  bool figures = true;            // `aippms experiment` ends by drawing the figures (`aippms plot`)
  std::optional<Score> score;     // what the table shows; default: default_score(the problem's discount)
  std::vector<Setting> settings;  // [set]: for every run
  std::vector<Setting> overrides; // --set of `aippms experiment` (ExperimentFilters): after everything the file sets
  std::vector<GridAxis> grid;     // the first axis is the outermost of the rows (`instance` when there are instances)
  std::vector<ExperimentInstance> instances;  // [[instance]], in the file's order; the axis holds their names
  std::vector<ExperimentConfiguration> configurations;  // the bound's, if any, last
  // The grid cells in row order, each the list of (axis, value index).
  std::vector<std::vector<std::size_t>> cells() const;
  std::string cell_text(const std::vector<std::size_t>& cell) const;  // "sigma_s=0.1 budget=30"
  int trials_of(const std::vector<std::size_t>& cell) const;          // the cell's instance's, else `trials`
};

// Reads and checks an experiment file. Every mistake is a UsageError "FILE:LINE: what; what is allowed".
AIPPMS_API Experiment load_experiment(const std::filesystem::path& file);

// What `aippms experiment FILE --only ... --cells ... --set ...` keeps of the file: configurations by name,
// a slice of the grid (every key=value names an axis and one of its values; several values of one axis
// are kept together), and settings that override the file's for every run.
struct AIPPMS_API ExperimentFilters {
  std::vector<std::string> only;      // configuration names
  std::vector<std::string> cells;     // "key=value"
  std::vector<std::string> settings;  // "key=value", "component.key=value", as --set takes them
  bool empty() const { return only.empty() && cells.empty() && settings.empty(); }
  // The command-line words: {"--only", "A,B", "--cells", "budget=30", "--set", "iterations=10"}, in that order.
  std::vector<std::string> words() const;
  // The words joined by spaces ("--only A,B --cells budget=30 --set iterations=10"); "" without filters.
  std::string text() const;
};
// Splits "a,b,c" (an --only or --cells value) into its words at the commas outside brackets, since a name
// or a value may hold commas: "instance=RockSample(7,8),instance=Tag" is two words. An empty word is a
// UsageError naming `option`.
AIPPMS_API std::vector<std::string> comma_list(const std::string& text, const std::string& option);
// The experiment with the filters applied: the configurations named (in the file's order), the grid's axes
// cut to the values named (the paper values with them), the settings in Experiment::overrides. A name that
// is no configuration, a key that is no grid axis, a value the axis does not hold, or a --set of a grid
// axis is a UsageError of one line with the closest names.
AIPPMS_API Experiment filter_experiment(Experiment experiment, const ExperimentFilters& filters);

// Every (cell, configuration) resolved against the registry, and one job per trial. `parallel_trials`
// (the run's --jobs): a configuration whose trials that many at once would not fit in memory is refused
// (check_before_trials).
struct AIPPMS_API ExperimentPlan {
  std::vector<std::unique_ptr<RunConfiguration>> configurations;
  std::vector<TrialJob> jobs;
};
AIPPMS_API ExperimentPlan plan_experiment(const Experiment& experiment, const Registry& registry,
                                          int parallel_trials = 1);

// The key that identifies a trial for --resume: label, cell, resolved parameters, seed and trial.
AIPPMS_API std::string trial_key(const std::string& trial_json_line);
AIPPMS_API std::string trial_key(const TrialJob& job);

// The paper-shaped table of an experiment from the lines of its trials.jsonl: rows are the grid cells,
// columns the configurations, each cell `mean ± standard error` over the finished trials, the best per
// row in bold, the paper's value in brackets when the file names one. Markdown.
AIPPMS_API std::string experiment_table(const Experiment& experiment, const std::vector<std::string>& lines);
// The same, streamed from a trials.jsonl: memory grows with the cells and trials (16 bytes each: reward and
// planning time), not with the file.
AIPPMS_API std::string experiment_table(const Experiment& experiment, const std::filesystem::path& trials_file);
// The same from any source of lines: `next_line` fills its argument and returns false at the end.
AIPPMS_API std::string experiment_table(const Experiment& experiment,
                                        const std::function<bool(std::string&)>& next_line);

}  // namespace aippms
