#include "aippms/host/experiment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aippms/core/error.hpp"
#include "support/plugins.hpp"
#include "support/scratch_file.hpp"

namespace aippms {
namespace {

const std::filesystem::path fixture_dir = std::filesystem::path(AIPPMS_SOURCE_DIR) / "tests/fixtures/experiments";

using test::write_scratch_file;

std::string error_of(const std::string& text) {
  const auto path = write_scratch_file("aippms_bad_experiment.toml", text);
  try {
    const Experiment x = load_experiment(path);
    plan_experiment(x, test::plugins());
  } catch (const UsageError& e) {
    std::string what = e.what();
    const std::string prefix = path.string() + ":";
    return what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what;
  }
  return "";
}

const std::string valid = R"(problem = "rover"
trials = 2
[[grid]]
key = "budget"
values = [20, 30]
[[configuration]]
name = "A"
belief = "gp"
solver = "mcts_dpw"
)";

TEST(ExperimentFile, AValidFileGivesTheGridTheConfigurationsAndOneJobPerTrial) {
  const Experiment x = load_experiment(fixture_dir / "small_rover.toml");
  EXPECT_EQ(x.name, "small rover");
  EXPECT_EQ(x.problem, "rover");
  EXPECT_EQ(x.trials, 3);
  EXPECT_EQ(x.seed, 4u);
  EXPECT_TRUE(x.figures);
  EXPECT_FALSE(load_experiment(write_scratch_file("aippms_no_figures.toml", "figures = false\n" + valid)).figures);
  ASSERT_EQ(x.grid.size(), 1u);
  EXPECT_EQ(x.grid[0].key, "budget");
  ASSERT_EQ(x.configurations.size(), 2u);
  EXPECT_EQ(x.configurations[0].paper.size(), 2u);
  EXPECT_FALSE(x.configurations[0].paper[1].value.has_value());
  EXPECT_EQ(x.cells().size(), 2u);
  EXPECT_EQ(x.cell_text(x.cells()[1]), "budget=16");

  const ExperimentPlan plan = plan_experiment(x, test::plugins());
  ASSERT_EQ(plan.jobs.size(), 2u * 2u * 3u);
  EXPECT_EQ(plan.jobs[0].label, "MCTS-DPW");
  EXPECT_EQ(plan.jobs[0].cell, "budget=12");
  const RunConfiguration& first = *plan.jobs[0].config;
  EXPECT_DOUBLE_EQ(first.problem.values.real("budget"), 12.0);
  EXPECT_EQ(first.problem.values.integer("size"), 5);
  EXPECT_EQ(first.solver.values.integer("iterations"), 20);
  const RunConfiguration& last = *plan.jobs.back().config;
  EXPECT_DOUBLE_EQ(last.problem.values.real("budget"), 16.0);
  EXPECT_EQ(last.solver.values.integer("depth"), 1);
  EXPECT_EQ(last.belief.name(), "discrete");
}

TEST(ExperimentFile, EachMistakeIsOneLineWithTheFileTheLineAndWhatIsAllowed) {
  EXPECT_EQ(error_of(valid), "");
  EXPECT_EQ(error_of("colour = 3\n" + valid),
            "1: unknown key 'colour' in the experiment (allowed: name, description, problem, trials, seed, figures, "
            "score, set, instance, grid, configuration, bound)");
  EXPECT_EQ(error_of("figures = \"no\"\n" + valid), "1: 'figures' must be true or false");
  EXPECT_EQ(error_of("trials = \"many\"\nproblem = \"rover\"\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\nsolver=\"raster\"\n"),
            "1: 'trials' must be an integer in [1, 1000000]");
  EXPECT_EQ(error_of("problem = 4\n"), "1: 'problem' must be a string");
  EXPECT_EQ(error_of("problem = \"rover\"\n[[grid]]\nkey = \"budget\"\nvalues = []\n[[configuration]]\nname=\"A\"\n"
                     "belief=\"gp\"\nsolver=\"raster\"\n"),
            "4: grid 'budget' has no values: give at least one");
  EXPECT_EQ(error_of("problem = \"rover\"\ngrid = []\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\nsolver=\"raster\"\n"),
            "2: the grid is empty: give at least one [[grid]] axis or leave it out");
  EXPECT_EQ(error_of("problem = \"rover\"\n"), "1: the experiment needs 'configuration'");
  EXPECT_EQ(error_of("problem = \"rover\"\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\nsolver=\"mcts\"\ncolor=1\n"),
            "6: unknown key 'color' in [[configuration]] (allowed: name, belief, solver, set, paper)");
  const std::string unknown = error_of("problem = \"rover\"\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\nsolver=\"mcts\"\n");
  EXPECT_EQ(unknown.rfind("2: configuration 'A' (): unknown solver 'mcts'; closest: mcts_dpw", 0), 0u) << unknown;
  EXPECT_EQ(error_of("problem = \"rover\"\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\nsolver=\"raster\"\n"
                     "set = { budget = -3 }\n"),
            "6: rover: parameter 'budget' = '-3' is not allowed: expected a number in (0, inf)");
  EXPECT_EQ(error_of("problem = \"rover\"\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\nsolver=\"raster\"\n"
                     "set = { nosuch = 1 }\n").substr(0, 30),
            "6: unknown parameter 'nosuch':");
  EXPECT_EQ(error_of("problem = \"rover\"\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\nsolver=\"raster\"\npaper=[1]\n"
                     "[[grid]]\nkey=\"budget\"\nvalues=[20,30]\n"),
            "6: 'paper' must list one value per grid cell (2), in row order");
  EXPECT_EQ(error_of("problem = \"rover\n"), error_of("problem = \"rover\n"));
  EXPECT_EQ(error_of("problem = \"rover\n").rfind("1: not valid TOML: ", 0), 0u);
  EXPECT_NE(error_of("problem = \"isrs\"\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\nsolver=\"raster\"\n")
                .find("cannot run on problem 'isrs'"),
            std::string::npos);
}

// [[instance]] tables: rows of several problems in one table. Each is a value of the grid's first axis,
// `instance`, with its own problem (or the file's), settings and trials (or the file's: an instance whose
// returns vary more needs more to decide); a [[grid]] axis crosses them all.
TEST(ExperimentFile, InstancesAreTheFirstAxisEachWithItsProblemAndSettings) {
  const std::string body = R"toml(trials = 2
[set]
max_steps = 10
[[instance]]
name = "Tiger 0.85"
problem = "tiger"
[[instance]]
name = "Tiger 0.7"
problem = "tiger"
set = { listen_accuracy = 0.7 }
[[instance]]
name = "RockSample(4,4)"
problem = "rocksample"
trials = 3
set = { size = 4, rocks = 4 }
[[grid]]
key = "pomcp.tree_queries"
values = [10, 20]
[[configuration]]
name = "POMCP"
solver = "pomcp"
)toml";
  const Experiment x = load_experiment(write_scratch_file("aippms_instances.toml", body));
  EXPECT_EQ(x.problem, "");
  ASSERT_EQ(x.instances.size(), 3u);
  ASSERT_EQ(x.grid.size(), 2u);
  EXPECT_EQ(x.grid[0].key, "instance");
  ASSERT_EQ(x.cells().size(), 6u);
  EXPECT_EQ(x.cell_text(x.cells()[3]), "instance=Tiger 0.7 pomcp.tree_queries=20");
  EXPECT_EQ(x.trials_of(x.cells()[3]), 2);
  EXPECT_EQ(x.trials_of(x.cells()[5]), 3);
  const ExperimentPlan plan = plan_experiment(x, test::plugins());
  ASSERT_EQ(plan.jobs.size(), 4u * 2u + 2u * 3u);
  const RunConfiguration& tiger_07 = *plan.jobs[6].config;  // cell 3, trial 1
  EXPECT_EQ(plan.jobs[6].cell, "instance=Tiger 0.7 pomcp.tree_queries=20");
  EXPECT_EQ(tiger_07.problem.name(), "tiger");
  EXPECT_DOUBLE_EQ(tiger_07.problem.values.real("listen_accuracy"), 0.7);
  EXPECT_EQ(tiger_07.solver.values.integer("tree_queries"), 20);
  EXPECT_EQ(plan.jobs.back().trial, 3);
  const RunConfiguration& rocks = *plan.jobs.back().config;
  EXPECT_EQ(rocks.problem.name(), "rocksample");
  EXPECT_EQ(rocks.problem.values.integer("size"), 4);
  EXPECT_DOUBLE_EQ(plan.jobs[0].config->problem.values.real("listen_accuracy"), 0.85);

  // Filters pick instances by name; the table's rows are labelled by them.
  const Experiment only_rocks = filter_experiment(x, {{}, {"instance=RockSample(4,4)"}, {}});
  EXPECT_EQ(only_rocks.cells().size(), 2u);
  const ExperimentPlan rocks_plan = plan_experiment(only_rocks, test::plugins());
  EXPECT_EQ(rocks_plan.jobs.size(), 2u * 3u);
  EXPECT_EQ(rocks_plan.jobs[0].config->problem.name(), "rocksample");
  const std::string table = experiment_table(x, std::vector<std::string>{});
  EXPECT_NE(table.find("| instance | pomcp.tree_queries |"), std::string::npos);
  EXPECT_NE(table.find("over the trials (3 on RockSample(4,4), 2 elsewhere)"), std::string::npos) << table;

  // The file's problem is the default of an instance that names none.
  const Experiment defaulted = load_experiment(write_scratch_file("aippms_instances_default.toml",
      "problem = \"tiger\"\n[[instance]]\nname = \"a\"\n[[configuration]]\nname = \"P\"\nsolver = \"pomcp\"\n"));
  EXPECT_EQ(defaulted.instances[0].problem, "tiger");

  // Mistakes, each one line.
  const std::string config = "[[configuration]]\nname = \"P\"\nsolver = \"pomcp\"\n";
  EXPECT_EQ(error_of("[[instance]]\nname = \"a\"\n" + config),
            "1: instance 'a' names no problem, and the experiment has no 'problem'");
  EXPECT_EQ(error_of("[[instance]]\nname = \"a\"\nproblem = \"tiger\"\n[[instance]]\nname = \"a\"\nproblem = \"tiger\"\n" + config),
            "4: instance name 'a' appears twice");
  EXPECT_EQ(error_of("[[instance]]\nname = \"a\"\nproblem = \"tiger\"\ncolour = 1\n" + config),
            "4: unknown key 'colour' in [[instance]] (allowed: name, problem, trials, set)");
  EXPECT_EQ(error_of("problem = \"tiger\"\n[[instance]]\nname = \"a\"\n[[grid]]\nkey = \"instance\"\nvalues = [1]\n" + config),
            "4: grid key 'instance' is the axis of the [[instance]] tables; give them instead");
  EXPECT_EQ(error_of("[[instance]]\nname = \"a\"\nproblem = \"tiger\"\ntrials = 0\n" + config),
            "4: 'trials' = 0 is not allowed: expected an integer in [1, 1000000]");
  std::string six_configurations;
  for (const char* name : {"P", "Q", "R", "S", "T", "U"})
    six_configurations += fmt::format("[[configuration]]\nname = \"{}\"\nsolver = \"pomcp\"\n", name);
  EXPECT_EQ(error_of("trials = 1000000\n[[instance]]\nname = \"a\"\nproblem = \"tiger\"\n[[instance]]\nname = \"b\"\n"
                     "problem = \"tiger\"\ntrials = 1000000\n" + six_configurations),
            "1: 1000000 trials x 2 grid cells x 6 configurations is more than 10000000 trials in all; run fewer");
  EXPECT_EQ(error_of(config), "1: the experiment needs 'problem'");
  const std::string wrong_key = error_of("[[instance]]\nname = \"t\"\nproblem = \"tiger\"\nset = { size = 4 }\n" + config);
  EXPECT_EQ(wrong_key.rfind("4: unknown parameter 'size': no selected component (tiger,", 0), 0u) << wrong_key;
}

TEST(ExperimentFilters, CellValuesMayHoldCommasInBrackets) {
  using V = std::vector<std::string>;
  EXPECT_EQ(comma_list("budget=12", "cells"), V{"budget=12"});
  EXPECT_EQ(comma_list("budget=12,budget=16", "cells"), (V{"budget=12", "budget=16"}));
  EXPECT_EQ(comma_list("instance=RockSample(7,8),instance=Tag", "cells"), (V{"instance=RockSample(7,8)", "instance=Tag"}));
  EXPECT_EQ(comma_list("instance=Foo(a=1,b=2)", "cells"), V{"instance=Foo(a=1,b=2)"});
  EXPECT_EQ(comma_list("instance=[1,2],instance={3,4}", "cells"), (V{"instance=[1,2]", "instance={3,4}"}));
  // A word without '=' stays a word of its own, for filter_experiment to refuse with its name.
  EXPECT_EQ(comma_list("budget,budget=12", "cells"), (V{"budget", "budget=12"}));
  EXPECT_THROW(comma_list("budget=12,,budget=16", "cells"), UsageError);
  EXPECT_THROW(comma_list("budget=12,", "cells"), UsageError);
}

// Integers are range-checked before any narrowing cast: 4294967297 trials would wrap to 1, 2147483648 to a
// negative count that runs nothing.
TEST(ExperimentFile, IntegersOutOfRangeAreRefusedWithTheKeyAndTheRange) {
  const std::string body = "problem = \"rover\"\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\nsolver=\"raster\"\n";
  // What the messages say of a number past 64 bits (the TOML parser's refusal) and of one past 32 bits
  // for an integer parameter without a declared bound.
  const std::string past_64_bits =
      "does not fit in a TOML integer (signed 64-bit: [-9223372036854775808, 9223372036854775807])";
  const std::string past_32_bits = "is not allowed: expected an integer in [1, 2147483647] (an integer parameter "
                                   "without a declared bound is limited to 32 bits)";
  for (const char* trials : {"4294967297", "2147483648", "1000001", "0", "-3", "-9223372036854775808"})
    EXPECT_EQ(error_of(std::string("trials = ") + trials + "\n" + body),
              std::string("1: 'trials' = ") + trials + " is not allowed: expected an integer in [1, 1000000]")
        << trials;
  EXPECT_EQ(error_of("trials = 2.5\n" + body), "1: 'trials' must be an integer in [1, 1000000]");
  EXPECT_EQ(error_of("seed = -1\n" + body),
            "1: 'seed' = -1 is not allowed: expected an integer in [0, 9223372036854775807] (TOML integers are "
            "signed 64-bit)");
  EXPECT_EQ(load_experiment(write_scratch_file("aippms_big_seed.toml", "seed = 9223372036854775807\n" + body)).seed,
            9223372036854775807u);
  // Past 64 bits the TOML parser itself refuses the number; the message still names the key and its range.
  EXPECT_EQ(error_of("seed = 18446744073709551615\n" + body),
            "1: 'seed' = 18446744073709551615 " + past_64_bits +
                "; expected an integer in [0, 9223372036854775807] (TOML integers are signed 64-bit)");
  EXPECT_EQ(error_of("trials = 99999999999999999999\n" + body),
            "1: 'trials' = 99999999999999999999 " + past_64_bits + "; expected an integer in [1, 1000000]");
  EXPECT_EQ(error_of(body + "set = { budget = 1e999 }\n"),
            "6: 'budget' = 1e999 is beyond the range of a double (magnitudes from about 2.2e-308 to 1.8e308, or 0)");
  EXPECT_EQ(error_of(body + "[[grid]]\nkey = \"size\"\nvalues = [5,\n  99999999999999999999]\n"),
            "9: 99999999999999999999 " + past_64_bits);
  // Grid values and settings for integer parameters: the parameter's own range, or int's without one.
  EXPECT_EQ(error_of(body + "[[grid]]\nkey = \"size\"\nvalues = [5, 4294967297]\n"),
            "6: rover: parameter 'size' = '4294967297' is not allowed: expected an integer in [2, 1000]");
  const std::string dpw = "problem = \"rover\"\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\nsolver=\"mcts_dpw\"\n";
  EXPECT_EQ(error_of(dpw + "set = { iterations = 4294967297 }\n"),
            "6: mcts_dpw: parameter 'iterations' = '4294967297' " + past_32_bits);
  EXPECT_EQ(error_of(body + "set = { max_steps = 2147483648 }\n"),
            "6: run: parameter 'max_steps' = '2147483648' " + past_32_bits);
  EXPECT_EQ(error_of(body + "set = { budget = inf }\n"),
            "6: rover: parameter 'budget' = 'inf' is not allowed: expected a finite number in (0, inf)");
  EXPECT_EQ(error_of(body + "set = { sigma_s = nan }\n").substr(0, 50), "6: rover: parameter 'sigma_s' = 'nan' is not allow");
  // Every (cell, configuration, trial) is a job held in memory: too many in all is refused up front.
  EXPECT_EQ(error_of("trials = 1000000\nproblem = \"rover\"\n[[grid]]\nkey = \"budget\"\nvalues = "
                     "[20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120]\n[[configuration]]\nname=\"A\"\nbelief=\"gp\"\n"
                     "solver=\"raster\"\n"),
            "1: 1000000 trials x 11 grid cells x 1 configurations is more than 10000000 trials in all; run fewer");
}

// Hostile nesting would overflow the TOML parser's stack: refused with the line before parsing.
TEST(ExperimentFile, DeepNestingAndFoldersAreOneLineErrors) {
  std::string dotted = "problem = \"rover\"\n[a";
  for (int i = 0; i < 5000; ++i) dotted += ".a";
  dotted += "]\n";
  EXPECT_EQ(error_of(dotted), "2: nested deeper than 32 levels; an experiment file needs only a few");
  const std::string arrays = "x = " + std::string(5000, '[') + std::string(5000, ']') + "\n";
  EXPECT_EQ(error_of(arrays), "1: nested deeper than 32 levels; an experiment file needs only a few");
  // Brackets inside strings and comments do not count.
  EXPECT_EQ(error_of("name = \"" + std::string(100, '[') + "\" # " + std::string(100, '{') + "\n" + valid), "");
  try {
    load_experiment(std::filesystem::temp_directory_path());
    FAIL() << "a folder was read as an experiment file";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("is a folder, not an experiment file"), std::string::npos) << e.what();
  }
}

TEST(ExperimentFile, AMissingFileIsAUsageError) {
  EXPECT_THROW(load_experiment("/no/such/file.toml"), UsageError);
}

// Every experiment file the repository ships loads and plans against the registry (each configuration of
// each cell resolved and its components created once, as `aippms experiment` does before any trial), from
// the repository's root as the files' relative paths expect: a shipped file that no longer runs fails here.
TEST(ExperimentFile, EveryShippedExperimentPlans) {
  const std::filesystem::path root(AIPPMS_SOURCE_DIR);
  const auto previous = std::filesystem::current_path();
  std::filesystem::current_path(root);
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(root / "experiments"))
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  EXPECT_GE(files.size(), 10u);
  for (const auto& file : files) {
    SCOPED_TRACE(file.filename().string());
    try {
      const Experiment x = load_experiment(file);
      const ExperimentPlan plan = plan_experiment(x, test::plugins());
      std::size_t trials = 0;
      for (const auto& cell : x.cells()) trials += static_cast<std::size_t>(x.trials_of(cell));
      EXPECT_EQ(plan.jobs.size(), trials * x.configurations.size());
    } catch (const Error& e) {
      ADD_FAILURE() << e.what();
    }
  }
  std::filesystem::current_path(previous);
}

// Three trials per cell with rewards worked out by hand.
std::string line(const std::string& label, const std::string& cell, int trial, double reward, bool success) {
  nlohmann::json j{{"label", label}, {"cell", cell}, {"params", {{"problem", {{"budget", 1}}}}},
                   {"seed", 4},       {"trial", trial}, {"status", "ok"},
                   {"total_reward", reward}, {"success", success}, {"planning_ms_mean", 2.0}};
  return j.dump();
}

TEST(ExperimentTable, CellsEqualAHandComputation) {
  const Experiment x = load_experiment(fixture_dir / "small_rover.toml");
  std::vector<std::string> lines{
      // MCTS-DPW at budget 12: rewards 1, 2, 6 -> mean 3, sd sqrt(((2^2 + 1 + 3^2)) / 2) = sqrt(7), se sqrt(7/3)
      line("MCTS-DPW", "budget=12", 1, 1.0, true), line("MCTS-DPW", "budget=12", 2, 2.0, true),
      line("MCTS-DPW", "budget=12", 3, 6.0, true),
      line("MCTS-DPW", "budget=12", 3, 6.0, true),  // a duplicate line counts once
      // The other at budget 12: 4, 4, 4 -> 4 ± 0 (the best of the row)
      line("Random rollouts only", "budget=12", 1, 4.0, true), line("Random rollouts only", "budget=12", 2, 4.0, true),
      line("Random rollouts only", "budget=12", 3, 4.0, true),
      // budget 16: MCTS-DPW fails once; the other has one trial
      line("MCTS-DPW", "budget=16", 1, 1.0, false), line("MCTS-DPW", "budget=16", 2, 1.0, true),
      line("Random rollouts only", "budget=16", 1, -1.0, true), "{\"truncated", };
  const std::string table = experiment_table(x, lines);
  EXPECT_NE(table.find("| budget | MCTS-DPW | Random rollouts only |"), std::string::npos) << table;
  EXPECT_NE(table.find("| 12 | 3.00 ± 1.53 [1.50] | **4.00 ± 0.00** |"), std::string::npos) << table;
  EXPECT_NE(table.find("| 16 | fails (1/2) [fails] | **-1.00 ± 0.00** |"), std::string::npos) << table;
}

// A discounted problem is scored by its discounted return unless the file says `score = "total"`.
TEST(ExperimentTable, TheScoreFollowsTheDiscountOrTheFile) {
  auto discounted_line = [](int trial, double total, double discounted) {
    nlohmann::json j{{"label", "POMCP"},         {"cell", ""},          {"params", nlohmann::json::object()},
                     {"seed", 1},                {"trial", trial},      {"status", "ok"},
                     {"total_reward", total},    {"discounted_reward", discounted},
                     {"discount", 0.95},         {"success", true},     {"planning_ms_mean", 1.0}};
    return j.dump();
  };
  const std::string body = "problem = \"tiger\"\n[[configuration]]\nname = \"POMCP\"\nsolver = \"pomcp\"\n";
  const std::vector<std::string> lines{discounted_line(1, 10.0, 2.0), discounted_line(2, 20.0, 4.0)};
  const std::string by_default =
      experiment_table(load_experiment(write_scratch_file("aippms_score_default.toml", body)), lines);
  EXPECT_NE(by_default.find("| **3.00 ± 1.00** |"), std::string::npos) << by_default;
  EXPECT_NE(by_default.find("mean discounted return (gamma 0.95)"), std::string::npos) << by_default;
  const std::string total =
      experiment_table(load_experiment(write_scratch_file("aippms_score_total.toml", "score = \"total\"\n" + body)), lines);
  EXPECT_NE(total.find("| **15.00 ± 5.00** |"), std::string::npos) << total;
  EXPECT_NE(total.find("mean sum of rewards"), std::string::npos) << total;
  EXPECT_EQ(error_of("score = \"best\"\n" + body),
            "1: 'score' = \"best\" is not allowed: expected \"total\" or \"discounted\"");
}

// `bound = "clairvoyant"` adds the oracle's column; the others show their share of its mean.
TEST(ExperimentTable, TheBoundColumnIsTheOracleAndCellsShowTheirShareOfIt) {
  const Experiment x = load_experiment(write_scratch_file("aippms_bound.toml", "bound = \"clairvoyant\"\n" + valid));
  ASSERT_EQ(x.configurations.size(), 2u);
  const ExperimentConfiguration& bound = x.configurations.back();
  EXPECT_TRUE(bound.bound);
  EXPECT_EQ(bound.name, "bound (oracle)");
  EXPECT_EQ(bound.solver, "clairvoyant");
  // Its trials run with the planner given the world, on the same worlds as every other column.
  const ExperimentPlan plan = plan_experiment(x, test::plugins());
  ASSERT_EQ(plan.jobs.size(), 2u * 2u * 2u);
  EXPECT_EQ(plan.jobs.back().label, "bound (oracle)");
  EXPECT_TRUE(plan.jobs.back().config->run.oracle);
  EXPECT_FALSE(plan.jobs.front().config->run.oracle);
  // A: 1 and 3 (mean 2); the bound: 4 and 4 (mean 4, both proved exact) -> A is 50% of it. At budget 30
  // one bound trial is not proved exact. `exact` as trials.jsonl writes it now (an integer) and as files
  // written before held it (a double).
  auto bound_line = [](const std::string& cell, int trial, double reward, const nlohmann::json& exact) {
    nlohmann::json j = nlohmann::json::parse(line("bound (oracle)", cell, trial, reward, true));
    j["planner_values"] = nlohmann::json::array({{{"exact", exact}}});
    return j.dump();
  };
  const std::vector<std::string> lines{line("A", "budget=20", 1, 1.0, true),   line("A", "budget=20", 2, 3.0, true),
                                       bound_line("budget=20", 1, 4.0, 1), bound_line("budget=20", 2, 4.0, 1.0),
                                       line("A", "budget=30", 1, 2.0, true),   bound_line("budget=30", 1, 8.0, 0),
                                       bound_line("budget=30", 2, 8.0, 1)};
  const std::string table = experiment_table(x, lines);
  EXPECT_NE(table.find("| 20 | **2.00 ± 1.00** (50%) | 4.00 ± 0.00 (exact) |"), std::string::npos) << table;
  EXPECT_NE(table.find("| 30 | **2.00 ± 0.00** (25%) | 8.00 ± 0.00 (lower bound: 1/2 exact) |"), std::string::npos)
      << table;
  EXPECT_EQ(error_of("bound = 3\n" + valid), "1: 'bound' must be a string");
}

}  // namespace
}  // namespace aippms
