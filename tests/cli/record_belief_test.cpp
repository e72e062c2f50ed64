// run.record_belief writes the belief's mean and variance at every location before the first step and after
// each step, and changes nothing else; run.record_world writes a non-field problem's observations.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <nlohmann/json.hpp>

#include "support/command.hpp"
#include "support/trials.hpp"

namespace aippms::test {
namespace {

std::filesystem::path fresh_dir(const std::string& name) { return aippms::test::fresh_dir("record_belief_test", name); }

// Runs `run` with run.record_belief and without it; `check` sees each recorded line, and the rest of the line
// must equal the trial's line without the setting (its origins may name the setting).
void expect_only_the_record_differs(const std::string& run, const std::string& name,
                                    const std::function<void(const nlohmann::json& line)>& check) {
  const auto dir = fresh_dir(name + "_recorded"), plain_dir = fresh_dir(name + "_plain");
  ASSERT_EQ(run_cli(run + " --set run.record_belief=true --out " + dir.string()).exit_code, 0);
  ASSERT_EQ(run_cli(run + " --out " + plain_dir.string()).exit_code, 0);
  const auto recorded = outcomes(dir / "trials.jsonl"), plain = outcomes(plain_dir / "trials.jsonl");
  ASSERT_FALSE(recorded.empty());
  ASSERT_EQ(recorded.size(), plain.size());
  for (const auto& [key, text] : recorded) {
    auto line = nlohmann::json::parse(text);
    check(line);
    auto without = nlohmann::json::parse(plain.at(key));
    for (const char* part : {"belief_record", "origins"}) line.erase(part);
    without.erase("origins");
    EXPECT_EQ(line.dump(), without.dump()) << key;
  }
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(plain_dir);
}

TEST(CliRecordBelief, TheBeliefOfEveryStepAndNothingElseChanges) {
  expect_only_the_record_differs(
      "run --problem rover --set size=5 --set budget=14 --set iterations=20 --trials 2 --seed 3 --jobs 2", "rover",
      [](const nlohmann::json& line) {
        const auto& record = line.at("belief_record");
        const std::size_t steps = line["steps"];
        EXPECT_TRUE(record["complete"].get<bool>());
        ASSERT_EQ(record["mean"].size(), steps + 1);
        ASSERT_EQ(record["variance"].size(), steps + 1);
        for (std::size_t k = 0; k <= steps; ++k) {
          ASSERT_EQ(record["mean"][k].size(), 25u);
          for (const auto& v : record["variance"][k]) EXPECT_GE(v.get<double>(), 0.0);
        }
        // After a drill the drilled cell is known (variance near 0).
        for (std::size_t k = 1; k <= steps; ++k) {
          if (line["actions"][k - 1] == "drill") {
            EXPECT_LT(record["variance"][k][line["locations"][k - 1].get<std::size_t>()].get<double>(), 1e-6);
          }
        }
      });
}

TEST(CliRecordBelief, TheBoundLeavesOutLaterStepsAndSaysSo) {
  // 100,000 values / 10,000 locations: the belief before the first step and after steps 1..9.
  const auto dir = fresh_dir("bound");
  const auto r = run_cli("run --problem rover --belief discrete --set prior=problem --solver rollout_lookahead "
                         "--set samples=0 --set size=100 --set budget=145 --evaluation-grid none --trials 1 "
                         "--set run.record_belief=true --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto line = nlohmann::json::parse(lines_of(dir / "trials.jsonl").at(0));
  const auto& record = line.at("belief_record");
  ASSERT_GT(line["steps"].get<std::size_t>(), 9u);
  EXPECT_FALSE(record["complete"].get<bool>());
  EXPECT_EQ(record["mean"].size(), 10u);
  std::filesystem::remove_all(dir);
}

TEST(CliRecordBelief, ANonFieldBeliefIsSummarisedByItsMostFrequentStates) {
  // The summary draws from its own random stream: the trial is the same trial.
  expect_only_the_record_differs("run --problem tiger --trials 3 --jobs 2", "tiger", [](const nlohmann::json& line) {
    const auto& record = line.at("belief_record");
    EXPECT_EQ(record["samples"], 100);
    ASSERT_EQ(record["states"].size(), line["steps"].get<std::size_t>() + 1);
    for (const auto& step : record["states"]) {
      double shares = 0.0;
      ASSERT_FALSE(step.empty());
      for (const auto& s : step) {
        EXPECT_TRUE(s["state"].contains("tiger")) << s;
        shares += s["share"].get<double>();
      }
      EXPECT_NEAR(shares, 1.0, 1e-9);  // tiger has two states a step: both among the five kept
    }
    // Before the first observation the tiger is behind either door about as often.
    EXPECT_GE(record["states"][0][0]["share"].get<double>(), 0.3);
  });
}

TEST(CliRecordWorld, ANonFieldProblemRecordsEveryObservation) {
  const auto dir = fresh_dir("tiger");
  ASSERT_EQ(run_cli("run --problem tiger --trials 2 --jobs 1 --set run.record_world=true --out " + dir.string()).exit_code, 0);
  for (const auto& text : lines_of(dir / "trials.jsonl")) {
    const auto line = nlohmann::json::parse(text);
    ASSERT_EQ(line.at("observations").size(), line["steps"].get<std::size_t>());
    for (std::size_t k = 0; k < line["steps"].get<std::size_t>(); ++k)
      EXPECT_FALSE(line["observations"][k].is_null()) << line["actions"][k];
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aippms::test
