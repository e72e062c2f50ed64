// `aippms list` and `aippms describe`.
#include <algorithm>
#include <fmt/format.h>

#include "aippms/error.hpp"
#include "cli.hpp"

namespace aippms::cli {

int list_command(const std::vector<std::string>& args) {
  po::options_description options("list options");
  options.add_options()("kind", po::value<std::string>(), "only this kind: problem, belief, solver or rollout");
  add_common_options(options);
  po::variables_map values;
  if (!parse("aippms list [--kind K]", options, {}, args, values)) return 0;
  std::vector<PluginKind> kinds{PluginKind::problem, PluginKind::belief, PluginKind::solver, PluginKind::rollout};
  if (values.count("kind")) {
    const std::string kind = values["kind"].as<std::string>();
    auto it = std::find_if(kinds.begin(), kinds.end(), [&](PluginKind k) { return kind == to_string(k); });
    if (it == kinds.end())
      throw UsageError(fmt::format("unknown kind '{}': expected one of problem, belief, solver, rollout", kind));
    kinds = {*it};
  }
  const Registry registry = load_registry(values);
  print_diagnostics(registry);
  for (PluginKind kind : kinds) {
    auto plugins = registry.of_kind(kind);
    std::sort(plugins.begin(), plugins.end(),
              [](auto* a, auto* b) { return a->descriptor.name < b->descriptor.name; });
    for (const auto* p : plugins)
      fmt::print("{:<8} {:<12} {}\n", to_string(kind), p->descriptor.name, p->descriptor.summary);
  }
  return 0;
}

int describe_command(const std::vector<std::string>& args) {
  po::options_description options("describe options");
  options.add_options()("name", po::value<std::string>(), "the component to describe");
  add_common_options(options);
  po::positional_options_description positional;
  positional.add("name", 1);
  po::variables_map values;
  if (!parse("aippms describe NAME", options, positional, args, values)) return 0;
  if (!values.count("name")) throw UsageError("describe needs a component name (see: aippms list)");
  const Registry registry = load_registry(values);
  print_diagnostics(registry);
  const PluginRecord& record = registry.require(values["name"].as<std::string>());
  const auto& d = record.descriptor;
  fmt::print("{} ({}): {}\nfile: {}\n", d.name, to_string(d.kind), d.summary, record.file.string());
  if (d.parameters.empty()) {
    fmt::print("parameters: none\n");
    return 0;
  }
  fmt::print("parameters:\n");
  for (const auto& p : d.parameters)
    fmt::print("  {:<16} {:<8} default {:<12} {}\n  {:<16} {:<8} allowed: {}\n", p.name, to_string(p.type),
               format_value(p.default_value), p.help, "", "", p.allowed());
  return 0;
}

}  // namespace aippms::cli
