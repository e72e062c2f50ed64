// `aippms run`.
#include "aippms/error.hpp"
#include "cli.hpp"

namespace aippms::cli {

int run_command(const std::vector<std::string>&) {
  throw UsageError("run: not available yet");
}

}  // namespace aippms::cli
