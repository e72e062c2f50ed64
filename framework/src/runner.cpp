#include "aippms/runner.hpp"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <tuple>

#include "aippms/error.hpp"
#include "aippms/plugin.hpp"

namespace aippms {

std::vector<TrialResult> run_jobs(const std::vector<TrialJob>& jobs, const RunOptions& options) {
  std::vector<TrialResult> results(jobs.size());
  for (auto& r : results) r.status = "not run";
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr failure;  // the first exception of a callback (a failed write, say), rethrown after the join
  std::mutex mutex;
  Progress progress{0, jobs.size(), 0.0};
  const auto start = std::chrono::steady_clock::now();
  auto stopped = [&] { return failed.load() || (options.stop && options.stop->load()); };
  auto worker = [&] {
    for (;;) {
      if (stopped()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= jobs.size()) return;
      TrialResult result = run_trial(*jobs[i].config, jobs[i].seed, jobs[i].trial);
      if (stopped()) return;  // interrupted mid-trial: the trial did not finish cleanly
      std::lock_guard lock(mutex);
      try {
        results[i] = std::move(result);
        ++progress.done;
        progress.elapsed_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (options.on_result) options.on_result(jobs[i], results[i]);
        if (options.on_progress) options.on_progress(progress);
      } catch (...) {
        // An exception must not leave a worker thread (that would terminate the process): stop every
        // worker and hand it to the caller.
        if (!failure) failure = std::current_exception();
        failed = true;
        return;
      }
    }
  };
  const int threads = std::max(1, std::min<int>(options.jobs, static_cast<int>(jobs.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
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
  nlohmann::json origins;  // where each resolved value came from, when not the default
  for (const Component* c : config.selected())
    for (const auto& [key, origin] : c->origins)
      if (origin != "default") origins[c->name() + "." + key] = origin;
  if (!origins.is_null()) line["origins"] = origins;
  line["planner_model"] = result.oracle ? "oracle" : "belief";
  line["seed"] = job.seed;
  line["trial"] = job.trial;
  line["status"] = result.status;
  if (result.status != "ok") line["error"] = result.error;
  line["max_steps"] = config.run.max_steps;
  line["total_reward"] = number(result.total_reward);
  line["discounted_reward"] = number(result.discounted_reward);
  line["discount"] = number(result.discount);
  line["success"] = result.success;
  if (result.truncated) line["truncated"] = true;
  if (!result.failure.empty()) line["failure"] = result.failure;
  line["steps"] = result.steps.size();
  line["planning_ms_mean"] = number(result.planning_ms_mean());
  nlohmann::json actions = nlohmann::json::array(), rewards = nlohmann::json::array(),
                 planning = nlohmann::json::array(), iterations = nlohmann::json::array();
  for (const auto& s : result.steps) {
    actions.push_back(s.action_name);
    rewards.push_back(number(s.reward));
    planning.push_back(number(s.planning_ms));
    iterations.push_back(s.statistics.iterations);
  }
  line["actions"] = actions;
  line["rewards"] = rewards;
  line["planning_ms"] = planning;
  line["iterations"] = iterations;
  if (result.field) {
    // Field problems only: where the agent went, what it spent, and the evaluation GP along the way.
    nlohmann::json locations = nlohmann::json::array(), spent = nlohmann::json::array(),
                   trace = nlohmann::json::array({number(result.initial_trace_sigma)}),
                   rmse = nlohmann::json::array({number(result.initial_rmse)});
    for (const auto& s : result.steps) {
      locations.push_back(s.location);
      spent.push_back(number(s.spent));
      trace.push_back(number(s.trace_sigma));
      rmse.push_back(number(s.rmse));
    }
    line["locations"] = locations;
    line["spent"] = spent;
    // trace_sigma and rmse have one more entry than the steps: the value before the first step.
    line["trace_sigma"] = trace;
    line["rmse"] = rmse;
  }
  line["version"] = AIPPMS_VERSION_STRING;
  line["abi"] = AIPPMS_ABI_TAG;
  return line.dump();
}

namespace {
std::pair<double, double> mean_and_standard_error(const std::vector<double>& values) {
  const double n = static_cast<double>(values.size());
  if (values.empty()) return {0.0, 0.0};
  double sum = 0;
  for (double v : values) sum += v;
  const double mean = sum / n;
  double squares = 0;
  for (double v : values) squares += (v - mean) * (v - mean);
  return {mean, values.size() > 1 ? std::sqrt(squares / (n - 1)) / std::sqrt(n) : 0.0};
}
}  // namespace

Score default_score(double discount) { return discount < 1.0 ? Score::discounted : Score::total; }
const char* to_string(Score score) { return score == Score::discounted ? "discounted" : "total"; }
std::string score_description(Score score, double discount) {
  return score == Score::discounted ? fmt::format("discounted return (gamma {:g})", discount) : "sum of rewards";
}
std::pair<double, double> score_of(const Summary& s, Score score) {
  if (score == Score::discounted) return {s.discounted_mean, s.discounted_standard_error};
  return {s.reward_mean, s.reward_standard_error};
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
    std::vector<double> rewards, discounted;
    double successes = 0, steps = 0, planning = 0;
    for (std::size_t i : members[k]) {
      const auto& r = results[i];
      if (r.status == "not run") continue;
      if (r.status != "ok") {
        ++s.errors;
        continue;
      }
      if (s.trials == 0) s.discount = r.discount;
      ++s.trials;
      rewards.push_back(r.total_reward);
      discounted.push_back(r.discounted_reward);
      successes += r.success ? 1 : 0;
      s.failures += r.success ? 0 : 1;
      steps += static_cast<double>(r.steps.size());
      planning += r.planning_ms_mean();
    }
    if (s.trials == 0) continue;
    const double n = s.trials;
    std::tie(s.reward_mean, s.reward_standard_error) = mean_and_standard_error(rewards);
    std::tie(s.discounted_mean, s.discounted_standard_error) = mean_and_standard_error(discounted);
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
                   {"discounted_reward_mean", s.discounted_mean},
                   {"discounted_reward_standard_error", s.discounted_standard_error},
                   {"discount", s.discount},
                   {"success_rate", s.success_rate},
                   {"steps_mean", s.steps_mean},
                   {"planning_ms_mean", s.planning_ms_mean}});
  }
  return all.dump(2);
}

std::string summary_table(const std::vector<Summary>& summaries, std::optional<Score> score) {
  const double discount = summaries.empty() ? 1.0 : summaries.front().discount;
  const Score shown = score.value_or(default_score(discount));
  std::string out = fmt::format("{:<36} {:>6} {:>18} {:>8} {:>7} {:>11}\n", "configuration", "trials",
                                shown == Score::discounted ? "discounted (± s.e.)" : "reward (± s.e.)", "success",
                                "steps", "ms/step");
  for (const auto& s : summaries) {
    const auto [mean, standard_error] = score_of(s, shown);
    // A failed mission is not a reward: as in the experiment tables, a configuration that failed any
    // mission shows how many it failed rather than an average of partial rewards.
    const std::string score_text =
        s.failures == 0 ? fmt::format("{:.2f} ± {:.2f}", mean, standard_error)
        : s.failures == s.trials ? std::string("fails")
                                 : fmt::format("fails ({}/{})", s.failures, s.trials);
    out += fmt::format("{:<36} {:>6} {:>18} {:>7.0f}% {:>7.1f} {:>11.3f}", s.label, s.trials, score_text,
                       100.0 * s.success_rate, s.steps_mean, s.planning_ms_mean);
    if (s.errors) out += fmt::format("   ({} trials failed with an error; see trials.jsonl)", s.errors);
    out += "\n";
  }
  return out;
}

JsonLinesWriter::JsonLinesWriter(const std::filesystem::path& file, bool append)
    : file_(std::fopen(file.c_str(), append ? "a" : "w")), path_(file) {
  if (!file_) throw UsageError(fmt::format("cannot write '{}': {}", file.string(), std::strerror(errno)));
}

JsonLinesWriter::~JsonLinesWriter() { std::fclose(file_); }

void JsonLinesWriter::write(const std::string& line) {
  // Every write is checked: a full disk must stop the run, never leave a file that looks complete.
  if (std::fputs(line.c_str(), file_) < 0 || std::fputc('\n', file_) == EOF || std::fflush(file_) != 0)
    throw Error(fmt::format("cannot write '{}': {}; the lines before this one are complete", path_.string(),
                            std::strerror(errno)));
}

void JsonLinesWriter::sync() {
  if (std::fflush(file_) != 0 || ::fsync(::fileno(file_)) != 0)
    throw Error(fmt::format("cannot write '{}': {}", path_.string(), std::strerror(errno)));
}

void write_whole_file(const std::filesystem::path& file, const std::string& text) {
  const std::filesystem::path temporary = file.string() + ".tmp";
  std::FILE* out = std::fopen(temporary.c_str(), "w");
  if (!out) throw Error(fmt::format("cannot write '{}': {}", temporary.string(), std::strerror(errno)));
  const bool written = std::fwrite(text.data(), 1, text.size(), out) == text.size() && std::fflush(out) == 0 &&
                       ::fsync(::fileno(out)) == 0;
  const int error = errno;
  std::fclose(out);
  if (!written) {
    std::filesystem::remove(temporary);
    throw Error(fmt::format("cannot write '{}': {}", file.string(), std::strerror(error)));
  }
  std::error_code ec;
  std::filesystem::rename(temporary, file, ec);
  if (ec) throw Error(fmt::format("cannot write '{}': {}", file.string(), ec.message()));
}

}  // namespace aippms
