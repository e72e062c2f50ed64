#include "plot_results.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <set>
#include <sstream>

#include "aippms/core/error.hpp"
#include "aippms/host/experiment.hpp"

namespace aippms::cli::plot {

namespace {

namespace fs = std::filesystem;

// Calls `use(line, text)` for each finished trial of the folder, once each, in file order.
template <class Use>
void for_each_trial(const fs::path& dir, Use&& use) {
  const fs::path file = dir / "trials.jsonl";
  if (fs::is_directory(file))
    throw UsageError(fmt::format("{} is a folder, not a results file (plot reads the folder an `aippms experiment` or "
                                 "`aippms run` wrote)", file.string()));
  if (!fs::is_regular_file(file))
    throw UsageError(fmt::format("{}: no such file (plot reads the folder an `aippms experiment` or `aippms run` wrote)",
                                 file.string()));
  std::ifstream in(file);
  std::set<std::string> seen;
  int number = 0, finished = 0;
  for (std::string text; std::getline(in, text);) {
    ++number;
    if (text.empty()) continue;
    TrialLine line;
    try {
      line.json = nlohmann::json::parse(text);
      if (line.json.value("status", std::string()) != "ok") continue;
      if (!seen.insert(trial_key(text)).second) continue;
      line.label = line.json.at("label").get<std::string>();
      line.cell = line.json.value("cell", std::string());
    } catch (const nlohmann::json::exception&) {
      continue;  // a line cut short by an interrupted run
    }
    line.number = number;
    ++finished;
    use(std::move(line));
  }
  if (finished == 0) throw UsageError(fmt::format("{}: no finished trial (no line with status ok)", file.string()));
}

std::vector<std::string> words_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

}  // namespace

std::vector<std::string> cells_of(const fs::path& dir) {
  std::vector<std::string> cells;
  for_each_trial(dir, [&](TrialLine&& l) {
    if (std::find(cells.begin(), cells.end(), l.cell) == cells.end()) cells.push_back(l.cell);
  });
  return cells;
}

std::vector<TrialLine> trials_in_cell(const fs::path& dir, const std::string& cell) {
  std::vector<TrialLine> out;
  for_each_trial(dir, [&](TrialLine&& l) {
    if (l.cell != cell) return;
    nlohmann::json kept = nlohmann::json::object();
    for (const char* key : {"trial", "trace_sigma", "rmse"})
      if (l.json.contains(key)) kept[key] = std::move(l.json[key]);
    l.json = std::move(kept);
    out.push_back(std::move(l));
  });
  return out;
}

TrialLine full_line(const fs::path& dir, const TrialLine& slim) {
  std::ifstream in(dir / "trials.jsonl");
  std::string text;
  for (int n = 0; n < slim.number && std::getline(in, text); ++n) {
  }
  TrialLine line = slim;
  line.json = nlohmann::json::parse(text);
  return line;
}

std::string choose_cell(const std::vector<std::string>& cells, const std::optional<std::string>& requested) {
  if (!requested) return cells.back();
  if (std::find(cells.begin(), cells.end(), *requested) != cells.end()) return *requested;
  const auto wanted = words_of(*requested);
  std::vector<std::string> matches;
  for (const auto& c : cells) {
    const auto have = words_of(c);
    if (!wanted.empty() && std::all_of(wanted.begin(), wanted.end(), [&](const std::string& w) {
          return std::find(have.begin(), have.end(), w) != have.end();
        }))
      matches.push_back(c);
  }
  if (matches.size() == 1) return matches.front();
  std::vector<std::string> quoted;
  for (const auto& c : (matches.empty() ? cells : matches)) quoted.push_back("'" + c + "'");
  throw UsageError(fmt::format("--cell '{}' {} (cells: {})", *requested,
                               matches.empty() ? "matches no cell" : "matches more than one cell",
                               fmt::join(quoted, ", ")));
}

}  // namespace aippms::cli::plot
