// `aippms view DIR`: DIR/report.html, one self-contained page (its script and styles inline, no network)
// that shows a results folder: the run's or experiment's table, every configuration's trials with their
// returns, and an episode player for a trial (view_page.cpp has the page).
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "aippms/core/error.hpp"
#include "aippms/run/session.hpp"
#include "cli.hpp"
#include "plot_rerun.hpp"
#include "view_page.hpp"

namespace aippms::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// What the player draws of a field problem's instance: where each location is, the graph's edges, the start
// and the goal. Made from a trial's recorded configuration, once per (label, cell): the instances of one
// configuration share their graph.
json map_of(const plot::TrialLine& line, const fs::path& file, const Registry& registry) {
  auto config = std::make_shared<const RunConfiguration>(plot::configuration_of(line, file, registry));
  const Session session(config, line.json.at("seed").get<std::uint64_t>(), line.json.at("trial").get<int>());
  const FieldProblem* problem = session.field_problem();
  if (!problem) return nullptr;
  const LocationGraph& graph = problem->graph();
  json coordinates = json::array(), edges = json::array();
  for (int v = 0; v < graph.size(); ++v) {
    const Point2 p = graph.coordinates(v);
    coordinates.push_back({p.x, p.y});
    for (const auto& edge : graph.neighbours(v))
      if (edge.to > v) edges.push_back({v, edge.to});
  }
  return {{"coordinates", coordinates}, {"edges", edges}, {"start", problem->start()}, {"goal", problem->goal()}};
}

std::string whole_file(const fs::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The trees of --tree-out's `folder`, by step ("1": step-0001.json, ...), for steps 1..steps.
json trees_of(const fs::path& folder, int steps) {
  if (!fs::is_directory(folder))
    throw UsageError(fmt::format("--trees '{}': no such folder (the DIR of aippms run --tree-out DIR)", folder.string()));
  json trees = json::object();
  for (int step = 1; step <= steps; ++step) {
    const fs::path file = folder / fmt::format("step-{:04d}.json", step);
    if (!fs::is_regular_file(file)) continue;  // a step whose plan kept no tree (a forced move, say)
    try {
      trees[std::to_string(step)] = json::parse(whole_file(file));
    } catch (const json::exception& e) {
      throw UsageError(fmt::format("--trees: {} is not a search tree's JSON ({})", file.string(), e.what()));
    }
  }
  if (trees.empty())
    throw UsageError(fmt::format("--trees '{}': no step-NNNN.json of the trial's {} steps", folder.string(), steps));
  return trees;
}

}  // namespace

int view_command(const std::vector<std::string>& args) {
  po::options_description options("view options");
  options.add_options()("dir", po::value<std::string>(), "a results folder (of aippms run or aippms experiment)")
      ("out", po::value<std::string>(), "the page to write (default: DIR/report.html)")
      ("trees", po::value<std::string>(),
       "the folder of `aippms run --trials 1 --tree-out`: the player also shows each step's search tree");
  po::variables_map values;
  if (!parse_with_operand("aippms view DIR [--out FILE] [--trees TREE_DIR]", options, "dir",
                          "view needs a results folder (aippms view DIR)", args, values))
    return 0;
  const fs::path dir = values["dir"].as<std::string>();
  const fs::path trials_file = dir / "trials.jsonl";
  if (!fs::is_regular_file(trials_file))
    throw UsageError(fmt::format("{}: no trials.jsonl (a results folder of aippms run or aippms experiment)", dir.string()));
  const fs::path out = values.count("out") ? fs::path(values["out"].as<std::string>()) : dir / "report.html";
  const Registry registry = load_registry(values);
  print_diagnostics(registry);

  json data;
  data["folder"] = dir.string();
  if (fs::is_regular_file(dir / "table.md")) data["table"] = whole_file(dir / "table.md");
  if (fs::is_regular_file(dir / "summary.json")) {
    try {
      data["summary"] = json::parse(whole_file(dir / "summary.json"));
    } catch (const json::exception&) {
      data["summary"] = nullptr;  // a summary cut short by a kill: the trials below still show
    }
  }
  json trials = json::array(), maps = json::array();
  std::map<std::pair<std::string, std::string>, int> map_index;  // (label, cell) -> maps[i]
  int cut = 0;
  std::ifstream in(trials_file);
  int number = 0;
  for (std::string text; std::getline(in, text);) {
    ++number;
    if (text.empty()) continue;
    json j;
    try {
      j = json::parse(text);
    } catch (const json::exception&) {
      ++cut;  // a line cut short when its run was killed
      continue;
    }
    if (!j.is_object() || !j.contains("label")) continue;  // a shard file's header
    // What the page does not show: it stays small for a sweep of many trials.
    for (const char* unused : {"origins", "planner_values", "iterations", "nodes", "max_depth", "abi", "version"})
      j.erase(unused);
    if (j.contains("locations") && j.value("status", std::string()) == "ok") {
      plot::TrialLine line{j, number, j.at("label").get<std::string>(), j.value("cell", std::string())};
      const auto key = std::make_pair(line.label, line.cell);
      auto it = map_index.find(key);
      if (it == map_index.end()) {
        json map;
        try {
          map = map_of(line, trials_file, registry);
        } catch (const std::exception& e) {
          // The folder still shows without its map (a plugin missing here, say); the page says why.
          map = {{"unavailable", e.what()}};
        }
        maps.push_back(std::move(map));
        it = map_index.emplace(key, static_cast<int>(maps.size()) - 1).first;
      }
      j["map"] = it->second;
    }
    trials.push_back(std::move(j));
  }
  if (trials.empty()) throw UsageError(fmt::format("{}: no trials to show", trials_file.string()));
  if (values.count("trees")) {
    const fs::path folder = values["trees"].as<std::string>();
    // --tree-out writes the trees of one trial only (it needs --trials 1): they belong to the folder's trial.
    if (trials.size() != 1)
      throw UsageError(fmt::format("--trees: {} holds {} trials; search trees come from a run of one trial "
                                   "(aippms run --trials 1 --tree-out DIR)", trials_file.string(), trials.size()));
    data["trees"] = trees_of(folder, trials.front().value("steps", 0));
  }
  data["trials"] = std::move(trials);
  data["maps"] = std::move(maps);
  data["cut_lines"] = cut;

  write_whole_file(out, report_page(data));
  fmt::print("report: {}\n", out.string());
  return 0;
}

}  // namespace aippms::cli
