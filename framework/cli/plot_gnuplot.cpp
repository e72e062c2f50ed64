#include "plot_gnuplot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <set>

#include "aippms/core/error.hpp"

namespace aippms::cli::plot {

namespace {

namespace fs = std::filesystem;

// A gnuplot single-quoted string (no escapes inside but '' for a quote).
std::string gp_string(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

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

struct Marker {
  Point2 at;
  std::string label;
};

}  // namespace

std::string number(double v) { return fmt::format("{:.10g}", v); }

std::string cell_title(const std::string& cell) { return cell.empty() ? std::string() : ", " + cell; }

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

  // The script. Each kind of marker (a label the problem chose) gets the next style of one palette, in
  // the order the kinds first appear: the framework knows no problem's words.
  struct Style {
    int point_type;
    const char* colour;
    double size;
  };
  const std::vector<Style> palette{{7, "#00c000", 1.6}, {5, "#e00000", 1.4}, {9, "#00e5ff", 1.6},
                                   {3, "#ff2020", 1.8}, {11, "#ff8000", 1.5}, {13, "#c000c0", 1.5}};
  std::string styles, marker_plots;
  for (std::size_t k = 0; k < kinds.size(); ++k) {
    const Style& style = palette[k % palette.size()];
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

}  // namespace aippms::cli::plot
