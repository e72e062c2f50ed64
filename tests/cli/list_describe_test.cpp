// The CLI's list and describe, and its handling of bad input, as a user sees them.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <unistd.h>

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

// A shared object whose code ends the process when loaded (a sanitizer runtime aborts inside dlopen when
// it is not the first library) is refused from its symbols: one line, and the real plugins still list.
TEST(CliList, ASharedObjectThatAbortsWhenLoadedIsOneLineAndNeverLoaded) {
  const auto r = run_cli("list --plugin-path " + fixtures + "/foreign");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("rollout  random "), std::string::npos) << r.out;
  EXPECT_EQ(line_count(r.err), 2) << r.err;
  EXPECT_NE(r.err.find("/foreign/libfixture_aborting.so: not an aippms plugin"), std::string::npos) << r.err;
}

std::vector<std::filesystem::path> sanitizer_runtimes() {
  std::vector<std::filesystem::path> found;
  std::error_code ec;
  for (const char* lib : {"/usr/lib/x86_64-linux-gnu/libasan.so.8", "/usr/lib/x86_64-linux-gnu/libtsan.so.2",
                          "/usr/lib/x86_64-linux-gnu/libubsan.so.1"})
    if (std::filesystem::is_regular_file(lib, ec)) found.emplace_back(lib);
  for (const auto& llvm : std::filesystem::directory_iterator("/usr/lib", ec)) {
    if (llvm.path().filename().string().rfind("llvm-", 0) != 0) continue;
    for (const auto& version : std::filesystem::directory_iterator(llvm.path() / "lib/clang", ec)) {
      const auto lib = version.path() / "lib/linux/libclang_rt.asan-x86_64.so";
      if (std::filesystem::is_regular_file(lib, ec)) found.push_back(lib);
    }
  }
  return found;
}

TEST(CliList, ACopyOfASanitizerRuntimeIsOneLineAndTheRealPluginsStillList) {
  const auto runtimes = sanitizer_runtimes();
  if (runtimes.empty()) GTEST_SKIP() << "no sanitizer runtime on this machine";
  const auto dir = std::filesystem::temp_directory_path() / ("aippms_sanitizer_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const auto& lib : runtimes) std::filesystem::copy_file(lib, dir / lib.filename());
  const auto r = run_cli("list --plugin-path " + dir.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("problem  rover "), std::string::npos) << r.out;
  EXPECT_EQ(line_count(r.err), static_cast<int>(runtimes.size())) << r.err;
  for (const auto& lib : runtimes)
    EXPECT_NE(r.err.find(lib.filename().string() + ": not an aippms plugin"), std::string::npos) << r.err;
  std::filesystem::remove_all(dir);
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
  expect_contains(r.out, {
      "fixture_rollout (rollout): a rollout that does nothing", "count            integer  default 3",
      "allowed: an integer in [1, 10]", "allowed: one of fast|slow"});
}

TEST(CliList, BeliefsSayWhatTheyNeed) {
  const auto r = run_cli("list --kind belief");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& [name, needs] : std::vector<std::pair<std::string, std::string>>{
           {"gp", "(needs: a field problem)"},
           {"discrete", "(needs: a field problem, the problem's value support (discrete_field))"},
           {"particles", "(needs: an observation likelihood or observation equality)"}}) {
    const auto at = r.out.find("belief   " + name + " ");
    ASSERT_NE(at, std::string::npos) << name << " in " << r.out;
    const std::string line = r.out.substr(at, r.out.find('\n', at) - at);
    EXPECT_NE(line.find(needs), std::string::npos) << line;
  }
}

TEST(CliDescribe, ShowsRequirementsCapabilitiesSuggestionsAndOrigins) {
  const auto solver = run_cli("describe mcts_dpw");
  ASSERT_EQ(solver.exit_code, 0) << solver.err;
  EXPECT_NE(solver.out.find("needs: a field problem, a field belief, the problem's belief MDP (belief_mdp)"), std::string::npos)
      << solver.out;
  const auto problem = run_cli("describe tiger");
  ASSERT_EQ(problem.exit_code, 0) << problem.err;
  EXPECT_NE(problem.out.find("capabilities: observation_likelihood, observation_equality, preferred_actions, value_bound, default_policy, observation_text"),
            std::string::npos)
      << problem.out;
  EXPECT_NE(problem.out.find("max_depth=10"), std::string::npos) << problem.out;
  // In a configuration, each effective value says where it came from.
  const auto effective = run_cli("describe pomcp --problem tiger --set tree_queries=7");
  ASSERT_EQ(effective.exit_code, 0) << effective.err;
  expect_contains(effective.out, {
      "in tiger+particles+pomcp(preferred)", "effective: 7 (--set)", "effective: 10 (suggested by tiger)",
      "effective: 50 (suggested by tiger)", "effective: false (default)"});
  const auto run = run_cli("describe run --problem tiger");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("max_steps 10 (suggested by tiger)"), std::string::npos) << run.out;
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
  EXPECT_EQ(v.out.rfind("aippms 0.6.5\nplugin ABI aippms-0.6r4|", 0), 0u) << v.out;
}

}  // namespace
}  // namespace aippms::test
