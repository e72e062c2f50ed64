// `aippms list` and `aippms describe`.
#include <algorithm>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <optional>

#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "cli.hpp"

namespace aippms::cli {

namespace {

std::string requirement_text(const Requirements& r) {
  const std::vector<std::string> needs = requirement_names(r);
  return needs.empty() ? std::string("nothing beyond a problem") : fmt::format("{}", fmt::join(needs, ", "));
}

std::string capability_text(const ProblemCapabilities& c) {
  const std::vector<std::string> has = capability_names(c);
  return has.empty() ? std::string("none") : fmt::format("{}", fmt::join(has, ", "));
}

void print_parameters(const std::vector<ParamSpec>& parameters, const Component* effective) {
  if (parameters.empty()) {
    fmt::print("parameters: none\n");
    return;
  }
  fmt::print("parameters:\n");
  for (const auto& p : parameters) {
    fmt::print("  {:<16} {:<8} default {:<12} {}\n  {:<16} {:<8} allowed: {}\n", p.name, to_string(p.type),
               format_value(p.default_value), p.help, "", "", p.allowed());
    if (effective)
      fmt::print("  {:<16} {:<8} effective: {} ({})\n", "", "", format_value(effective->values.get(p.name)),
                 effective->origin(p.name));
  }
}

}  // namespace

int list_command(const std::vector<std::string>& args) {
  po::options_description options("list options");
  options.add_options()("kind", po::value<std::string>(), "only this kind: problem, belief, solver or rollout");
  po::variables_map values;
  if (!parse("aippms list [--kind K]", options, {}, args, values)) return 0;
  const Registry registry = load_registry(values);
  print_diagnostics(registry);
  const std::optional<std::string> kind =
      values.count("kind") ? std::optional<std::string>(values["kind"].as<std::string>()) : std::nullopt;
  for (const PluginRecord* p : listed_plugins(registry, kind)) {
    const PluginKind k = p->descriptor.kind;
    // Beliefs say what they need, so that an impossible combination is visible before a run.
    const std::string needs = k == PluginKind::belief
                                  ? fmt::format(" (needs: {})", requirement_text(p->descriptor.requirements))
                                  : std::string();
    fmt::print("{:<8} {:<12} {}{}\n", to_string(k), p->descriptor.name, p->descriptor.summary, needs);
  }
  return 0;
}

int describe_command(const std::vector<std::string>& args) {
  po::options_description options("describe options");
  options.add_options()("name", po::value<std::string>(), "the component to describe (or run: the simulator's settings)")
      ("problem", po::value<std::string>(), "show effective values in a run of this problem")
      ("belief", po::value<std::string>(), "... with this belief")
      ("solver", po::value<std::string>(), "... with this solver")
      ("set", po::value<std::vector<std::string>>()->composing(), "... with these settings");
  po::variables_map values;
  if (!parse_with_operand("aippms describe NAME [--problem P] [--belief B] [--solver S] [--set key=value ...]", options,
                          "name", "describe needs a component name (see: aippms list)", args, values))
    return 0;
  const Registry registry = load_registry(values);
  print_diagnostics(registry);
  const std::string name = values["name"].as<std::string>();

  // With a configuration: resolve it (NAME takes its own role), and show every effective value's origin.
  std::optional<RunConfiguration> config;
  const bool configured = values.count("problem") || values.count("belief") || values.count("solver") ||
                          values.count("set");
  if (configured) {
    SessionRequest request;
    if (values.count("problem")) request.problem = values["problem"].as<std::string>();
    if (values.count("belief")) request.belief = values["belief"].as<std::string>();
    if (values.count("solver")) request.solver = values["solver"].as<std::string>();
    if (values.count("set"))
      for (const auto& text : values["set"].as<std::vector<std::string>>())
        request.settings.push_back(parse_setting(text));
    config = describe_configuration(registry, name, request);
  }

  if (name == "run") {
    fmt::print("run: the simulator's own settings (--set run.KEY=VALUE, or --max-steps / --planner-model)\n");
    print_parameters(run_parameters(), nullptr);
    if (config)
      fmt::print("effective in {}: planner_model {} ({}), max_steps {} ({})\n", config->label(),
                 config->run.oracle ? "oracle" : "belief", config->run.planner_model_origin, config->run.max_steps,
                 config->run.max_steps_origin);
    return 0;
  }
  const PluginRecord& record = registry.require(name);
  const auto& d = record.descriptor;
  fmt::print("{} ({}): {}\nfile: {}\n", d.name, to_string(d.kind), d.summary, record.file.string());
  if (d.kind == PluginKind::problem) {
    fmt::print("capabilities: {}\n", capability_text(d.capabilities));
    if (d.suggest) {
      const ProblemSuggestions suggested = d.suggest(ParamValues(d.parameters));
      std::vector<std::string> items;
      for (const auto& [key, value] : suggested.settings) items.push_back(key + "=" + format_value(value));
      if (suggested.max_steps) items.push_back(fmt::format("max_steps={}", *suggested.max_steps));
      fmt::print("suggests (at its defaults, for keys nobody set): {}\n",
                 items.empty() ? std::string("nothing") : fmt::format("{}", fmt::join(items, ", ")));
    }
  } else {
    fmt::print("needs: {}\n", requirement_text(d.requirements));
    if (d.kind == PluginKind::belief) fmt::print("makes field beliefs: {}\n", d.field_belief ? "yes" : "no");
  }
  const Component* effective = nullptr;
  if (config) {
    for (const Component* c : config->selected())
      if (c->plugin == &record) effective = c;
    fmt::print("in {}{}\n", config->label(), effective ? "" : ": not selected");
  }
  print_parameters(d.parameters, effective);
  return 0;
}

}  // namespace aippms::cli
