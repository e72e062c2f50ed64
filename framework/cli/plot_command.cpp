// `aippms plot DIR`: the paper's figures from a results folder, as plain data files and gnuplot scripts in
// DIR/figures, rendered to PNG and SVG. A user restyles a figure by editing its .gp file and running
// `gnuplot NAME.gp` in that folder; nothing needs recompiling.
//
//   trajectory.dat/.gp -> trajectory.png/.svg: TrSigma and RMSE of the evaluation GP along the trajectory,
//                         mean +- one standard deviation over the trials, one line per configuration;
//   field.dat, path.dat, markers.dat, field.gp -> field.png/.svg: the evaluation GP after one trial's
//                         episode (re-run deterministically from its line), with the path and the
//                         landmarks and marked actions, as the problem declares them (the rover: mean and variance,
//                         drill sites; ISRS: variance, rocks, beacons).
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "aippms/core/error.hpp"
#include "cli.hpp"
#include "plot_gnuplot.hpp"
#include "plot_rerun.hpp"
#include "plot_results.hpp"

namespace aippms::cli {

namespace fs = std::filesystem;
using namespace plot;

bool gnuplot_available() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

void write_figures(const PlotRequest& request, const Registry& registry) {
  const std::string cell = choose_cell(cells_of(request.dir), request.cell);
  const std::vector<TrialLine> lines = trials_in_cell(request.dir, cell);
  std::vector<const TrialLine*> in_cell;
  std::vector<std::string> labels;
  for (const auto& l : lines) {
    in_cell.push_back(&l);
    if (std::find(labels.begin(), labels.end(), l.label) == labels.end()) labels.push_back(l.label);
  }
  // The trial whose field is drawn.
  const std::string label = request.label.value_or(labels.front());
  if (std::find(labels.begin(), labels.end(), label) == labels.end()) {
    std::vector<std::string> quoted;
    for (const auto& l : labels) quoted.push_back("'" + l + "'");
    throw UsageError(fmt::format("--label '{}': no finished trial of that configuration in cell '{}' (configurations: {})",
                                 label, cell, fmt::join(quoted, ", ")));
  }
  const TrialLine* chosen = nullptr;
  std::vector<int> trials;
  for (const TrialLine* l : in_cell) {
    if (l->label != label) continue;
    const int t = l->json.at("trial").get<int>();
    trials.push_back(t);
    if (request.trial ? t == *request.trial : (!chosen || t < chosen->json.at("trial").get<int>())) chosen = l;
  }
  if (!chosen) {
    std::sort(trials.begin(), trials.end());
    throw UsageError(fmt::format("--trial {}: '{}' has no finished trial {} in cell '{}' (finished: {})", *request.trial,
                                 label, *request.trial, cell, fmt::join(trials, ", ")));
  }
  const fs::path figures = request.dir / "figures";
  std::error_code ec;
  fs::create_directories(figures, ec);
  if (ec) throw UsageError(fmt::format("cannot create '{}' ({})", figures.string(), ec.message()));
  write_trajectory(figures, in_cell, labels, cell);

  const fs::path file = request.dir / "trials.jsonl";
  const TrialLine chosen_line = full_line(request.dir, *chosen);
  chosen = &chosen_line;
  const RunConfiguration config = configuration_of(*chosen, file, registry);
  TrialOptions options;
  options.record_final_field = true;
  const std::uint64_t seed = chosen->json.at("seed").get<std::uint64_t>();
  const int trial = chosen->json.at("trial").get<int>();
  const TrialResult result = rerun_within_record(*chosen, file, config, seed, trial, options);
  if (result.status != "ok")
    throw Error(fmt::format("{}:{}: re-running the trial failed: {}", file.string(), chosen->number, result.error));
  if (!result.final_field)
    throw UsageError(fmt::format("problem '{}' is not a field problem: there is no field to draw", config.problem.name()));
  const nlohmann::json& recorded = chosen->json.at("total_reward");
  const double expected = recorded.is_number() ? recorded.get<double>() : std::nan("");
  const std::size_t recorded_steps = chosen->json.value("steps", std::size_t{0});
  const bool same_reward = std::abs(result.total_reward - expected) <= 1e-9 * std::max(1.0, std::abs(expected));
  if (!same_reward || recorded_steps != result.steps.size())
    throw Error(fmt::format(
        "{}:{}: re-running trial {} of '{}' gave total reward {} in {} steps, but the line says {} in {}: the results "
        "were made by another version of aippms or its plugins (the line says version {})",
        file.string(), chosen->number, trial, label, number(result.total_reward), result.steps.size(),
        recorded.dump(), recorded_steps, chosen->json.value("version", std::string("unknown"))));
  write_field(figures, *chosen, *result.final_field, result);

  fmt::print("figures: {} ({}field: {}, trial {})\n", figures.string(), cell.empty() ? "" : "cell '" + cell + "'; ",
             label, trial);
  if (!request.render) return;
  if (!gnuplot_available())
    throw UsageError(fmt::format("gnuplot not found: the data and scripts are in {}; install gnuplot (Debian: apt install "
                                 "gnuplot-nox) and run `gnuplot trajectory.gp field.gp` there, or pass --no-render",
                                 figures.string()));
  fs::remove(figures / "gnuplot.log", ec);
  for (const char* name : {"trajectory", "field"}) render(figures, name);
  fmt::print("  {0}/trajectory.png .svg, {0}/field.png .svg\n", figures.string());
}

int plot_command(const std::vector<std::string>& args) {
  po::options_description options("plot options");
  options.add_options()("dir", po::value<std::string>(), "the results folder (holding trials.jsonl)")
      ("cell", po::value<std::string>(), "the grid cell to draw, e.g. \"budget=100\" (default: the last one)")
      ("label", po::value<std::string>(), "the configuration whose episode the field figure shows (default: the first)")
      ("trial", po::value<int>(), "the trial the field figure shows (default: 1)")
      ("no-render", "write the data files and gnuplot scripts only");
  po::variables_map values;
  if (!parse_with_operand("aippms plot DIR [--cell \"key=value ...\"] [--label NAME] [--trial N] [--no-render]", options,
                          "dir", "plot needs a results folder (one that holds trials.jsonl)", args, values))
    return 0;
  PlotRequest request;
  request.dir = values["dir"].as<std::string>();
  if (values.count("cell")) request.cell = values["cell"].as<std::string>();
  if (values.count("label")) request.label = values["label"].as<std::string>();
  if (values.count("trial")) {
    request.trial = values["trial"].as<int>();
    if (*request.trial < 1) throw UsageError(fmt::format("--trial {} is not allowed: expected an integer >= 1", *request.trial));
  }
  request.render = !values.count("no-render");
  const Registry registry = load_registry(values);
  print_diagnostics(registry);
  write_figures(request, registry);
  return 0;
}

}  // namespace aippms::cli
