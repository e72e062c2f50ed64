#pragma once
// The evaluation GP: the same for every solver whatever belief it planned with. The
// problem's kernel, conditioned on every measurement the agent received, evaluated on a fine grid with
// spacing 0.1 over the locations' bounding box; the truth at a grid point is the value of the location
// it lies in (the nearest location). A fine grid of more than local_above_points points (maps larger than
// about 32 x 32) is conditioned locally (LocalGaussianProcessPosterior at its default cutoff: mean and
// variance within 1e-6 of the exact ones), so that its memory is that of the measurements' windows, not
// N_eval values per measurement; smaller grids, the paper's 10 x 10 among them, stay exact.
#include <cstdint>
#include <memory>
#include <vector>

#include "aippms/field.hpp"

namespace aippms {

class GaussianProcessPosterior;
class LocalGaussianProcessPosterior;

class AIPPMS_API EvaluationGp {
 public:
  static constexpr int local_above_points = 100000;
  explicit EvaluationGp(const FieldProblem& problem, double spacing = 0.1);
  // The fine grid's points for this problem, without building it (the locations' bounding box).
  static std::int64_t point_count_for(const FieldProblem& problem, double spacing = 0.1);
  // What the evaluation GP of this problem holds, roughly: per fine-grid point its coordinates, its
  // location, the mean and variance, and a second base of them while a local posterior folds; an exact
  // one (at most local_above_points points) also one row per measurement, not counted here.
  static constexpr int bytes_per_point = 56;
  static double estimated_bytes(const FieldProblem& problem) {
    return static_cast<double>(point_count_for(problem)) * bytes_per_point;
  }
  ~EvaluationGp();
  EvaluationGp(EvaluationGp&&) noexcept;
  void add(std::span<const Measurement> measurements);
  double trace_sigma() const;
  double rmse(const FieldState& world) const;
  int point_count() const;
  // The posterior mean and variance at every fine-grid point, row-major from the bottom-left (for plots).
  std::vector<double> means() const;
  std::vector<double> variances() const;
  bool is_local() const { return local_ != nullptr; }

 private:
  template <class Means>
  double rmse_of(const Means& means, const FieldState& world) const;

  const FieldProblem* problem_;
  std::unique_ptr<GaussianProcessPosterior> posterior_;         // exact, or
  std::unique_ptr<LocalGaussianProcessPosterior> local_;        // local
  std::vector<int> location_of_point_;  // the location each fine-grid point lies in
  std::vector<int> point_of_location_;  // the fine-grid point at each location's coordinates
};

}  // namespace aippms
