// aippms: the command-line front end. Every user-facing error is one line on stderr and exit code 2
// (a usage error) or 1 (anything else).
#include <cstdio>
#include <fmt/format.h>
#include <string>
#include <vector>

#include "aippms/core/error.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/version.hpp"
#include "cli.hpp"

namespace {

constexpr const char* usage = R"(usage: aippms <command> [options]

commands:
  list [--kind problem|belief|solver|rollout]   every component, with its summary
  describe NAME                                 a component's parameters, types, defaults and help
  run [--problem P] [--belief B] [--solver S] [--set key=value ...]
      [--trials N] [--seed S] [--jobs J] [--out DIR]
                                                run trials and print a summary
  experiment FILE [--jobs J] [--out DIR] [--resume | --fresh]
      [--only NAME,...] [--cells key=value,...] [--set key=value ...]
                                                a sweep from an experiment file, ending with its table
                                                and its figures
  experiment FILE --shard I/N|auto | --collect [--partial] | --slurm [--shards N] [--submit]
                                                the sweep over many machines: one shard of it, the
                                                merge of the shards, or the Slurm scripts for both
  plot DIR [--cell "key=value ..."] [--label NAME] [--trial N] [--no-render]
                                                figures of a results folder (gnuplot; PNG and SVG)
  view DIR [--out FILE] [--trees TREE_DIR]      DIR/report.html: the folder's table, trials and an episode
                                                player (and search trees), one page that opens from the
                                                file system
  serve [--listen 127.0.0.1:PORT | --listen PATH]
                                                planners for a loop outside (a robot, a simulator): JSON
                                                lines on stdin/stdout or a local socket
  world [--listen ...]                          the framework's simulated world, same protocol
  check PROBLEM [--set key=value ...] [--samples N] [--copies N] [--seed S]
                                                sampled checks that the problem's step, likelihood,
                                                clone, hash and actions agree (exit 1 on a disagreement)

options for every command:
  --plugin-path DIR   also load plugins from DIR (repeatable; after AIPPMS_PLUGIN_PATH)
  --help              the command's own options
  --version           print the version and the plugin ABI tag
)";

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::fputs(usage, args.empty() ? stderr : stdout);
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "--version") {
    fmt::print("aippms {}\nplugin ABI {}\n", AIPPMS_VERSION_STRING, AIPPMS_ABI_TAG);
    return 0;
  }
  const std::string command = args[0];
  args.erase(args.begin());
  try {
    if (command == "list") return aippms::cli::list_command(args);
    if (command == "describe") return aippms::cli::describe_command(args);
    if (command == "run") return aippms::cli::run_command(args);
    if (command == "experiment") return aippms::cli::experiment_command(args);
    if (command == "plot") return aippms::cli::plot_command(args);
    if (command == "view") return aippms::cli::view_command(args);
    if (command == "serve") return aippms::cli::serve_command(args);
    if (command == "world") return aippms::cli::world_command(args);
    if (command == "check") return aippms::cli::check_command(args);
    throw aippms::UsageError(
        fmt::format("unknown command '{}' (commands: list, describe, run, experiment, plot, view, serve, world, check; "
                    "see aippms --help)",
                    command));
  } catch (const aippms::UsageError& e) {
    fmt::print(stderr, "aippms: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "aippms: error: {}\n", e.what());
    return 1;
  }
}
