// The CLI's list and describe, and its handling of bad input, as a user sees them.
#include <gtest/gtest.h>

#include <sstream>

#include "support/command.hpp"

namespace aippms::test {
namespace {

const std::string fixtures = AIPPMS_TEST_FIXTURE_DIR;

TEST(CliList, ListsEveryInTreePluginWithItsSummary) {
  const auto r = run_cli("list");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("rollout  random "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("problem  rover "), std::string::npos) << r.out;
  const auto solvers = run_cli("list --kind solver");
  std::stringstream lines(solvers.out);
  for (std::string line; std::getline(lines, line);) EXPECT_EQ(line.rfind("solver ", 0), 0u) << line;
  EXPECT_NE(solvers.out.find("solver   mcts_dpw"), std::string::npos) << solvers.out;
}

TEST(CliList, BadPluginFilesGiveOneLineEachAndTheGoodOnesStillList) {
  const auto r = run_cli("list --plugin-path " + fixtures + "/mixed");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("rollout  fixture_rollout "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rollout  random "), std::string::npos) << r.out;
  EXPECT_EQ(line_count(r.err), 5) << r.err;
  for (const char* file : {"README.txt", "libaippms_broken.so", "libfixture_no_factory.so",
                           "libaippms_fixture_other_abi.so", "libaippms_fixture_good_copy.so"})
    EXPECT_NE(r.err.find(std::string("/mixed/") + file + ": "), std::string::npos) << file << "\n" << r.err;
}

TEST(CliList, EnvironmentPathIsSearchedToo) {
  const auto r = run_cli("list --kind solver");
  const auto with_env = [&] {
    setenv("AIPPMS_PLUGIN_PATH", (fixtures + "/good").c_str(), 1);
    auto result = run_cli("list --kind solver");
    unsetenv("AIPPMS_PLUGIN_PATH");
    return result;
  }();
  EXPECT_EQ(r.out.find("fixture_throwing"), std::string::npos);
  EXPECT_NE(with_env.out.find("solver   fixture_throwing"), std::string::npos) << with_env.out;
}

TEST(CliDescribe, ShowsParametersTypesDefaultsAndHelp) {
  const auto r = run_cli("describe fixture_rollout --plugin-path " + fixtures + "/good");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("fixture_rollout (rollout): a rollout that does nothing"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("count            integer  default 3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("allowed: an integer in [1, 10]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("allowed: one of fast|slow"), std::string::npos) << r.out;
}

TEST(CliDescribe, UnknownNameIsOneLineWithTheClosestNamesAndExitCode2) {
  const auto r = run_cli("describe nosuch");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("aippms: unknown component 'nosuch'; closest: ", 0), 0u) << r.err;
  const auto near = run_cli("describe randon");
  EXPECT_NE(near.err.find("closest: random"), std::string::npos) << near.err;
}

TEST(CliUsage, BadFlagsAndCommandsAreOneLineWithExitCode2) {
  for (const char* args : {"list --bogus", "frobnicate", "list --kind planet", "describe", ""}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    if (*args) {
      EXPECT_EQ(line_count(r.err), 1) << args << ": " << r.err;
    }
  }
}

TEST(CliUsage, HelpAndVersionOnEverySubcommand) {
  for (const char* args : {"--help", "list --help", "describe --help", "run --help"}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 0) << args;
    EXPECT_NE(r.out.find("usage: aippms"), std::string::npos) << args << ": " << r.out;
  }
  const auto v = run_cli("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_EQ(v.out.rfind("aippms 0.2.0\nplugin ABI aippms-0.2|", 0), 0u) << v.out;
}

}  // namespace
}  // namespace aippms::test
