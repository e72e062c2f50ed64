#pragma once
// Shared pieces of the `aippms` subcommands.
#include <boost/program_options.hpp>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "aippms/host/configuration.hpp"
#include "aippms/host/registry.hpp"
#include "aippms/host/results_folder.hpp"
#include "aippms/host/runner.hpp"
#include "progress.hpp"

namespace aippms::cli {

namespace po = boost::program_options;

// Adds the options every subcommand has (--plugin-path, --help) to the subcommand's `options`, then
// parses `args` (the words after the subcommand) into `values`; unknown options are a UsageError.
// Returns false if --help was given (after printing usage).
bool parse(const std::string& usage, po::options_description& options,
           const po::positional_options_description& positional, const std::vector<std::string>& args,
           po::variables_map& values);
// The same for a subcommand with one operand, the positional option `operand` declared among `options`;
// a UsageError `missing` if it was not given.
bool parse_with_operand(const std::string& usage, po::options_description& options, const std::string& operand,
                        const std::string& missing, const std::vector<std::string>& args, po::variables_map& values);
Registry load_registry(const po::variables_map& values);
// --problem, --belief, --solver, --set, --max-steps, --planner-model (run and describe).
void add_configuration_options(po::options_description& options);
// The solver when none is named: the build's default (AIPPMS_DEFAULT_SOLVER) for a field problem,
// pomcp for any other.
std::string default_solver(const Registry& registry, const std::string& problem);
// The configuration those options select; UsageError for anything the registry refuses.
RunConfiguration configuration_from(const po::variables_map& values, const Registry& registry);
// An integer option given as text (program_options would wrap "-1" or refuse "1e9" without the range):
// its value in [min, max], or a UsageError "--NAME TEXT is not allowed: expected an integer in [min, max]".
std::uint64_t integer_option(const po::variables_map& values, const std::string& name, std::uint64_t min,
                             std::uint64_t max);
// The default of --jobs: the number of cores.
std::string default_jobs();
// Prints the registry's diagnostics on stderr, one line each.
void print_diagnostics(const Registry& registry);

// The options of a run on `jobs` threads that writes each finished trial's line to `writer`, counts it in
// `summary` and shows it on `progress` (all of which must outlive the run); installs the SIGINT and
// SIGTERM handler, so that a stop keeps the finished trials.
RunOptions recording_run(int jobs, JsonLinesWriter& writer, SummaryBuilder& summary, ProgressDisplay& progress);

int list_command(const std::vector<std::string>& args);
int describe_command(const std::vector<std::string>& args);
int run_command(const std::vector<std::string>& args);
int experiment_command(const std::vector<std::string>& args);
int plot_command(const std::vector<std::string>& args);
int view_command(const std::vector<std::string>& args);
int serve_command(const std::vector<std::string>& args);
int world_command(const std::vector<std::string>& args);
int check_command(const std::vector<std::string>& args);

// The figures of a results folder (plot_command.cpp): data files and gnuplot scripts in dir/figures,
// rendered to PNG and SVG unless `render` is false. Throws UsageError for a folder or choice that does not
// work (no trials.jsonl, an unknown cell, label or trial, gnuplot missing), Error when the re-run of the
// drawn trial does not reproduce its line.
struct PlotRequest {
  std::filesystem::path dir;
  std::optional<std::string> cell;   // default: the last cell in the file's order
  std::optional<std::string> label;  // the configuration the field figure shows; default: the cell's first
  std::optional<int> trial;          // the trial the field figure shows; default: its first (1)
  bool render = true;
};
void write_figures(const PlotRequest& request, const Registry& registry);
bool gnuplot_available();

}  // namespace aippms::cli
