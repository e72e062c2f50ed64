#include "progress.hpp"

#include <csignal>
#include <fmt/format.h>
#include <unistd.h>

#include "aippms/core/stop.hpp"

namespace aippms::cli {

ProgressDisplay::ProgressDisplay(std::string what) : what_(std::move(what)), terminal_(isatty(STDERR_FILENO) != 0) {}

void ProgressDisplay::update(const Progress& p) {
  const double rate = p.elapsed_seconds > 0 ? static_cast<double>(p.done) / p.elapsed_seconds : 0.0;
  const double left = rate > 0 ? static_cast<double>(p.total - p.done) / rate : 0.0;
  if (terminal_) {
    const int width = 30;
    const int filled = p.total ? static_cast<int>(width * p.done / p.total) : width;
    fmt::print(stderr, "\r{} [{}{}] {}/{}  {:.1f}/s  {:.0f}s left ", what_, std::string(filled, '#'),
               std::string(width - filled, '.'), p.done, p.total, rate, left);
    drawn_ = true;
  } else if (p.done == p.total || p.done >= last_plain_ + std::max<std::size_t>(1, p.total / 10)) {
    fmt::print(stderr, "{}: {}/{} done, {:.1f}/s, {:.0f}s left\n", what_, p.done, p.total, rate, left);
    last_plain_ = p.done;
  }
}

void ProgressDisplay::finish() {
  if (terminal_ && drawn_) fmt::print(stderr, "\n");
}

namespace {
extern "C" void on_stop_signal(int signal) {
  aippms::request_stop(signal);
  // A second signal of the same kind ends the process at once, as it would without this handler.
  std::signal(signal, SIG_DFL);
}
}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

int interrupted_exit_status() {
  const int signal = aippms::stop_signal();
  return 128 + (signal != 0 ? signal : SIGINT);
}

}  // namespace aippms::cli
