// `aippms experiment FILE`: the whole grid x configuration x trial sweep of an experiment file, in
// parallel, resumable, ending with the paper-shaped table.
#include <fmt/format.h>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "aippms/error.hpp"
#include "aippms/experiment.hpp"
#include "cli.hpp"
#include "progress.hpp"

namespace aippms::cli {

namespace {

// The figures of the last cell (`aippms plot OUT`). They are derived from trials.jsonl and can be redrawn at
// any time, so a problem with them is reported and does not change the sweep's exit code.
void draw_figures(const Experiment& experiment, const std::filesystem::path& out, const Registry& registry) {
  PlotRequest request;
  request.dir = out;
  if (!experiment.grid.empty()) request.cell = experiment.cell_text(experiment.cells().back());
  request.render = gnuplot_available();
  try {
    write_figures(request, registry);
    if (!request.render)
      fmt::print(stderr, "aippms: gnuplot not found: the figures' data and scripts are in {}; install gnuplot and run "
                         "`aippms plot {}`\n", (out / "figures").string(), out.string());
  } catch (const std::exception& e) {
    fmt::print(stderr, "aippms: no figures: {} (redraw with `aippms plot {}`)\n", e.what(), out.string());
  }
}

}  // namespace

int experiment_command(const std::vector<std::string>& args) {
  po::options_description options("experiment options");
  options.add_options()("file", po::value<std::string>(), "the experiment file (TOML; see docs/experiments.md)")
      ("jobs", po::value<std::string>()->default_value(default_jobs()),
       "parallel trials (results do not depend on it)")
      ("out", po::value<std::string>(), "results folder (default: results/<file name>)")
      ("resume", "keep the finished trials already in the folder and run only the rest")
      ("fresh", "discard a previous run in the folder and start over");
  add_common_options(options);
  po::positional_options_description positional;
  positional.add("file", 1);
  po::variables_map values;
  if (!parse("aippms experiment FILE [--jobs J] [--out DIR] [--resume | --fresh]", options, positional, args, values)) return 0;
  if (!values.count("file")) throw UsageError("experiment needs a file (see experiments/*.toml)");
  const int jobs = static_cast<int>(integer_option(values, "jobs", 1, 4096));
  if (values.count("resume") && values.count("fresh")) throw UsageError("--resume and --fresh exclude each other");

  const std::filesystem::path file = values["file"].as<std::string>();
  const Experiment experiment = load_experiment(file);
  const Registry registry = load_registry(values);
  print_diagnostics(registry);
  const ExperimentPlan plan = plan_experiment(experiment, registry);

  const std::filesystem::path out =
      values.count("out") ? std::filesystem::path(values["out"].as<std::string>()) : "results" / file.stem();
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw UsageError(fmt::format("--out '{}': cannot create the folder ({})", out.string(), ec.message()));
  const auto trials_file = out / "trials.jsonl";
  const ResultsLock lock(out);  // one process per results folder

  if (std::filesystem::is_directory(trials_file))
    throw UsageError(fmt::format("{} is a folder, not a results file: choose another --out", trials_file.string()));
  const bool previous = std::filesystem::exists(trials_file);
  if (previous && !values.count("resume") && !values.count("fresh"))
    throw UsageError(fmt::format("{} exists: add --resume to continue that run, or --fresh to start over",
                                 trials_file.string()));

  SummaryBuilder summary;
  for (const auto& job : plan.jobs) summary.declare(job);
  // With --resume, keep every finished trial (once) and drop cut, error and duplicate lines. The file is
  // rewritten atomically (a temporary file, fsync, rename) and streamed, never held in memory: a kill
  // during the rewrite leaves the old file, which still has every finished trial.
  std::set<std::string> done;
  {
    AtomicFileWriter rewrite(trials_file);
    if (previous && values.count("resume")) {
      std::ifstream in(trials_file);
      if (!in) throw UsageError(fmt::format("cannot read {}", trials_file.string()));
      for (std::string line; std::getline(in, line);) {
        if (line.find("\"status\":\"ok\"") == std::string::npos) continue;
        std::string key;
        try {
          key = trial_key(line);
        } catch (const std::exception&) {
          continue;  // a line cut short when the previous run was killed: that trial runs again
        }
        if (!done.insert(key).second) continue;
        rewrite.write(line);
        rewrite.write("\n");
        summary.add_line(line);
      }
    }
    rewrite.commit();
  }
  std::vector<std::size_t> remaining;  // indices into plan.jobs
  for (std::size_t i = 0; i < plan.jobs.size(); ++i)
    if (!done.count(trial_key(plan.jobs[i]))) remaining.push_back(i);
  const std::size_t already = plan.jobs.size() - remaining.size();
  if (already > 0) fmt::print(stderr, "aippms: resuming: {} of {} trials already done\n", already, plan.jobs.size());
  done.clear();

  JsonLinesWriter writer(trials_file, true);
  ProgressDisplay progress(experiment.name);
  RunOptions run;
  run.jobs = jobs;
  install_interrupt_handler();
  run.on_result = [&](const TrialJob& job, const TrialResult& result) {
    writer.write(trial_json_line(job, result));
    summary.add(job, result);
  };
  run.on_progress = [&](const Progress& p) { progress.update(p); };
  const RunOutcome outcome =
      run_jobs(JobSource{remaining.size(), [&](std::size_t i) { return plan.jobs[remaining[i]]; }}, run);
  progress.finish();
  if (!outcome.thread_note.empty()) fmt::print(stderr, "aippms: --jobs {}: {}\n", jobs, outcome.thread_note);
  write_whole_file(out / "summary.json", summary_json(summary.summaries()) + "\n");
  if (outcome.interrupted) {
    // No table from part of the trials: it would read as the experiment's result.
    std::filesystem::remove(out / "table.md", ec);
    fmt::print(stderr, "aippms: interrupted: {} of {} trials finished, in {}; summary.json is partial; continue "
                       "with --resume\n", already + outcome.finished, plan.jobs.size(), trials_file.string());
    return interrupted_exit_status();
  }

  const std::string table = experiment_table(experiment, trials_file);
  write_whole_file(out / "table.md", "# " + experiment.name + "\n\n" + table);
  fmt::print("{}\n\n{}", experiment.name, table);
  fmt::print("results: {}\n", out.string());
  if (experiment.figures) draw_figures(experiment, out, registry);
  return outcome.errors ? 1 : 0;
}

}  // namespace aippms::cli
