#include "aippms/run/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/gp/gaussian_process.hpp"
#include "aippms/gp/local_gaussian_process.hpp"

namespace aippms {

namespace {

KernelSpec kernel_of(const GaussianProcessSuggestion& suggestion) {
  KernelSpec kernel;
  kernel.kind = suggestion.kernel == "matern52" ? KernelKind::matern52 : KernelKind::squared_exponential;
  kernel.length_scale = suggestion.length_scale;
  return kernel;
}

}  // namespace

namespace {

struct FineGrid {
  double min_x, min_y;
  std::int64_t columns, rows;
};

FineGrid fine_grid(const LocationGraph& graph, double spacing) {
  double min_x = std::numeric_limits<double>::infinity(), min_y = min_x, max_x = -min_x, max_y = -min_x;
  for (int v = 0; v < graph.size(); ++v) {
    const Point2 p = graph.coordinates(v);
    min_x = std::min(min_x, p.x), max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y), max_y = std::max(max_y, p.y);
  }
  // Round so that 1 + 90 * 0.1 lands on 10 exactly enough to count 91 points.
  return {min_x, min_y, static_cast<std::int64_t>(std::floor((max_x - min_x) / spacing + 1e-6)) + 1,
          static_cast<std::int64_t>(std::floor((max_y - min_y) / spacing + 1e-6)) + 1};
}

}  // namespace

const char* to_string(EvaluationGrid grid) { return grid == EvaluationGrid::fine ? "fine" : "cells"; }

namespace {

// The cells grid is the locations of a grid problem: spacing 1 over their bounding box is every cell,
// in vertex order (row-major from (1, 1)).
double spacing_of(const FieldProblem& problem, EvaluationGrid grid) {
  if (grid == EvaluationGrid::fine) return EvaluationGp::fine_spacing;
  if (!problem.graph().is_grid())
    throw UsageError(fmt::format("evaluation_grid = cells needs a grid problem; the locations of problem '{}' are not "
                                 "a regular grid (use evaluation_grid = fine or none)",
                                 problem.name()));
  return 1.0;
}

}  // namespace

std::int64_t EvaluationGp::point_count_for(const FieldProblem& problem, EvaluationGrid grid) {
  const FineGrid g = fine_grid(problem.graph(), spacing_of(problem, grid));
  return g.columns * g.rows;
}

bool EvaluationGp::is_local_for(const FieldProblem& problem, EvaluationGrid grid) {
  const std::int64_t points = point_count_for(problem, grid);
  if (grid == EvaluationGrid::cells) return points > cells_local_above_points;
  // The fine grid's points are a regular grid whenever the locations' bounding box has some extent.
  return points > local_above_points;
}

double EvaluationGp::estimated_bytes(const FieldProblem& problem, EvaluationGrid grid, double readings) {
  const double points = static_cast<double>(point_count_for(problem, grid));
  if (!is_local_for(problem, grid)) return points * bytes_per_point + readings * 8.0 * points;
  const FineGrid g = fine_grid(problem.graph(), spacing_of(problem, grid));
  const double reach =
      std::floor(LocalGaussianProcessPosterior::default_cutoff * problem.suggested_gp_prior().length_scale /
                 spacing_of(problem, grid));
  const double side_x = std::min<double>(static_cast<double>(g.columns), 2.0 * reach + 1.0);
  const double side_y = std::min<double>(static_cast<double>(g.rows), 2.0 * reach + 1.0);
  const double window = 8.0 * side_x * side_y;
  return points * bytes_per_point + readings * window +
         std::min<double>(readings, LocalGaussianProcessPosterior::max_patch_depth) * 2.0 * window;
}

std::optional<EvaluationGrid> evaluation_grid_for(const FieldProblem& problem, const std::string& setting) {
  if (setting == "none") return std::nullopt;
  if (setting == "fine") return EvaluationGrid::fine;
  if (setting == "cells") {
    spacing_of(problem, EvaluationGrid::cells);  // refuses a problem that is not a grid
    return EvaluationGrid::cells;
  }
  if (setting != "auto") throw UsageError(fmt::format("evaluation_grid '{}': expected auto, fine, cells or none", setting));
  // Above this the fine grid would be local and hold a window of about 26,000 values per reading.
  if (EvaluationGp::point_count_for(problem, EvaluationGrid::fine) <= EvaluationGp::local_above_points ||
      !problem.graph().is_grid())
    return EvaluationGrid::fine;
  return EvaluationGrid::cells;
}

EvaluationGp::EvaluationGp(const FieldProblem& problem, EvaluationGrid grid_kind)
    : problem_(&problem), grid_(grid_kind) {
  const double spacing = spacing_of(problem, grid_kind);
  const LocationGraph& graph = problem.graph();
  const int n = graph.size();
  const FineGrid grid = fine_grid(graph, spacing);
  const double min_x = grid.min_x, min_y = grid.min_y;
  const int columns = static_cast<int>(grid.columns), rows = static_cast<int>(grid.rows);
  Eigen::MatrixX2d points(static_cast<Eigen::Index>(rows) * columns, 2);
  location_of_point_.resize(static_cast<std::size_t>(rows) * columns);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      const int i = r * columns + c;
      const double x = min_x + c * spacing, y = min_y + r * spacing;
      points.row(i) << x, y;
      int location;
      if (graph.is_grid()) {
        // A point lies in the cell whose centre is nearest; halves go up (floor(x + 0.5)).
        const int g = graph.grid_size();
        const int cx = std::clamp(static_cast<int>(std::floor(x + 0.5)), 1, g);
        const int cy = std::clamp(static_cast<int>(std::floor(y + 0.5)), 1, g);
        location = graph.vertex_at(cx, cy);
      } else {
        double best = std::numeric_limits<double>::infinity();
        location = 0;
        for (int v = 0; v < n; ++v) {
          const Point2 p = graph.coordinates(v);
          const double d = (p.x - x) * (p.x - x) + (p.y - y) * (p.y - y);
          if (d < best) best = d, location = v;
        }
      }
      location_of_point_[i] = location;
    }
  }
  // Measurements are taken at locations; each location's coordinates is the nearest fine-grid point.
  point_of_location_.resize(n);
  for (int v = 0; v < n; ++v) {
    const Point2 p = graph.coordinates(v);
    // Rounding may land a location on the extreme coordinate one column or row past the grid, whose
    // count was floored: clamp it onto the last one.
    const int c = std::min(columns - 1, static_cast<int>(std::lround((p.x - min_x) / spacing)));
    const int r = std::min(rows - 1, static_cast<int>(std::lround((p.y - min_y) / spacing)));
    point_of_location_[v] = r * columns + c;
  }
  const auto suggestion = problem.suggested_gp_prior();
  auto prior = std::make_shared<GaussianProcessPrior>(std::move(points), kernel_of(suggestion), suggestion.prior_mean);
  // Conditioned in place, it never anchors: the reference row order costs nothing and keeps the
  // published TrSigma and RMSE figures bit for bit.
  prior->set_row_cache_limit(0);
  if (is_local_for(problem, grid_kind) && prior->is_grid())
    local_ = std::make_unique<LocalGaussianProcessPosterior>(std::move(prior));
  else
    posterior_ = std::make_unique<GaussianProcessPosterior>(std::move(prior));
}

EvaluationGp::~EvaluationGp() = default;
EvaluationGp::EvaluationGp(EvaluationGp&&) noexcept = default;

void EvaluationGp::add(std::span<const Measurement> measurements) {
  thread_local std::vector<LinearTerm> terms;
  for (const auto& m : measurements) {
    terms.clear();
    for (const auto& t : m.terms) terms.push_back({point_of_location_.at(static_cast<std::size_t>(t.location)), t.weight});
    if (local_) local_->condition(terms, m.reading, m.noise.gaussian_variance());
    else posterior_->condition(terms, m.reading, m.noise.gaussian_variance());
  }
}

double EvaluationGp::trace_sigma() const { return local_ ? local_->trace() : posterior_->trace(); }

double EvaluationGp::rmse(const FieldState& world) const {
  if (local_) {
    thread_local std::vector<double> means;  // 32 MB at 200 x 200: kept, not reallocated every step
    local_->means_into(means);
    return rmse_of(means, world);
  }
  return rmse_of(posterior_->means(), world);
}

template <class Means>
double EvaluationGp::rmse_of(const Means& means, const FieldState& world) const {
  double sum = 0.0;
  for (std::size_t i = 0; i < location_of_point_.size(); ++i) {
    const double error = means[static_cast<Eigen::Index>(i)] - problem_->evaluation_value(world, location_of_point_[i]);
    sum += error * error;
  }
  return std::sqrt(sum / static_cast<double>(location_of_point_.size()));
}

int EvaluationGp::point_count() const { return static_cast<int>(location_of_point_.size()); }

std::vector<double> EvaluationGp::means() const {
  if (local_) return local_->means();
  const auto& m = posterior_->means();
  return {m.data(), m.data() + m.size()};
}

std::vector<double> EvaluationGp::variances() const {
  if (local_) return local_->variances();
  const auto& v = posterior_->variances();
  return {v.data(), v.data() + v.size()};
}

}  // namespace aippms
