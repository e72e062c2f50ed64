#pragma once
// The aippms CLI as a child process that a test can signal, wait for with a deadline and kill: for the
// tests of interrupts and crash safety, which must never wait without a bound.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <filesystem>
#include <optional>
#include <spawn.h>
#include <string>
#include <thread>
#include <vector>

#include "support/command.hpp"

extern char** environ;

namespace aippms::test {

using Clock = std::chrono::steady_clock;

// "exit N", "signal N" or "not reaped" (-1) for a wait status.
inline std::string describe_status(int status) {
  if (status == -1) return "not reaped";
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

// The exit code of a wait status, or minus the signal that ended it.
inline int exit_code_of(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status); }

inline bool killed_by_sigkill(int status) { return status != -1 && WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL; }

class CliProcess {
 public:
  // Starts the CLI with `arguments`; stdin from /dev/null, stdout and stderr to the files given (an empty
  // path: /dev/null). started() says whether it could be started.
  CliProcess(const std::vector<std::string>& arguments, const std::filesystem::path& out_file,
             const std::filesystem::path& err_file) {
    std::vector<std::string> words{AIPPMS_CLI_PATH};
    words.insert(words.end(), arguments.begin(), arguments.end());
    std::vector<char*> argv;
    for (auto& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    const std::string out = out_file.empty() ? "/dev/null" : out_file.string();
    const std::string err = err_file.empty() ? "/dev/null" : err_file.string();
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    started_at_ = Clock::now();
    if (::posix_spawn(&pid_, AIPPMS_CLI_PATH, &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  // The same, with stdout and stderr in `output_dir` (created), read back by out() and err().
  CliProcess(const std::vector<std::string>& arguments, const std::filesystem::path& output_dir)
      : CliProcess(arguments, make_folder(output_dir) / "stdout", output_dir / "stderr") {
    output_dir_ = output_dir;
  }
  CliProcess(const CliProcess&) = delete;
  CliProcess& operator=(const CliProcess&) = delete;
  // A test that fails half-way leaves no process behind.
  ~CliProcess() {
    if (pid_ > 0 && !status_) kill_and_reap(std::chrono::seconds(60));
  }

  bool started() const { return pid_ > 0; }
  Clock::time_point started_at() const { return started_at_; }
  void signal(int number) const {
    if (pid_ > 0 && !status_) ::kill(pid_, number);
  }

  // The wait status once the process has ended, or nothing if it still runs at `deadline` (-1 if it
  // cannot be waited for).
  std::optional<int> wait_until(Clock::time_point deadline) {
    if (status_ || pid_ <= 0) return pid_ <= 0 ? std::optional<int>(-1) : status_;
    for (;;) {
      int status = 0;
      const pid_t r = ::wait4(pid_, &status, WNOHANG, &usage_);
      if (r == pid_) return status_ = status;
      if (r < 0 && errno != EINTR) return status_ = -1;
      if (Clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  std::optional<int> wait_for(Clock::duration limit) { return wait_until(Clock::now() + limit); }

  // SIGKILL and reap within `limit` (a process in an fsync still dies within it): the wait status, or
  // -1 if it could not be reaped.
  int kill_and_reap(Clock::duration limit) {
    signal(SIGKILL);
    const auto status = wait_for(limit);
    return status ? *status : -1;
  }

  std::string out() const { return read_file(output_dir_ / "stdout"); }
  std::string err() const { return read_file(output_dir_ / "stderr"); }

  // Peak resident memory of the ended process (getrusage of the child), in kB.
  long peak_rss_kb() const { return usage_.ru_maxrss; }

 private:
  static std::filesystem::path make_folder(const std::filesystem::path& dir) {
    std::filesystem::create_directories(dir);
    return dir;
  }

  std::filesystem::path output_dir_;
  pid_t pid_ = -1;
  Clock::time_point started_at_;
  std::optional<int> status_;
  rusage usage_{};
};

}  // namespace aippms::test
