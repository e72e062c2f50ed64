#include "aippms/host/results_folder.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <system_error>
#include <unistd.h>

#include "aippms/core/error.hpp"

namespace aippms {

void create_results_folder(const std::filesystem::path& out) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw UsageError(fmt::format("--out '{}': cannot create the folder ({})", out.string(), ec.message()));
}

std::filesystem::path take_new_results_folder(const std::filesystem::path& parent, const std::string& stem) {
  create_results_folder(parent);
  for (int attempt = 1;; ++attempt) {
    const std::filesystem::path folder = parent / (attempt == 1 ? stem : fmt::format("{}-{}", stem, attempt));
    std::error_code ec;
    // create_directory is mkdir(2): exactly one process gets `true` for a name.
    if (std::filesystem::create_directory(folder, ec)) return folder;
    if (ec) throw UsageError(fmt::format("cannot create the results folder '{}' ({})", folder.string(), ec.message()));
    if (attempt == 100000)
      throw UsageError(fmt::format("'{}' holds {} folders named {}-N: choose --out", parent.string(), attempt, stem));
  }
}

void check_new_trials_file(const std::filesystem::path& trials_file, bool fresh) {
  if (std::filesystem::is_directory(trials_file))
    throw UsageError(fmt::format("{} is a folder, not a results file: choose another --out", trials_file.string()));
  if (std::filesystem::exists(trials_file) && !fresh)
    throw UsageError(fmt::format("{} holds the results of an earlier run: choose another --out, or add --fresh to "
                                 "replace them", trials_file.string()));
}

ResultsLock::ResultsLock(const std::filesystem::path& dir, const std::string& lock_name, const std::string& what) {
  const std::filesystem::path file = dir / lock_name;
  const std::string held = what.empty() ? dir.string() : what;
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw UsageError(fmt::format("cannot lock '{}': {}", file.string(), std::strerror(errno)));
  char text[32] = {0};
  const ssize_t got = ::pread(fd_, text, sizeof text - 1, 0);
  const long holder = got > 0 ? std::strtol(text, nullptr, 10) : 0;
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    throw UsageError(fmt::format("'{}' is in use by process {} (another aippms run or experiment); wait for it or "
                                 "choose another --out", held, holder > 0 ? std::to_string(holder) : "?"));
  }
  // flock dies with its holder; a pid still in the file is a process that ended without cleaning up.
  if (holder > 0 && holder != ::getpid())
    fmt::print(stderr, "aippms: taking over the lock of process {} in '{}', which is no longer running\n", holder,
               held);
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size()))
    throw UsageError(fmt::format("cannot write '{}': {}", file.string(), std::strerror(errno)));
}

ResultsLock::~ResultsLock() {
  if (fd_ < 0) return;
  // Empty the file before letting go, so that the next holder sees no stale pid.
  [[maybe_unused]] const int truncated = ::ftruncate(fd_, 0);
  ::flock(fd_, LOCK_UN);
  ::close(fd_);
}

}  // namespace aippms
