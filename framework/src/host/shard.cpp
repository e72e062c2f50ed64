#include "aippms/host/shard.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/plugin.hpp"

namespace aippms {

std::string ShardSpec::text() const { return fmt::format("{}/{}", index, count); }

namespace {

std::optional<long long> whole_number(std::string_view text) {
  long long value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

}  // namespace

ShardSpec parse_shard(const std::string& text, const std::string& option) {
  const auto slash = text.find('/');
  const auto index = slash == std::string::npos ? std::nullopt : whole_number(std::string_view(text).substr(0, slash));
  const auto count = slash == std::string::npos ? std::nullopt : whole_number(std::string_view(text).substr(slash + 1));
  if (!index || !count || *count < 1 || *count > max_shards || *index < 1 || *index > *count)
    throw UsageError(fmt::format("{}{}{} is not allowed: expected I/N with 1 <= I <= N <= {} (e.g. 1/4){}", option,
                                 option.ends_with('=') ? "" : " ", text, max_shards,
                                 option == "--shard" ? ", or auto" : ""));
  return {static_cast<int>(*index), static_cast<int>(*count)};
}

ShardSpec shard_from_environment(const std::function<const char*(const char*)>& environment) {
  if (const char* generic = environment("AIPPMS_SHARD")) return parse_shard(generic, "AIPPMS_SHARD=");
  const char* id_text = environment("SLURM_ARRAY_TASK_ID");
  if (!id_text)
    throw UsageError("--shard auto: no shard in the environment: expected a Slurm array task (SLURM_ARRAY_TASK_ID "
                     "with SLURM_ARRAY_TASK_COUNT or SLURM_ARRAY_TASK_MIN/MAX) or AIPPMS_SHARD=I/N");
  auto number = [&](const char* name, bool required) -> std::optional<long long> {
    const char* text = environment(name);
    if (!text) {
      if (required)
        throw UsageError(fmt::format("--shard auto: SLURM_ARRAY_TASK_ID is set but {} is not", name));
      return std::nullopt;
    }
    const auto value = whole_number(text);
    if (!value) throw UsageError(fmt::format("--shard auto: {}={} is not a whole number", name, text));
    return value;
  };
  const long long id = *number("SLURM_ARRAY_TASK_ID", true);
  const auto min = number("SLURM_ARRAY_TASK_MIN", false), max = number("SLURM_ARRAY_TASK_MAX", false);
  const auto count = number("SLURM_ARRAY_TASK_COUNT", false);
  const long long step = number("SLURM_ARRAY_TASK_STEP", false).value_or(1);
  // The array's first task is shard 1, whatever its id (--array=0-3 and --array=1-4 both make 1/4 .. 4/4).
  const long long first = min.value_or(count ? 1 : 0);
  if (!count && (!min || !max))
    throw UsageError("--shard auto: SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor "
                     "SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_MAX are");
  if (step < 1 || (id - first) % step != 0)
    throw UsageError(fmt::format("--shard auto: task {} is not on the array's range (first {}, step {}); use an array "
                                 "of consecutive ids, e.g. --array=1-N", id, first, step));
  const long long shards = count ? *count : (*max - *min) / step + 1;
  const long long index = (id - first) / step + 1;
  return parse_shard(fmt::format("{}/{}", index, shards), fmt::format("--shard auto (SLURM_ARRAY_TASK_ID={}):", id));
}

double expected_trial_cost(const RunConfiguration& config) {
  const auto problem = make_problem(config.problem, 0);
  double locations = 1, steps = config.run.max_steps;
  if (const auto* field = dynamic_cast<const FieldProblem*>(problem.get())) {
    locations = field->graph().size();
    steps = std::min(steps, std::ceil(std::max(1.0, field->budget())));
  }
  // The solver's simulation budget, as it states it (PluginDescriptor::search_effort). A solver without one
  // (the raster sweep) plans at no cost beyond its step.
  const auto& effort_of = config.solver.plugin->descriptor.search_effort;
  const SearchEffort effort = effort_of ? effort_of(config.solver.values) : SearchEffort{};
  const double simulations = effort.simulations;
  const double depth = std::max(1.0, effort.depth);
  // Measured on the rover with MCTS-DPW (docs/experiments.md): the time of a simulated step grows about
  // linearly with the locations, from a fixed part about that of 100 locations.
  return (locations + 100.0) * steps * (1.0 + simulations * depth);
}

std::vector<int> assign_shards(const ExperimentPlan& plan, int count) {
  std::unordered_map<const RunConfiguration*, double> cost_of;
  for (const auto& config : plan.configurations) cost_of[config.get()] = expected_trial_cost(*config);
  std::vector<double> cost(plan.jobs.size());
  for (std::size_t i = 0; i < plan.jobs.size(); ++i) cost[i] = cost_of.at(plan.jobs[i].config);
  std::vector<std::size_t> order(plan.jobs.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
  // (load, shard), the least loaded on top; a tie goes to the lower shard.
  using Load = std::pair<double, int>;
  std::priority_queue<Load, std::vector<Load>, std::greater<Load>> loads;
  for (int s = 0; s < count; ++s) loads.push({0.0, s});
  std::vector<int> shard(plan.jobs.size());
  for (const std::size_t i : order) {
    auto [load, s] = loads.top();
    loads.pop();
    shard[i] = s;
    loads.push({load + cost[i], s});
  }
  return shard;
}

std::string shard_file_name(const ShardSpec& shard) {
  return fmt::format("trials.shard-{}-of-{}.jsonl", shard.index, shard.count);
}

bool is_shard_file_name(const std::string& name) {
  const std::string prefix = "trials.shard-", suffix = ".jsonl";
  return name.size() > prefix.size() + suffix.size() && name.rfind(prefix, 0) == 0 &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string experiment_hash(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw UsageError(fmt::format("{}: cannot read", file.string()));
  // FNV-1a, 64 bits: a check that shards ran the same text, not a defence against forgery.
  std::uint64_t hash = 14695981039346656037ull;
  char buffer[65536];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      hash ^= static_cast<unsigned char>(buffer[i]);
      hash *= 1099511628211ull;
    }
  }
  return fmt::format("fnv1a64:{:016x}", hash);
}

std::string shard_header_line(const ShardSpec& shard, const std::filesystem::path& experiment_file,
                              const std::string& hash, std::size_t trials) {
  nlohmann::json header;
  header["aippms_shard"] = shard.text();
  header["experiment"] = experiment_file.string();
  header["experiment_hash"] = hash;
  header["version"] = AIPPMS_VERSION_STRING;
  header["abi"] = AIPPMS_ABI_TAG;
  header["trials"] = trials;
  return header.dump();
}

std::optional<ShardHeader> parse_shard_header(const std::string& line) {
  const auto j = nlohmann::json::parse(line, nullptr, false);
  if (!j.is_object() || !j.contains("aippms_shard") || !j["aippms_shard"].is_string()) return std::nullopt;
  ShardHeader h;
  try {
    h.shard = parse_shard(j["aippms_shard"].get<std::string>());
    h.experiment = j.at("experiment").get<std::string>();
    h.hash = j.at("experiment_hash").get<std::string>();
    h.version = j.at("version").get<std::string>();
    h.abi = j.at("abi").get<std::string>();
    h.trials = j.at("trials").get<std::size_t>();
  } catch (const std::exception&) {
    return std::nullopt;
  }
  return h;
}

std::optional<std::string> shard_header_mismatch(const ShardHeader& header, const std::string& hash) {
  if (header.hash != hash)
    return fmt::format("from another experiment file ({} has hash {}, this file {}); keep one sweep per --out",
                       header.experiment, header.hash, hash);
  if (header.version != AIPPMS_VERSION_STRING || header.abi != AIPPMS_ABI_TAG)
    return fmt::format("written by another build of aippms (version {}, ABI {}; this one is {}, ABI {}); run every "
                       "shard and the collect with one install", header.version, header.abi, AIPPMS_VERSION_STRING,
                       AIPPMS_ABI_TAG);
  return std::nullopt;
}

}  // namespace aippms
