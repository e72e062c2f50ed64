#pragma once
// `aippms plot`'s figures as data files and gnuplot scripts (plot_command.cpp): the trajectory of TrSigma
// and RMSE over the trials, and one trial's final field with its path and markers.
#include <filesystem>
#include <string>
#include <vector>

#include "aippms/run/simulator.hpp"
#include "plot_results.hpp"

namespace aippms::cli::plot {

// A number as the data files and messages write it (10 significant digits).
std::string number(double v);
// ", CELL", or nothing for a run without cells, for titles.
std::string cell_title(const std::string& cell);
// trajectory.dat and trajectory.gp for the trials `lines` of the configurations `labels`, in `cell`.
void write_trajectory(const std::filesystem::path& figures, const std::vector<const TrialLine*>& lines,
                      const std::vector<std::string>& labels, const std::string& cell);
// field.dat, path.dat, markers.dat and field.gp for the final field of the re-run `result` of `line`.
void write_field(const std::filesystem::path& figures, const TrialLine& line, const FinalField& field,
                 const TrialResult& result);
// Runs `gnuplot SCRIPT` in the figures folder; its messages go to gnuplot.log there.
void render(const std::filesystem::path& figures, const std::string& name);

}  // namespace aippms::cli::plot
