// `aippms experiment FILE --collect` (the shards of a folder merged into one sweep's results) and
// `aippms experiment FILE --slurm` (the sbatch scripts that run the shards and then the collect).
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sys/wait.h>
#include <unordered_map>
#include <unistd.h>

#include "aippms/core/error.hpp"
#include "cli.hpp"
#include "experiment_parts.hpp"

namespace aippms::cli {

std::string shell_word(const std::string& text) {
  const bool plain = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::string_view("/._-+=:,@%").find(c) != std::string_view::npos;
  });
  if (plain) return text;
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string shard_command(const ExperimentPaths& paths, const ShardSpec& shard) {
  std::string command = fmt::format("aippms experiment {} --shard {} --resume --out {}", shell_word(paths.file.string()),
                                    shard.text(), shell_word(paths.out.string()));
  for (const auto& p : paths.plugin_paths) command += " --plugin-path " + shell_word(p);
  return command + filter_arguments(paths.filters);
}

std::string filter_arguments(const ExperimentFilters& filters) {
  std::string out;
  for (const auto& word : filters.words()) {
    out += ' ';  // appended apart: GCC 12 warns (-Wrestrict, a false positive) on " " + std::string&&
    out += shell_word(word);
  }
  return out;
}

namespace {
constexpr const char* filters_file_name = "filters.json";

// The record of `filters`: {"only": [...], "cells": [...], "set": [...]}; null without filters.
nlohmann::json filters_record(const ExperimentFilters& filters) {
  if (filters.empty()) return nullptr;
  return {{"only", filters.only}, {"cells", filters.cells}, {"set", filters.settings}};
}
}  // namespace

void check_folder_filters(const ExperimentPaths& paths, const char* mode) {
  const auto file = paths.out / filters_file_name;
  nlohmann::json made_with = nullptr;
  if (std::filesystem::exists(file)) {
    std::ifstream in(file);
    try {
      made_with = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception&) {
      throw UsageError(fmt::format("{}: not the record of a sweep's filters; move the folder away", file.string()));
    }
  }
  if (made_with == filters_record(paths.filters)) return;
  ExperimentFilters before;
  if (made_with.is_object()) {
    before.only = made_with.value("only", std::vector<std::string>());
    before.cells = made_with.value("cells", std::vector<std::string>());
    before.settings = made_with.value("set", std::vector<std::string>());
  }
  throw UsageError(fmt::format("{} {}: the folder was made with {}, not {}: give the same filters, or another --out",
                               mode, paths.out.string(), before.empty() ? "no filters" : before.text(),
                               paths.filters.empty() ? "no filters" : paths.filters.text()));
}

void write_folder_filters(const ExperimentPaths& paths) {
  const auto file = paths.out / filters_file_name;
  if (paths.filters.empty()) {
    std::error_code ec;
    std::filesystem::remove(file, ec);
    return;
  }
  // The shards of a folder may start at once: each writes its own file and renames it into place.
  const auto own = paths.out / fmt::format(".{}.{}", filters_file_name, ::getpid());
  write_whole_file(own, filters_record(paths.filters).dump() + "\n");
  std::filesystem::rename(own, file);
}

namespace {

// Where each job of the plan is, by (label, cell, trial); its full key (every resolved parameter) is
// compared only for the lines found, so the map stays small.
std::string short_key(const std::string& label, const std::string& cell, int trial) {
  return fmt::format("{}\x1f{}\x1f{}", label, cell, trial);
}

struct ShardFile {
  std::filesystem::path path;
  ShardHeader header;
};

std::string job_text(const TrialJob& job) {
  return fmt::format("'{}'{} trial {}", job.label, job.cell.empty() ? "" : " (" + job.cell + ")", job.trial);
}

}  // namespace

int collect_shards(const Experiment& experiment, const ExperimentPlan& plan, const Registry& registry,
                   const ExperimentPaths& paths, bool partial) {
  const auto& out = paths.out;
  const ResultsLock lock(out);
  check_folder_filters(paths, "--collect");
  const std::string hash = experiment_hash(paths.file);

  // The shard files and their headers: one split of one experiment file by one build.
  std::vector<ShardFile> files;
  std::vector<std::filesystem::path> names;
  for (const auto& entry : std::filesystem::directory_iterator(out))
    if (entry.is_regular_file() && is_shard_file_name(entry.path().filename().string())) names.push_back(entry.path());
  std::sort(names.begin(), names.end());
  if (names.empty())
    throw UsageError(fmt::format("{} has no shard files (trials.shard-I-of-N.jsonl): run the shards first (aippms "
                                 "experiment {} --shard I/N --out {})", out.string(), paths.file.string(), out.string()));
  std::map<int, std::filesystem::path> by_index;
  for (const auto& name : names) {
    std::ifstream in(name);
    std::string first;
    std::getline(in, first);
    const auto header = parse_shard_header(first);
    if (!header) throw UsageError(fmt::format("{}:1: not a shard file (its first line is not a shard header)", name.string()));
    if (const auto why = shard_header_mismatch(*header, hash))
      throw UsageError(fmt::format("{}: {}", name.string(), *why));
    if (!files.empty() && header->shard.count != files.front().header.shard.count)
      throw UsageError(fmt::format("{}: shard {} of a split into {}, but {} is of a split into {}: collect one split at "
                                   "a time (move the other's files away)", name.string(), header->shard.text(),
                                   header->shard.count, files.front().path.string(), files.front().header.shard.count));
    if (const auto [it, fresh] = by_index.emplace(header->shard.index, name); !fresh)
      throw UsageError(fmt::format("{}: shard {} again (also in {}); keep one file per shard", name.string(),
                                   header->shard.text(), it->second.string()));
    files.push_back({name, *header});
  }
  const int count = files.front().header.shard.count;
  // A shard's file stays locked while that shard runs: collecting it then would miss its last trials.
  std::vector<std::unique_ptr<ResultsLock>> shard_locks;
  for (const auto& f : files)
    shard_locks.push_back(std::make_unique<ResultsLock>(out, shard_lock_name(f.header.shard), f.path.string()));

  const std::vector<int> assigned = assign_shards(plan, count);
  std::vector<std::size_t> planned(count, 0);
  for (const int s : assigned) ++planned[s];
  std::unordered_map<std::string, std::size_t> job_of;
  job_of.reserve(plan.jobs.size());
  for (std::size_t i = 0; i < plan.jobs.size(); ++i)
    job_of.emplace(short_key(plan.jobs[i].label, plan.jobs[i].cell, plan.jobs[i].trial), i);

  // Every line checked and copied in shard order; trials.jsonl is replaced only if all of it holds.
  std::vector<std::uint32_t> found_in(plan.jobs.size(), 0);  // 1 + index into files, 0: missing
  SummaryBuilder summary;
  for (const auto& job : plan.jobs) summary.declare(job);
  std::size_t cut = 0, errors = 0;
  AtomicFileWriter merged(out / "trials.jsonl");
  for (std::size_t f = 0; f < files.size(); ++f) {
    const ShardFile& file = files[f];
    const ShardSpec& shard = file.header.shard;
    if (file.header.trials != planned[shard.index - 1])
      throw UsageError(fmt::format("{}: its header plans {} trials, but shard {} of {} has {}: it was split differently",
                                   file.path.string(), file.header.trials, shard.text(), paths.file.string(),
                                   planned[shard.index - 1]));
    std::ifstream in(file.path);
    std::string line;
    std::getline(in, line);  // the header
    for (int number = 2; std::getline(in, line); ++number) {
      const std::string where = fmt::format("{}:{}", file.path.string(), number);
      const auto j = nlohmann::json::parse(line, nullptr, false);
      if (!j.is_object() || !j.contains("label") || !j.contains("trial") || !j["trial"].is_number_integer()) {
        if (partial) {
          ++cut;
          continue;
        }
        throw UsageError(fmt::format("{}: a line cut short (the shard was killed while writing it); finish the shard "
                                     "with: {}", where, shard_command(paths, shard)));
      }
      const auto it = job_of.find(short_key(j["label"].get<std::string>(), j.value("cell", std::string()),
                                            j["trial"].get<int>()));
      if (it == job_of.end() || trial_key(line) != trial_key(plan.jobs[it->second]))
        throw UsageError(fmt::format("{}: a trial that is not in the plan of {} (another version of its plugins?)",
                                     where, paths.file.string()));
      const std::size_t i = it->second;
      if (assigned[i] != shard.index - 1)
        throw UsageError(fmt::format("{}: trial {} belongs to shard {}/{}, not {}", where, job_text(plan.jobs[i]),
                                     assigned[i] + 1, count, shard.text()));
      if (found_in[i])
        throw UsageError(fmt::format("{}: trial {} appears twice in this file", where, job_text(plan.jobs[i])));
      found_in[i] = static_cast<std::uint32_t>(f + 1);
      errors += j.value("status", std::string()) == "error" ? 1 : 0;
      merged.write(line);
      merged.write("\n");
      summary.add_line(line);
    }
  }

  std::size_t missing = 0;
  std::vector<std::size_t> missing_per_shard(count, 0);
  for (std::size_t i = 0; i < plan.jobs.size(); ++i)
    if (!found_in[i]) {
      ++missing;
      ++missing_per_shard[assigned[i]];
    }
  if (missing && !partial) {
    // Which trials, and the commands that run exactly those (a shard's --resume runs only what it lacks).
    constexpr std::size_t listed = 20;
    std::size_t shown = 0;
    for (std::size_t i = 0; i < plan.jobs.size() && shown < listed; ++i)
      if (!found_in[i]) {
        fmt::print(stderr, "aippms: missing: {} (shard {}/{})\n", job_text(plan.jobs[i]), assigned[i] + 1, count);
        ++shown;
      }
    if (missing > shown) fmt::print(stderr, "aippms: missing: ... and {} more\n", missing - shown);
    for (int s = 0; s < count; ++s)
      if (missing_per_shard[s])
        fmt::print(stderr, "aippms: run shard {}/{} ({} of its {} trials missing{}): {}\n", s + 1, count,
                   missing_per_shard[s], planned[s], by_index.count(s + 1) ? "" : ", no file",
                   shard_command(paths, {s + 1, count}));
    throw UsageError(fmt::format("{} of {} trials are missing from {}: no table from part of the trials (run the "
                                 "shards above, or add --partial)", missing, plan.jobs.size(), out.string()));
  }
  merged.commit();

  std::string title_note, counts;
  if (missing) {
    title_note = fmt::format(" (partial: {} of {} trials)", plan.jobs.size() - missing, plan.jobs.size());
    counts = "\nPartial: finished trials per cell (of the planned):\n\n";
    for (const auto& s : summary.summaries())
      counts += fmt::format("- {}{}: {} of {}\n", s.label, s.cell.empty() ? "" : " (" + s.cell + ")", s.trials + s.errors,
                            s.planned);
    if (cut) counts += fmt::format("\n{} lines cut short were left out.\n", cut);
  }
  fmt::print(stderr, "aippms: collected {} trials from {} shard files of {}\n", plan.jobs.size() - missing,
             files.size(), count);
  finish_experiment(experiment, paths, registry, summary, title_note, counts);
  if (errors) fmt::print(stderr, "aippms: {} trials failed with an error (see trials.jsonl)\n", errors);
  return errors ? 1 : 0;
}

namespace {

// The running executable: a script must call the same install that wrote it.
std::filesystem::path own_executable() {
  std::error_code ec;
  auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error(fmt::format("cannot find the aippms executable (/proc/self/exe: {})", ec.message()));
  return self;
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::string_view rest(path);
  while (!rest.empty()) {
    const auto colon = rest.find(':');
    const std::filesystem::path dir(std::string(rest.substr(0, colon)));
    if (::access((dir / program).c_str(), X_OK) == 0) return true;
    if (colon == std::string_view::npos) break;
    rest.remove_prefix(colon + 1);
  }
  return false;
}

void write_script(const std::filesystem::path& file, const std::string& text) {
  write_whole_file(file, text);
  std::filesystem::permissions(file, std::filesystem::perms::owner_exec | std::filesystem::perms::group_exec,
                               std::filesystem::perm_options::add);
}

}  // namespace

int write_slurm_scripts(const Experiment& experiment, const ExperimentPlan& plan, const ExperimentPaths& paths,
                        const SlurmOptions& options) {
  if (static_cast<std::size_t>(options.shards) > plan.jobs.size())
    throw UsageError(fmt::format("--shards {} is more than the {} trials of {}: use at most {}", options.shards,
                                 plan.jobs.size(), paths.file.string(), plan.jobs.size()));
  // Checked here rather than by sbatch, after the array would have been queued.
  if (options.time && !std::regex_match(*options.time, std::regex(R"((\d+-)?\d+(:\d+){0,2})")))
    throw UsageError(fmt::format("--time {} is not allowed: expected Slurm's MINUTES, HH:MM:SS, D-HH or D-HH:MM:SS",
                                 *options.time));
  if (options.partition && !std::regex_match(*options.partition, std::regex(R"([A-Za-z0-9_.,-]+)")))
    throw UsageError(fmt::format("--partition '{}' is not allowed: expected a partition name (letters, digits, _ . , -)",
                                 *options.partition));
  // Absolute paths: the jobs run in whatever folder Slurm starts them in.
  ExperimentPaths absolute{std::filesystem::absolute(paths.file), std::filesystem::absolute(paths.out), {}, paths.filters};
  for (const auto& p : paths.plugin_paths) absolute.plugin_paths.push_back(std::filesystem::absolute(p).string());
  std::string plugins;
  for (const auto& p : absolute.plugin_paths) plugins += " --plugin-path " + shell_word(p);
  plugins += filter_arguments(paths.filters);
  const auto dir = absolute.out / "slurm";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError(fmt::format("cannot create '{}': {}", dir.string(), ec.message()));

  // Partition and time limit for both jobs; CPUs for the shards (the collect is one thread).
  std::string limits;
  if (options.partition) limits += fmt::format("#SBATCH --partition={}\n", *options.partition);
  if (options.time) limits += fmt::format("#SBATCH --time={}\n", *options.time);
  const std::string stem = paths.file.stem().string();
  // A job script: its purpose, its #SBATCH lines, shell lines before the command, and the command's own
  // arguments. AIPPMS (the environment at submission, which sbatch passes on) overrides the executable
  // that wrote the script.
  auto job_script = [&](const std::string& purpose, const std::string& directives, const std::string& prelude,
                        const std::string& arguments) {
    return fmt::format("#!/bin/bash\n# Written by `aippms experiment --slurm` for\n#   {}\n{}{}{}set -euo pipefail\n"
                       "AIPPMS=${{AIPPMS:-{}}}\n{}exec \"$AIPPMS\" experiment {} {} --out {}{}\n",
                       absolute.file.string(), purpose, directives, limits, shell_word(own_executable().string()),
                       prelude, shell_word(absolute.file.string()), arguments, shell_word(absolute.out.string()),
                       plugins);
  };
  write_script(dir / "shards.sbatch",
               job_script("# One array task per shard; a task that is requeued or resubmitted continues its shard (--resume).\n",
                          fmt::format("#SBATCH --job-name={}\n#SBATCH --array=1-{}\n#SBATCH --cpus-per-task={}\n"
                                      "#SBATCH --output={}/shard-%a-of-{}.out\n",
                                      shell_word("aippms-" + stem), options.shards, options.cpus, dir.string(),
                                      options.shards),
                          fmt::format("# Task I is shard I of {0} however the tasks were submitted: a resubmission of some\n"
                                      "# tasks (sbatch --array=3,7) changes SLURM_ARRAY_TASK_MIN, MAX and COUNT, not the split.\n"
                                      "export AIPPMS_SHARD=\"$SLURM_ARRAY_TASK_ID/{0}\"\n",
                                      options.shards),
                          "--shard auto --resume --jobs \"${SLURM_CPUS_PER_TASK:-1}\""));
  write_script(dir / "collect.sbatch",
               job_script("# Merges the shards into trials.jsonl, table.md and the figures, once every shard has succeeded\n"
                          "# (submit.sh: --dependency=afterok).\n",
                          fmt::format("#SBATCH --job-name={}\n#SBATCH --cpus-per-task=1\n#SBATCH --output={}/collect.out\n",
                                      shell_word("aippms-" + stem + "-collect"), dir.string()),
                          "", "--collect"));
  write_script(dir / "submit.sh",
               fmt::format("#!/bin/bash\n"
                           "# Submits the shards of\n#   {file}\n# as an array job, then the collect job after them.\n"
                           "set -euo pipefail\n"
                           "cd {dir}\n"
                           "shards=$(sbatch --parsable shards.sbatch)\n"
                           "shards=${{shards%%;*}}  # --parsable prints JOBID or JOBID;CLUSTER\n"
                           "collect=$(sbatch --parsable --dependency=afterok:$shards collect.sbatch)\n"
                           "collect=${{collect%%;*}}\n"
                           "echo \"shards: job $shards (array 1-{shards}); collect: job $collect (after every shard succeeded)\"\n",
                           fmt::arg("file", absolute.file.string()), fmt::arg("dir", shell_word(dir.string())),
                           fmt::arg("shards", options.shards)));

  fmt::print("{}: {} trials in {} shards (balanced by expected cost), {} CPU(s) each\nscripts: {}/shards.sbatch, "
             "{}/collect.sbatch, {}/submit.sh\n", experiment.name, plan.jobs.size(), options.shards, options.cpus,
             dir.string(), dir.string(), dir.string());
  if (!options.submit) {
    fmt::print("submit with: bash {}/submit.sh\n", shell_word(dir.string()));
    return 0;
  }
  if (!on_path("sbatch"))
    throw UsageError(fmt::format("--submit: sbatch is not on PATH (is this a Slurm login node?); the scripts are in {}",
                                 dir.string()));
  std::fflush(stdout);
  const std::string command = "bash " + shell_word((dir / "submit.sh").string()) + " 2>&1";
  std::FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) throw Error(fmt::format("--submit: cannot run {}", command));
  std::string output;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
  const int status = ::pclose(pipe);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    while (!output.empty() && output.back() == '\n') output.pop_back();
    std::replace(output.begin(), output.end(), '\n', ' ');
    throw Error(fmt::format("--submit: sbatch failed: {}", output));
  }
  fmt::print("{}results: {} (trials.jsonl and table.md once the collect job has run; logs in {})\n", output,
             absolute.out.string(), dir.string());
  return 0;
}

}  // namespace aippms::cli
