#pragma once
// One error hierarchy. Library code throws; only the CLI turns an error into a message and an exit code.
#include <stdexcept>
#include <string>

#include "aippms/core/export.hpp"

namespace aippms {

// Base of every error the core reports.
class AIPPMS_API Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The user asked for something impossible: unknown name, bad parameter, bad file. The CLI exits with 2.
class AIPPMS_API UsageError : public Error {
 public:
  using Error::Error;
};

// A plugin failed: it could not be loaded, or it threw. The message names the plugin.
class AIPPMS_API PluginError : public Error {
 public:
  using Error::Error;
};

}  // namespace aippms
