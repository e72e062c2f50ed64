#pragma once
// Stopping a run early. A process-wide request, set by the CLI on SIGINT or SIGTERM (or by a watchdog),
// that long loops check: solvers once per planning iteration, the simulator before and after every plan.
// A trial that meets the request ends with status "interrupted" and is not a finished trial: it is
// neither written nor counted, and a later --resume runs it again.
#include "aippms/core/error.hpp"
#include "aippms/core/export.hpp"

namespace aippms {

// Asks every running trial to stop. Async-signal-safe: it only stores to lock-free atomics. `signal` is
// the signal that asked (0 for none), kept for the exit status.
AIPPMS_API void request_stop(int signal = 0) noexcept;
// Cheap enough to call once per planning iteration (one relaxed atomic load).
AIPPMS_API bool stop_requested() noexcept;
// The signal given to request_stop (0 if none, or if no stop was requested).
AIPPMS_API int stop_signal() noexcept;
// Forgets a request (tests; a process that goes on after an interrupted run).
AIPPMS_API void clear_stop() noexcept;

// Thrown out of a trial that met a stop request; run_trial turns it into status "interrupted".
class AIPPMS_API Interrupted : public Error {
 public:
  Interrupted() : Error("interrupted") {}
};

}  // namespace aippms
