#include <cerrno>
#include <charconv>
#include <limits>
#include <thread>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>
#include <iostream>

#include "aippms/core/error.hpp"
#include "cli.hpp"

namespace aippms::cli {

bool parse(const std::string& usage, po::options_description& options,
           const po::positional_options_description& positional, const std::vector<std::string>& args,
           po::variables_map& values) {
  options.add_options()("plugin-path", po::value<std::vector<std::string>>()->composing(),
                        "also load plugins from this folder (repeatable)")("help,h", "show this help");
  try {
    po::store(po::command_line_parser(args).options(options).positional(positional).run(), values);
    po::notify(values);
  } catch (const po::error& e) {
    throw UsageError(fmt::format("{} (see: {} --help)", e.what(), usage.substr(0, usage.find(' ', 7))));
  }
  if (values.count("help")) {
    std::cout << "usage: " << usage << "\n\n" << options << "\n";
    return false;
  }
  return true;
}

bool parse_with_operand(const std::string& usage, po::options_description& options, const std::string& operand,
                        const std::string& missing, const std::vector<std::string>& args, po::variables_map& values) {
  po::positional_options_description positional;
  positional.add(operand.c_str(), 1);
  if (!parse(usage, options, positional, args, values)) return false;
  if (!values.count(operand)) throw UsageError(missing);
  return true;
}

Registry load_registry(const po::variables_map& values) {
  std::vector<std::filesystem::path> extra;
  if (values.count("plugin-path"))
    for (const auto& p : values["plugin-path"].as<std::vector<std::string>>()) extra.emplace_back(p);
  return Registry(Registry::default_search_path(extra));
}

void add_configuration_options(po::options_description& options) {
  options.add_options()
      ("problem", po::value<std::string>()->default_value(AIPPMS_DEFAULT_PROBLEM), "problem plugin")
      ("belief", po::value<std::string>(),
       "belief model plugin (default: gp for a field problem, particles for any other)")
      ("solver", po::value<std::string>(),
       "solver plugin (default: " AIPPMS_DEFAULT_SOLVER " for a field problem, pomcp for any other)")
      ("set", po::value<std::vector<std::string>>()->composing(),
       "key=value, component.key=value or role.key=value (role: problem, belief, solver, rollout, run); "
       "repeatable; see aippms describe NAME")
      ("max-steps", po::value<long>(), "episode cap (same as --set run.max_steps=N; default: the problem's "
                                       "suggestion, else 100000)")
      ("planner-model", po::value<std::string>(),
       "belief (default: the planner samples observations from its belief) or oracle (from the true world; "
       "same as --set run.planner_model=...)")
      ("evaluation-grid", po::value<std::string>(),
       "where TrSigma and RMSE are measured: auto (default: fine up to maps of about 32 x 32, cells above), fine "
       "(a 0.1 grid), cells (the locations) or none (same as --set run.evaluation_grid=...)")
      ("evaluation-every", po::value<std::string>(),
       "TrSigma and RMSE after every k-th step and the last, the others null (default 1; 0: the last only; "
       "same as --set run.evaluation_every=k)");
}

std::string default_solver(const Registry& registry, const std::string& problem) {
  return aippms::default_solver(registry.require(problem, PluginKind::problem));
}

RunConfiguration configuration_from(const po::variables_map& values, const Registry& registry) {
  std::vector<Setting> settings;
  if (values.count("set"))
    for (const auto& text : values["set"].as<std::vector<std::string>>()) settings.push_back(parse_setting(text));
  if (values.count("max-steps")) {
    settings.push_back(max_steps_setting(values["max-steps"].as<long>()));
  }
  if (values.count("planner-model"))
    settings.push_back(parse_setting("run.planner_model=" + values["planner-model"].as<std::string>(), "--planner-model"));
  if (values.count("evaluation-grid"))
    settings.push_back(
        parse_setting("run.evaluation_grid=" + values["evaluation-grid"].as<std::string>(), "--evaluation-grid"));
  if (values.count("evaluation-every"))
    settings.push_back(
        parse_setting("run.evaluation_every=" + values["evaluation-every"].as<std::string>(), "--evaluation-every"));
  const std::string problem = values["problem"].as<std::string>();
  const std::string belief = values.count("belief") ? values["belief"].as<std::string>() : std::string();
  const std::string solver =
      values.count("solver") ? values["solver"].as<std::string>() : default_solver(registry, problem);
  return resolve_configuration(registry, problem, belief, solver, settings);
}

std::uint64_t integer_option(const po::variables_map& values, const std::string& name, std::uint64_t min,
                             std::uint64_t max) {
  return integer_in_range(name, values[name].as<std::string>(), min, max);
}

RunOptions recording_run(int jobs, JsonLinesWriter& writer, SummaryBuilder& summary, ProgressDisplay& progress) {
  RunOptions run;
  run.jobs = jobs;
  install_interrupt_handler();
  run.on_result = [&writer, &summary](const TrialJob& job, const TrialResult& result) {
    writer.write(trial_json_line(job, result));
    summary.add(job, result);
  };
  run.on_progress = [&progress](const Progress& p) { progress.update(p); };
  return run;
}

std::string default_jobs() { return std::to_string(std::max(1u, std::thread::hardware_concurrency())); }

void print_diagnostics(const Registry& registry) {
  for (const auto& d : registry.diagnostics()) fmt::print(stderr, "aippms: plugin {}\n", d.line());
}

}  // namespace aippms::cli
