#pragma once
// Runs the aippms CLI as a user would, capturing stdout, stderr and the exit code.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace aippms::test {

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `arguments` is appended to the program's path as shell words (the tests quote what needs quoting);
// `shell_prefix`, if given, is put before the path inside a bash -c (limits, environment).
inline CommandResult run_program(const std::string& program, const std::string& arguments,
                                 const std::string& shell_prefix = "") {
  static int counter = 0;
  const auto base = std::filesystem::temp_directory_path() /
                    ("aippms_cli_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  const std::string cli = program + " " + arguments;
  const std::string command = (shell_prefix.empty() ? cli : "bash -c '" + shell_prefix + " " + cli + "'") + " >" +
                              base.string() + ".out 2>" + base.string() + ".err";
  const int status = std::system(command.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(base.string() + ".out");
  r.err = read_file(base.string() + ".err");
  std::filesystem::remove(base.string() + ".out");
  std::filesystem::remove(base.string() + ".err");
  return r;
}

// The aippms CLI.
inline CommandResult run_cli(const std::string& arguments, const std::string& shell_prefix = "") {
  return run_program(AIPPMS_CLI_PATH, arguments, shell_prefix);
}

// A fresh (removed, not created) folder under the temporary folder, named for the test file and this process.
inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("aippms_" + prefix + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

inline int line_count(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

// Each of `pieces` occurs in `text` (a command's output); a failure names the piece and shows the text.
inline void expect_contains(const std::string& text, std::initializer_list<std::string> pieces) {
  for (const std::string& piece : pieces) EXPECT_NE(text.find(piece), std::string::npos) << piece << " in:\n" << text;
}

// The command failed with `exit_code` and said why in one line of stderr, which holds `message`: how
// every CLI error is reported.
inline void expect_one_line_error(const CommandResult& r, int exit_code, const std::string& message) {
  EXPECT_EQ(r.exit_code, exit_code) << r.err;
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
}

}  // namespace aippms::test
