// `aippms experiment FILE`: the whole grid x configuration x trial sweep of an experiment file, in
// parallel, resumable, ending with the paper-shaped table; or one shard of it (--shard), the collect of
// the shards (--collect) or the Slurm scripts that run both (--slurm): experiment_shards.cpp.
#include <fmt/format.h>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>
#include <cstdlib>

#include "aippms/core/error.hpp"
#include "aippms/host/experiment.hpp"
#include "cli.hpp"
#include "experiment_parts.hpp"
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

// Shard (or whole-run) header of an existing results file kept by --resume: it must come from this
// experiment file and build, else the kept trials would mix two sweeps.
void check_kept_header(const std::filesystem::path& trials_file, const std::string& first_line, const ShardSpec& shard,
                       const std::string& hash) {
  const auto header = parse_shard_header(first_line);
  if (!header)
    throw UsageError(fmt::format("{}:1: not a shard's results file (no shard header); move it away, or start the "
                                 "shard over with --fresh", trials_file.string()));
  if (header->shard != shard)
    throw UsageError(fmt::format("{}: holds shard {}, not {}; move it away, or start the shard over with --fresh",
                                 trials_file.string(), header->shard.text(), shard.text()));
  if (const auto why = shard_header_mismatch(*header, hash))
    throw UsageError(fmt::format("{}: {}; or start the shard over with --fresh", trials_file.string(), *why));
}

}  // namespace

void finish_experiment(const Experiment& experiment, const ExperimentPaths& paths, const Registry& registry,
                       const SummaryBuilder& summary, const std::string& title_note, const std::string& after_table) {
  write_whole_file(paths.out / "summary.json", summary_json(summary.summaries()) + "\n");
  const std::string table = experiment_table(experiment, paths.out / "trials.jsonl") + after_table;
  // The title says which part of the file's sweep this is, so that a filtered table never reads as the whole.
  const std::string title =
      experiment.name + (paths.filters.empty() ? "" : " (filtered: " + paths.filters.text() + ")") + title_note;
  write_whole_file(paths.out / "table.md", "# " + title + "\n\n" + table);
  fmt::print("{}\n\n{}", title, table);
  fmt::print("results: {}\n", paths.out.string());
  if (experiment.figures) draw_figures(experiment, paths.out, registry);
}

std::string shard_lock_name(const ShardSpec& shard) {
  return fmt::format(".aippms.shard-{}-of-{}.lock", shard.index, shard.count);
}

int experiment_command(const std::vector<std::string>& args) {
  po::options_description options("experiment options");
  options.add_options()("file", po::value<std::string>(), "the experiment file (TOML; see docs/experiments.md)")
      ("jobs", po::value<std::string>()->default_value(default_jobs()),
       "parallel trials (results do not depend on it)")
      ("out", po::value<std::string>(), "results folder (default: results/<file name>)")
      ("resume", "keep the finished trials already in the folder and run only the rest")
      ("fresh", "discard a previous run in the folder and start over")
      ("shard", po::value<std::string>(),
       "I/N: run only shard I of N of the plan, into OUT/trials.shard-I-of-N.jsonl; auto: the shard from "
       "SLURM_ARRAY_TASK_ID (a Slurm array) or AIPPMS_SHARD=I/N")
      ("collect", "merge the shard files of --out into trials.jsonl and make the table and figures")
      ("partial", "with --collect: accept missing trials (the table says how many each cell has)")
      ("slurm", "write sbatch scripts that run the shards as a Slurm array and then collect them")
      ("shards", po::value<std::string>()->default_value("10"), "with --slurm: the number of shards (array tasks)")
      ("cpus", po::value<std::string>()->default_value("1"), "with --slurm: CPUs per shard (its --jobs)")
      ("partition", po::value<std::string>(), "with --slurm: the Slurm partition")
      ("time", po::value<std::string>(), "with --slurm: the time limit of each shard (Slurm's --time, e.g. 2:00:00)")
      ("submit", "with --slurm: submit the scripts with sbatch and print the job ids")
      ("only", po::value<std::vector<std::string>>()->composing(),
       "NAME[,NAME...]: run only these configurations (the file's [[configuration]] names; repeatable)")
      ("cells", po::value<std::vector<std::string>>()->composing(),
       "key=value[,key=value...]: run only the grid cells with these axis values (several values of one axis: "
       "each is kept; repeatable)")
      ("set", po::value<std::vector<std::string>>()->composing(),
       "key=value: override a setting for every run, after everything the file sets (repeatable; recorded in "
       "the trials' params and origins)");
  po::variables_map values;
  if (!parse_with_operand("aippms experiment FILE [--jobs J] [--out DIR] [--resume | --fresh] [--only NAMES] "
                          "[--cells key=value,...] [--set key=value] [--shard I/N | --collect [--partial] "
                          "| --slurm [--shards N] [--cpus C] [--partition P] [--time T] [--submit]]",
                          options, "file", "experiment needs a file (see experiments/*.toml)", args, values))
    return 0;
  const int jobs = static_cast<int>(integer_option(values, "jobs", 1, 4096));
  if (values.count("resume") && values.count("fresh")) throw UsageError("--resume and --fresh exclude each other");
  auto exclusive = [&](const char* mode, std::initializer_list<const char*> others) {
    if (!values.count(mode)) return;
    for (const char* other : others)
      if (values.count(other) && !values[other].defaulted())
        throw UsageError(fmt::format("--{} and --{} exclude each other", mode, other));
  };
  exclusive("collect", {"shard", "resume", "fresh", "slurm"});
  exclusive("slurm", {"shard", "resume", "fresh"});
  if (values.count("partial") && !values.count("collect")) throw UsageError("--partial goes with --collect");
  for (const char* option : {"shards", "cpus", "partition", "time", "submit"})
    if (values.count(option) && !values[option].defaulted() && !values.count("slurm"))
      throw UsageError(fmt::format("--{} goes with --slurm", option));
  // Before the experiment is loaded: a bad --shard is the same message wherever it runs.
  std::optional<ShardSpec> shard;
  if (values.count("shard")) {
    const std::string text = values["shard"].as<std::string>();
    shard = text == "auto" ? shard_from_environment([](const char* name) { return std::getenv(name); })
                           : parse_shard(text);
  }

  ExperimentPaths paths;
  paths.file = values["file"].as<std::string>();
  if (values.count("plugin-path")) paths.plugin_paths = values["plugin-path"].as<std::vector<std::string>>();
  if (values.count("only"))
    for (const auto& text : values["only"].as<std::vector<std::string>>())
      for (auto& name : comma_list(text, "only")) paths.filters.only.push_back(std::move(name));
  if (values.count("cells"))
    for (const auto& text : values["cells"].as<std::vector<std::string>>())
      for (auto& pair : comma_list(text, "cells")) paths.filters.cells.push_back(std::move(pair));
  if (values.count("set")) paths.filters.settings = values["set"].as<std::vector<std::string>>();
  const Experiment experiment = filter_experiment(load_experiment(paths.file), paths.filters);
  const Registry registry = load_registry(values);
  print_diagnostics(registry);
  const ExperimentPlan plan = plan_experiment(experiment, registry, jobs);

  paths.out = values.count("out") ? std::filesystem::path(values["out"].as<std::string>()) : "results" / paths.file.stem();
  const auto& out = paths.out;
  create_results_folder(out);

  if (values.count("slurm")) {
    SlurmOptions slurm;
    slurm.shards = static_cast<int>(integer_option(values, "shards", 1, max_shards));
    slurm.cpus = static_cast<int>(integer_option(values, "cpus", 1, 4096));
    if (values.count("partition")) slurm.partition = values["partition"].as<std::string>();
    if (values.count("time")) slurm.time = values["time"].as<std::string>();
    slurm.submit = values.count("submit") != 0;
    return write_slurm_scripts(experiment, plan, paths, slurm);
  }
  if (values.count("collect")) return collect_shards(experiment, plan, registry, paths, values.count("partial") != 0);

  const auto trials_file = out / (shard ? shard_file_name(*shard) : "trials.jsonl");
  // One process per results file: the whole run locks the folder, a shard only its own file.
  const ResultsLock lock = shard ? ResultsLock(out, shard_lock_name(*shard), trials_file.string()) : ResultsLock(out);

  if (std::filesystem::is_directory(trials_file))
    throw UsageError(fmt::format("{} is a folder, not a results file: choose another --out", trials_file.string()));
  const bool previous = std::filesystem::exists(trials_file);
  if (previous && !values.count("resume") && !values.count("fresh"))
    throw UsageError(fmt::format("{} exists: add --resume to continue that run, or --fresh to start over",
                                 trials_file.string()));

  // The jobs of this process: all of them, or its shard's.
  std::vector<std::size_t> selected;
  if (shard) {
    const std::vector<int> assigned = assign_shards(plan, shard->count);
    for (std::size_t i = 0; i < plan.jobs.size(); ++i)
      if (assigned[i] == shard->index - 1) selected.push_back(i);
  } else {
    selected.resize(plan.jobs.size());
    for (std::size_t i = 0; i < selected.size(); ++i) selected[i] = i;
  }
  const std::string hash = shard ? experiment_hash(paths.file) : std::string();
  if (previous && values.count("resume")) check_folder_filters(paths, "--resume");
  write_folder_filters(paths);

  SummaryBuilder summary;
  for (const std::size_t i : selected) summary.declare(plan.jobs[i]);
  // With --resume, keep every finished trial (once) and drop cut, error and duplicate lines. The file is
  // rewritten atomically (a temporary file, fsync, rename) and streamed, never held in memory: a kill
  // during the rewrite leaves the old file, which still has every finished trial. A shard's file starts
  // with its header, which must match this experiment file and build.
  std::set<std::string> done;
  {
    AtomicFileWriter rewrite(trials_file);
    if (shard) rewrite.write(shard_header_line(*shard, paths.file, hash, selected.size()) + "\n");
    if (previous && values.count("resume")) {
      std::ifstream in(trials_file);
      if (!in) throw UsageError(fmt::format("cannot read {}", trials_file.string()));
      bool first = true;
      for (std::string line; std::getline(in, line); first = false) {
        if (shard && first) {
          check_kept_header(trials_file, line, *shard, hash);
          continue;
        }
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
  for (const std::size_t i : selected)
    if (!done.count(trial_key(plan.jobs[i]))) remaining.push_back(i);
  const std::size_t already = selected.size() - remaining.size();
  const std::string what = shard ? fmt::format("shard {}: ", shard->text()) : std::string();
  if (already > 0)
    fmt::print(stderr, "aippms: {}resuming: {} of {} trials already done\n", what, already, selected.size());
  done.clear();

  JsonLinesWriter writer(trials_file, true);
  ProgressDisplay progress(shard ? fmt::format("{} (shard {})", experiment.name, shard->text()) : experiment.name);
  RunOptions run = recording_run(jobs, writer, summary, progress);
  const RunOutcome outcome =
      run_jobs(JobSource{remaining.size(), [&](std::size_t i) { return plan.jobs[remaining[i]]; }}, run);
  progress.finish();
  if (!outcome.thread_note.empty()) fmt::print(stderr, "aippms: --jobs {}: {}\n", jobs, outcome.thread_note);
  if (shard) {
    // A shard's trials are only part of the table: the collect makes it (and summary.json) from all of them.
    if (outcome.interrupted) {
      fmt::print(stderr, "aippms: interrupted: {} of {} trials of shard {} finished, in {}; continue with {}\n",
                 already + outcome.finished, selected.size(), shard->text(), trials_file.string(),
                 shard_command(paths, *shard));
      return interrupted_exit_status();
    }
    fmt::print("shard {}: {} trials in {}{}\nwhen every shard has finished: aippms experiment {} --collect --out {}\n",
               shard->text(), selected.size(), trials_file.string(),
               outcome.errors ? fmt::format(" ({} failed with an error)", outcome.errors) : std::string(),
               shell_word(paths.file.string()), shell_word(out.string()));
    return outcome.errors ? 1 : 0;
  }
  if (outcome.interrupted) {
    write_whole_file(out / "summary.json", summary_json(summary.summaries()) + "\n");
    // No table from part of the trials: it would read as the experiment's result.
    std::error_code ec;
    std::filesystem::remove(out / "table.md", ec);
    fmt::print(stderr, "aippms: interrupted: {} of {} trials finished, in {}; summary.json is partial; continue "
                       "with --resume\n", already + outcome.finished, plan.jobs.size(), trials_file.string());
    return interrupted_exit_status();
  }
  finish_experiment(experiment, paths, registry, summary);
  return outcome.errors ? 1 : 0;
}

}  // namespace aippms::cli
