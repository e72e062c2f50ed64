#include "aippms/runner.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "aippms/error.hpp"
#include "aippms/plugin.hpp"

namespace aippms {

std::vector<TrialResult> run_jobs(const std::vector<TrialJob>& jobs, const RunOptions& options) {
  std::vector<TrialResult> results(jobs.size());
  for (auto& r : results) r.status = "not run";
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  Progress progress{0, jobs.size(), 0.0};
  const auto start = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (;;) {
      if (options.stop && options.stop->load()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= jobs.size()) return;
      TrialResult result = run_trial(*jobs[i].config, jobs[i].seed, jobs[i].trial);
      if (options.stop && options.stop->load()) return;  // interrupted mid-trial: the trial did not finish cleanly
      std::lock_guard lock(mutex);
      results[i] = std::move(result);
      ++progress.done;
      progress.elapsed_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (options.on_result) options.on_result(jobs[i], results[i]);
      if (options.on_progress) options.on_progress(progress);
    }
  };
  const int threads = std::max(1, std::min<int>(options.jobs, static_cast<int>(jobs.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return results;
}

namespace {

nlohmann::json to_json(const ParamValue& value) {
  return std::visit([](const auto& v) { return nlohmann::json(v); }, value);
}

nlohmann::json to_json(const Component& component) {
  nlohmann::json params = nlohmann::json::object();
  for (const auto& [key, value] : component.values.all()) params[key] = to_json(value);
  return params;
}

// JSON has no NaN or infinity; a non-finite number is written as null.
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

std::string trial_json_line(const TrialJob& job, const TrialResult& result) {
  const RunConfiguration& config = *job.config;
  nlohmann::json line;
  line["label"] = job.label;
  if (!job.cell.empty()) line["cell"] = job.cell;
  line["problem"] = config.problem.name();
  line["belief"] = config.belief.name();
  line["solver"] = config.solver.name();
  line["rollout"] = config.rollout ? nlohmann::json(config.rollout->name()) : nlohmann::json(nullptr);
  nlohmann::json params;
  params["problem"] = to_json(config.problem);
  params["belief"] = to_json(config.belief);
  params["solver"] = to_json(config.solver);
  if (config.rollout) params["rollout"] = to_json(*config.rollout);
  line["params"] = params;
  line["planner_model"] = result.oracle ? "oracle" : "belief";
  line["seed"] = job.seed;
  line["trial"] = job.trial;
  line["status"] = result.status;
  if (result.status != "ok") line["error"] = result.error;
  line["total_reward"] = number(result.total_reward);
  line["success"] = result.success;
  if (!result.failure.empty()) line["failure"] = result.failure;
  line["steps"] = result.steps.size();
  line["planning_ms_mean"] = number(result.planning_ms_mean());
  nlohmann::json actions = nlohmann::json::array(), locations = nlohmann::json::array(),
                 rewards = nlohmann::json::array(), planning = nlohmann::json::array(),
                 spent = nlohmann::json::array(), trace = nlohmann::json::array({number(result.initial_trace_sigma)}),
                 rmse = nlohmann::json::array({number(result.initial_rmse)}), iterations = nlohmann::json::array();
  for (const auto& s : result.steps) {
    actions.push_back(s.action_name);
    locations.push_back(s.location);
    rewards.push_back(number(s.reward));
    planning.push_back(number(s.planning_ms));
    spent.push_back(number(s.spent));
    trace.push_back(number(s.trace_sigma));
    rmse.push_back(number(s.rmse));
    iterations.push_back(s.statistics.iterations);
  }
  line["actions"] = actions;
  line["locations"] = locations;
  line["rewards"] = rewards;
  line["spent"] = spent;
  line["planning_ms"] = planning;
  line["iterations"] = iterations;
  // trace_sigma and rmse have one more entry than the steps: the value before the first step.
  line["trace_sigma"] = trace;
  line["rmse"] = rmse;
  line["version"] = AIPPMS_VERSION_STRING;
  line["abi"] = AIPPMS_ABI_TAG;
  return line.dump();
}

std::vector<Summary> summarize(const std::vector<TrialJob>& jobs, const std::vector<TrialResult>& results) {
  std::vector<Summary> out;
  std::vector<std::vector<std::size_t>> members;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    std::size_t k = 0;
    while (k < out.size() && (out[k].label != jobs[i].label || out[k].cell != jobs[i].cell)) ++k;
    if (k == out.size()) {
      out.push_back(Summary{jobs[i].label, jobs[i].cell, jobs[i].config->label()});
      members.emplace_back();
    }
    members[k].push_back(i);
  }
  for (std::size_t k = 0; k < out.size(); ++k) {
    Summary& s = out[k];
    std::vector<double> rewards;
    double successes = 0, steps = 0, planning = 0;
    for (std::size_t i : members[k]) {
      const auto& r = results[i];
      if (r.status == "not run") continue;
      if (r.status != "ok") {
        ++s.errors;
        continue;
      }
      ++s.trials;
      rewards.push_back(r.total_reward);
      successes += r.success ? 1 : 0;
      s.failures += r.success ? 0 : 1;
      steps += static_cast<double>(r.steps.size());
      planning += r.planning_ms_mean();
    }
    if (s.trials == 0) continue;
    const double n = s.trials;
    double sum = 0;
    for (double r : rewards) sum += r;
    s.reward_mean = sum / n;
    double squares = 0;
    for (double r : rewards) squares += (r - s.reward_mean) * (r - s.reward_mean);
    s.reward_standard_error = s.trials > 1 ? std::sqrt(squares / (n - 1)) / std::sqrt(n) : 0.0;
    s.success_rate = successes / n;
    s.steps_mean = steps / n;
    s.planning_ms_mean = planning / n;
  }
  return out;
}

std::string summary_json(const std::vector<Summary>& summaries) {
  nlohmann::json all = nlohmann::json::array();
  for (const auto& s : summaries) {
    all.push_back({{"label", s.label},
                   {"cell", s.cell},
                   {"configuration", s.configuration},
                   {"trials", s.trials},
                   {"errors", s.errors},
                   {"mission_failures", s.failures},
                   {"total_reward_mean", s.reward_mean},
                   {"total_reward_standard_error", s.reward_standard_error},
                   {"success_rate", s.success_rate},
                   {"steps_mean", s.steps_mean},
                   {"planning_ms_mean", s.planning_ms_mean}});
  }
  return all.dump(2);
}

std::string summary_table(const std::vector<Summary>& summaries) {
  std::string out = fmt::format("{:<36} {:>6} {:>18} {:>8} {:>7} {:>11}\n", "configuration", "trials", "reward (± s.e.)",
                                "success", "steps", "ms/step");
  for (const auto& s : summaries) {
    out += fmt::format("{:<36} {:>6} {:>18} {:>7.0f}% {:>7.1f} {:>11.3f}", s.label, s.trials,
                       fmt::format("{:.2f} ± {:.2f}", s.reward_mean, s.reward_standard_error), 100.0 * s.success_rate,
                       s.steps_mean, s.planning_ms_mean);
    if (s.errors) out += fmt::format("   ({} trials failed with an error; see trials.jsonl)", s.errors);
    out += "\n";
  }
  return out;
}

JsonLinesWriter::JsonLinesWriter(const std::filesystem::path& file, bool append)
    : file_(std::fopen(file.c_str(), append ? "a" : "w")) {
  if (!file_) throw UsageError(fmt::format("cannot write '{}'", file.string()));
}

JsonLinesWriter::~JsonLinesWriter() { std::fclose(file_); }

void JsonLinesWriter::write(const std::string& line) {
  std::fputs(line.c_str(), file_);
  std::fputc('\n', file_);
  std::fflush(file_);
}

}  // namespace aippms
