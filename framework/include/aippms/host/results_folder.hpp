#pragma once
// A results folder as a run writes it (`aippms run`, `aippms experiment`, the Python package's run): the
// folder made, its trials file checked, and the lock that keeps a second process out of it.
#include <filesystem>
#include <string>

#include "aippms/core/export.hpp"

namespace aippms {

// Creates `out` (and its parents) if missing; UsageError "--out 'DIR': cannot create the folder (why)".
AIPPMS_API void create_results_folder(const std::filesystem::path& out);
// Takes a folder no run has taken: creates `parent`/`stem` atomically (mkdir, which fails when the folder
// exists), else `stem`-2, `stem`-3, ...; returns the one it created. Two runs started in the same second
// (or at once) get different folders, and neither finds the other's trials in its own.
AIPPMS_API std::filesystem::path take_new_results_folder(const std::filesystem::path& parent, const std::string& stem);
// Refuses (UsageError) a trials file that is a folder, or that holds an earlier run's trials unless
// `fresh` (the caller then replaces it).
AIPPMS_API void check_new_trials_file(const std::filesystem::path& trials_file, bool fresh);

// Holds DIR/.aippms.lock (flock) while a run or experiment writes DIR, so that a second process on
// the same folder is refused with one line naming the holder's pid. The lock dies with its process; a
// lock file left by a dead process is taken over with a note on stderr.
// A shard (--shard I/N) holds its own lock file instead, so that the shards of one folder run at once:
// `lock_name` is then .aippms.shard-I-of-N.lock and `what` the shard's results file.
class AIPPMS_API ResultsLock {
 public:
  explicit ResultsLock(const std::filesystem::path& dir, const std::string& lock_name = ".aippms.lock",
                       const std::string& what = "");
  ~ResultsLock();
  ResultsLock(const ResultsLock&) = delete;
  ResultsLock& operator=(const ResultsLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace aippms
