#pragma once
// The progress display on stderr: a bar redrawn in place on a terminal, a plain line otherwise.
#include "aippms/host/runner.hpp"

namespace aippms::cli {

class ProgressDisplay {
 public:
  explicit ProgressDisplay(std::string what);
  void update(const Progress& progress);
  void finish();

 private:
  std::string what_;
  bool terminal_;
  std::size_t last_plain_ = 0;
  bool drawn_ = false;
};

// SIGINT (Ctrl-C) or SIGTERM (a scheduler's time limit, `timeout`, systemd): the first one asks the run to
// stop (stop.hpp): trials in flight end at their next planning iteration and are dropped, finished
// trials are already on disk. A second signal of the same kind ends the process at once.
void install_interrupt_handler();
// The exit status of a run that a signal stopped: 128 + the signal's number (130 SIGINT, 143 SIGTERM).
int interrupted_exit_status();

}  // namespace aippms::cli
