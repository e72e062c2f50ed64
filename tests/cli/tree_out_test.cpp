// `aippms run --tree-out`: the search tree of every step as JSON and DOT, the root's action values in
// trials.jsonl, and the refusals (more than one trial, --tree-depth alone, a solver without a tree).
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/command.hpp"

namespace aippms::test {
namespace {

std::filesystem::path fresh_dir(const std::string& name) { return aippms::test::fresh_dir("tree_out_test", name); }

nlohmann::json first_trial(const std::filesystem::path& dir) {
  std::stringstream in(read_file(dir / "trials.jsonl"));
  std::string line;
  std::getline(in, line);
  return nlohmann::json::parse(line);
}

std::string step_file(int step, const char* extension) { return fmt::format("step-{:04d}.{}", step, extension); }

// For each tree solver: one tree per step, whose root N is the step's iterations and whose root actions
// are the step's N:/Q: planner values.
TEST(CliTreeOut, EveryStepOfEveryTreeSolverIsWritten) {
  struct Case {
    const char* solver;
    const char* belief;
    const char* budget;  // the solver's iteration parameter
  };
  for (const Case c : {Case{"mcts_dpw", "gp", "iterations=30"}, Case{"pomcp", "discrete", "tree_queries=40"},
                       Case{"pomcpow", "discrete", "tree_queries=40"}}) {
    SCOPED_TRACE(c.solver);
    const auto dir = fresh_dir(c.solver), trees = dir / "trees";
    const auto r = run_cli(fmt::format("run --problem rover --belief {} --solver {} --set size=5 --set budget=12 "
                                       "--set {} --trials 1 --jobs 2 --out {} --tree-out {}",
                                       c.belief, c.solver, c.budget, dir.string(), trees.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("search trees: " + trees.string()), std::string::npos) << r.out;
    const auto t = first_trial(dir);
    const int steps = t["steps"];
    ASSERT_GT(steps, 0);
    ASSERT_EQ(t["planner_values"].size(), static_cast<std::size_t>(steps));
    for (int s = 1; s <= steps; ++s) {
      const auto tree = nlohmann::json::parse(read_file(trees / step_file(s, "json")));
      EXPECT_TRUE(std::filesystem::exists(trees / step_file(s, "dot")));
      const auto& root = tree["nodes"][0];
      EXPECT_EQ(tree["solver"], c.solver);
      EXPECT_EQ(root["N"], t["iterations"][s - 1]) << "step " << s;
      EXPECT_EQ(tree["tree_nodes"], t["nodes"][s - 1]) << "step " << s;
      for (const auto& n : tree["nodes"]) EXPECT_LE(n["depth"].get<int>(), 3);  // the default --tree-depth
      const auto& values = t["planner_values"][s - 1];
      long visits = 0;
      for (const auto& a : root["actions"]) {
        const std::string name = a["action"];
        EXPECT_EQ(values["N:" + name], a["N"]) << "step " << s << " " << name;
        // trials.jsonl holds Q with 6 significant digits, the tree in full.
        EXPECT_EQ(values["Q:" + name].get<double>(), std::stod(fmt::format("{:.6g}", a["Q"].get<double>())))
            << "step " << s << " " << name;
        visits += a["N"].get<long>();
      }
      EXPECT_EQ(visits, root["N"].get<long>()) << "step " << s;
    }
    EXPECT_FALSE(std::filesystem::exists(trees / step_file(steps + 1, "json")));
    std::filesystem::remove_all(dir);
  }
}

TEST(CliTreeOut, TreeDepthLimitsTheLevelsWritten) {
  const auto dir = fresh_dir("depth"), trees = dir / "trees";
  const auto r = run_cli("run --problem rover --belief discrete --solver pomcp --set size=5 --set budget=12 --trials 1 "
                         "--out " + dir.string() + " --tree-out " + trees.string() + " --tree-depth 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto tree = nlohmann::json::parse(read_file(trees / step_file(1, "json")));
  EXPECT_EQ(tree["depth_limit"], 1);
  EXPECT_LT(tree["nodes"].size(), tree["tree_nodes"].get<std::size_t>());
  for (const auto& n : tree["nodes"]) EXPECT_LE(n["depth"].get<int>(), 1);
  std::filesystem::remove_all(dir);
}

TEST(CliTreeOut, MisuseIsOneLineAndExitTwo) {
  const auto dir = fresh_dir("misuse");
  const std::string base = "run --problem rover --belief gp --solver mcts_dpw --set size=5 --set budget=12 --out " +
                           dir.string();
  struct Case {
    std::string arguments, message;
  };
  for (const Case& c :
       {Case{" --trials 2 --tree-out " + (dir / "t").string(),
             "--tree-out writes the search trees of one trial: use --trials 1 (not 2)"},
        Case{" --trials 1 --tree-depth 2", "--tree-depth goes with --tree-out"},
        Case{" --trials 1 --tree-out " + (dir / "t").string() + " --tree-depth -1", "--tree-depth"}}) {
    const auto r = run_cli(base + c.arguments);
    EXPECT_EQ(r.exit_code, 2) << c.arguments;
    EXPECT_EQ(line_count(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "trials.jsonl")) << c.arguments;
  }
  std::filesystem::remove_all(dir);
}

TEST(CliTreeOut, ASolverWithoutATreeSaysSoInOneLine) {
  const auto dir = fresh_dir("raster"), trees = dir / "trees";
  const auto r = run_cli("run --problem rover --belief gp --solver raster --set size=5 --set budget=30 --trials 1 "
                         "--out " + dir.string() + " --tree-out " + trees.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("aippms: --tree-out: solver 'raster' keeps no search tree; no tree was written"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(std::filesystem::is_empty(trees));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aippms::test
