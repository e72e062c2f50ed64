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
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "aippms/core/error.hpp"
#include "aippms/host/experiment.hpp"
#include "aippms/run/simulator.hpp"
#include "aippms/core/stop.hpp"
#include "cli.hpp"

namespace aippms::cli {

namespace {

namespace fs = std::filesystem;

struct TrialLine {
  nlohmann::json json;
  int number = 0;  // line number in trials.jsonl, for messages
  std::string label, cell;
};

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

// The cells of the folder's finished trials, in the order they first appear.
std::vector<std::string> cells_of(const fs::path& dir) {
  std::vector<std::string> cells;
  for_each_trial(dir, [&](TrialLine&& l) {
    if (std::find(cells.begin(), cells.end(), l.cell) == cells.end()) cells.push_back(l.cell);
  });
  return cells;
}

// The finished trials of one cell, each holding only what the trajectory figure and the choice of the
// drawn trial need: a large sweep is read a line at a time, never held whole.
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

// The whole line `number` (1-based) of the folder's trials.jsonl, as JSON.
TrialLine full_line(const fs::path& dir, const TrialLine& slim) {
  std::ifstream in(dir / "trials.jsonl");
  std::string text;
  for (int n = 0; n < slim.number && std::getline(in, text); ++n) {
  }
  TrialLine line = slim;
  line.json = nlohmann::json::parse(text);
  return line;
}

std::vector<std::string> words_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// The cell to draw: the requested one (exactly, or the only cell having every given key=value), or the
// cell that appears last in the file's order (the last row of an experiment's table).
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

std::string number(double v) { return fmt::format("{:.10g}", v); }

// A gnuplot single-quoted string (no escapes inside but '' for a quote).
std::string gp_string(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string cell_title(const std::string& cell) { return cell.empty() ? std::string() : ", " + cell; }

// The lines of a .gp script that render the drawing commands `body` to NAME.png (pngcairo) and NAME.svg.
std::string render_both(const std::string& name, const std::string& body) {
  return fmt::format(
      "do for [kind in \"png svg\"] {{\n"
      "  if (kind eq \"png\") {{\n"
      "    set terminal pngcairo size width, height font font_name noenhanced\n"
      "    set output \"{0}.png\"\n"
      "  }} else {{\n"
      "    set terminal svg size width, height font font_name noenhanced dynamic background \"#ffffff\"\n"
      "    set output \"{0}.svg\"\n"
      "  }}\n"
      "{1}"
      "  set output\n"
      "}}\n",
      name, body);
}

// Colour-blind-safe line colours (Okabe-Ito), one per configuration.
const std::vector<std::string> line_colours{"#0072b2", "#d55e00", "#009e73", "#cc79a7",
                                            "#e69f00", "#56b4e9", "#000000", "#f0e442"};

// ---- trajectory ----

struct Moments {
  int n = 0;
  double mean = 0.0, sd = 0.0;
};

Moments moments(const std::vector<double>& values) {
  Moments m;
  m.n = static_cast<int>(values.size());
  if (!m.n) return m;
  for (double v : values) m.mean += v;
  m.mean /= m.n;
  double squares = 0.0;
  for (double v : values) squares += (v - m.mean) * (v - m.mean);
  m.sd = m.n > 1 ? std::sqrt(squares / (m.n - 1)) : 0.0;
  return m;
}

void write_trajectory(const fs::path& figures, const std::vector<const TrialLine*>& lines,
                      const std::vector<std::string>& labels, const std::string& cell) {
  std::ofstream dat(figures / "trajectory.dat");
  dat << "# aippms plot: TrSigma and RMSE of the evaluation GP along the trajectory"
      << (cell.empty() ? std::string() : ", cell \"" + cell + "\"") << "\n"
      << "# One block per configuration (gnuplot `index K`, K from 0), blocks separated by two blank lines.\n"
      << "# Step 0 is before the first action; at step i only the trials that took at least i steps count.\n"
      << "# sd: the sample standard deviation over those trials (0 for a single trial).\n"
      << "# columns: step trace_sigma_mean trace_sigma_sd rmse_mean rmse_sd trials\n";
  std::string plots_trace, plots_rmse, styles;
  for (std::size_t k = 0; k < labels.size(); ++k) {
    std::vector<std::vector<double>> trace, rmse;
    int trials = 0;
    for (const TrialLine* l : lines) {
      if (l->label != labels[k]) continue;
      ++trials;
      auto collect = [](const nlohmann::json& values, std::vector<std::vector<double>>& into) {
        if (!values.is_array()) return;
        if (into.size() < values.size()) into.resize(values.size());
        for (std::size_t i = 0; i < values.size(); ++i)
          if (values[i].is_number()) into[i].push_back(values[i].get<double>());
      };
      collect(l->json.value("trace_sigma", nlohmann::json()), trace);
      collect(l->json.value("rmse", nlohmann::json()), rmse);
    }
    dat << (k ? "\n\n" : "\n") << "# block " << k << ": " << labels[k] << " (" << trials << " trials)\n";
    for (std::size_t i = 0; i < std::max(trace.size(), rmse.size()); ++i) {
      const Moments t = moments(i < trace.size() ? trace[i] : std::vector<double>{});
      const Moments r = moments(i < rmse.size() ? rmse[i] : std::vector<double>{});
      if (!t.n && !r.n) continue;
      dat << i << ' ' << number(t.mean) << ' ' << number(t.sd) << ' ' << number(r.mean) << ' ' << number(r.sd) << ' '
          << std::max(t.n, r.n) << '\n';
    }
    const std::size_t c = k + 1;
    styles += fmt::format("colour_{0} = \"{1}\"; title_{0} = {2}; shown_{0}(n) = n >= min_fraction * {3}\n", c,
                          line_colours[k % line_colours.size()], gp_string(labels[k]), trials);
    auto add = [&](std::string& plots, int mean_column) {
      plots += fmt::format(
          "{0}'trajectory.dat' index {1} using (shown_{4}($6) ? $1 : NaN):(${2}-${3}):(${2}+${3}) with filledcurves "
          "fillstyle transparent solid band_opacity noborder lc rgb colour_{4} notitle, \\\n"
          "       '' index {1} using (shown_{4}($6) ? $1 : NaN):{2} with lines lw line_width lc rgb colour_{4} title title_{4}",
          k ? ", \\\n       " : "  plot ", k, mean_column, mean_column + 1, c);
    };
    add(plots_trace, 2);
    add(plots_rmse, 4);
  }
  std::ofstream gp(figures / "trajectory.gp");
  gp << "# aippms plot: TrSigma and RMSE along the trajectory, mean +- one standard deviation over the trials,\n"
        "# from trajectory.dat (columns: step trace_sigma_mean trace_sigma_sd rmse_mean rmse_sd trials).\n"
        "# Restyle freely, then rerun in this folder:  gnuplot trajectory.gp\n"
        "set encoding utf8\n"
        "width = 900; height = 400; font_name = \"Sans,10\"\n"
        "line_width = 2; band_opacity = 0.18\n"
        "# Steps that fewer than min_fraction of a configuration's trials reached are left out (0 shows every\n"
        "# step): past them the mean is over the few longest episodes, which is a different population.\n"
        "min_fraction = 0.75\n"
     << styles
     << "figure_title = " << gp_string("Evaluation GP along the trajectory (mean ± 1 sd over the trials)" + cell_title(cell))
     << "\n\n"
     << render_both("trajectory",
                    "  set multiplot layout 1, 2 title figure_title\n"
                    "  set grid lc rgb \"#dddddd\"\n"
                    "  set key top right Left reverse box opaque width 3\n"
                    "  set xlabel (min_fraction > 0 ? sprintf(\"step (while at least %g%% of a configuration's trials last)\", "
                    "100 * min_fraction) : \"step\")\n"
                    "  set xrange [0:*]; set autoscale xfixmax\n"
                    "  set ylabel \"TrSigma\"\n"
                    "  set title \"TrSigma (sum of the posterior variances)\"\n" +
                        plots_trace +
                        "\n"
                        "  set ylabel \"RMSE\"\n"
                        "  set title \"RMSE of the posterior mean\"\n"
                        "  unset key\n" +
                        plots_rmse +
                        "\n"
                        "  unset multiplot\n");
}

// ---- field ----

ParamValue value_of(const nlohmann::json& v, const std::string& where) {
  if (v.is_boolean()) return v.get<bool>();
  if (v.is_number_integer()) return v.get<std::int64_t>();
  if (v.is_number_float()) return v.get<double>();
  if (v.is_string()) return v.get<std::string>();
  throw UsageError(fmt::format("{}: a parameter value must be a number, a bool or a string", where));
}

// The run configuration a trial line was made with: its components and every resolved parameter.
RunConfiguration configuration_of(const TrialLine& line, const fs::path& file, const Registry& registry) {
  const auto& j = line.json;
  const std::string origin = fmt::format("{}:{}", file.string(), line.number);
  std::vector<Setting> settings;
  const nlohmann::json& params = j.at("params");
  for (const char* kind : {"problem", "belief", "solver", "rollout"}) {
    if (!params.contains(kind) || !j.contains(kind) || !j.at(kind).is_string()) continue;
    for (const auto& [key, value] : params.at(kind).items()) {
      Setting s;
      s.component = j.at(kind).get<std::string>();
      s.key = key;
      s.value = value_of(value, origin);
      s.from_text = false;
      s.origin = origin;
      settings.push_back(std::move(s));
    }
  }
  return resolve_configuration(registry, j.at("problem").get<std::string>(), j.at("belief").get<std::string>(),
                               j.at("solver").get<std::string>(), settings);
}

struct Marker {
  Point2 at;
  std::string label;
};

void write_field(const fs::path& figures, const TrialLine& line, const FinalField& field, const TrialResult& result) {
  const std::string trial_text =
      fmt::format("{}{}, trial {}: total reward {}", line.label, cell_title(line.cell), result.trial,
                  number(result.total_reward));
  {
    std::ofstream dat(figures / "field.dat");
    dat << "# aippms plot: the evaluation GP after the episode of " << trial_text << "\n"
        << "# The fine grid: " << field.columns << " x " << field.rows << " points, spacing " << number(field.spacing)
        << "; one block per row of constant y (a blank line between rows), from the bottom.\n"
        << "# columns: x y mean variance\n";
    for (int r = 0; r < field.rows; ++r) {
      if (r) dat << '\n';
      for (int c = 0; c < field.columns; ++c) {
        const std::size_t i = static_cast<std::size_t>(r) * field.columns + c;
        dat << number(field.origin_x + c * field.spacing) << ' ' << number(field.origin_y + r * field.spacing) << ' '
            << number(field.means[i]) << ' ' << number(field.variances[i]) << '\n';
      }
    }
  }
  {
    std::ofstream dat(figures / "path.dat");
    dat << "# aippms plot: the path of " << trial_text << "\n"
        << "# The start, then the location after every step (graph coordinates).\n"
        << "# columns: x y step action\n";
    const Point2 start = field.coordinates.at(static_cast<std::size_t>(field.start));
    dat << number(start.x) << ' ' << number(start.y) << " 0 start\n";
    for (std::size_t i = 0; i < result.steps.size(); ++i) {
      const Point2 p = field.coordinates.at(static_cast<std::size_t>(result.steps[i].location));
      dat << number(p.x) << ' ' << number(p.y) << ' ' << i + 1 << ' ' << result.steps[i].action_name << '\n';
    }
  }
  // Markers: the problem's landmarks of the initial world, and the places of the actions it marks
  // (the rover's drill sites), both as the problem declares them.
  std::vector<Marker> markers;
  std::set<std::pair<int, std::string>> seen;
  for (const auto& [location, label] : field.landmarks)
    if (seen.insert({location, label}).second) markers.push_back({field.coordinates.at(location), label});
  for (const auto& [location, label] : field.action_marks)
    if (seen.insert({location, label}).second)
      markers.push_back({field.coordinates.at(static_cast<std::size_t>(location)), label});
  std::vector<std::string> kinds;  // in first-appearance order
  for (const auto& m : markers)
    if (std::find(kinds.begin(), kinds.end(), m.label) == kinds.end()) kinds.push_back(m.label);
  {
    std::ofstream dat(figures / "markers.dat");
    dat << "# aippms plot: the landmarks of the initial world and the marked actions of " << trial_text << "\n"
        << "# columns: x y label (quoted)\n";
    for (const auto& m : markers) dat << number(m.at.x) << ' ' << number(m.at.y) << " \"" << m.label << "\"\n";
  }

  // The script. Point styles per kind of marker; anything a problem names beyond these gets a default.
  struct Style {
    const char* kind;
    int point_type;
    const char* colour;
    double size;
  };
  const std::vector<Style> known{{"good rock", 7, "#00c000", 1.6},
                                 {"bad rock", 5, "#e00000", 1.4},
                                 {"beacon", 9, "#00e5ff", 1.6},
                                 {"drill site", 3, "#ff2020", 1.8}};
  std::string styles, marker_plots;
  for (std::size_t k = 0; k < kinds.size(); ++k) {
    Style style{nullptr, 6 + 2 * static_cast<int>(k), "#ff8000", 1.5};
    for (const auto& s : known)
      if (kinds[k] == s.kind) style = s;
    const std::size_t n = k + 1;
    styles += fmt::format("marker_{0} = {1}; marker_{0}_pt = {2}; marker_{0}_colour = \"{3}\"; marker_{0}_size = {4}\n",
                          n, gp_string(kinds[k]), style.point_type, style.colour, style.size);
    marker_plots += fmt::format(
        ", \\\n       'markers.dat' using 1:(strcol(3) eq marker_{0} ? $2 : NaN) with points pt marker_{0}_pt "
        "ps marker_{0}_size lc rgb marker_{0}_colour title marker_{0}",
        n);
  }
  const double half = field.spacing / 2.0;
  const std::string ranges = fmt::format(
      "x_min = {}; x_max = {}; y_min = {}; y_max = {}\n", number(field.origin_x - half),
      number(field.origin_x + (field.columns - 1) * field.spacing + half), number(field.origin_y - half),
      number(field.origin_y + (field.rows - 1) * field.spacing + half));
  const std::string path_plots =
      // A light line on a dark outline shows on either end of the palette; the key shows the outline.
      ", \\\n       'path.dat' using 1:2 with lines lw path_width + 2 lc rgb path_outline title \"path\""
      ", \\\n       'path.dat' using 1:2 with linespoints lw path_width pt 7 ps 0.5 lc rgb path_colour notitle";
  // Mean and variance side by side, unless the problem says its mean says little (ISRS's goodness).
  const bool both = field.shows_mean;
  std::string body =
      "  set size ratio -1\n"
      "  set xrange [x_min:x_max]; set yrange [y_min:y_max]\n"
      "  set xtics 1 out nomirror; set ytics 1 out nomirror\n"
      "  set palette defined (0 \"#440154\", 1 \"#3b528b\", 2 \"#21918c\", 3 \"#5ec962\", 4 \"#fde725\")\n";
  if (both) {
    // Fixed margins, with the key right of both colour boxes, so that both maps have the same size.
    body += "  set multiplot layout 1, 2 title figure_title margins 0.04, 0.80, 0.08, 0.88 spacing 0.11\n"
            "  set title \"posterior mean\"\n"
            "  unset key\n"
            "  plot 'field.dat' using 1:2:3 with image notitle" +
            path_plots + marker_plots +
            "\n"
            "  set title \"posterior variance\"\n"
            "  set key at screen 0.995, 0.86 right top Left reverse box opaque samplen 1.5 width 1\n"
            "  set cbrange [0:*]\n"
            "  plot 'field.dat' using 1:2:4 with image notitle" +
            path_plots + marker_plots +
            "\n"
            "  unset multiplot\n";
  } else {
    // The key just right of the colour box (graph coordinates), not at the far edge of the canvas.
    body += "  set key at graph 1.32, 1 left top Left reverse box opaque samplen 1.5\n"
            "  set lmargin at screen 0.07; set rmargin at screen 0.62\n"
            "  set title figure_title . \"\\nposterior variance\"\n"
            "  set cbrange [0:*]\n"
            "  plot 'field.dat' using 1:2:4 with image notitle" +
            path_plots + marker_plots + "\n";
  }
  std::ofstream gp(figures / "field.gp");
  gp << "# aippms plot: the evaluation GP after one episode (field.dat: x y mean variance), the path (path.dat)\n"
        "# and the landmarks (markers.dat: x y label).\n"
        "# Restyle freely, then rerun in this folder:  gnuplot field.gp\n"
        "set encoding utf8\n"
     << (both ? "width = 900; height = 400" : "width = 640; height = 420") << "; font_name = \"Sans,10\"\n"
     << "path_width = 1.5; path_colour = \"#ffffff\"; path_outline = \"#000000\"\n"
     << ranges << styles << "figure_title = " << gp_string(trial_text) << "\n\n"
     << render_both("field", body);
}

// Runs `gnuplot SCRIPT` in the figures folder; its messages go to gnuplot.log there.
void render(const fs::path& figures, const std::string& name) {
  const std::string command = fmt::format("cd '{}' && gnuplot {}.gp >>gnuplot.log 2>&1", figures.string(), name);
  if (std::system(command.c_str()) != 0)
    throw Error(fmt::format("gnuplot failed on {} (its messages are in {})", (figures / (name + ".gp")).string(),
                            (figures / "gnuplot.log").string()));
  for (const char* extension : {".png", ".svg"}) {
    const fs::path file = figures / (name + extension);
    std::error_code ec;
    if (!fs::is_regular_file(file) || fs::file_size(file, ec) == 0)
      throw Error(fmt::format("gnuplot wrote no {} (its messages are in {})", file.string(),
                              (figures / "gnuplot.log").string()));
  }
}

}  // namespace

bool gnuplot_available() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

namespace {

// Re-runs the drawn trial to get its final field, but only for about as long as the line says it took:
// plot reads results, it must not run parameters that were edited into a line (iterations = 4e12, say).
TrialResult rerun_within_record(const TrialLine& line, const fs::path& file, const RunConfiguration& config,
                                std::uint64_t seed, int trial, const TrialOptions& options) {
  double recorded_ms = 0.0;
  if (const auto it = line.json.find("planning_ms"); it != line.json.end() && it->is_array())
    for (const auto& ms : *it)
      if (ms.is_number()) recorded_ms += ms.get<double>();
  // Generous: a loaded machine, a slower one, and the belief and evaluation updates that planning_ms leaves out.
  const auto limit = std::chrono::milliseconds(static_cast<long long>(std::min(10.0 * recorded_ms, 1e9))) +
                     std::chrono::seconds(5);
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  std::thread watchdog([&] {
    std::unique_lock lock(mutex);
    if (!finished.wait_for(lock, limit, [&] { return done; })) request_stop();
  });
  TrialResult result = run_trial(config, seed, trial, options);
  {
    std::lock_guard lock(mutex);
    done = true;
  }
  finished.notify_one();
  watchdog.join();
  if (result.status == "interrupted") {
    clear_stop();
    throw UsageError(fmt::format("{}:{}: re-running trial {} took more than {:.0f} s although the line records {:.0f} ms of "
                            "planning: its parameters do not match its record (edited, or made by another build)",
                            file.string(), line.number, trial,
                            std::chrono::duration<double>(limit).count(), recorded_ms));
  }
  return result;
}

}  // namespace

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
  add_common_options(options);
  po::positional_options_description positional;
  positional.add("dir", 1);
  po::variables_map values;
  if (!parse("aippms plot DIR [--cell \"key=value ...\"] [--label NAME] [--trial N] [--no-render]", options, positional,
             args, values))
    return 0;
  if (!values.count("dir")) throw UsageError("plot needs a results folder (one that holds trials.jsonl)");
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
