#include "aippms/host/experiment.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <functional>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <toml++/toml.h>

#include "aippms/core/error.hpp"
#include "aippms/host/registry.hpp"
#include "aippms/run/simulator.hpp"

namespace aippms {

namespace {

struct Reader {
  std::string file;

  [[noreturn]] void fail(const toml::source_region& where, const std::string& what) const {
    throw UsageError(fmt::format("{}:{}: {}", file, where.begin.line, what));
  }
  int line(const toml::node& node) const { return static_cast<int>(node.source().begin.line); }

  void only_keys(const toml::table& table, std::initializer_list<const char*> allowed, const char* where) const {
    for (auto&& [key, value] : table) {
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key.str() == a; })) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(key.source(), fmt::format("unknown key '{}' in {} (allowed: {})", key.str(), where, list));
      }
    }
  }

  const toml::node& need(const toml::table& table, const char* key, const char* where) const {
    const toml::node* node = table.get(key);
    if (!node) fail(table.source(), fmt::format("{} needs '{}'", where, key));
    return *node;
  }

  // An integer in [lo, hi]: anything else (a float, a string, a value out of range) is refused with the
  // key and the range, before a narrowing cast could wrap it (4294967297 trials would become 1).
  std::int64_t integer(const toml::node& node, const char* key, std::int64_t lo, std::int64_t hi,
                       const std::string& range) const {
    const auto* i = node.as_integer();
    if (!i) fail(node.source(), fmt::format("'{}' must be an integer in {}", key, range));
    if (i->get() < lo || i->get() > hi)
      fail(node.source(), fmt::format("'{}' = {} is not allowed: expected an integer in {}", key, i->get(), range));
    return i->get();
  }

  std::string text(const toml::node& node, const char* key) const {
    if (!node.is_string()) fail(node.source(), fmt::format("'{}' must be a string", key));
    return std::string(*node.as_string());
  }

  ParamValue value(const toml::node& node, const std::string& key) const {
    if (auto* i = node.as_integer()) return std::int64_t{i->get()};
    if (auto* d = node.as_floating_point()) return d->get();
    if (auto* b = node.as_boolean()) return b->get();
    if (auto* s = node.as_string()) return s->get();
    fail(node.source(), fmt::format("'{}' must be a number, a bool or a string", key));
  }

  std::vector<Setting> settings(const toml::node& node, const char* where) const {
    const toml::table* table = node.as_table();
    if (!table) fail(node.source(), fmt::format("'{}' must be a table of key = value", where));
    std::vector<Setting> out;
    for (auto&& [key, value] : *table) {
      Setting s;
      std::string name(key.str());
      if (const auto dot = name.find('.'); dot != std::string::npos) {
        s.component = name.substr(0, dot);
        name = name.substr(dot + 1);
      }
      s.key = name;
      s.value = this->value(value, std::string(key.str()));
      s.from_text = false;
      s.origin = fmt::format("{}:{}", file, key.source().begin.line);
      out.push_back(std::move(s));
    }
    return out;
  }
};

}  // namespace

std::vector<std::vector<std::size_t>> Experiment::cells() const {
  std::vector<std::vector<std::size_t>> out{{}};
  for (const auto& axis : grid) {
    std::vector<std::vector<std::size_t>> next;
    for (const auto& prefix : out)
      for (std::size_t i = 0; i < axis.values.size(); ++i) {
        next.push_back(prefix);
        next.back().push_back(i);
      }
    out = std::move(next);
  }
  return out;
}

std::string Experiment::cell_text(const std::vector<std::size_t>& cell) const {
  std::string out;
  for (std::size_t a = 0; a < grid.size(); ++a)
    out += fmt::format("{}{}={}", a ? " " : "", grid[a].key, format_value(grid[a].values[cell[a]]));
  return out;
}

namespace {

// The column of the experiment's bound (`bound = "clairvoyant"`).
constexpr const char* bound_column_name = "bound (oracle)";
constexpr const char* instance_axis = "instance";

// Trials per (cell, configuration): each is a job held in memory until the run ends, so a count that
// fits in an int but not in memory (2^31 - 1) would end in std::bad_alloc rather than in a message.
constexpr std::int64_t max_trials = 1000000;

// Every trial the experiment plans (load_experiment keeps it within max_jobs; each term is at most
// max_trials x the configurations, far from overflowing).
std::int64_t planned_trials(const Experiment& x) {
  std::int64_t total = 0;
  for (const auto& cell : x.cells())
    total += static_cast<std::int64_t>(x.trials_of(cell)) * static_cast<std::int64_t>(x.configurations.size());
  return total;
}

// ... and in all, over the grid's cells and the configurations.
constexpr std::int64_t max_jobs = 10000000;
// A TOML integer is a signed 64-bit number, so a seed from a file stops at 2^63 - 1 (--seed takes [0, 2^64)).
const std::string seed_range = "[0, 9223372036854775807] (TOML integers are signed 64-bit)";

std::string range_text(std::int64_t lo, std::int64_t hi) { return fmt::format("[{}, {}]", lo, hi); }

// What a top-level key allows, for a number the TOML parser itself could not hold.
std::string allowed_for(const std::string& key) {
  if (key == "trials") return "; expected an integer in " + range_text(1, max_trials);
  if (key == "seed") return "; expected an integer in " + seed_range;
  return "";
}

// toml++ refuses a number past 64 bits ("'99999999999999999999' is not representable in 64 bits") with
// the line but not the key: the key is read back from the line, so the message can name it and its range.
std::optional<std::string> unrepresentable_number(const std::filesystem::path& path, const toml::parse_error& e) {
  const std::string_view what = e.description();
  const auto open = what.find('\'');
  const auto close = open == std::string_view::npos ? open : what.find('\'', open + 1);
  if (close == std::string_view::npos) return std::nullopt;
  const std::string number(what.substr(open + 1, close - open - 1));
  // A float past a double's range is "not representable" or, in some versions, "could not be interpreted".
  double ignored = 0;
  const bool float_overflow =
      std::from_chars(number.data(), number.data() + number.size(), ignored).ec == std::errc::result_out_of_range;
  if (what.find("is not representable in 64 bits") == std::string_view::npos && !float_overflow) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  std::string line;
  for (std::uint32_t n = 0; n < e.source().begin.line && std::getline(in, line);) ++n;
  // The key is the last word before the '=' that precedes the number (`seed = N`, `set = { budget = N }`).
  std::string key;
  const auto at = line.find(number);
  if (const auto equals = line.rfind('=', at == std::string::npos ? std::string::npos : at);
      equals != std::string::npos) {
    const auto last = line.find_last_not_of(" \t", equals == 0 ? 0 : equals - 1);
    if (last != std::string::npos && equals > 0) {
      auto first = last + 1;
      while (first > 0 && (std::isalnum(static_cast<unsigned char>(line[first - 1])) ||
                           std::string_view("_-.\"'").find(line[first - 1]) != std::string_view::npos))
        --first;
      key = line.substr(first, last + 1 - first);
      std::erase_if(key, [](char c) { return c == '"' || c == '\''; });
    }
  }
  const bool is_float = number.find_first_of(".eE") != std::string::npos && number.rfind("0x", 0) != 0;
  const std::string why = is_float ? "is beyond the range of a double (magnitudes from about 2.2e-308 to 1.8e308, or 0)"
                                   : "does not fit in a TOML integer (signed 64-bit: [-9223372036854775808, "
                                     "9223372036854775807])";
  return fmt::format("{}:{}: {}{} {}{}", path.string(), e.source().begin.line, key.empty() ? "" : "'" + key + "' = ",
                     number, why, allowed_for(key));
}

// The TOML parser recurses once per level of nesting (inline arrays and tables, dotted header keys), so a
// hostile file of thousands of levels would overflow its stack. Experiment files need a few levels: refuse
// more than max_nesting, with the line, before parsing.
constexpr int max_nesting = 32;

void check_nesting(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  int depth = 0, line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    char quote = 0;
    int dots = 0;
    const bool header = line.find_first_not_of(" \t") != std::string::npos && line[line.find_first_not_of(" \t")] == '[';
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quote) {
        if (c == '\\' && quote == '"') ++i;
        else if (c == quote) quote = 0;
        continue;
      }
      if (c == '#') break;
      if (c == '"' || c == '\'') quote = c;
      else if (c == '[' || c == '{') ++depth;
      else if (c == ']' || c == '}') depth = std::max(depth - 1, 0);
      else if (c == '.' && header) ++dots;
      if (depth > max_nesting || dots > max_nesting)
        throw UsageError(fmt::format("{}:{}: nested deeper than {} levels; an experiment file needs only a few",
                                     path.string(), line_number, max_nesting));
    }
  }
}

}  // namespace

Experiment load_experiment(const std::filesystem::path& path) {
  Reader r{path.string()};
  if (std::filesystem::is_directory(path))
    throw UsageError(fmt::format("{}: is a folder, not an experiment file", path.string()));
  if (std::filesystem::exists(path)) check_nesting(path);
  toml::table root;
  try {
    root = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    if (!std::filesystem::exists(path)) throw UsageError(fmt::format("{}: no such file", path.string()));
    if (const auto message = unrepresentable_number(path, e)) throw UsageError(*message);
    r.fail(e.source(), fmt::format("not valid TOML: {}", e.description()));
  }
  r.only_keys(root,
              {"name", "description", "problem", "trials", "seed", "figures", "score", "set", "instance", "grid",
               "configuration", "bound"},
              "the experiment");
  Experiment x;
  x.file = path;
  x.name = root.get("name") ? r.text(*root.get("name"), "name") : path.stem().string();
  if (const toml::node* problem = root.get("problem")) x.problem = r.text(*problem, "problem");
  if (const toml::node* trials = root.get("trials"))
    x.trials = static_cast<int>(r.integer(*trials, "trials", 1, max_trials, range_text(1, max_trials)));
  if (const toml::node* seed = root.get("seed"))
    x.seed = static_cast<std::uint64_t>(r.integer(*seed, "seed", 0, std::numeric_limits<std::int64_t>::max(), seed_range));
  if (const toml::node* figures = root.get("figures")) {
    auto* b = figures->as_boolean();
    if (!b) r.fail(figures->source(), "'figures' must be true or false");
    x.figures = b->get();
  }
  if (const toml::node* score = root.get("score")) {
    const std::string text = r.text(*score, "score");
    if (text == "total") x.score = Score::total;
    else if (text == "discounted") x.score = Score::discounted;
    else r.fail(score->source(), fmt::format("'score' = \"{}\" is not allowed: expected \"total\" or \"discounted\"", text));
  }
  if (const toml::node* set = root.get("set")) x.settings = r.settings(*set, "set");

  if (const toml::node* instances = root.get("instance")) {
    const toml::array* list = instances->as_array();
    if (!list || list->empty()) r.fail(instances->source(), "'instance' must be one or more [[instance]] tables");
    GridAxis axis;
    axis.key = instance_axis;
    axis.line = r.line(*instances);
    std::set<std::string> seen;
    for (const toml::node& node : *list) {
      const toml::table* table = node.as_table();
      if (!table) r.fail(node.source(), "each [[instance]] must be a table with a name");
      r.only_keys(*table, {"name", "problem", "trials", "set"}, "[[instance]]");
      ExperimentInstance instance;
      instance.line = r.line(node);
      instance.name = r.text(r.need(*table, "name", "[[instance]]"), "name");
      if (!seen.insert(instance.name).second)
        r.fail(node.source(), fmt::format("instance name '{}' appears twice", instance.name));
      instance.problem = table->get("problem") ? r.text(*table->get("problem"), "problem") : x.problem;
      if (instance.problem.empty())
        r.fail(node.source(), fmt::format("instance '{}' names no problem, and the experiment has no 'problem'", instance.name));
      if (const toml::node* set = table->get("set")) instance.settings = r.settings(*set, "set");
      if (const toml::node* trials = table->get("trials"))
        instance.trials = static_cast<int>(r.integer(*trials, "trials", 1, max_trials, range_text(1, max_trials)));
      axis.values.emplace_back(instance.name);
      x.instances.push_back(std::move(instance));
    }
    x.grid.push_back(std::move(axis));
  } else if (x.problem.empty()) {
    r.need(root, "problem", "the experiment");  // fails: without instances the file names its problem
  }
  if (const toml::node* grid = root.get("grid")) {
    const toml::array* axes = grid->as_array();
    if (!axes) r.fail(grid->source(), "'grid' must be a list of [[grid]] tables with key and values");
    std::set<std::string> seen;
    for (const toml::node& axis_node : *axes) {
      const toml::table* axis = axis_node.as_table();
      if (!axis) r.fail(axis_node.source(), "each [[grid]] entry must be a table with key and values");
      r.only_keys(*axis, {"key", "values"}, "[[grid]]");
      GridAxis a;
      a.key = r.text(r.need(*axis, "key", "[[grid]]"), "key");
      a.line = r.line(axis_node);
      if (!seen.insert(a.key).second) r.fail(axis_node.source(), fmt::format("grid key '{}' appears twice", a.key));
      if (a.key == instance_axis)
        r.fail(axis_node.source(), fmt::format("grid key '{}' is the axis of the [[instance]] tables; give them instead",
                                               instance_axis));
      const toml::node& values = r.need(*axis, "values", "[[grid]]");
      const toml::array* list = values.as_array();
      if (!list) r.fail(values.source(), fmt::format("grid '{}': 'values' must be a list", a.key));
      if (list->empty()) r.fail(values.source(), fmt::format("grid '{}' has no values: give at least one", a.key));
      for (const toml::node& v : *list) a.values.push_back(r.value(v, a.key));
      x.grid.push_back(std::move(a));
    }
    if (axes->empty()) r.fail(grid->source(), "the grid is empty: give at least one [[grid]] axis or leave it out");
  }

  const toml::node& configurations = r.need(root, "configuration", "the experiment");
  const toml::array* list = configurations.as_array();
  if (!list || list->empty())
    r.fail(configurations.source(), "'configuration' must be one or more [[configuration]] tables");
  // Counted, not listed: a grid of many axes would not fit in memory as a list.
  std::size_t cell_count = 1;
  for (const auto& axis : x.grid) {
    if (axis.values.size() > static_cast<std::size_t>(max_jobs) / cell_count)
      r.fail(root.get(axis.key == instance_axis ? "instance" : "grid")->source(), fmt::format("the grid has more than {} cells; use fewer axes or values", max_jobs));
    cell_count *= axis.values.size();
  }
  std::set<std::string> names;
  for (const toml::node& node : *list) {
    const toml::table* table = node.as_table();
    if (!table) r.fail(node.source(), "each [[configuration]] must be a table");
    r.only_keys(*table, {"name", "belief", "solver", "set", "paper"}, "[[configuration]]");
    ExperimentConfiguration c;
    c.line = r.line(node);
    c.name = r.text(r.need(*table, "name", "[[configuration]]"), "name");
    if (!names.insert(c.name).second) r.fail(node.source(), fmt::format("configuration name '{}' appears twice", c.name));
    if (const toml::node* belief = table->get("belief")) c.belief = r.text(*belief, "belief");
    c.solver = r.text(r.need(*table, "solver", "[[configuration]]"), "solver");
    if (const toml::node* set = table->get("set")) c.settings = r.settings(*set, "set");
    if (const toml::node* paper = table->get("paper")) {
      const toml::array* values = paper->as_array();
      if (!values || values->size() != cell_count)
        r.fail(paper->source(), fmt::format("'paper' must list one value per grid cell ({}), in row order", cell_count));
      for (const toml::node& v : *values) {
        if (auto* number = v.as_floating_point()) c.paper.push_back({number->get()});
        else if (auto* integer = v.as_integer()) c.paper.push_back({static_cast<double>(integer->get())});
        else if (v.is_string() && *v.as_string() == "fails") c.paper.push_back({std::nullopt});
        else r.fail(v.source(), "a paper value must be a number or \"fails\"");
      }
    }
    x.configurations.push_back(std::move(c));
  }
  if (const toml::node* bound = root.get("bound")) {
    // The bound: the named oracle solver on the same instances (same seeds, so the same worlds).
    ExperimentConfiguration c;
    c.line = r.line(*bound);
    c.solver = r.text(*bound, "bound");
    c.name = bound_column_name;
    c.bound = true;
    if (!names.insert(c.name).second)
      r.fail(bound->source(), fmt::format("a configuration is named '{}', the bound's column", c.name));
    Setting oracle;
    oracle.component = "run";
    oracle.key = "planner_model";
    oracle.value = std::string("oracle");
    oracle.from_text = false;
    oracle.origin = fmt::format("{}:{} (bound)", r.file, c.line);
    c.settings.push_back(std::move(oracle));
    x.configurations.push_back(std::move(c));
  }
  if (planned_trials(x) > max_jobs) {
    const toml::node* trials = root.get("trials");
    r.fail(trials ? trials->source() : root.source(),
           fmt::format("{} trials x {} grid cells x {} configurations is more than {} trials in all; run fewer",
                       x.trials, cell_count, x.configurations.size(), max_jobs));
  }
  return x;
}

std::vector<std::string> ExperimentFilters::words() const {
  std::vector<std::string> out;
  auto joined = [](const std::vector<std::string>& names) { return fmt::format("{}", fmt::join(names, ",")); };
  if (!only.empty()) out.insert(out.end(), {"--only", joined(only)});
  if (!cells.empty()) out.insert(out.end(), {"--cells", joined(cells)});
  for (const auto& s : settings) out.insert(out.end(), {"--set", s});
  return out;
}

std::string ExperimentFilters::text() const { return fmt::format("{}", fmt::join(words(), " ")); }

std::vector<std::string> comma_list(const std::string& text, const std::string& option) {
  std::vector<std::string> words;
  std::string word;
  int depth = 0;  // of (), [] and {}
  auto end_word = [&] {
    if (word.empty())
      throw UsageError(fmt::format("--{} '{}': an empty name; separate names with single commas", option, text));
    words.push_back(std::move(word));
    word.clear();
  };
  for (char c : text) {
    if (c == ',' && depth == 0) {
      end_word();
      continue;
    }
    if (c == '(' || c == '[' || c == '{') ++depth;
    if ((c == ')' || c == ']' || c == '}') && depth > 0) --depth;
    word += c;
  }
  end_word();
  return words;
}

Experiment filter_experiment(Experiment x, const ExperimentFilters& filters) {
  const std::string file = x.file.string();
  auto closest = [](const std::string& name, const std::vector<std::string>& candidates) {
    const auto near = closest_names(name, candidates);
    return near.empty() ? std::string() : fmt::format("; closest: {}", fmt::join(near, ", "));
  };
  if (!filters.only.empty()) {
    std::vector<std::string> names;
    for (const auto& c : x.configurations) names.push_back(c.name);
    for (const auto& wanted : filters.only)
      if (std::find(names.begin(), names.end(), wanted) == names.end())
        throw UsageError(fmt::format("--only '{}': {} has no configuration of that name{} (it has: {})", wanted, file,
                                     closest(wanted, names), fmt::join(names, ", ")));
    std::erase_if(x.configurations, [&](const ExperimentConfiguration& c) {
      return std::find(filters.only.begin(), filters.only.end(), c.name) == filters.only.end();
    });
  }
  if (!filters.cells.empty()) {
    std::vector<std::string> keys;
    for (const auto& axis : x.grid) keys.push_back(axis.key);
    std::vector<std::set<std::size_t>> kept(x.grid.size());  // empty: the whole axis
    for (const auto& pair : filters.cells) {
      const auto equals = pair.find('=');
      if (equals == std::string::npos || equals == 0)
        throw UsageError(fmt::format("--cells '{}': expected key=value, a grid axis and one of its values", pair));
      const std::string key = pair.substr(0, equals), value = pair.substr(equals + 1);
      const auto axis = std::find(keys.begin(), keys.end(), key);
      if (axis == keys.end())
        throw UsageError(fmt::format("--cells '{}': '{}' is no grid axis of {}{} (axes: {})", pair, key, file,
                                     closest(key, keys), keys.empty() ? "none" : fmt::format("{}", fmt::join(keys, ", "))));
      const GridAxis& a = x.grid[static_cast<std::size_t>(axis - keys.begin())];
      std::vector<std::string> values;
      for (const auto& v : a.values) values.push_back(format_value(v));
      const auto at = std::find(values.begin(), values.end(), value);
      if (at == values.end())
        throw UsageError(fmt::format("--cells '{}': axis '{}' has no value {}{} (values: {})", pair, key, value,
                                     closest(value, values), fmt::join(values, ", ")));
      kept[static_cast<std::size_t>(axis - keys.begin())].insert(static_cast<std::size_t>(at - values.begin()));
    }
    // The paper values follow their cells: keep those whose every axis value is kept.
    const auto cells = x.cells();
    std::vector<bool> cell_kept(cells.size(), true);
    for (std::size_t c = 0; c < cells.size(); ++c)
      for (std::size_t a = 0; a < x.grid.size(); ++a)
        if (!kept[a].empty() && !kept[a].count(cells[c][a])) cell_kept[c] = false;
    for (auto& configuration : x.configurations) {
      if (configuration.paper.empty()) continue;
      std::vector<PaperValue> paper;
      for (std::size_t c = 0; c < cells.size(); ++c)
        if (cell_kept[c]) paper.push_back(configuration.paper[c]);
      configuration.paper = std::move(paper);
    }
    for (std::size_t a = 0; a < x.grid.size(); ++a) {
      if (kept[a].empty()) continue;
      std::vector<ParamValue> values;
      for (const std::size_t i : kept[a]) values.push_back(x.grid[a].values[i]);
      x.grid[a].values = std::move(values);
    }
  }
  for (const auto& text : filters.settings) {
    Setting s = parse_setting(text, "--set");
    const std::string qualified = s.component.empty() ? s.key : s.component + "." + s.key;
    for (const auto& axis : x.grid)
      if (axis.key == qualified || axis.key == s.key)
        throw UsageError(fmt::format("--set {}: '{}' is a grid axis of {}: choose its values with --cells {}=VALUE",
                                     text, axis.key, file, axis.key));
    x.overrides.push_back(std::move(s));
  }
  return x;
}

namespace {

const ExperimentInstance& instance_named(const Experiment& x, const std::string& name) {
  for (const auto& instance : x.instances)
    if (instance.name == name) return instance;
  throw UsageError(fmt::format("{}: no instance is named '{}'", x.file.string(), name));  // filters keep names
}

}  // namespace

int Experiment::trials_of(const std::vector<std::size_t>& cell) const {
  for (std::size_t a = 0; a < grid.size() && a < cell.size(); ++a)
    if (grid[a].key == instance_axis && !instances.empty())
      return instance_named(*this, std::get<std::string>(grid[a].values[cell[a]])).trials.value_or(trials);
  return trials;
}

ExperimentPlan plan_experiment(const Experiment& x, const Registry& registry, int parallel_trials) {
  ExperimentPlan plan;
  const std::int64_t trials_at_once = std::min<std::int64_t>(parallel_trials, planned_trials(x));
  for (const auto& cell : x.cells()) {
    const std::string cell_text = x.cell_text(cell);
    for (const auto& c : x.configurations) {
      std::vector<Setting> settings = x.settings;
      std::string problem = x.problem;
      for (std::size_t a = 0; a < x.grid.size(); ++a) {
        if (x.grid[a].key == instance_axis && !x.instances.empty()) {
          const ExperimentInstance& instance = instance_named(x, std::get<std::string>(x.grid[a].values[cell[a]]));
          problem = instance.problem;
          settings.insert(settings.end(), instance.settings.begin(), instance.settings.end());
          continue;
        }
        Setting s;
        s.key = x.grid[a].key;
        if (const auto dot = s.key.find('.'); dot != std::string::npos) {
          s.component = s.key.substr(0, dot);
          s.key = s.key.substr(dot + 1);
        }
        s.value = x.grid[a].values[cell[a]];
        s.from_text = false;
        s.origin = fmt::format("{}:{}", x.file.string(), x.grid[a].line);
        settings.push_back(std::move(s));
      }
      settings.insert(settings.end(), c.settings.begin(), c.settings.end());
      settings.insert(settings.end(), x.overrides.begin(), x.overrides.end());
      try {
        auto config = std::make_unique<RunConfiguration>(
            resolve_configuration(registry, problem, c.belief, c.solver, settings));
        // Create each component once, so that a refusal (a budget that cannot reach the goal, a size one
        // trial's memory cannot hold) is reported now, with the line, rather than as failed trials.
        // Trials at once: the --jobs, or all the trials if fewer; any of them may be this configuration's.
        check_before_trials(*config, static_cast<int>(trials_at_once));
        plan.configurations.push_back(std::move(config));
      } catch (const UsageError& e) {
        const std::string what = e.what();
        if (what.rfind(x.file.string() + ":", 0) == 0) throw;
        throw UsageError(fmt::format("{}:{}: configuration '{}' ({}): {}", x.file.string(), c.line, c.name, cell_text, what));
      }
      for (int t = 1; t <= x.trials_of(cell); ++t)
        plan.jobs.push_back({plan.configurations.back().get(), c.name, cell_text, x.seed, t});
    }
  }
  return plan;
}

namespace {

std::string key_of(const std::string& label, const std::string& cell, const std::string& params, std::uint64_t seed,
                   int trial) {
  return fmt::format("{}\x1f{}\x1f{}\x1f{}\x1f{}", label, cell, params, seed, trial);
}

}  // namespace

std::string trial_key(const std::string& line) {
  const auto j = nlohmann::json::parse(line);
  return key_of(j.at("label").get<std::string>(), j.value("cell", std::string()), j.at("params").dump(),
                j.at("seed").get<std::uint64_t>(), j.at("trial").get<int>());
}

std::string trial_key(const TrialJob& job) {
  // The same fields trial_json_line writes, so a resumed run recognises its own lines.
  TrialResult empty;
  return trial_key(trial_json_line(job, empty));
}

std::string experiment_table(const Experiment& x, const std::vector<std::string>& lines) {
  std::size_t next = 0;
  return experiment_table(x, [&](std::string& line) {
    if (next == lines.size()) return false;
    line = lines[next++];
    return true;
  });
}

std::string experiment_table(const Experiment& x, const std::filesystem::path& trials_file) {
  std::ifstream in(trials_file);
  if (!in) throw UsageError(fmt::format("cannot read {}", trials_file.string()));
  return experiment_table(x, [&](std::string& line) { return static_cast<bool>(std::getline(in, line)); });
}

std::string experiment_table(const Experiment& x, const std::function<bool(std::string&)>& next_line) {
  struct Cell {
    std::vector<double> rewards, planning, planning_cpu;
    int failures = 0;
    int proved = 0;  // trials whose first step says the plan is exact (planner_values[0].exact == 1)
  };
  std::map<std::pair<std::string, std::string>, Cell> results;  // (cell, label)
  std::set<std::string> seen;
  // The score: as the file says, else by the problem's discount (from the first finished trial).
  std::optional<Score> score = x.score;
  double discount = 1.0;
  for (std::string line; next_line(line);) {
    if (line.empty()) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception&) {
      continue;  // a partial last line of an interrupted run
    }
    if (j.value("status", std::string()) != "ok") continue;
    if (!seen.insert(trial_key(line)).second) continue;
    if (!score) {
      discount = j.value("discount", 1.0);
      score = default_score(discount);
    } else if (j.contains("discount") && j.at("discount").is_number()) {
      discount = j.at("discount").get<double>();
    }
    const char* key = *score == Score::discounted ? "discounted_reward" : "total_reward";
    Cell& c = results[{j.value("cell", std::string()), j.at("label").get<std::string>()}];
    c.rewards.push_back(j.contains(key) && j.at(key).is_number() ? j.at(key).get<double>() : 0.0);
    c.failures += j.at("success").get<bool>() ? 0 : 1;
    c.planning.push_back(j.at("planning_ms_mean").is_number() ? j.at("planning_ms_mean").get<double>() : 0.0);
    // Trials of 0.6.1 and before have no CPU time.
    if (const auto cpu = j.find("planning_cpu_ms_mean"); cpu != j.end() && cpu->is_number())
      c.planning_cpu.push_back(cpu->get<double>());
    if (const auto v = j.find("planner_values"); v != j.end() && v->is_array() && !v->empty() &&
                                                 v->front().is_object() && v->front().value("exact", 0.0) == 1.0)
      ++c.proved;
  }
  // Sums in sorted order, so that the table is a function of the set of trials, not of the order they
  // finished in (a collect of shards reads them in another order than a single machine wrote them).
  for (auto& [where, c] : results) {
    std::sort(c.rewards.begin(), c.rewards.end());
    std::sort(c.planning.begin(), c.planning.end());
    std::sort(c.planning_cpu.begin(), c.planning_cpu.end());
  }

  std::string out = "|";
  for (const auto& axis : x.grid) out += fmt::format(" {} |", axis.key);
  for (const auto& c : x.configurations) out += fmt::format(" {} |", c.name);
  out += "\n|";
  for (std::size_t i = 0; i < x.grid.size() + x.configurations.size(); ++i) out += " --- |";
  out += "\n";
  const auto cells = x.cells();
  // Planning time per configuration, averaged over the rows; with instances, per instance (problems of
  // one table differ too much in cost for one mean to say anything).
  const bool by_instance = !x.instances.empty();
  struct Timing {
    std::vector<double> wall_sum, cpu_sum;
    std::vector<int> wall_count, cpu_count;
  };
  std::vector<std::string> groups;
  std::map<std::string, Timing> timings;
  for (std::size_t row = 0; row < cells.size(); ++row) {
    const std::string group = by_instance ? std::get<std::string>(x.grid[0].values[cells[row][0]]) : std::string();
    if (!timings.count(group)) {
      groups.push_back(group);
      const std::size_t k = x.configurations.size();
      timings[group] = {std::vector<double>(k, 0.0), std::vector<double>(k, 0.0), std::vector<int>(k, 0), std::vector<int>(k, 0)};
    }
    Timing& timing = timings[group];
    const std::string cell_text = x.cell_text(cells[row]);
    out += "|";
    for (std::size_t a = 0; a < x.grid.size(); ++a) out += fmt::format(" {} |", format_value(x.grid[a].values[cells[row][a]]));
    // The best configuration of the row: the highest mean among those that never failed the mission.
    std::vector<std::optional<double>> means(x.configurations.size());
    for (std::size_t k = 0; k < x.configurations.size(); ++k) {
      auto it = results.find({cell_text, x.configurations[k].name});
      if (it == results.end() || it->second.rewards.empty() || it->second.failures) continue;
      double sum = 0;
      for (double v : it->second.rewards) sum += v;
      means[k] = sum / static_cast<double>(it->second.rewards.size());
    }
    std::optional<std::size_t> best, bound;
    for (std::size_t k = 0; k < means.size(); ++k) {
      if (x.configurations[k].bound) {
        bound = k;
        continue;
      }
      if (means[k] && (!best || *means[k] > *means[*best])) best = k;
    }
    for (std::size_t k = 0; k < x.configurations.size(); ++k) {
      const auto& config = x.configurations[k];
      std::string text;
      auto it = results.find({cell_text, config.name});
      if (it == results.end() || it->second.rewards.empty()) {
        text = "not run";
      } else {
        const Cell& c = it->second;
        const double n = static_cast<double>(c.rewards.size());
        double planning = 0, planning_cpu = 0;
        for (double v : c.planning) planning += v;
        timing.wall_sum[k] += planning / n;
        ++timing.wall_count[k];
        for (double v : c.planning_cpu) planning_cpu += v;
        if (!c.planning_cpu.empty()) {
          timing.cpu_sum[k] += planning_cpu / static_cast<double>(c.planning_cpu.size());
          ++timing.cpu_count[k];
        }
        if (c.failures) {
          text = c.failures == static_cast<int>(c.rewards.size()) ? "fails" : fmt::format("fails ({}/{})", c.failures, c.rewards.size());
        } else {
          double squares = 0;
          for (double v : c.rewards) squares += (v - *means[k]) * (v - *means[k]);
          const double se = n > 1 ? std::sqrt(squares / (n - 1) / n) : 0.0;
          text = fmt::format("{:.2f} ± {:.2f}", *means[k], se);
          if (best && *best == k) text = "**" + text + "**";
          if (config.bound) {
            text += c.proved == static_cast<int>(c.rewards.size()) ? " (exact)" : fmt::format(" (lower bound: {}/{} exact)", c.proved, c.rewards.size());
          } else if (bound && means[*bound] && std::abs(*means[*bound]) > 1e-12) {
            text += fmt::format(" ({:.0f}%)", 100.0 * *means[k] / *means[*bound]);
          }
        }
      }
      if (!config.paper.empty()) {
        const auto& p = config.paper[row];
        text += p.value ? fmt::format(" [{:.2f}]", *p.value) : std::string(" [fails]");
      }
      out += " " + text + " |";
    }
    out += "\n";
  }
  out += "\n";
  // Every timing line starts "Mean planning time per step": they differ between any two runs.
  const auto timing_line = [&](const std::string& what, const std::string& group, const std::vector<double>& sum,
                               const std::vector<int>& count) {
    std::string line = "Mean planning time per step (" + what + ")" + (group.empty() ? "" : ", " + group) + ":";
    bool any = false;
    for (std::size_t k = 0; k < x.configurations.size(); ++k)
      if (count[k]) {
        line += fmt::format(" {} {:.3f};", x.configurations[k].name, sum[k] / count[k]);
        any = true;
      }
    if (!any) return;
    line.back() = '\n';
    out += line;
  };
  for (const auto& group : groups) {
    const Timing& timing = timings[group];
    timing_line("ms", group, timing.wall_sum, timing.wall_count);
    timing_line("CPU ms", group, timing.cpu_sum, timing.cpu_count);
  }
  bool any_paper = false;
  for (const auto& c : x.configurations) any_paper |= !c.paper.empty();
  bool any_bound = false;
  for (const auto& c : x.configurations) any_bound |= c.bound;
  // Instances with trials of their own say so; the others have the experiment's.
  std::string trial_counts;
  for (const auto& instance : x.instances)
    if (instance.trials && *instance.trials != x.trials)
      trial_counts += fmt::format("{}{} on {}", trial_counts.empty() ? "" : ", ", *instance.trials, instance.name);
  if (!trial_counts.empty()) trial_counts = fmt::format(" ({}, {} elsewhere)", trial_counts, x.trials);
  out += fmt::format("Cells: mean {} ± standard error over the trials{}{}{}; best of the row in bold.\n",
                     score_description(score.value_or(Score::total), discount), trial_counts,
                     any_paper ? "; [the paper's value]" : "",
                     any_bound ? "; (the share of the bound's mean); the bound is the oracle's mean on the same "
                                 "instances, exact where every trial's plan is proved optimal"
                               : "");
  return out;
}

}  // namespace aippms
