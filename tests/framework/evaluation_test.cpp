// The evaluation GP's grids and schedule (run.evaluation_grid, run.evaluation_every), and the memory
// estimate a run is checked against before its first trial: against the batch GP formula, a second run
// measured every step, and sizes worked out by hand.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Dense>

#include "aippms/run/evaluation.hpp"
#include "aippms/gp/gaussian_process.hpp"
#include "aippms/gp/local_gaussian_process.hpp"
#include "aippms/run/simulator.hpp"
#include "support/plugins.hpp"

namespace aippms::test {
namespace {

std::shared_ptr<const FieldProblem> field_problem(const RunConfiguration& config) {
  auto problem = std::dynamic_pointer_cast<const FieldProblem>(make_problem(config.problem, 3));
  EXPECT_NE(problem, nullptr);
  return problem;
}

// The cells grid is the locations: TrSigma and RMSE after three noisy readings are those of the batch
// formula Sigma = K - K_xm (K_mm + s2 I)^-1 K_mx over the 25 cells of a 5 x 5 rover (l = 1, s2 = 1).
TEST(EvaluationGp, TheCellsGridIsTheBatchPosteriorAtTheLocations) {
  const auto config = configure("rover", "gp", "mcts_dpw", {"size=5", "budget=12"});
  const auto problem = field_problem(config);
  EvaluationGp evaluation(*problem, EvaluationGrid::cells);
  ASSERT_EQ(evaluation.point_count(), 25);
  EXPECT_EQ(EvaluationGp::point_count_for(*problem, EvaluationGrid::cells), 25);
  EXPECT_FALSE(evaluation.is_local());
  EXPECT_DOUBLE_EQ(evaluation.trace_sigma(), 25.0);

  const std::vector<int> at = {0, 7, 24};
  const std::vector<double> readings = {0.3, -0.2, 0.9};
  const double noise = 0.01;
  std::vector<Measurement> measurements;
  for (std::size_t i = 0; i < at.size(); ++i)
    measurements.push_back(Measurement::point(at[i], readings[i], SensorNoise::gaussian(noise)));
  evaluation.add(measurements);

  const LocationGraph& graph = problem->graph();
  auto k = [&](int a, int b) {
    const Point2 p = graph.coordinates(a), q = graph.coordinates(b);
    return std::exp(-((p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y)) / 2.0);
  };
  Eigen::MatrixXd kmm(3, 3), kxm(25, 3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) kmm(i, j) = k(at[i], at[j]) + (i == j ? noise : 0.0);
  for (int x = 0; x < 25; ++x)
    for (int j = 0; j < 3; ++j) kxm(x, j) = k(x, at[j]);
  const Eigen::LDLT<Eigen::MatrixXd> solve(kmm);
  const Eigen::VectorXd alpha = solve.solve(Eigen::Map<const Eigen::VectorXd>(readings.data(), 3));
  const Eigen::VectorXd means = kxm * alpha;  // prior mean 0
  const double trace = 25.0 - (kxm * solve.solve(kxm.transpose())).trace();
  EXPECT_NEAR(evaluation.trace_sigma(), trace, 1e-12);

  Rng rng(5);
  const auto world = problem->initial_state(rng);
  const FieldState& state = as_field_state(*world);
  double squares = 0.0;
  for (int x = 0; x < 25; ++x) squares += std::pow(means[x] - problem->evaluation_value(state, x), 2);
  EXPECT_NEAR(evaluation.rmse(state), std::sqrt(squares / 25.0), 1e-12);
}

TEST(EvaluationGp, AutoIsTheFineGridUpTo100000PointsAndTheCellsAbove) {
  // 10 x 10: 91 x 91 = 8,281 fine points; 31 x 31: 301^2 = 90,601; 32 x 32: 311^2 = 96,721;
  // 33 x 33: 321^2 = 103,041 > 100,000.
  for (const auto& [size, expected] : std::vector<std::pair<int, EvaluationGrid>>{
           {10, EvaluationGrid::fine}, {32, EvaluationGrid::fine}, {33, EvaluationGrid::cells}}) {
    const auto config = configure("rover", "gp", "mcts_dpw", {"size=" + std::to_string(size)});
    const auto problem = field_problem(config);
    EXPECT_EQ(evaluation_grid_for(*problem, "auto"), expected) << size;
  }
  const auto survey = field_problem(configure("survey", "gp", "mcts_dpw"));
  EXPECT_EQ(evaluation_grid_for(*survey, "auto"), EvaluationGrid::fine);
  EXPECT_EQ(evaluation_grid_for(*survey, "none"), std::nullopt);
  try {
    evaluation_grid_for(*survey, "cells");
    ADD_FAILURE() << "cells on a graph that is not a grid";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("evaluation_grid = cells needs a grid problem"), std::string::npos) << e.what();
  }
}

// evaluation_every = 3 records the 3rd, 6th, ... steps and the last, the very values of a run measured
// every step (the evaluation is conditioned every step either way); the others are empty; the trial is
// otherwise the same. none records nothing.
TEST(EvaluationGp, SkippedStepsAreEmptyAndTheMeasuredOnesAreThoseOfEveryStep) {
  const std::vector<std::string> base = {"size=5", "budget=14", "iterations=20"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), base.begin(), base.end());
    return run_trial(configure("rover", "gp", "mcts_dpw", extra), 2, 1);
  };
  const TrialResult every = with({}), third = with({"evaluation_every=3"}), end = with({"evaluation_every=0"}),
                    none = with({"evaluation_grid=none"});
  ASSERT_EQ(every.status, "ok") << every.error;
  ASSERT_GE(every.steps.size(), 5u);
  for (const TrialResult* r : {&third, &end, &none}) {
    ASSERT_EQ(r->status, "ok") << r->error;
    ASSERT_EQ(r->steps.size(), every.steps.size());
    EXPECT_EQ(r->total_reward, every.total_reward);
  }
  EXPECT_EQ(every.evaluation_grid, "fine");
  EXPECT_EQ(every.evaluation_points, 41 * 41);
  const std::size_t last = every.steps.size() - 1;
  for (std::size_t i = 0; i < every.steps.size(); ++i) {
    ASSERT_TRUE(every.steps[i].trace_sigma.has_value());
    const bool measured = (i + 1) % 3 == 0 || i == last;
    EXPECT_EQ(third.steps[i].trace_sigma.has_value(), measured) << i;
    EXPECT_EQ(third.steps[i].rmse.has_value(), measured) << i;
    if (measured) {
      EXPECT_EQ(*third.steps[i].trace_sigma, *every.steps[i].trace_sigma) << i;
      EXPECT_EQ(*third.steps[i].rmse, *every.steps[i].rmse) << i;
    }
    EXPECT_EQ(end.steps[i].trace_sigma.has_value(), i == last) << i;
    EXPECT_FALSE(none.steps[i].trace_sigma.has_value());
    EXPECT_FALSE(none.steps[i].rmse.has_value());
  }
  EXPECT_EQ(*end.steps[last].rmse, *every.steps[last].rmse);
  EXPECT_EQ(third.initial_trace_sigma, every.initial_trace_sigma);
  EXPECT_FALSE(none.initial_trace_sigma.has_value());
  EXPECT_EQ(none.evaluation_grid, "none");
}

// A local posterior conditioned in place on a base it alone holds updates the base where it is; one
// whose base is shared (here: with a copy kept alive) takes patches. Both give the same bits.
TEST(EvaluationGp, ALocalPosteriorUpdatedInPlaceEqualsOneThatTakesPatches) {
  const int side = 60;
  Eigen::MatrixX2d points(side * side, 2);
  for (int r = 0; r < side; ++r)
    for (int c = 0; c < side; ++c) points.row(r * side + c) << c, r;
  auto prior = std::make_shared<const GaussianProcessPrior>(std::move(points), KernelSpec{}, 0.0);
  LocalGaussianProcessPosterior in_place(prior), patched(prior);
  std::vector<LocalGaussianProcessPosterior> kept;  // holds every state of `patched`, so its base is shared
  Rng rng(11);
  // More readings than max_patch_depth, so that in_place folds into a base of its own and then updates it.
  for (int i = 0; i < 3 * LocalGaussianProcessPosterior::max_patch_depth; ++i) {
    const int q = static_cast<int>(rng.uniform() * side * side) % (side * side);
    const double value = rng.normal(), noise = i % 2 ? 0.01 : exact_noise_variance;
    in_place.condition(q, value, noise);
    kept.push_back(patched);
    patched.condition(q, value, noise);
  }
  EXPECT_EQ(in_place.trace(), patched.trace());
  EXPECT_EQ(in_place.means(), patched.means());
  EXPECT_EQ(in_place.variances(), patched.variances());
}

// The estimate's terms, worked out by hand for a 50 x 50 rover (budget 300, moves cost 1: 301 readings
// at most) on the fine grid: 491 x 491 points at 72 bytes; each reading a row over a window of 161 x 161
// points (8 length scales at spacing 0.1 on each side), and the first 64 a patch of twice that.
TEST(MemoryEstimate, TheFineEvaluationGridIsItsPointsAndAWindowPerReading) {
  const auto config = configure("rover", "gp", "mcts_dpw", {"size=50", "budget=300", "evaluation_grid=fine"});
  const auto problem = field_problem(config);
  const double window = 8.0 * 161 * 161;
  const double expected = 491.0 * 491.0 * 72 + 301 * window + 64 * 2 * window;
  EXPECT_DOUBLE_EQ(estimated_trial_bytes(config, *problem).evaluation, expected);
  // The cells grid: 2,500 points, local (above 2,048), a window of 17 x 17 cells.
  const auto cells = configure("rover", "gp", "mcts_dpw", {"size=50", "budget=300", "evaluation_grid=cells"});
  const double cell_window = 8.0 * 17 * 17;
  EXPECT_DOUBLE_EQ(estimated_trial_bytes(cells, *problem).evaluation,
                   2500.0 * 72 + 301 * cell_window + 64 * 2 * cell_window);
  const auto none = configure("rover", "gp", "mcts_dpw", {"size=50", "budget=300", "evaluation_grid=none"});
  EXPECT_EQ(estimated_trial_bytes(none, *problem).evaluation, 0.0);
}

// The gp belief's term follows its conditioning: exact holds a row of n values per reading, local a window.
TEST(MemoryEstimate, TheGpBeliefTermDependsOnItsConditioning) {
  const std::vector<std::string> map = {"size=100", "budget=600", "evaluation_grid=none"};
  auto belief_bytes = [&](const std::string& conditioning) {
    std::vector<std::string> texts = map;
    texts.push_back("conditioning=" + conditioning);
    const auto config = configure("rover", "gp", "mcts_dpw", texts);
    return estimated_trial_bytes(config, *field_problem(config)).belief;
  };
  const double n = 10000, vector = 8 * n, readings = 601;
  // The lattice table (2 n values), a row per reading, two vectors, 100 tree beliefs of three vectors,
  // and the anchors' rows for the 61 cells within 5 moves, twice.
  EXPECT_DOUBLE_EQ(belief_bytes("exact"), 2 * vector + readings * vector + 2 * vector + 100 * 3 * vector +
                                               2 * 61 * vector);
  const double window = 8.0 * 17 * 17;
  EXPECT_DOUBLE_EQ(belief_bytes("local"), 2 * vector + readings * 3 * window + 6 * vector + 100 * 3 * window);
  EXPECT_EQ(belief_bytes("auto"), belief_bytes("exact"));  // local above 10,000 cells only
}

}  // namespace
}  // namespace aippms::test
