// LocalGaussianProcessPosterior against the exact posterior (GaussianProcessPosterior): the error bound
// of local conditioning on random instances, and its bookkeeping (patches, compaction, copies).
#include "aippms/gp/local_gaussian_process.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "aippms/core/error.hpp"
#include "aippms/gp/gaussian_process.hpp"
#include "aippms/core/random.hpp"

namespace aippms {
namespace {

std::shared_ptr<const GaussianProcessPrior> lattice_prior(int columns, int rows, double spacing, KernelSpec kernel,
                                                          double prior_mean = 0.2) {
  Eigen::MatrixX2d points(columns * rows, 2);
  for (int i = 0; i < columns * rows; ++i) {
    points(i, 0) = 1.0 + spacing * (i % columns);
    points(i, 1) = 1.0 + spacing * (i / columns);
  }
  return std::make_shared<const GaussianProcessPrior>(std::move(points), kernel, prior_mean);
}

struct Reading {
  std::vector<LinearTerm> terms;
  double value;
  double noise_variance;
};

// What the grid problems measure: point readings (exact ones too), footprints of neighbouring cells, a
// cell against its neighbour, and repeats at a few points (so that compaction fires), noise from exact
// (1e-9) to 1, spread over the map. Functionals of far-apart cells are not local: see the header.
std::vector<Reading> random_readings(int count, int columns, int rows, Rng& rng) {
  const int n = columns * rows;
  std::vector<Reading> readings;
  const std::vector<int> repeated{rng.uniform_int(n), rng.uniform_int(n)};
  // Repeats read one value with their noise: exact repeats agree (as a rock's do), not contradict.
  const double repeated_value[] = {rng.normal(0.2, 1.0), rng.normal(0.2, 1.0)};
  const double noises[] = {1e-9, 1e-4, 0.01, 0.1, 1.0};
  for (int k = 0; k < count; ++k) {
    Reading r;
    const int q = rng.uniform_int(n), c = q % columns, y = q / columns;
    const bool inner = c + 1 < columns && y + 1 < rows;
    r.noise_variance = noises[rng.uniform_int(5)];
    switch (k % 6) {
      case 1:
        if (inner) r.terms = {{q, 0.25}, {q + 1, 0.25}, {q + columns, 0.25}, {q + columns + 1, 0.25}};
        break;
      case 2:
        if (inner) r.terms = {{q, 1.0}, {q + 1, -1.0}};
        break;
      case 0:
        if (k % 12 == 0) break;  // a point met once
        [[fallthrough]];
      case 3:
      case 4:
      case 5: r.terms = {{repeated[static_cast<std::size_t>(k % 2)], 1.0}}; break;
      default: break;
    }
    if (r.terms.empty()) r.terms = {{q, 1.0}};
    if (r.terms.size() > 1) r.noise_variance = std::max(r.noise_variance, 1e-4);
    r.value = k % 6 != 1 && k % 6 != 2 && k % 12 != 0 ? repeated_value[k % 2] + std::sqrt(r.noise_variance) * rng.normal() : rng.normal(0.2, 1.0);
    readings.push_back(std::move(r));
  }
  return readings;
}

struct Difference {
  double mean = 0.0, variance = 0.0, trace = 0.0;  // the largest absolute differences (trace: relative)
};

Difference difference(const LocalGaussianProcessPosterior& local, const GaussianProcessPosterior& exact) {
  Difference d;
  const std::vector<double> means = local.means(), variances = local.variances();
  for (int i = 0; i < exact.prior()->size(); ++i) {
    d.mean = std::max(d.mean, std::abs(means[static_cast<std::size_t>(i)] - exact.mean(i)));
    d.variance = std::max(d.variance, std::abs(variances[static_cast<std::size_t>(i)] - exact.variance(i)));
    // The point reads walk the patches; the materialised vectors gather them: both must agree.
    EXPECT_EQ(local.mean(i), means[static_cast<std::size_t>(i)]);
    EXPECT_EQ(local.variance(i), variances[static_cast<std::size_t>(i)]);
  }
  d.trace = std::abs(local.trace() - exact.trace()) / exact.trace();
  return d;
}

void expect_within(const LocalGaussianProcessPosterior& local, const GaussianProcessPosterior& exact, double bound) {
  const Difference d = difference(local, exact);
  EXPECT_LE(d.mean, bound);
  EXPECT_LE(d.variance, bound);
  EXPECT_LE(d.trace, bound);
}

// Conditions both on every reading, in place.
void condition_both(LocalGaussianProcessPosterior& local, GaussianProcessPosterior& exact,
                    const std::vector<Reading>& readings) {
  for (const Reading& r : readings) {
    local.condition(r.terms, r.value, r.noise_variance);
    exact.condition(r.terms, r.value, r.noise_variance);
  }
}

// The documented bound: at the default cutoff with the squared exponential, mean and variance within
// 1e-6 of the exact posterior on random instances (sizes, length scales and spacings vary; the windows
// are far smaller than the maps, so the truncation matters). Measured when written: 2.8e-9 in mean,
// 2e-16 in variance; at a cutoff of 6 the exact readings made it 3.4e-4, at 7 4.3e-7.
TEST(LocalGaussianProcess, DefaultCutoffIsWithin1e6OfTheExactPosteriorOnRandomInstances) {
  Rng rng(20230529);
  double worst_mean = 0.0, worst_variance = 0.0;
  for (int instance = 0; instance < 8; ++instance) {
    const int columns = 36 + rng.uniform_int(12), rows = 36 + rng.uniform_int(12);
    const double spacing = instance % 2 == 0 ? 1.0 : 0.75;
    const KernelSpec kernel{KernelKind::squared_exponential, rng.uniform(0.5, 1.2), rng.uniform(0.5, 2.0)};
    SCOPED_TRACE(testing::Message() << "instance " << instance << ": " << columns << " x " << rows << ", spacing "
                                    << spacing << ", l " << kernel.length_scale);
    const auto prior = lattice_prior(columns, rows, spacing, kernel);
    LocalGaussianProcessPosterior local(prior);
    ASSERT_LT(2 * local.reach_x() + 1, columns) << "the window must be smaller than the map";
    GaussianProcessPosterior exact(prior);
    const std::vector<Reading> readings = random_readings(90, columns, rows, rng);
    for (std::size_t k = 0; k < readings.size(); ++k) {
      const Reading& r = readings[k];
      // Children as a planner makes them, and in-place conditioning, alternately.
      if (k % 2 == 0) local = local.conditioned(r.terms, r.value, r.noise_variance);
      else local.condition(r.terms, r.value, r.noise_variance);
      exact.condition(r.terms, r.value, r.noise_variance);
      if (k % 15 == 14 || k + 1 == readings.size()) {
        const Difference d = difference(local, exact);
        EXPECT_LE(d.mean, 1e-6) << "after " << k + 1;
        EXPECT_LE(d.variance, 1e-6) << "after " << k + 1;
        EXPECT_LE(d.trace, 1e-6) << "after " << k + 1;
        worst_mean = std::max(worst_mean, d.mean);
        worst_variance = std::max(worst_variance, d.variance);
      }
    }
    EXPECT_LT(local.measurement_count(), static_cast<int>(readings.size())) << "compaction was meant to fire";
    EXPECT_EQ(local.measurement_count(), exact.measurement_count());
  }
  RecordProperty("worst_mean_difference", fmt::format("{:.3g}", worst_mean));
  RecordProperty("worst_variance_difference", fmt::format("{:.3g}", worst_variance));
}

// The evaluation GP's grid: spacing 0.1, regular only to rounding (not a lattice, so no table): the
// kernel comes from the offsets, and the bound holds as on a lattice.
TEST(LocalGaussianProcess, AGridRegularOnlyToRoundingIsWithinTheBound) {
  const auto prior = lattice_prior(60, 55, 0.1, {KernelKind::squared_exponential, 0.25, 1.0});
  ASSERT_TRUE(prior->is_grid());
  ASSERT_FALSE(prior->is_lattice());
  LocalGaussianProcessPosterior local(prior);
  EXPECT_EQ(local.reach_x(), 19);  // the spacing read off the points is 0.1 + 9e-17: floor(2 / it) = 19
  GaussianProcessPosterior exact(prior);
  Rng rng(8);
  condition_both(local, exact, random_readings(60, 60, 55, rng));
  expect_within(local, exact, 1e-6);
}

// A cutoff that reaches across the whole map drops only row entries below the tolerance: the exact
// posterior to ~1e-9, for either kernel.
TEST(LocalGaussianProcess, ACutoffBeyondTheMapIsTheExactPosterior) {
  for (KernelKind kind : {KernelKind::squared_exponential, KernelKind::matern52}) {
    const auto prior = lattice_prior(9, 7, 1.0, {kind, 1.2, 1.0});
    LocalGaussianProcessPosterior local(prior, 100.0);
    GaussianProcessPosterior exact(prior);
    Rng rng(5);
    condition_both(local, exact, random_readings(40, 9, 7, rng));
    expect_within(local, exact, 1e-9);
  }
}

// The bound's first factor; Matern 5/2 decays slower than the squared exponential (1.1e-4 at 6 length
// scales, 2e-6 at 8, 6e-10 at 12, 9e-12 at 14): with exact readings it needs a cutoff of about 14 (at 12
// the mean was 3.8e-6 off when this was written).
TEST(LocalGaussianProcess, KernelAtCutoffIsTheDocumentedBound) {
  EXPECT_NEAR(LocalGaussianProcessPosterior::kernel_at_cutoff({KernelKind::squared_exponential, 2.0, 3.0}, 6.0),
              std::exp(-18.0), 1e-20);
  EXPECT_NEAR(LocalGaussianProcessPosterior::kernel_at_cutoff({KernelKind::matern52, 1.0, 1.0}, 6.0), 1.1e-4, 0.1e-4);
  EXPECT_LT(LocalGaussianProcessPosterior::kernel_at_cutoff({KernelKind::matern52, 1.0, 1.0}, 12.0), 1e-9);
  EXPECT_LT(LocalGaussianProcessPosterior::kernel_at_cutoff({KernelKind::matern52, 1.0, 1.0}, 14.0), 1e-11);
  const auto prior = lattice_prior(40, 40, 1.0, {KernelKind::matern52, 1.0, 1.0});
  LocalGaussianProcessPosterior local(prior, 14.0);
  GaussianProcessPosterior exact(prior);
  Rng rng(9);
  condition_both(local, exact, random_readings(50, 40, 40, rng));
  const Difference d = difference(local, exact);
  EXPECT_LE(d.mean, 1e-6);
  EXPECT_LE(d.variance, 1e-6);
}

// A child leaves its parent as it was, also past the patch depth at which the chain is folded.
TEST(LocalGaussianProcess, ChildrenLeaveTheirParentsUntouched) {
  const auto prior = lattice_prior(30, 30, 1.0, {KernelKind::squared_exponential, 1.0, 1.0});
  std::vector<LocalGaussianProcessPosterior> chain{LocalGaussianProcessPosterior(prior)};
  std::vector<std::vector<double>> means_at{chain.back().means()};
  std::vector<double> traces{chain.back().trace()};
  Rng rng(77);
  const int depth = LocalGaussianProcessPosterior::max_patch_depth + 20;
  for (int k = 0; k < depth; ++k) {
    const int q = rng.uniform_int(900);
    const LinearTerm term{q, 1.0};
    chain.push_back(chain.back().conditioned(std::span<const LinearTerm>(&term, 1), rng.normal(), 0.05));
    means_at.push_back(chain.back().means());
    traces.push_back(chain.back().trace());
  }
  for (std::size_t k = 0; k < chain.size(); ++k) {
    EXPECT_EQ(chain[k].means(), means_at[k]) << k;
    EXPECT_EQ(chain[k].trace(), traces[k]) << k;
  }
  // The trace kept from the windows' changes is the sum of the variances.
  const std::vector<double> v = chain.back().variances();
  double sum = 0.0;
  for (double x : v) sum += x;
  EXPECT_NEAR(chain.back().trace(), sum, 1e-9 * sum);
}

// Joint samples use the local covariance: with the same generator they are the exact posterior's draws
// to within the approximation.
TEST(LocalGaussianProcess, SamplesAreTheExactPosteriorsDrawsToTheBound) {
  const auto prior = lattice_prior(30, 30, 1.0, {KernelKind::squared_exponential, 1.0, 1.0});
  LocalGaussianProcessPosterior local(prior);
  GaussianProcessPosterior exact(prior);
  Rng readings_rng(3);
  condition_both(local, exact, random_readings(40, 30, 30, readings_rng));
  const std::vector<int> indices{0, 1, 31, 450, 899, 451};
  std::vector<double> a(indices.size()), b(indices.size());
  Rng first(11), second(11);
  local.sample(indices, first, a);
  exact.sample(indices, second, b);
  for (std::size_t j = 0; j < indices.size(); ++j) EXPECT_NEAR(a[j], b[j], 1e-5) << j;
  std::vector<double> one(1), other(1);
  Rng third(12), fourth(12);
  local.sample(std::vector<int>{450}, third, one);
  exact.sample(std::vector<int>{450}, fourth, other);
  EXPECT_NEAR(one[0], other[0], 1e-6);
}

TEST(LocalGaussianProcess, RefusesABadCutoffAndPointsThatAreNotAGrid) {
  const auto prior = lattice_prior(5, 5, 1.0, {KernelKind::squared_exponential, 1.0, 1.0});
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()})
    EXPECT_THROW(LocalGaussianProcessPosterior(prior, bad), UsageError) << bad;
  Eigen::MatrixX2d scattered(3, 2);
  scattered << 0.0, 0.0, 1.0, 0.3, 0.2, 2.0;
  const auto irregular = std::make_shared<const GaussianProcessPrior>(scattered, KernelSpec{}, 0.0);
  EXPECT_THROW(LocalGaussianProcessPosterior(irregular, 6.0), UsageError);
  LocalGaussianProcessPosterior local(prior);
  EXPECT_THROW(local.condition(25, 0.0, 0.1), std::out_of_range);
  EXPECT_THROW(local.condition(3, 0.0, -1.0), UsageError);
  EXPECT_THROW(local.condition(3, std::numeric_limits<double>::quiet_NaN(), 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace aippms
