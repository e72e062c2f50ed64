#include "aippms/core/stop.hpp"

#include <atomic>

namespace aippms {

namespace {
std::atomic<bool> requested{false};
std::atomic<int> requesting_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "request_stop runs in a signal handler");
}  // namespace

void request_stop(int signal) noexcept {
  if (signal != 0) requesting_signal.store(signal);
  requested.store(true);
}

bool stop_requested() noexcept { return requested.load(std::memory_order_relaxed); }

int stop_signal() noexcept { return requested.load() ? requesting_signal.load() : 0; }

void clear_stop() noexcept {
  requested.store(false);
  requesting_signal.store(0);
}

}  // namespace aippms
