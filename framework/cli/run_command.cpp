// `aippms run`: trials of one configuration, in parallel, with a summary on stdout.
#include <algorithm>
#include <limits>
#include <chrono>
#include <ctime>
#include <fmt/format.h>
#include <fstream>
#include <optional>
#include <thread>

#include "aippms/core/error.hpp"
#include "aippms/host/runner.hpp"
#include "aippms/search/tree_search.hpp"
#include "cli.hpp"
#include "progress.hpp"

namespace aippms::cli {

namespace {

// Where --tree-out writes the search trees, and how deep.
struct TreeOutput {
  std::filesystem::path folder;
  int depth_limit = 3;
};

// --tree-out and --tree-depth, checked: the trees of one trial only (the files are named by step).
std::optional<TreeOutput> tree_output(const po::variables_map& values, int trials) {
  if (!values.count("tree-out")) {
    if (values.count("tree-depth")) throw UsageError("--tree-depth goes with --tree-out");
    return std::nullopt;
  }
  if (trials != 1)
    throw UsageError(fmt::format("--tree-out writes the search trees of one trial: use --trials 1 (not {})", trials));
  TreeOutput out;
  out.folder = values["tree-out"].as<std::string>();
  if (values.count("tree-depth"))
    out.depth_limit = static_cast<int>(integer_option(values, "tree-depth", 0, 1000000));
  std::error_code ec;
  std::filesystem::create_directories(out.folder, ec);
  if (ec)
    throw UsageError(fmt::format("--tree-out '{}': cannot create the folder ({})", out.folder.string(), ec.message()));
  return out;
}

// Writes the planner's tree after step `step` as step-NNNN.json and step-NNNN.dot; false if the planner
// keeps no tree.
bool write_tree(const TreeOutput& out, int step, const Planner& planner) {
  SearchTree tree;
  if (!planner.search_tree(tree, out.depth_limit)) return false;
  const std::string stem = fmt::format("step-{:04d}", step);
  write_whole_file(out.folder / (stem + ".json"), search_tree_json(tree) + "\n");
  write_whole_file(out.folder / (stem + ".dot"), search_tree_dot(tree));
  return true;
}

}  // namespace

int run_command(const std::vector<std::string>& args) {
  po::options_description options("run options");
  add_configuration_options(options);
  options.add_options()
      ("trials", po::value<std::string>()->default_value("50"), "number of trials")
      ("seed", po::value<std::string>()->default_value("1"),
       "root seed, an integer in [0, 2^64); trial t uses a seed derived from (seed, t)")
      ("jobs", po::value<std::string>()->default_value(default_jobs()),
       "parallel trials (results do not depend on it)")
      ("out", po::value<std::string>(), "results folder (default: results/run-<time>, with -2, -3, ... when a run took that name)")
      ("fresh", "replace the results of an earlier run in --out (without it, an existing trials.jsonl is refused)")
      ("tree-out", po::value<std::string>(),
       "write the solver's search tree after each step to DIR/step-0001.json (and .dot for Graphviz); needs "
       "--trials 1")
      ("tree-depth", po::value<std::string>(),
       "with --tree-out: the deepest tree level written (root = 0; default 3), so that large trees stay small");
  po::variables_map values;
  if (!parse("aippms run [options]", options, {}, args, values)) return 0;
  const int trials = static_cast<int>(integer_option(values, "trials", 1, std::numeric_limits<int>::max()));
  const int jobs = static_cast<int>(integer_option(values, "jobs", 1, 4096));
  const std::optional<TreeOutput> trees = tree_output(values, trials);

  const Registry registry = load_registry(values);
  print_diagnostics(registry);
  const RunConfiguration config = configuration_from(values, registry);
  // Up front, so that a parameter combination a plugin refuses (a budget that cannot reach the goal, say)
  // or a size the memory cannot hold is one usage error rather than fifty failed trials.
  check_before_trials(config, std::min(jobs, trials));

  std::filesystem::path out;
  if (values.count("out")) {
    out = values["out"].as<std::string>();
  } else {
    const std::time_t now = std::time(nullptr);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
    out = take_new_results_folder("results", fmt::format("run-{}", stamp));
  }
  create_results_folder(out);

  // Parsed by hand: program_options would wrap "-1" around to 2^64 - 1 without a word.
  const std::uint64_t seed = integer_option(values, "seed", 0, std::numeric_limits<std::uint64_t>::max());
  const TrialJob first{&config, config.label(), "", seed, 1};
  const JobSource trial_jobs = trial_series(first, trials);

  const ResultsLock lock(out);  // one process per results folder
  const auto trials_file = out / "trials.jsonl";
  check_new_trials_file(trials_file, values.count("fresh") != 0);
  JsonLinesWriter writer(trials_file, false);
  ProgressDisplay progress(config.label());
  SummaryBuilder summary;
  summary.declare(first, trials);
  RunOptions run = recording_run(jobs, writer, summary, progress);
  bool tree_kept = true;
  if (trees) {
    run.trial.after_plan = [&](int step, const Planner& planner) {
      if (tree_kept) tree_kept = write_tree(*trees, step, planner);
    };
  }
  const RunOutcome outcome = run_jobs(trial_jobs, run);
  progress.finish();
  if (!outcome.thread_note.empty()) fmt::print(stderr, "aippms: --jobs {}: {}\n", jobs, outcome.thread_note);

  const auto summaries = summary.summaries();
  write_whole_file(out / "summary.json", summary_json(summaries) + "\n");
  fmt::print("{}", summary_table(summaries));
  if (!summaries.empty() && summaries.front().trials > 0) {
    const double discount = summaries.front().discount;
    fmt::print("score: {}{}\n", score_description(default_score(discount), discount),
               discount < 1.0 ? fmt::format(" (sum of rewards: {:.2f} ± {:.2f})", summaries.front().reward_mean,
                                            summaries.front().reward_standard_error)
                              : std::string());
  }
  fmt::print("results: {}\n", trials_file.string());
  if (trees && !tree_kept)
    fmt::print(stderr, "aippms: --tree-out: solver '{}' keeps no search tree; no tree was written\n",
               config.solver.name());
  else if (trees)
    fmt::print("search trees: {}\n", trees->folder.string());
  if (outcome.interrupted) {
    fmt::print(stderr, "aippms: interrupted: {} of {} trials finished, in {}; the summary is partial\n",
               outcome.finished, trials, trials_file.string());
    return interrupted_exit_status();
  }
  if (outcome.errors) return 1;
  return 0;
}

}  // namespace aippms::cli
