#pragma once
// Shared pieces of the `aippms` subcommands.
#include <boost/program_options.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "aippms/registry.hpp"

namespace aippms::cli {

namespace po = boost::program_options;

// Adds --plugin-path and --help to a subcommand's options.
void add_common_options(po::options_description& options);
// Parses `args` (the words after the subcommand) into `values`; unknown options are a UsageError.
// Returns false if --help was given (after printing usage).
bool parse(const std::string& usage, const po::options_description& options,
           const po::positional_options_description& positional, const std::vector<std::string>& args,
           po::variables_map& values);
Registry load_registry(const po::variables_map& values);
// Prints the registry's diagnostics on stderr, one line each.
void print_diagnostics(const Registry& registry);

int list_command(const std::vector<std::string>& args);
int describe_command(const std::vector<std::string>& args);
int run_command(const std::vector<std::string>& args);
int experiment_command(const std::vector<std::string>& args);

}  // namespace aippms::cli
