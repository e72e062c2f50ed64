// The cost of sensing in the GP: one measurement of a linear functional (a footprint average over t
// cells) against a point reading, at the rover's size (100 query points, 30 earlier measurements).
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "aippms/gp/gaussian_process.hpp"
#include "aippms/core/random.hpp"

namespace {

using namespace aippms;

std::shared_ptr<const GaussianProcessPrior> rover_prior() {
  Eigen::MatrixX2d points(100, 2);
  for (int i = 0; i < 100; ++i) points.row(i) << 1 + i % 10, 1 + i / 10;
  return std::make_shared<const GaussianProcessPrior>(points, KernelSpec{}, 0.0);
}

// Copy + condition on the average of the t cells of a square-ish footprint (t = range(0)).
void BM_GpConditionFootprint(benchmark::State& state) {
  const int t = static_cast<int>(state.range(0));
  GaussianProcessPosterior posterior(rover_prior());
  Rng rng(3);
  for (int i = 0; i < 30; ++i) posterior.condition(rng.uniform_int(100), rng.uniform(), 0.01);
  std::vector<LinearTerm> terms;
  for (int i = 0; i < t; ++i) terms.push_back({(i % 5) + 10 * (i / 5), 1.0 / t});
  for (auto _ : state) {
    GaussianProcessPosterior child(posterior);
    child.condition(terms, 0.5, 0.01);
    benchmark::DoNotOptimize(child.trace());
  }
}
BENCHMARK(BM_GpConditionFootprint)->Arg(1)->Arg(2)->Arg(5)->Arg(9)->Arg(25)->Unit(benchmark::kMicrosecond);

}  // namespace
