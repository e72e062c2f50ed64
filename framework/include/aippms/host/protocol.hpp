#pragma once
// The line protocol of `aippms serve` and `aippms world`: one JSON object per line in, one per line out.
// A server holds many sessions, each with its own id: planners (a Session: act, observe, belief) and
// worlds (a SimulatedWorld: step, finish). Every request gets exactly one response line; a bad request
// gets {"ok": false, "error": {"code", "message"}} and the server goes on. Messages and error codes:
// docs/in_the_loop.md.
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include "aippms/host/registry.hpp"

namespace aippms {

struct ProtocolLimits {
  std::size_t max_sessions = 1000;  // open sessions at once (a create beyond: too_many_sessions)
  int max_depth = 64;               // nesting of brackets in a request (deeper: too_deep)
  int max_samples = 1000;           // belief samples in one response
};

class AIPPMS_API ProtocolServer {
 public:
  // `default_role`: the role of a create that names none ("planner" for `aippms serve`, "world" for
  // `aippms world`). `registry` must outlive the server.
  ProtocolServer(const Registry& registry, std::string default_role = "planner", ProtocolLimits limits = {});
  ~ProtocolServer();
  ProtocolServer(const ProtocolServer&) = delete;
  ProtocolServer& operator=(const ProtocolServer&) = delete;

  // One request line (without its newline) in, its response line (without newline) out. Never throws.
  // Thread-safe: connections may call it at once; the requests of one session are served one at a time.
  std::string handle(std::string_view line);
  std::size_t open_sessions() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// The error response for a line the transport could not read whole (longer than its limit).
AIPPMS_API std::string protocol_error_line(const std::string& code, const std::string& message);

}  // namespace aippms
