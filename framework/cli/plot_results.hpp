#pragma once
// `aippms plot`'s reading of a results folder: its finished trials, a line at a time, so that a large
// sweep is never held whole (plot_command.cpp).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace aippms::cli::plot {

struct TrialLine {
  nlohmann::json json;
  int number = 0;  // line number in trials.jsonl, for messages
  std::string label, cell;
};

// The cells of the folder's finished trials, in the order they first appear.
std::vector<std::string> cells_of(const std::filesystem::path& dir);
// The finished trials of one cell, each holding only what the trajectory figure and the choice of the
// drawn trial need.
std::vector<TrialLine> trials_in_cell(const std::filesystem::path& dir, const std::string& cell);
// The whole line of `slim` (its number, 1-based) of the folder's trials.jsonl, as JSON.
TrialLine full_line(const std::filesystem::path& dir, const TrialLine& slim);
// The cell to draw: the requested one (exactly, or the only cell having every given key=value), or the
// cell that appears last in the file's order (the last row of an experiment's table).
std::string choose_cell(const std::vector<std::string>& cells, const std::optional<std::string>& requested);

}  // namespace aippms::cli::plot
