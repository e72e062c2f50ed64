#pragma once
// Shared by the fuzz targets: what counts as a finding. Bad input must end in aippms::Error (UsageError
// for a user's mistake); any other exception escaping is a finding, reported with its type, then abort()
// so that libFuzzer saves the input (as it does for a crash or a sanitizer report).
#include <cstdio>
#include <cstdlib>
#include <cxxabi.h>
#include <exception>
#include <string>
#include <typeinfo>

#include "aippms/core/error.hpp"

namespace aippms::fuzz {

[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "\n==aippms-fuzz== FINDING: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

inline std::string current_exception_type() {
  const std::type_info* type = abi::__cxa_current_exception_type();
  if (!type) return "?";
  int status = 0;
  char* name = abi::__cxa_demangle(type->name(), nullptr, nullptr, &status);
  std::string out = status == 0 && name ? name : type->name();
  std::free(name);
  return out;
}

// Runs `work`; an aippms::Error is the expected outcome of bad input, anything else is a finding.
template <class Work>
void expect_only_aippms_errors(const char* where, Work&& work) {
  try {
    work();
  } catch (const aippms::Error&) {
    // bad input, reported the way the CLI reports it
  } catch (const std::exception& e) {
    finding(std::string(where) + ": an exception other than aippms::Error escaped: " + current_exception_type() +
            ": " + e.what());
  } catch (...) {
    finding(std::string(where) + ": a non-std exception escaped: " + current_exception_type());
  }
}

}  // namespace aippms::fuzz
