#pragma once
// Scratch files for tests that hand a file to the code under test (an experiment file, say).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

namespace aippms::test {

// A file in the temporary folder holding `text`, removed when the process exits. Named after the running
// test and the process as well as `name`: ctest runs the tests of one file in parallel, and two of them
// writing one scratch file would read each other's text.
inline std::filesystem::path write_scratch_file(const std::string& name, const std::string& text) {
  struct Written {
    std::vector<std::filesystem::path> paths;
    ~Written() {
      std::error_code ignored;
      for (const auto& path : paths) std::filesystem::remove(path, ignored);
    }
  };
  static Written written;
  const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const auto path = std::filesystem::temp_directory_path() / (test + "-" + std::to_string(::getpid()) + "-" + name);
  std::ofstream(path) << text;
  written.paths.push_back(path);
  return path;
}

}  // namespace aippms::test
