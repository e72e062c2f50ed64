// `--jobs` past the threads the process may create (an address-space limit: every thread reserves its
// stack) must not abort the run: either every trial runs on the threads there are, with a note, or the
// run is refused with one line.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "support/command.hpp"

namespace aippms::test {
namespace {

// The CLI under `ulimit -v` (kilobytes). One malloc arena, so that the limit runs out for thread stacks
// (8 MB each) rather than for the arenas glibc reserves per thread (64 MB each).
CommandResult run_limited(long kilobytes, const std::string& arguments) {
  return run_cli(arguments, "ulimit -v " + std::to_string(kilobytes) + " && MALLOC_ARENA_MAX=1 exec");
}

int ok_lines(const std::filesystem::path& trials) {
  int n = 0;
  std::stringstream in(read_file(trials));
  for (std::string line; std::getline(in, line);) n += line.find("\"status\":\"ok\"") != std::string::npos;
  return n;
}

// Exit 0 with every trial done and a note that fewer threads ran, or exit 2 with one line; never an
// abort ("terminate called without an active exception").
void expect_done_or_refused(const CommandResult& r, const std::filesystem::path& dir, int trials,
                            bool threads_run_out) {
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 2) << "exit " << r.exit_code << "\n" << r.err;
  EXPECT_EQ(r.err.find("terminate called"), std::string::npos) << r.err;
  if (r.exit_code == 2) {
    EXPECT_EQ(line_count(r.err), 1) << r.err;
    EXPECT_EQ(r.err.rfind("aippms: ", 0), 0u) << r.err;
    return;
  }
  EXPECT_EQ(ok_lines(dir / "trials.jsonl"), trials) << r.out;
  if (threads_run_out) {
    EXPECT_NE(r.err.find("thread"), std::string::npos) << "no note that fewer threads were used:\n" << r.err;
  }
}

std::filesystem::path fresh_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("aippms_jobs_limit_" + name + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

TEST(CliJobsLimit, MoreJobsThanThreadsCanBeMadeIsNotAnAbort) {
  // The report's case: the rover at its defaults, four trials, a thousand jobs, 2 GB of address space.
  // (A runner that makes no more threads than trials never runs out here, so no note is required.)
  const auto dir = fresh_dir("rover");
  const auto r = run_limited(2000000, "run --jobs 1000 --trials 4 --seed 1 --out " + dir.string());
  expect_done_or_refused(r, dir, 4, false);
  std::filesystem::remove_all(dir);
}

TEST(CliJobsLimit, MoreTrialsThanThreadsCanBeMadeAllRunOrAreRefused) {
  // As many trials as jobs, so that a runner that makes no more threads than trials still runs out:
  // 1 GB holds about a hundred 8 MB stacks. Tiny trials (Tiger, one query, ten particles) keep it fast.
  const auto dir = fresh_dir("tiger");
  const auto r = run_limited(1000000, "run --problem tiger --set tree_queries=1 --set particles=10 --jobs 400 "
                                      "--trials 400 --seed 1 --out " + dir.string());
  expect_done_or_refused(r, dir, 400, true);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aippms::test
