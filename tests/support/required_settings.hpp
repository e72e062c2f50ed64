#pragma once
// The settings without which a problem of the registry cannot be made (a required parameter), so that
// registry-driven tests can make every problem: pomdp_file reads a model file.
#include <string>
#include <vector>

namespace aippms::test {

// Bare `key=value` texts.
inline std::vector<std::string> required_settings(const std::string& problem) {
  if (problem == "pomdp_file") return {"file=tiger"};
  return {};
}

// `texts` after the problem's required settings (qualified by the problem's name), which they may override.
inline std::vector<std::string> with_required_settings(const std::string& problem, const std::vector<std::string>& texts) {
  std::vector<std::string> out;
  for (const auto& t : required_settings(problem)) out.push_back(problem + "." + t);
  out.insert(out.end(), texts.begin(), texts.end());
  return out;
}

}  // namespace aippms::test
