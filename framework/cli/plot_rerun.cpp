#include "plot_rerun.hpp"

#include <chrono>
#include <condition_variable>
#include <fmt/format.h>
#include <mutex>
#include <thread>

#include "aippms/core/error.hpp"
#include "aippms/core/stop.hpp"

namespace aippms::cli::plot {

namespace {

namespace fs = std::filesystem;

ParamValue value_of(const nlohmann::json& v, const std::string& where) {
  if (v.is_boolean()) return v.get<bool>();
  if (v.is_number_integer()) return v.get<std::int64_t>();
  if (v.is_number_float()) return v.get<double>();
  if (v.is_string()) return v.get<std::string>();
  throw UsageError(fmt::format("{}: a parameter value must be a number, a bool or a string", where));
}

}  // namespace

RunConfiguration configuration_of(const TrialLine& line, const fs::path& file, const Registry& registry) {
  const auto& j = line.json;
  const std::string origin = fmt::format("{}:{}", file.string(), line.number);
  std::vector<Setting> settings;
  const nlohmann::json& params = j.at("params");
  for (const char* kind : {"problem", "belief", "solver", "rollout"}) {
    if (!params.contains(kind) || !j.contains(kind) || !j.at(kind).is_string()) continue;
    for (const auto& [key, value] : params.at(kind).items()) {
      Setting s;
      s.component = j.at(kind).get<std::string>();
      s.key = key;
      s.value = value_of(value, origin);
      s.from_text = false;
      s.origin = origin;
      settings.push_back(std::move(s));
    }
  }
  return resolve_configuration(registry, j.at("problem").get<std::string>(), j.at("belief").get<std::string>(),
                               j.at("solver").get<std::string>(), settings);
}

TrialResult rerun_within_record(const TrialLine& line, const fs::path& file, const RunConfiguration& config,
                                std::uint64_t seed, int trial, const TrialOptions& options) {
  double recorded_ms = 0.0;
  if (const auto it = line.json.find("planning_ms"); it != line.json.end() && it->is_array())
    for (const auto& ms : *it)
      if (ms.is_number()) recorded_ms += ms.get<double>();
  // Generous: a loaded machine, a slower one, and the belief and evaluation updates that planning_ms leaves out.
  const auto limit = std::chrono::milliseconds(static_cast<long long>(std::min(10.0 * recorded_ms, 1e9))) +
                     std::chrono::seconds(5);
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  std::thread watchdog([&] {
    std::unique_lock lock(mutex);
    if (!finished.wait_for(lock, limit, [&] { return done; })) request_stop();
  });
  TrialResult result = run_trial(config, seed, trial, options);
  {
    std::lock_guard lock(mutex);
    done = true;
  }
  finished.notify_one();
  watchdog.join();
  if (result.status == "interrupted") {
    clear_stop();
    throw UsageError(fmt::format("{}:{}: re-running trial {} took more than {:.0f} s although the line records {:.0f} ms of "
                            "planning: its parameters do not match its record (edited, or made by another build)",
                            file.string(), line.number, trial,
                            std::chrono::duration<double>(limit).count(), recorded_ms));
  }
  return result;
}

}  // namespace aippms::cli::plot
