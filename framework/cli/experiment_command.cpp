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

std::vector<std::string> read_lines(const std::filesystem::path& file) {
  std::vector<std::string> lines;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(line);
  return lines;
}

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
      ("jobs", po::value<int>()->default_value(static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))),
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
  const int jobs = values["jobs"].as<int>();
  if (jobs < 1) throw UsageError(fmt::format("--jobs {} is not allowed: expected an integer >= 1", jobs));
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

  // With --resume, keep every finished trial (once) and rewrite the file without partial or error lines.
  std::vector<std::string> kept;
  std::set<std::string> done;
  if (std::filesystem::exists(trials_file)) {
    if (!values.count("resume") && !values.count("fresh"))
      throw UsageError(fmt::format("{} exists: add --resume to continue that run, or --fresh to start over",
                                   trials_file.string()));
    if (values.count("resume")) {
      for (const auto& line : read_lines(trials_file)) {
        try {
          if (line.find("\"status\":\"ok\"") == std::string::npos) continue;
          if (done.insert(trial_key(line)).second) kept.push_back(line);
        } catch (const std::exception&) {
          // A line cut short when the previous run was killed: that trial runs again.
        }
      }
    }
  }
  {
    // Atomically (a temporary file, fsync, rename): a kill during the rewrite leaves the old file or the
    // new one, and the finished trials are in both.
    std::string text;
    for (const auto& line : kept) text += line + "\n";
    write_whole_file(trials_file, text);
  }
  std::vector<TrialJob> remaining;
  for (const auto& job : plan.jobs)
    if (!done.count(trial_key(job))) remaining.push_back(job);
  if (!kept.empty())
    fmt::print(stderr, "aippms: resuming: {} of {} trials already done\n", plan.jobs.size() - remaining.size(), plan.jobs.size());

  JsonLinesWriter writer(trials_file, true);
  ProgressDisplay progress(experiment.name);
  RunOptions run;
  run.jobs = jobs;
  run.stop = &install_interrupt_handler();
  run.on_result = [&](const TrialJob& job, const TrialResult& result) { writer.write(trial_json_line(job, result)); };
  run.on_progress = [&](const Progress& p) { progress.update(p); };
  const auto results = run_jobs(remaining, run);
  progress.finish();

  const std::string table = experiment_table(experiment, read_lines(trials_file));
  write_whole_file(out / "table.md", "# " + experiment.name + "\n\n" + table);
  write_whole_file(out / "summary.json", summary_json(summarize(remaining, results)) + "\n");
  fmt::print("{}\n\n{}", experiment.name, table);
  fmt::print("results: {}\n", out.string());
  if (run.stop->load()) {
    fmt::print(stderr, "aippms: interrupted; the finished trials are in {}; continue with --resume\n",
               trials_file.string());
    return 130;
  }
  if (experiment.figures) draw_figures(experiment, out, registry);
  for (const auto& r : results)
    if (r.status == "error") return 1;
  return 0;
}

}  // namespace aippms::cli
