#pragma once
// The evaluation GP: the same for every solver whatever belief it planned with. The
// problem's kernel, conditioned on every measurement the agent received, evaluated on a fine grid with
// spacing 0.1 over the locations' bounding box; the truth at a grid point is the value of the location
// it lies in (the nearest location).
#include <memory>
#include <vector>

#include "aippms/field.hpp"

namespace aippms {

class GaussianProcessPosterior;

class AIPPMS_API EvaluationGp {
 public:
  explicit EvaluationGp(const FieldProblem& problem, double spacing = 0.1);
  ~EvaluationGp();
  EvaluationGp(EvaluationGp&&) noexcept;
  void add(std::span<const Measurement> measurements);
  double trace_sigma() const;
  double rmse(const FieldState& world) const;
  int point_count() const;
  // The posterior mean and variance at every fine-grid point, row-major from the bottom-left (for plots).
  std::vector<double> means() const;
  std::vector<double> variances() const;

 private:
  const FieldProblem* problem_;
  std::unique_ptr<GaussianProcessPosterior> posterior_;
  std::vector<int> location_of_point_;  // the location each fine-grid point lies in
  std::vector<int> point_of_location_;  // the fine-grid point at each location's coordinates
};

}  // namespace aippms
