// `aippms run` without --out: runs started at once (so in the same second) each take their own folder.
#include <gtest/gtest.h>

#include <set>
#include <sstream>

#include "support/command.hpp"

namespace aippms::test {
namespace {

TEST(CliRunDefaultFolder, RunsStartedAtOnceEachTakeTheirOwnFolder) {
  const auto dir = fresh_dir("default_folder_test", "concurrent");
  std::filesystem::create_directories(dir);
  constexpr int runs = 3;
  // Started together by one shell: all three pick their default name within the same second.
  std::string script = "cd " + dir.string() + " || exit 1; ";
  for (int i = 0; i < runs; ++i)
    script += std::string(AIPPMS_CLI_PATH) + " run --problem tiger --trials 1 --jobs 1 >out" + std::to_string(i) +
              " 2>err" + std::to_string(i) + " & ";
  script += "wait";
  ASSERT_EQ(std::system(("bash -c '" + script + "'").c_str()), 0);

  std::set<std::string> folders;
  for (int i = 0; i < runs; ++i) {
    const std::string err = read_file(dir / ("err" + std::to_string(i)));
    EXPECT_EQ(err.find("aippms: "), std::string::npos) << "run " << i << ": " << err;
    const std::string out = read_file(dir / ("out" + std::to_string(i)));
    const auto at = out.find("results: ");
    ASSERT_NE(at, std::string::npos) << out;
    std::string file = out.substr(at + 9, out.find('\n', at) - at - 9);
    folders.insert(std::filesystem::path(file).parent_path().string());
  }
  EXPECT_EQ(folders.size(), static_cast<std::size_t>(runs));
  // Every folder keeps its own run's one trial: none was replaced by another.
  int taken = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "results")) {
    ++taken;
    EXPECT_EQ(line_count(read_file(entry.path() / "trials.jsonl")), 1) << entry.path();
    EXPECT_EQ(entry.path().filename().string().rfind("run-", 0), 0u) << entry.path();
  }
  EXPECT_EQ(taken, runs);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aippms::test
