#pragma once
// The page of `aippms view` (view_command.cpp): HTML with its own styles and script, the folder's data inline.
#include <nlohmann/json.hpp>
#include <string>

namespace aippms::cli {

// The report page for `data` ({"folder", "table"?, "summary"?, "trials": [...], "maps": [...], "cut_lines"}).
std::string report_page(const nlohmann::json& data);

}  // namespace aippms::cli
