#include <fmt/format.h>
#include <iostream>

#include "aippms/error.hpp"
#include "cli.hpp"

namespace aippms::cli {

void add_common_options(po::options_description& options) {
  options.add_options()("plugin-path", po::value<std::vector<std::string>>()->composing(),
                        "also load plugins from this folder (repeatable)")("help,h", "show this help");
}

bool parse(const std::string& usage, const po::options_description& options,
           const po::positional_options_description& positional, const std::vector<std::string>& args,
           po::variables_map& values) {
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

Registry load_registry(const po::variables_map& values) {
  std::vector<std::filesystem::path> extra;
  if (values.count("plugin-path"))
    for (const auto& p : values["plugin-path"].as<std::vector<std::string>>()) extra.emplace_back(p);
  return Registry(Registry::default_search_path(extra));
}

void print_diagnostics(const Registry& registry) {
  for (const auto& d : registry.diagnostics()) fmt::print(stderr, "aippms: plugin {}\n", d.line());
}

}  // namespace aippms::cli
