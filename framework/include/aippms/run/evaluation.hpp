#pragma once
// The evaluation GP: the same for every solver whatever belief it planned with. The problem's kernel,
// conditioned on every measurement the agent received, evaluated on a grid over the locations' bounding
// box; the truth at a grid point is the value of the location it lies in (the nearest location).
//
// Two grids (the run's evaluation_grid, RunSettings):
//   - fine: spacing 0.1, about 100 points per cell (the paper's TrSigma and RMSE). A fine grid of more
//     than local_above_points points (maps larger than about 32 x 32) is conditioned locally
//     (LocalGaussianProcessPosterior at its default cutoff: mean and variance within 1e-6 of the exact
//     ones); smaller grids, the paper's 10 x 10 among them, stay exact.
//   - cells: the locations of a grid problem themselves (spacing 1), 1/100 of the fine grid's points and
//     of its rows' memory; local above cells_local_above_points (the planner's own bound for an exact
//     prior table).
// `auto` picks fine up to local_above_points fine-grid points and cells above (evaluation_grid_for).
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "aippms/core/field.hpp"

namespace aippms {

class GaussianProcessPosterior;
class LocalGaussianProcessPosterior;

enum class EvaluationGrid { fine, cells };
AIPPMS_API const char* to_string(EvaluationGrid grid);

class AIPPMS_API EvaluationGp {
 public:
  static constexpr double fine_spacing = 0.1;
  static constexpr int local_above_points = 100000;
  static constexpr int cells_local_above_points = 2048;
  // `cells` needs a grid problem (UsageError otherwise).
  explicit EvaluationGp(const FieldProblem& problem, EvaluationGrid grid = EvaluationGrid::fine);
  // The grid's points for this problem, without building it.
  static std::int64_t point_count_for(const FieldProblem& problem, EvaluationGrid grid = EvaluationGrid::fine);
  // Whether that grid is conditioned locally.
  static bool is_local_for(const FieldProblem& problem, EvaluationGrid grid);
  // What the evaluation GP of this problem holds after `readings` measurements, roughly: per point its
  // coordinates, its location, the prior's and the current mean and variance and the buffer RMSE reads them
  // into (bytes_per_point); per reading one row of A, N values when exact, a window of the cutoff around
  // the reading when local, and, local, a patch of means and variances as large for each of the first
  // max_patch_depth readings (later ones update the base in place).
  static constexpr int bytes_per_point = 72;
  static double estimated_bytes(const FieldProblem& problem, EvaluationGrid grid, double readings);
  ~EvaluationGp();
  EvaluationGp(EvaluationGp&&) noexcept;
  void add(std::span<const Measurement> measurements);
  double trace_sigma() const;
  double rmse(const FieldState& world) const;
  int point_count() const;
  EvaluationGrid grid() const { return grid_; }
  double spacing() const { return grid_ == EvaluationGrid::fine ? fine_spacing : 1.0; }
  // The posterior mean and variance at every grid point, row-major from the bottom-left (for plots).
  std::vector<double> means() const;
  std::vector<double> variances() const;
  bool is_local() const { return local_ != nullptr; }

 private:
  template <class Means>
  double rmse_of(const Means& means, const FieldState& world) const;

  const FieldProblem* problem_;
  EvaluationGrid grid_;
  std::unique_ptr<GaussianProcessPosterior> posterior_;         // exact, or
  std::unique_ptr<LocalGaussianProcessPosterior> local_;        // local
  std::vector<int> location_of_point_;  // the location each grid point lies in
  std::vector<int> point_of_location_;  // the grid point at each location's coordinates
};

// The grid a run's evaluation_grid setting ("auto", "fine" or "cells") means for this problem; nullopt for
// "none". `cells` on a problem that is not a grid: UsageError naming the problem.
AIPPMS_API std::optional<EvaluationGrid> evaluation_grid_for(const FieldProblem& problem, const std::string& setting);

}  // namespace aippms
