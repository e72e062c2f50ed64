#pragma once
// The progress display on stderr: a bar redrawn in place on a terminal, a plain line otherwise.
#include "aippms/runner.hpp"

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

// Ctrl-C: the first one asks the run to stop after the trials in flight (finished trials are already on
// disk); a second one kills the process as usual.
const std::atomic<bool>& install_interrupt_handler();

}  // namespace aippms::cli
