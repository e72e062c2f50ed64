// `aippms check PROBLEM`: the model checks of host/model_check.hpp on one problem, resolved as `aippms run`
// resolves it (its --set values, the run's max_steps: the problem's suggestion unless --max-steps is given).
#include <fmt/format.h>
#include <limits>

#include "aippms/core/error.hpp"
#include "aippms/host/model_check.hpp"
#include "cli.hpp"

namespace aippms::cli {

int check_command(const std::vector<std::string>& args) {
  po::options_description options("check options");
  options.add_options()
      ("problem", po::value<std::string>(), "the problem plugin (also the first word after check)")
      ("set", po::value<std::vector<std::string>>()->composing(), "key=value for the problem (repeatable)")
      ("max-steps", po::value<long>(), "the run's episode cap the walks are measured against")
      ("samples", po::value<std::string>()->default_value("100"), "sampled states (one random walk each)")
      ("copies", po::value<std::string>()->default_value("2000"), "steps per sampled state and action")
      ("seed", po::value<std::string>()->default_value("1"), "root seed of the checks' random stream");
  po::variables_map values;
  if (!parse_with_operand("aippms check PROBLEM [--set key=value ...] [--samples N] [--copies N] [--seed S]", options,
                          "problem", "aippms check: name the problem (aippms check PROBLEM)", args, values))
    return 0;
  ModelCheckOptions check;
  check.samples = static_cast<int>(integer_option(values, "samples", 1, 1000000));
  check.copies = static_cast<int>(integer_option(values, "copies", 1, 100000000));
  check.seed = integer_option(values, "seed", 0, std::numeric_limits<std::uint64_t>::max());
  const Registry registry = load_registry(values);
  print_diagnostics(registry);
  std::vector<Setting> settings;
  if (values.count("set"))
    for (const auto& text : values["set"].as<std::vector<std::string>>()) settings.push_back(parse_setting(text));
  if (values.count("max-steps")) settings.push_back(max_steps_setting(values["max-steps"].as<long>()));
  // The run's defaults for the other roles, so that settings and suggestions resolve as for `aippms run`.
  const std::string problem = values["problem"].as<std::string>();
  const PluginRecord& record = registry.require(problem, PluginKind::problem);
  const RunConfiguration config = resolve_configuration(registry, record, "", aippms::default_solver(record), settings);
  const ModelCheckReport report = check_model(config, check);
  fmt::print("{}", report.text());
  return report.passed() ? 0 : 1;
}

}  // namespace aippms::cli
