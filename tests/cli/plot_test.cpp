// `aippms plot DIR` end to end, on a small results folder made by `aippms experiment` (small_rover.toml:
// a 5 x 5 rover, budgets 12 and 16, two configurations, 3 trials each), and the simulator's record of the
// final field that the field figure draws.
#include <gtest/gtest.h>

#include <chrono>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>

#include "aippms/core/error.hpp"
#include "aippms/run/simulator.hpp"
#include "support/command.hpp"
#include "support/plugins.hpp"

namespace aippms::test {
namespace {

namespace fs = std::filesystem;

const std::string small_rover = std::string(AIPPMS_SOURCE_DIR) + "/tests/fixtures/experiments/small_rover.toml";

fs::path fresh_dir(const std::string& name) { return aippms::test::fresh_dir("plot_test", name); }

// The results folder every test starts from, made once; a test that changes it works on a copy.
const fs::path& results() {
  struct Folder {
    fs::path dir = fresh_dir("results");
    Folder() {
      const auto r = run_cli("experiment " + small_rover + " --jobs 2 --out " + dir.string());
      EXPECT_EQ(r.exit_code, 0) << r.err;
      fs::remove_all(dir / "figures");  // drawn by the experiment; each test draws its own
    }
    ~Folder() { fs::remove_all(dir); }
  };
  static const Folder folder;
  return folder.dir;
}

fs::path copy_of_results(const std::string& name) {
  const auto dir = fresh_dir(name);
  fs::copy(results(), dir, fs::copy_options::recursive);
  return dir;
}

std::vector<nlohmann::json> trial_lines(const fs::path& dir) {
  std::vector<nlohmann::json> out;
  std::stringstream in(read_file(dir / "trials.jsonl"));
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

// A copy of the results whose trials.jsonl has every line passed through edit(line) first.
template <class Edit>
fs::path copy_of_results_edited(const std::string& name, Edit edit) {
  const auto dir = copy_of_results(name);
  auto lines = trial_lines(dir);
  std::ofstream out(dir / "trials.jsonl");
  for (auto& j : lines) {
    edit(j);
    out << j.dump() << "\n";
  }
  return dir;
}

// The numeric rows of a .dat file, by gnuplot block (`index`): blocks are separated by two blank lines.
std::vector<std::vector<std::vector<double>>> blocks_of(const fs::path& file) {
  std::vector<std::vector<std::vector<double>>> blocks(1);
  std::stringstream in(read_file(file));
  int blank = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) {
      ++blank;
      continue;
    }
    if (line[0] == '#') continue;
    if (blank >= 2 && !blocks.back().empty()) blocks.emplace_back();
    blank = 0;
    std::stringstream words(line);
    std::vector<double> row;
    for (std::string w; words >> w;) {
      try {
        row.push_back(std::stod(w));
      } catch (const std::exception&) {
        row.push_back(std::nan(""));  // a label column
      }
    }
    blocks.back().push_back(row);
  }
  return blocks;
}

std::vector<std::string> lines_of(const fs::path& file) {
  std::vector<std::string> out;
  std::stringstream in(read_file(file));
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') out.push_back(line);
  return out;
}

void expect_png_and_svg(const fs::path& figures, const std::string& name) {
  const auto png = figures / (name + ".png"), svg = figures / (name + ".svg");
  ASSERT_TRUE(fs::exists(png)) << png;
  ASSERT_TRUE(fs::exists(svg)) << svg;
  EXPECT_GT(fs::file_size(png), 1000u) << png;
  EXPECT_GT(fs::file_size(svg), 1000u) << svg;
  EXPECT_EQ(read_file(png).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << png;
  EXPECT_NE(read_file(svg).find("<svg"), std::string::npos) << svg;
}

TEST(CliPlot, DrawsBothFiguresAsPngAndSvgFromAResultsFolder) {
  const auto dir = copy_of_results("draw");
  const auto r = run_cli("plot " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("cell 'budget=16'; field: MCTS-DPW, trial 1"), std::string::npos) << r.out;
  for (const char* name : {"trajectory", "field"}) {
    expect_png_and_svg(dir / "figures", name);
    EXPECT_TRUE(fs::exists(dir / "figures" / (std::string(name) + ".gp")));
  }
  fs::remove_all(dir);
}

TEST(CliPlot, TheTrajectoryIsTheMeanAndStandardDeviationPerStepOverTheTrialsThatReachedIt) {
  const auto dir = copy_of_results("trajectory");
  ASSERT_EQ(run_cli("plot " + dir.string() + " --no-render").exit_code, 0);
  const auto blocks = blocks_of(dir / "figures/trajectory.dat");
  ASSERT_EQ(blocks.size(), 2u);  // MCTS-DPW, Random rollouts only
  const std::vector<std::string> labels{"MCTS-DPW", "Random rollouts only"};
  for (std::size_t k = 0; k < labels.size(); ++k) {
    // By hand from the lines: the default cell is the last one, budget=16.
    std::vector<nlohmann::json> trace, rmse;
    for (const auto& j : trial_lines(dir))
      if (j["label"] == labels[k] && j["cell"] == "budget=16") trace.push_back(j["trace_sigma"]), rmse.push_back(j["rmse"]);
    ASSERT_EQ(trace.size(), 3u);
    std::size_t longest = 0;
    for (const auto& t : trace) longest = std::max(longest, t.size());
    ASSERT_EQ(blocks[k].size(), longest) << labels[k];
    for (std::size_t i = 0; i < longest; ++i) {
      std::vector<double> t, e;
      for (std::size_t n = 0; n < trace.size(); ++n)
        if (i < trace[n].size()) t.push_back(trace[n][i].get<double>()), e.push_back(rmse[n][i].get<double>());
      const double mean = std::accumulate(t.begin(), t.end(), 0.0) / t.size();
      double squares = 0;
      for (double v : t) squares += (v - mean) * (v - mean);
      const double sd = t.size() > 1 ? std::sqrt(squares / (t.size() - 1)) : 0.0;
      const double rmse_mean = std::accumulate(e.begin(), e.end(), 0.0) / e.size();
      const auto& row = blocks[k][i];
      ASSERT_EQ(row.size(), 6u);
      EXPECT_EQ(row[0], static_cast<double>(i));
      EXPECT_NEAR(row[1], mean, 1e-6 * mean) << labels[k] << " step " << i;
      EXPECT_NEAR(row[2], sd, 1e-6 * mean + 1e-9) << labels[k] << " step " << i;
      EXPECT_NEAR(row[3], rmse_mean, 1e-8) << labels[k] << " step " << i;
      EXPECT_EQ(row[5], static_cast<double>(t.size()));
    }
    // Step 0, before any action, is the prior: the same for every trial (41 x 41 points of variance 1).
    EXPECT_NEAR(blocks[k][0][1], 41.0 * 41.0, 1e-6);
    EXPECT_EQ(blocks[k][0][2], 0.0);
  }
  // No PNG without rendering.
  EXPECT_FALSE(fs::exists(dir / "figures/trajectory.png"));
  EXPECT_TRUE(fs::exists(dir / "figures/trajectory.gp"));
  // Another cell on request.
  ASSERT_EQ(run_cli("plot " + dir.string() + " --no-render --cell budget=12").exit_code, 0);
  EXPECT_NE(read_file(dir / "figures/trajectory.dat").find("cell \"budget=12\""), std::string::npos);
  fs::remove_all(dir);
}

TEST(CliPlot, TheFieldFigureReplaysTheTrialItDrawsWithItsPathAndDrillSites) {
  const auto dir = copy_of_results("field");
  const auto r = run_cli("plot " + dir.string() + " --no-render --label 'Random rollouts only' --trial 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json line;
  for (const auto& j : trial_lines(dir))
    if (j["label"] == "Random rollouts only" && j["cell"] == "budget=16" && j["trial"] == 2) line = j;
  ASSERT_FALSE(line.is_null());
  // The fine grid over 1..5 at spacing 0.1: 41 x 41 points, a blank line between rows.
  const auto field = lines_of(dir / "figures/field.dat");
  ASSERT_EQ(field.size(), 41u * 41u);
  EXPECT_EQ(field.front().substr(0, 4), "1 1 ");
  EXPECT_EQ(field.back().substr(0, 4), "5 5 ");
  EXPECT_EQ(blocks_of(dir / "figures/field.dat").size(), 1u);  // single blank lines: one gnuplot block
  // The sum of the variances is the trial's last TrSigma.
  double trace = 0;
  const auto grid = blocks_of(dir / "figures/field.dat");
  for (const auto& row : grid[0]) trace += row[3];
  EXPECT_NEAR(trace, line["trace_sigma"].back().get<double>(), 1e-6 * trace);
  // The path: the start (1,1), then one row per step, at the line's locations (vertex (y-1)*5 + (x-1)).
  const auto path = blocks_of(dir / "figures/path.dat")[0];
  ASSERT_EQ(path.size(), line["steps"].get<std::size_t>() + 1);
  EXPECT_EQ(path[0][0], 1.0);
  EXPECT_EQ(path[0][1], 1.0);
  std::set<int> drilled;
  for (std::size_t i = 0; i < line["locations"].size(); ++i) {
    const int v = line["locations"][i].get<int>();
    EXPECT_EQ(path[i + 1][0], v % 5 + 1);
    EXPECT_EQ(path[i + 1][1], v / 5 + 1);
    if (line["actions"][i] == "drill") drilled.insert(v);
  }
  // The markers: the rover's distinct drill sites.
  const auto markers = lines_of(dir / "figures/markers.dat");
  EXPECT_EQ(markers.size(), drilled.size());
  for (const auto& m : markers) EXPECT_NE(m.find("\"drill site\""), std::string::npos) << m;
  const std::string script = read_file(dir / "figures/field.gp");
  EXPECT_NE(script.find("posterior mean"), std::string::npos);
  EXPECT_NE(script.find("posterior variance"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CliPlot, ALineTheReplayDoesNotReproduceIsAnError) {
  const auto dir = copy_of_results_edited("tampered", [](nlohmann::json& j) {
    if (j["label"] == "MCTS-DPW" && j["cell"] == "budget=16" && j["trial"] == 1)
      j["total_reward"] = j["total_reward"].get<double>() + 5.0;
  });
  const auto r = run_cli("plot " + dir.string() + " --no-render");
  expect_one_line_error(r, 1, "made by another version");
  fs::remove_all(dir);
}

// plot reads results: a line whose parameters were edited to hours of work is refused after about the
// time its record says the trial took, not run to the end.
TEST(CliPlot, ALineWhoseParametersWereEditedToHoursOfWorkIsRefusedPromptly) {
  const auto dir = copy_of_results_edited("edited", [](nlohmann::json& j) {
    if (j["solver"] == "mcts_dpw") j["params"]["solver"]["iterations"] = 2000000000;
  });
  const auto start = std::chrono::steady_clock::now();
  const auto r = run_cli("plot " + dir.string() + " --no-render");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
  expect_one_line_error(r, 2, "do not match its record");
  fs::remove_all(dir);
}

TEST(CliPlot, ABadFolderOrChoiceIsOneLineAndExitCode2) {
  const auto empty = fresh_dir("empty");
  fs::create_directories(empty);
  const auto r = run_cli("plot " + empty.string());
  expect_one_line_error(r, 2, (empty / "trials.jsonl").string() + ": no such file");
  EXPECT_FALSE(fs::exists(empty / "figures"));
  fs::create_directories(empty / "trials.jsonl");
  const auto folder = run_cli("plot " + empty.string());
  expect_one_line_error(folder, 2, "is a folder, not a results file");
  fs::remove_all(empty);

  const auto cell = run_cli("plot " + results().string() + " --no-render --cell budget=99");
  EXPECT_EQ(cell.exit_code, 2);
  EXPECT_EQ(line_count(cell.err), 1) << cell.err;
  EXPECT_NE(cell.err.find("--cell 'budget=99' matches no cell (cells: 'budget=12', 'budget=16')"), std::string::npos)
      << cell.err;
  const auto label = run_cli("plot " + results().string() + " --no-render --label Nobody");
  EXPECT_EQ(label.exit_code, 2);
  EXPECT_NE(label.err.find("--label 'Nobody'"), std::string::npos) << label.err;
  const auto trial = run_cli("plot " + results().string() + " --no-render --trial 9");
  EXPECT_EQ(trial.exit_code, 2);
  EXPECT_NE(trial.err.find("no finished trial 9"), std::string::npos) << trial.err;
  fs::remove_all(results() / "figures");
}

TEST(CliPlot, TheExperimentDrawsItsFiguresUnlessItsFileSaysFiguresFalse) {
  const auto with = fresh_dir("with"), without = fresh_dir("without");
  ASSERT_EQ(run_cli("experiment " + small_rover + " --jobs 2 --out " + with.string()).exit_code, 0);
  expect_png_and_svg(with / "figures", "trajectory");
  expect_png_and_svg(with / "figures", "field");
  EXPECT_NE(read_file(with / "figures/trajectory.dat").find("cell \"budget=16\""), std::string::npos);

  const auto file = fs::temp_directory_path() / ("aippms_no_figures_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(file) << "figures = false\n" << read_file(small_rover);
  ASSERT_EQ(run_cli("experiment " + file.string() + " --jobs 2 --out " + without.string()).exit_code, 0);
  EXPECT_TRUE(fs::exists(without / "trials.jsonl"));
  EXPECT_FALSE(fs::exists(without / "figures"));
  fs::remove(file);
  fs::remove_all(with);
  fs::remove_all(without);
}

// ---- the simulator's record of the final field ----

TEST(CliPlotRecord, TheFinalFieldIsTheEvaluationGpAfterTheLastStep) {
  const RunConfiguration config = configure("rover", "gp", "mcts_dpw", {"size=5", "budget=12", "iterations=20"});
  TrialOptions options;
  const TrialResult plain = run_trial(config, 4, 1, options);
  options.record_final_field = true;
  const TrialResult recorded = run_trial(config, 4, 1, options);
  ASSERT_EQ(recorded.status, "ok") << recorded.error;
  EXPECT_FALSE(plain.final_field.has_value());
  ASSERT_TRUE(recorded.final_field.has_value());
  EXPECT_EQ(recorded.total_reward, plain.total_reward);  // recording changes nothing
  const FinalField& f = *recorded.final_field;
  EXPECT_EQ(f.columns, 41);
  EXPECT_EQ(f.rows, 41);
  EXPECT_EQ(f.origin_x, 1.0);
  EXPECT_EQ(f.origin_y, 1.0);
  EXPECT_DOUBLE_EQ(f.spacing, 0.1);
  ASSERT_EQ(f.means.size(), 41u * 41u);
  ASSERT_EQ(f.variances.size(), 41u * 41u);
  ASSERT_FALSE(recorded.steps.empty());
  EXPECT_NEAR(std::accumulate(f.variances.begin(), f.variances.end(), 0.0), recorded.steps.back().trace_sigma.value(), 1e-6);
  ASSERT_EQ(f.coordinates.size(), 25u);
  EXPECT_EQ(f.coordinates[f.start], (Point2{1.0, 1.0}));
  EXPECT_TRUE(f.landmarks.empty());  // the rover marks its drill sites from the path
}

TEST(CliPlotRecord, IsrsLandmarksAreTheRocksOfTheInitialWorldAndTheBeacons) {
  for (const char* p : {"1.0", "0.0"}) {
    const RunConfiguration config = configure(
        "isrs", "gp", "mcts_dpw",
        {"size=4", "rocks=3", "beacons=2", "budget=10", std::string("good_probability=") + p, "iterations=20"});
    TrialOptions options;
    options.record_final_field = true;
    const TrialResult r = run_trial(config, 1, 1, options);
    ASSERT_EQ(r.status, "ok") << r.error;
    ASSERT_TRUE(r.final_field.has_value());
    std::map<std::string, int> count;
    std::set<int> cells;
    for (const auto& [location, label] : r.final_field->landmarks) {
      ++count[label];
      EXPECT_TRUE(cells.insert(location).second) << "two landmarks at " << location;
      EXPECT_FALSE(location == 0 && label != "beacon") << "a rock at the start";
    }
    // Every rock good (p = 1) or bad (p = 0) at the start, whatever the episode did to them.
    EXPECT_EQ(count[std::string(p) == "1.0" ? "good rock" : "bad rock"], 3) << p;
    EXPECT_EQ(count["beacon"], 2) << p;
    EXPECT_EQ(r.final_field->landmarks.size(), 5u) << p;
  }
}

}  // namespace
}  // namespace aippms::test
