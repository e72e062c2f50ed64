// libFuzzer target: the line protocol of `aippms serve` and `aippms world` (aippms::ProtocolServer). The
// input is split on '\n' into request lines (an empty one included), each handed to ProtocolServer::handle
// as the transport hands it a line, on two servers made fresh for every input:
//
//   plain     a registry without plugins, the CLI's limits, default role planner: every create is refused
//             (usage), so the input exercises the parser, the nesting check, field validation, the
//             dispatch and every error path; only "sessions" may succeed;
//   plugins   a registry of a few in-tree plugins (tiger and rover, their beliefs, solvers and rollouts,
//             from the build's plugin folder), small limits (3 sessions, 16 levels, 20 belief samples), so
//             that create, act, observe (observation_text.cpp: tiger's observations and the rover's field
//             readings), belief, step, finish, reset and close run on real sessions and worlds. Only
//             requests whose planning stays cheap reach it: a create naming other components, or with a
//             setting holding a number above 12 (iterations, particles, grid size...), goes to the plain
//             server only (cheap_create below).
//
// Expected outcome of a bad request: a response {"ok": false, "error": {"code", "message"}}. Findings: a
// crash, a sanitizer report, an exception escaping handle() (it promises never to throw), a response that
// is not one line of JSON object with a boolean "ok" (and string "error.code" / "error.message" when ok
// is false, "op" the request's op when true), a request's "id" not echoed, the error code "error" (the
// server's catch-all for an exception that is neither a refusal, a UsageError nor a PluginError: a
// request that got past validation and broke something), a refusal as too_deep of a shallow request or as
// bad_json of valid JSON, a create that succeeds without plugins, or more sessions open than the limit.
// See README.md here.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "aippms/host/protocol.hpp"
#include "aippms/host/registry.hpp"
#include "fuzz_support.hpp"

#ifndef AIPPMS_FUZZ_PLUGIN_DIR
#error "AIPPMS_FUZZ_PLUGIN_DIR: the build's plugin folder (tests/fuzz/CMakeLists.txt)"
#endif

namespace {

using aippms::fuzz::finding;
using nlohmann::json;

// The plugins server's registry: these plugins of the build, and only these (a registry of the whole
// folder would pick its defaults, and accept names, among whatever else happens to be built there).
// Also the components a create may name to reach it (an empty name or none: the defaults, all in here).
const char* const plugin_files[] = {"tiger", "rover", "particles", "gp", "discrete", "pomcp", "mcts_dpw",
                                    "raster", "random", "preferred", "gcb"};
const char* const cheap_problems[] = {"tiger", "rover"};
const char* const cheap_beliefs[] = {"particles", "gp", "discrete"};
const char* const cheap_solvers[] = {"pomcp", "mcts_dpw", "raster"};
// A setting of the plugins server holds no number above this in magnitude: tree queries, iterations,
// depths, particles, horizons, grid sizes and budgets this small keep a create, an act or an observe to
// milliseconds.
constexpr double max_setting_number = 12;

// AIPPMS_FUZZ_ECHO=1: print every request and response (to see what a finding's input does).
bool echo = false;

aippms::Registry plain_registry;  // no plugins
aippms::Registry plugin_registry;

aippms::ProtocolLimits plugin_limits() {
  aippms::ProtocolLimits limits;
  limits.max_sessions = 3;
  limits.max_depth = 16;
  limits.max_samples = 20;
  return limits;
}

// Scans a private folder of links to the plugins above (Registry::scan takes folders), then removes it:
// the libraries stay loaded.
void load_plugins() {
  namespace fs = std::filesystem;
  std::string name = (fs::temp_directory_path() / "aippms-fuzz-plugins-XXXXXX").string();
  if (!mkdtemp(name.data())) finding(std::string("harness: no scratch folder: ") + std::strerror(errno));
  const fs::path folder = name;
  for (const char* plugin : plugin_files) {
    const fs::path file = fs::path(AIPPMS_FUZZ_PLUGIN_DIR) / (std::string("libaippms_") + plugin + ".so");
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
      finding("harness: plugin " + file.string() + " is missing (build the fuzz_protocol target, which depends on it)");
    fs::create_symlink(file, folder / file.filename(), ec);
    if (ec) finding("harness: cannot link " + file.string() + ": " + ec.message());
  }
  plugin_registry.scan({folder});
  std::error_code ec;
  fs::remove_all(folder, ec);
  for (const auto& d : plugin_registry.diagnostics()) finding("harness: plugin registry: " + d.line());
  if (plugin_registry.plugins().size() != std::size(plugin_files)) finding("harness: not every plugin loaded");
}

template <std::size_t N>
bool listed(const char* const (&names)[N], const std::string& name) {
  for (const char* n : names)
    if (name == n) return true;
  return false;
}

// Every number written in `text` (read from each digit as strtod reads it: 1e9 and 0x1p40 included) is
// at most max_setting_number in magnitude.
bool small_numbers(std::string_view text) {
  const std::string copy(text);  // NUL-terminated for strtod (a NUL inside ends one number, not the scan)
  for (std::size_t i = 0; i < copy.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(copy[i]))) continue;
    const double v = std::strtod(copy.c_str() + i, nullptr);
    if (!(std::fabs(v) <= max_setting_number)) return false;
  }
  return true;
}

// Whether the component field names one of `names` or the default; a field of another type is refused by
// the server before anything runs, so it is cheap too.
template <std::size_t N>
bool cheap_component(const json& request, const char* key, const char* const (&names)[N]) {
  const auto it = request.find(key);
  if (it == request.end() || !it->is_string()) return true;
  const std::string& name = it->get_ref<const std::string&>();
  return name.empty() || listed(names, name);
}

// Whether the plugins server may take this request: anything but a create is bounded by the session's
// settings (and the server's limits); a create only with cheap components and small settings.
bool cheap_request(const json* request) {
  if (!request || !request->is_object()) return true;
  const auto op = request->find("op");
  if (op == request->end() || *op != "create") return true;
  if (!cheap_component(*request, "problem", cheap_problems) || !cheap_component(*request, "belief", cheap_beliefs) ||
      !cheap_component(*request, "solver", cheap_solvers))
    return false;
  const auto settings = request->find("settings");
  if (settings == request->end()) return true;
  if (settings->is_object()) {
    for (const auto& [key, value] : settings->items())
      if (!small_numbers(key) || !small_numbers(value.is_string() ? value.get_ref<const std::string&>() : value.dump()))
        return false;
  } else if (settings->is_array()) {
    for (const json& item : *settings)
      if (item.is_string() && !small_numbers(item.get_ref<const std::string&>())) return false;
  }
  return true;
}

// An upper bound of the line's nesting (every bracket, in strings too).
std::size_t brackets(std::string_view line) {
  std::size_t n = 0;
  for (const char c : line) n += c == '[' || c == '{';
  return n;
}

struct Server {
  const char* name;
  bool plugins;
  aippms::ProtocolLimits limits;
  aippms::ProtocolServer server;
  Server(const char* n, const aippms::Registry& registry, aippms::ProtocolLimits l)
      : name(n), plugins(!registry.plugins().empty()), limits(l), server(registry, "planner", l) {}
};

// A line as the report shows it: control bytes and backslashes escaped, long lines cut.
std::string shown(std::string_view text) {
  std::string out;
  for (const char c : text.substr(0, 300)) {
    if (c == '\\') {
      out += "\\\\";
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", static_cast<unsigned char>(c));
      out += hex;
    } else {
      out += c;
    }
  }
  return text.size() > 300 ? out + "... (" + std::to_string(text.size()) + " bytes)" : out;
}

// One request line through `s`, and what its response must be. `request`: the line as JSON (null: not
// valid JSON).
void serve(Server& s, std::string_view line, const json* request) {
  const bool valid_json = request != nullptr;
  std::string response;
  try {
    response = s.server.handle(line);
  } catch (...) {
    finding(std::string(s.name) + ": handle threw " + aippms::fuzz::current_exception_type() + " for '" +
            shown(line) + "'");
  }
  if (echo) std::fprintf(stderr, "%s <- %s\n%s -> %s\n", s.name, shown(line).c_str(), s.name, shown(response).c_str());
  const auto what = [&](const std::string& problem) {
    return std::string(s.name) + ": " + problem + "\n  request:  " + shown(line) + "\n  response: " + shown(response);
  };
  if (response.find_first_of("\n\r") != std::string::npos) finding(what("the response is not one line"));
  const json r = json::parse(response, nullptr, false);
  if (r.is_discarded() || !r.is_object()) finding(what("the response is not a JSON object"));
  const auto ok = r.find("ok");
  if (ok == r.end() || !ok->is_boolean()) finding(what("the response has no boolean \"ok\""));
  std::string code;
  if (!ok->get<bool>()) {
    const auto error = r.find("error");
    if (error == r.end() || !error->is_object()) finding(what("a refusal without an \"error\" object"));
    const auto c = error->find("code"), m = error->find("message");
    if (c == error->end() || !c->is_string() || c->get_ref<const std::string&>().empty())
      finding(what("a refusal without a string \"error.code\""));
    if (m == error->end() || !m->is_string()) finding(what("a refusal without a string \"error.message\""));
    code = c->get<std::string>();
    if (code == "error") finding(what("an unexpected exception inside the server (code \"error\")"));
  }
  if (brackets(line) <= static_cast<std::size_t>(s.limits.max_depth)) {
    if (code == "too_deep") finding(what("refused as too deep, but it nests at most " +
                                         std::to_string(brackets(line)) + " levels"));
    if (valid_json && code == "bad_json") finding(what("valid JSON refused as bad_json"));
    if (!valid_json && ok->get<bool>()) finding(what("invalid JSON accepted"));
  }
  if (request && request->is_object()) {
    // The request's "id" comes back as it was (after the same round trip through JSON text), unless the
    // request was too deep to read.
    const auto id = request->find("id");
    if (id != request->end() && !id->is_null() && code != "too_deep") {
      const json expected = json::parse(id->dump(-1, ' ', false, json::error_handler_t::replace), nullptr, false);
      const auto echoed = r.find("id");
      if (echoed == r.end() || *echoed != expected) finding(what("the request's \"id\" is not echoed"));
    }
    const auto op = request->find("op"), echoed = r.find("op");
    if (ok->get<bool>() && (op == request->end() || echoed == r.end() || *echoed != *op))
      finding(what("an accepted request whose response does not name its op"));
  }
  if (!s.plugins && ok->get<bool>() && (!request || !request->is_object() || request->value("op", json()) != "sessions"))
    finding(what("accepted without plugins (only \"sessions\" can succeed there)"));
  const std::size_t open = s.server.open_sessions();
  if (open > (s.plugins ? s.limits.max_sessions : 0))
    finding(what(std::to_string(open) + " sessions open, more than " + (s.plugins ? "the limit" : "none without plugins")));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* e = std::getenv("AIPPMS_FUZZ_ECHO");
  echo = e && std::string_view(e) == "1";
  load_plugins();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  Server plain("plain", plain_registry, aippms::ProtocolLimits{});
  Server plugins("plugins", plugin_registry, plugin_limits());
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = std::min(input.find('\n', start), input.size());
    const std::string_view line = input.substr(start, end - start);
    // The harness's own reading of the line, for the checks and the choice of servers (nlohmann's parser
    // and destructor do not recurse, and an input is at most -max_len bytes deep).
    const json parsed = json::parse(line, nullptr, false);
    const json* request = parsed.is_discarded() ? nullptr : &parsed;
    serve(plain, line, request);
    if (cheap_request(request)) serve(plugins, line, request);
    if (end == input.size()) break;
    start = end + 1;
  }
  return 0;
}
