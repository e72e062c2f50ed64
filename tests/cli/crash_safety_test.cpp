// Crash safety of the results files: `aippms experiment` and `aippms run` are SIGKILLed at random moments
// (a fixed seed picks them, spread from the first milliseconds, which land in --resume's rewrite of
// trials.jsonl, to the whole run), and after every kill the file must still hold every trial it held
// before, once each, with nothing but a cut last line; resuming to the end must give exactly the trials
// of an uninterrupted run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <set>
#include <spawn.h>
#include <sstream>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include "support/command.hpp"

extern char** environ;

namespace aippms::test {
namespace {

using Clock = std::chrono::steady_clock;
using Milliseconds = std::chrono::duration<double, std::milli>;

const std::string crash_experiment = std::string(AIPPMS_SOURCE_DIR) + "/tests/fixtures/experiments/crash_rover.toml";

// Generous bounds for a loaded machine; no wait in this file is unbounded.
constexpr auto whole_run_limit = std::chrono::seconds(180);
constexpr auto reap_limit = std::chrono::seconds(60);

std::filesystem::path fresh_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("aippms_crash_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

// ---------------------------------------------------------------------------------------------------------
// Child processes: the CLI started with posix_spawn, stdout to /dev/null, stderr to a file.

struct Child {
  pid_t pid = -1;
  Clock::time_point started;
  std::filesystem::path err_file;
};

Child spawn_cli(const std::vector<std::string>& arguments, const std::filesystem::path& err_file) {
  std::vector<std::string> words{AIPPMS_CLI_PATH};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  Child child;
  child.err_file = err_file;
  child.started = Clock::now();
  const int error = ::posix_spawn(&child.pid, AIPPMS_CLI_PATH, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (error != 0) child.pid = -1;
  return child;
}

// The child's wait status once it has ended, or nothing if it still runs at `deadline`.
std::optional<int> wait_until(const Child& child, Clock::time_point deadline) {
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(child.pid, &status, WNOHANG);
    if (r == child.pid) return status;
    if (r < 0 && errno != EINTR) return -1;  // not our child any more: nothing to wait for
    if (Clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

// SIGKILL and reap (bounded: a process in an fsync still dies within the limit).
int kill_and_reap(const Child& child) {
  ::kill(child.pid, SIGKILL);
  const auto status = wait_until(child, Clock::now() + reap_limit);
  return status ? *status : -1;
}

std::string describe_status(int status) {
  if (status == -1) return "not reaped";
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

bool killed_by_sigkill(int status) { return status != -1 && WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL; }

// Runs the CLI to its end (bounded); the exit code, or -1 if it did not end normally in time.
int run_to_end(const std::vector<std::string>& arguments, const std::filesystem::path& err_file, double* ms = nullptr) {
  const Child child = spawn_cli(arguments, err_file);
  if (child.pid < 0) return -1;
  const auto status = wait_until(child, Clock::now() + whole_run_limit);
  if (ms) *ms = Milliseconds(Clock::now() - child.started).count();
  if (!status) {
    kill_and_reap(child);  // hung: fail rather than wait for ever
    return -1;
  }
  return *status != -1 && WIFEXITED(*status) ? WEXITSTATUS(*status) : -1;
}

// ---------------------------------------------------------------------------------------------------------
// What is in a trials.jsonl: the lines ended by '\n', and what follows the last one (a line cut short).

struct FileState {
  bool exists = false;
  std::vector<std::string> complete;
  std::string fragment;
};

FileState state_of(const std::filesystem::path& file) {
  FileState s;
  s.exists = std::filesystem::exists(file);
  if (!s.exists) return s;
  const std::string text = read_file(file);
  std::size_t begin = 0;
  for (std::size_t end; (end = text.find('\n', begin)) != std::string::npos; begin = end + 1)
    s.complete.push_back(text.substr(begin, end - begin));
  s.fragment = text.substr(begin);
  return s;
}

std::string key_of(const nlohmann::json& j) {
  return j.value("label", std::string("?")) + "|" + j.value("cell", std::string()) + "|seed " +
         (j.contains("seed") ? j["seed"].dump() : "?") + "|trial " + (j.contains("trial") ? j["trial"].dump() : "?");
}

// A trial's outcome: what must not depend on the kills (no wall-clock fields such as planning_ms).
std::string outcome_of(const nlohmann::json& j) {
  nlohmann::json o;
  for (const char* field : {"label", "cell", "trial", "seed", "params", "status", "total_reward", "discounted_reward",
                            "success", "steps", "actions", "rewards", "locations"})
    o[field] = j.contains(field) ? j[field] : nlohmann::json();
  return o.dump();
}

using Outcomes = std::map<std::string, std::string>;  // key -> outcome

// Checks every complete line: JSON, "status":"ok", a trial of `reference` with its outcome, once. Appends
// what is wrong to `problems` and returns the keys.
std::set<std::string> check_lines(const FileState& s, const Outcomes& reference, std::vector<std::string>& problems) {
  std::set<std::string> keys;
  for (std::size_t i = 0; i < s.complete.size(); ++i) {
    const std::string where = "line " + std::to_string(i + 1);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(s.complete[i]);
    } catch (const std::exception&) {
      problems.push_back(where + " is not JSON (garbage in the middle of the file): '" + s.complete[i].substr(0, 120) +
                         "'");
      continue;
    }
    if (!j.is_object()) {
      problems.push_back(where + " is not a JSON object");
      continue;
    }
    if (j.value("status", std::string()) != "ok")
      problems.push_back(where + " has status " + j.value("status", std::string("(none)")));
    const std::string key = key_of(j);
    if (!keys.insert(key).second) problems.push_back(where + ": trial " + key + " is in the file twice");
    const auto it = reference.find(key);
    if (it == reference.end())
      problems.push_back(where + ": trial " + key + " is not a trial of the uninterrupted run");
    else if (it->second != outcome_of(j))
      problems.push_back(where + ": trial " + key + " differs from the uninterrupted run: " + outcome_of(j) + " vs " +
                         it->second);
  }
  return keys;
}

Outcomes outcomes_of(const std::filesystem::path& file, std::vector<std::string>& problems) {
  const FileState s = state_of(file);
  if (!s.exists) problems.push_back(file.string() + " does not exist");
  if (!s.fragment.empty())
    problems.push_back(file.string() + " ends with a cut line: '" + s.fragment.substr(0, 80) + "'");
  Outcomes out;
  for (const auto& line : s.complete) {
    try {
      const auto j = nlohmann::json::parse(line);
      if (!out.emplace(key_of(j), outcome_of(j)).second) problems.push_back("duplicate trial " + key_of(j));
    } catch (const std::exception&) {
      problems.push_back("a line of " + file.string() + " is not JSON: '" + line.substr(0, 120) + "'");
    }
  }
  return out;
}

std::string join(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += "  " + l + "\n";
  return out;
}

std::vector<std::string> temporary_files(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() >= 4 && name.compare(name.size() - 4, 4, ".tmp") == 0) out.push_back(name);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// ---------------------------------------------------------------------------------------------------------

// One step of a schedule: when to SIGKILL the process.
struct Kill {
  enum Kind {
    after_delay,   // `delay_ms` after its start
    after_growth,  // once trials.jsonl has grown `growth` bytes beyond its size at the start, then `delay_ms`
    at_rewrite,    // the moment --resume's rewrite of trials.jsonl shows (its temporary file, or the file changing)
  } kind = after_delay;
  double delay_ms = 0.0;
  std::uintmax_t growth = 0;

  std::string text() const {
    switch (kind) {
      case after_growth: return "after " + std::to_string(growth) + " more bytes + " + std::to_string(delay_ms) + " ms";
      case at_rewrite: return "at the rewrite";
      default: return "after " + std::to_string(delay_ms) + " ms";
    }
  }
};

std::uintmax_t size_of(const std::filesystem::path& file) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  return ec ? 0 : size;
}

std::optional<struct stat> stat_of(const std::string& path) {
  struct stat s {};
  if (::stat(path.c_str(), &s) != 0) return std::nullopt;
  return s;
}

// Whether a file appeared or changed (another inode, size or modification time); not whether it went.
bool changed(const std::optional<struct stat>& before, const std::optional<struct stat>& now) {
  if (!now) return false;
  if (!before) return true;
  return now->st_ino != before->st_ino || now->st_size != before->st_size ||
         now->st_mtim.tv_sec != before->st_mtim.tv_sec || now->st_mtim.tv_nsec != before->st_mtim.tv_nsec;
}

// Lets `child` run until the moment `kill` names, kills it (unless it ended first) and reaps it: the wait
// status, -1 if it could not be reaped. Bounded by whole_run_limit whatever happens.
int run_until_killed(const Child& child, const Kill& kill, const std::filesystem::path& trials_file,
                     std::uintmax_t size_at_start) {
  const auto deadline = child.started + whole_run_limit;
  // The rewrite shows as a change of trials.jsonl.tmp (not a stale one left by an earlier kill), or, if
  // that was missed or the rewrite is not atomic, as any change of trials.jsonl itself (a truncation, the
  // rename): whichever is seen first.
  const auto tmp = trials_file.string() + ".tmp";
  const std::optional<struct stat> tmp_before = stat_of(tmp), file_before = stat_of(trials_file.string());
  auto rewriting = [&] {
    return changed(tmp_before, stat_of(tmp)) || changed(file_before, stat_of(trials_file.string()));
  };
  auto trigger = [&] {
    if (kill.kind == Kill::at_rewrite) return rewriting();
    if (kill.kind == Kill::after_growth) return size_of(trials_file) >= size_at_start + kill.growth;
    return Clock::now() >= child.started + std::chrono::microseconds(static_cast<long>(kill.delay_ms * 1000));
  };
  for (;;) {
    if (trigger()) break;
    int status = 0;
    const pid_t r = ::waitpid(child.pid, &status, WNOHANG);
    if (r == child.pid) return status;  // ended before its kill
    if (r < 0 && errno != EINTR) return -1;
    if (Clock::now() >= deadline) break;
    if (kill.kind != Kill::at_rewrite) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  if (kill.kind == Kill::after_growth && kill.delay_ms > 0) {
    const auto status =
        wait_until(child, Clock::now() + std::chrono::microseconds(static_cast<long>(kill.delay_ms * 1000)));
    if (status) return *status;
  }
  return kill_and_reap(child);
}

TEST(CrashSafety, ExperimentKilledAtRandomMomentsAndResumedKeepsEveryFinishedTrialOnce) {
  const auto whole = fresh_dir("whole"), killed = fresh_dir("killed"), logs = fresh_dir("logs");
  std::filesystem::create_directories(logs);
  const std::vector<std::string> base{"experiment", crash_experiment, "--jobs", "2", "--out"};
  auto arguments = [&](const std::filesystem::path& out, bool resume) {
    auto a = base;
    a.push_back(out.string());
    if (resume) a.push_back("--resume");
    return a;
  };

  // The reference: an uninterrupted run; and how long a --resume with nothing left takes (start-up and
  // the rewrite of the whole file), which is where some of the early kills aim.
  double whole_ms = 0.0, resume_ms = 0.0;
  ASSERT_EQ(run_to_end(arguments(whole, false), logs / "whole.err", &whole_ms), 0) << read_file(logs / "whole.err");
  std::vector<std::string> problems;
  const Outcomes reference = outcomes_of(whole / "trials.jsonl", problems);
  ASSERT_TRUE(problems.empty()) << join(problems);
  ASSERT_EQ(reference.size(), 40u);
  const double line_bytes = static_cast<double>(size_of(whole / "trials.jsonl")) / reference.size();
  ASSERT_EQ(run_to_end(arguments(whole, true), logs / "whole_resume.err", &resume_ms), 0)
      << read_file(logs / "whole_resume.err");
  EXPECT_EQ(outcomes_of(whole / "trials.jsonl", problems), reference) << "resuming a finished run changed it";
  ASSERT_TRUE(problems.empty()) << join(problems);

  // The schedule, from a fixed seed: kills in the first milliseconds (start-up, lock, rewrite), around
  // the rewrite, in the middle of the appends (once the file has grown by a random fraction of a few
  // lines: the load of the machine changes how long anything takes), anywhere in a whole run, and
  // exactly during the rewrite. Most kills land before the sweep is over (a full-range one may end it
  // early: then the later resumes rewrite the whole file under a kill); the last --resume finishes it.
  std::mt19937 rng(13);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  std::vector<Kill> schedule;
  for (int i = 0; i < 22; ++i) {
    const int slot = i % 4;
    if (slot == 0)
      schedule.push_back({Kill::after_delay, uniform(0.0, 20.0)});
    else if (slot == 2)
      schedule.push_back({Kill::after_delay, uniform(0.0, 2.0 * resume_ms)});
    else if (slot == 3 && i >= 12)
      schedule.push_back({Kill::after_delay, uniform(0.0, whole_ms)});
    else
      schedule.push_back(
          {Kill::after_growth, uniform(0.0, 5.0), static_cast<std::uintmax_t>(uniform(0.2, 3.0) * line_bytes)});
    if (i % 4 == 3) schedule.push_back({Kill::at_rewrite});
  }

  std::set<std::string> before;  // the trials complete in the file after the previous kill
  bool existed = false;
  const auto aimed_at_rewrite =
      std::count_if(schedule.begin(), schedule.end(), [](const Kill& s) { return s.kind == Kill::at_rewrite; });
  int mid_run = 0, ended_first = 0, at_rewrite = 0, temporaries_seen = 0, takeovers = 0;
  std::string history;
  for (std::size_t k = 0; k < schedule.size(); ++k) {
    const Kill& step = schedule[k];
    // A line cut short, as a kill in the middle of a write would leave it (a line is one write(2), so the
    // kills themselves hardly ever do): the next resumes must drop it, even when killed in their rewrite.
    if (k % 9 == 4 && before.size() < reference.size() && std::filesystem::exists(killed / "trials.jsonl") &&
        state_of(killed / "trials.jsonl").fragment.empty()) {
      const std::string line = state_of(whole / "trials.jsonl").complete.at(k % reference.size());
      std::ofstream(killed / "trials.jsonl", std::ios::app) << line.substr(0, line.size() / 2);
      history += "  (a cut line appended)\n";
    }
    const auto err_file = logs / ("kill" + std::to_string(k) + ".err");
    const bool tmp_before = std::filesystem::exists(killed / "trials.jsonl.tmp");
    const Child child = spawn_cli(arguments(killed, k > 0), err_file);
    ASSERT_GE(child.pid, 0) << "cannot start " << AIPPMS_CLI_PATH;
    const int status = run_until_killed(child, step, killed / "trials.jsonl", size_of(killed / "trials.jsonl"));
    const double at_ms = Milliseconds(Clock::now() - child.started).count();
    const bool was_killed = killed_by_sigkill(status);
    const std::string context = "kill " + std::to_string(k) + " of " + std::to_string(schedule.size()) + " (" +
                                step.text() + "), landed at " + std::to_string(at_ms) +
                                " ms: " + describe_status(status) + "\nresults folder (kept): " + killed.string() +
                                "\nstderr of that process:\n" + read_file(err_file) + "\nearlier kills:\n" + history;
    ASSERT_NE(status, -1) << context;
    // A process that ended before its kill must have succeeded (a refused lock would be exit 2).
    ASSERT_TRUE(was_killed || (WIFEXITED(status) && WEXITSTATUS(status) == 0)) << context;
    // The lock of a killed process is free at once (flock); its stale pid only earns a note.
    ASSERT_EQ(read_file(err_file).find("is in use by process"), std::string::npos) << context;
    takeovers += read_file(err_file).find("taking over the lock of process") != std::string::npos;

    const FileState s = state_of(killed / "trials.jsonl");
    const auto temporaries = temporary_files(killed);
    const bool tmp_left = std::find(temporaries.begin(), temporaries.end(), "trials.jsonl.tmp") != temporaries.end();
    problems.clear();
    if (existed && !s.exists) problems.push_back("trials.jsonl is gone");
    const auto keys = check_lines(s, reference, problems);
    for (const auto& key : before)
      if (!keys.count(key)) problems.push_back("trial " + key + " was complete before this kill and is lost");
    ASSERT_TRUE(problems.empty()) << join(problems) << context;
    ASSERT_TRUE(was_killed || s.fragment.empty()) << "a run that ended left a cut line\n" << context;

    if (was_killed && s.complete.size() < reference.size() && keys.size() > before.size()) ++mid_run;
    ended_first += !was_killed;
    at_rewrite += step.kind == Kill::at_rewrite && tmp_left && !tmp_before;
    temporaries_seen += tmp_left;
    history += "  " + std::to_string(k) + ": " + std::to_string(at_ms) + " ms, " + describe_status(status) + ", " +
               std::to_string(keys.size()) + " trials" + (s.fragment.empty() ? "" : " + a cut line") +
               (tmp_left ? " + trials.jsonl.tmp" : "") + "\n";
    before = keys;
    existed = s.exists;
  }

  // Resume to the end: exactly the trials of the uninterrupted run, and no temporary file left behind.
  const auto last_err = logs / "last.err";
  ASSERT_EQ(run_to_end(arguments(killed, true), last_err), 0) << read_file(last_err) << "\nkills:\n" << history;
  problems.clear();
  const Outcomes resumed = outcomes_of(killed / "trials.jsonl", problems);
  ASSERT_TRUE(problems.empty()) << join(problems) << "kills:\n" << history;
  EXPECT_EQ(resumed.size(), reference.size());
  for (const auto& [key, outcome] : reference) {
    const auto it = resumed.find(key);
    if (it == resumed.end())
      ADD_FAILURE() << "trial " << key << " is missing after the last --resume";
    else
      EXPECT_EQ(it->second, outcome) << "trial " << key;
  }
  for (const auto& [key, outcome] : resumed) EXPECT_TRUE(reference.count(key)) << "extra trial " << key;
  EXPECT_EQ(temporary_files(killed), std::vector<std::string>{}) << "temporary files left in " << killed;
  EXPECT_NE(read_file(last_err).find("resuming: "), std::string::npos) << read_file(last_err);

  std::printf(
      "[ crash    ] experiment: %zu kills (%d mid-sweep with progress, %d ended before their kill, %d of %d "
      "aimed at the rewrite left trials.jsonl.tmp, %d left it in all, %d lock takeovers); whole run %.0f ms, empty "
      "resume %.0f ms\n",
      schedule.size(), mid_run, ended_first, at_rewrite, static_cast<int>(aimed_at_rewrite), temporaries_seen,
      takeovers, whole_ms, resume_ms);
  if (!HasFailure()) {
    std::filesystem::remove_all(whole);
    std::filesystem::remove_all(killed);
    std::filesystem::remove_all(logs);
  }
  if (HasFailure() || std::getenv("AIPPMS_CRASH_TEST_VERBOSE")) std::printf("kills:\n%s", history.c_str());
}

TEST(CrashSafety, RunKilledAtRandomMomentsLeavesOnlyFinishedTrialsAndACutLastLine) {
  const auto whole = fresh_dir("run_whole"), logs = fresh_dir("run_logs");
  std::filesystem::create_directories(logs);
  std::vector<std::string> base;
  std::istringstream words(
      "run --problem rover --belief gp --solver mcts_dpw --set size=5 --set budget=14 "
      "--set iterations=20 --trials 20 --seed 3 --jobs 2 --out");
  for (std::string w; words >> w;) base.push_back(w);
  auto arguments = [&](const std::filesystem::path& out) {
    auto a = base;
    a.push_back(out.string());
    return a;
  };
  double whole_ms = 0.0;
  ASSERT_EQ(run_to_end(arguments(whole), logs / "whole.err", &whole_ms), 0) << read_file(logs / "whole.err");
  std::vector<std::string> problems;
  const Outcomes reference = outcomes_of(whole / "trials.jsonl", problems);
  ASSERT_TRUE(problems.empty()) << join(problems);
  ASSERT_EQ(reference.size(), 20u);

  // A fixed seed: two kills in the first milliseconds, two once the file has grown by a random number
  // of lines (so they land among the appends whatever the load), two anywhere in a whole run.
  const double line_bytes = static_cast<double>(size_of(whole / "trials.jsonl")) / reference.size();
  std::mt19937 rng(31);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  std::vector<Kill> schedule;
  for (int k = 0; k < 6; ++k) {
    if (k < 2)
      schedule.push_back({Kill::after_delay, uniform(0.0, 20.0)});
    else if (k < 4)
      schedule.push_back(
          {Kill::after_growth, uniform(0.0, 5.0), static_cast<std::uintmax_t>(uniform(0.2, 12.0) * line_bytes)});
    else
      schedule.push_back({Kill::after_delay, uniform(0.0, whole_ms)});
  }
  std::vector<std::filesystem::path> dirs;
  int with_lines = 0, with_fragment = 0;
  for (std::size_t k = 0; k < schedule.size(); ++k) {
    const auto dir = fresh_dir("run_killed" + std::to_string(k));
    dirs.push_back(dir);
    const auto err_file = logs / ("kill" + std::to_string(k) + ".err");
    const Child child = spawn_cli(arguments(dir), err_file);
    ASSERT_GE(child.pid, 0) << "cannot start " << AIPPMS_CLI_PATH;
    const int status = run_until_killed(child, schedule[k], dir / "trials.jsonl", 0);
    const double at_ms = Milliseconds(Clock::now() - child.started).count();
    const std::string context = "kill " + std::to_string(k) + " (" + schedule[k].text() + ") landed at " +
                                std::to_string(at_ms) + " ms: " + describe_status(status) +
                                "; folder (kept): " + dir.string() + "\nstderr:\n" + read_file(err_file);
    ASSERT_NE(status, -1) << context;
    ASSERT_TRUE(killed_by_sigkill(status) || (WIFEXITED(status) && WEXITSTATUS(status) == 0)) << context;
    const FileState s = state_of(dir / "trials.jsonl");
    problems.clear();
    check_lines(s, reference, problems);
    ASSERT_TRUE(problems.empty()) << join(problems) << context;
    with_lines += !s.complete.empty();
    with_fragment += !s.fragment.empty();
  }
  // The folder of a killed run is usable again: the next process takes over the lock at once (and then
  // refuses, without --fresh, to overwrite the killed run's trials).
  const auto again_err = logs / "again.err";
  const auto with_file = std::find_if(dirs.rbegin(), dirs.rend(),
                                      [](const auto& d) { return std::filesystem::exists(d / "trials.jsonl"); });
  if (with_file != dirs.rend()) {
    EXPECT_EQ(run_to_end(arguments(*with_file), again_err), 2) << read_file(again_err);
    EXPECT_NE(read_file(again_err).find("holds the results of an earlier run"), std::string::npos)
        << read_file(again_err);
  }

  std::printf("[ crash    ] run: %zu kills (%d left finished lines, %d a cut last line); whole run %.0f ms\n",
              schedule.size(), with_lines, with_fragment, whole_ms);
  if (!HasFailure()) {
    std::filesystem::remove_all(whole);
    std::filesystem::remove_all(logs);
    for (const auto& d : dirs) std::filesystem::remove_all(d);
  }
}

}  // namespace
}  // namespace aippms::test
