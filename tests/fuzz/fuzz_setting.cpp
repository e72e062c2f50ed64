// libFuzzer target: a `--set` argument. The input is the text after `--set` ("key=value",
// "component.key=value"); it goes through aippms::parse_setting, and its value (or, for a malformed
// setting, the whole text) through the typed conversion of every kind of parameter a plugin declares:
// ParamSpec::parse (text from the command line) and ParamSpec::check (typed values, as an experiment
// file gives them), against the run's own schema and specs shaped like the in-tree plugins' (integer,
// real and text-or-number ranges, inclusive and exclusive bounds, bool, choice).
//
// Expected outcome of bad input: aippms::UsageError (any aippms::Error). Findings: a crash, a sanitizer
// report, another exception type escaping, or an accepted value that breaks the schema's promise (a
// value of the wrong type, out of range, not among the choices, a text-or-integer not handed on in
// digits, or one whose printed form does not parse back to itself, which results files and --resume
// rely on).
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "aippms/host/configuration.hpp"
#include "aippms/core/parameters.hpp"
#include "fuzz_support.hpp"

namespace {

using aippms::ParamSpec;
using aippms::ParamType;
using aippms::ParamValue;
using aippms::fuzz::finding;

ParamSpec text_or_number(std::string name, std::string word, bool integer, std::optional<double> min,
                         bool min_exclusive, std::optional<double> max) {
  ParamSpec spec = ParamSpec::text(std::move(name), word, "");
  spec.words = {std::move(word)};
  spec.words_or_integer = integer;
  spec.min = min;
  spec.min_exclusive = min_exclusive;
  spec.max = max;
  return spec;
}

const std::vector<ParamSpec>& specs() {
  static const std::vector<ParamSpec> all = [] {
    std::vector<ParamSpec> s = aippms::run_parameters();  // planner_model (choice), max_steps (integer >= 1)
    s.push_back(ParamSpec::integer("iterations", 100, "").at_least(1));
    s.push_back(ParamSpec::integer("size", 10, "").at_least(2).at_most(1000));
    s.push_back(ParamSpec::integer("horizon", 10, "").at_least(0).at_most(1000000));
    s.push_back(ParamSpec::integer("offset", 0, ""));
    s.push_back(ParamSpec::real("k_action", 1e4, "").above(0));
    s.push_back(ParamSpec::real("alpha", 0.5, "").at_least(0).at_most(1));
    s.push_back(ParamSpec::real("discount", 0.95, "").above(0).at_most(1));
    s.push_back(ParamSpec::real("listen_accuracy", 0.85, "").at_least(0.5).at_most(1));
    s.push_back(ParamSpec::real("preferred_value", 0, ""));
    s.push_back(ParamSpec::boolean("keep_tree", false, ""));
    s.push_back(ParamSpec::text("graph", "", ""));
    s.push_back(ParamSpec::choice("mode", "a", {"a", "bb", "a.b", ""}, ""));
    // mcts_dpw's rollout_depth: remaining or an integer >= 0; survey's start: first or an integer >= 0;
    // gp's length scale: problem or a number > 0; one with an upper bound too.
    s.push_back(text_or_number("rollout_depth", "remaining", true, 0.0, false, std::nullopt));
    s.push_back(text_or_number("length_scale", "problem", false, 0.0, true, std::nullopt));
    s.push_back(text_or_number("window", "all", true, 1.0, false, 64.0));
    return s;
  }();
  return all;
}

bool parses_as_number(const std::string& text, double& v) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  return !text.empty() && ec == std::errc() && end == text.data() + text.size();
}

bool in_range(const ParamSpec& spec, long double v) {
  if (spec.min && (spec.min_exclusive ? v <= *spec.min : v < *spec.min)) return false;
  if (spec.max && v > *spec.max) return false;
  return true;
}

// What the schema promises about a value it accepted.
void check_accepted(const ParamSpec& spec, const ParamValue& value, const std::string& input) {
  const auto what = [&] {  // only on a finding: building it costs more than the check
    return "'" + spec.name + "' (" + spec.allowed() + ") accepted '" + input + "' as '" + aippms::format_value(value) + "'";
  };
  switch (spec.type) {
    case ParamType::integer: {
      const auto* v = std::get_if<std::int64_t>(&value);
      if (!v) finding(what() + ": not an integer value");
      if (!in_range(spec, static_cast<long double>(*v))) finding(what() + ": out of range");
      break;
    }
    case ParamType::real: {
      const auto* v = std::get_if<double>(&value);
      if (!v) finding(what() + ": not a real value");
      if (!std::isfinite(*v) || !in_range(spec, *v)) finding(what() + ": out of range or not finite");
      break;
    }
    case ParamType::boolean:
      if (!std::holds_alternative<bool>(value)) finding(what() + ": not a bool value");
      break;
    case ParamType::text: {
      const auto* v = std::get_if<std::string>(&value);
      if (!v) finding(what() + ": not a string value");
      if (spec.words.empty()) break;
      bool word = false;
      for (const auto& w : spec.words) word |= *v == w;
      double number = 0;
      if (!word && !parses_as_number(*v, number)) finding(what() + ": neither a word nor a number");
      if (!word && (!std::isfinite(number) || !in_range(spec, number))) finding(what() + ": out of range");
      if (!word && spec.words_or_integer && std::floor(number) != number) finding(what() + ": not an integer");
      // The plugin reads an integer's text with an integer parser, so it must be handed on in digits.
      std::int64_t digits = 0;
      if (!word && spec.words_or_integer) {
        const auto [end, ec] = std::from_chars(v->data(), v->data() + v->size(), digits);
        if (ec != std::errc() || end != v->data() + v->size()) finding(what() + ": not written in digits");
      }
      break;
    }
    case ParamType::choice: {
      const auto* v = std::get_if<std::string>(&value);
      if (!v) finding(what() + ": not a string value");
      bool listed = false;
      for (const auto& c : spec.choices) listed |= *v == c;
      if (!listed) finding(what() + ": not one of the choices");
      break;
    }
  }
  // The printed form (summaries, trials.jsonl, describe) reads back as the same value.
  const std::string printed = aippms::format_value(value);
  try {
    const ParamValue again = spec.parse("fuzz", printed);
    if (again != value) finding(what() + ": its printed form '" + printed + "' parses as '" + aippms::format_value(again) + "'");
  } catch (const aippms::Error& e) {
    finding(what() + ": its printed form '" + printed + "' is refused: " + e.what());
  }
}

// The typed values an experiment file could give for this text: integer, float, bool, string.
std::vector<ParamValue> typed_values(const std::string& text) {
  std::vector<ParamValue> out{text};
  std::int64_t i = 0;
  if (auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), i);
      !text.empty() && ec == std::errc() && end == text.data() + text.size())
    out.emplace_back(i);
  if (double d = 0; parses_as_number(text, d)) out.emplace_back(d);
  if (text == "true" || text == "false") out.emplace_back(text == "true");
  return out;
}

void convert(const std::string& value) {
  for (const auto& spec : specs()) {
    aippms::fuzz::expect_only_aippms_errors("ParamSpec::parse", [&] {
      check_accepted(spec, spec.parse("fuzz", value), value);
    });
    for (const auto& typed : typed_values(value))
      aippms::fuzz::expect_only_aippms_errors("ParamSpec::check", [&] {
        check_accepted(spec, spec.check("fuzz", typed), value);
      });
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string value = text;
  aippms::fuzz::expect_only_aippms_errors("parse_setting", [&] {
    const aippms::Setting s = aippms::parse_setting(text, "--set");
    const auto* v = std::get_if<std::string>(&s.value);
    if (!v || !s.from_text) finding("parse_setting: the value of '" + text + "' is not its text");
    if (s.key.empty()) finding("parse_setting: accepted '" + text + "' with an empty key");
    if (s.key.find('=') != std::string::npos || s.component.find('.') != std::string::npos ||
        s.component.find('=') != std::string::npos)
      finding("parse_setting: '" + text + "' split at the wrong '=' or '.'");
    const std::string rebuilt = (s.component.empty() ? "" : s.component + ".") + s.key + "=" + *v;
    if (rebuilt != text) finding("parse_setting: '" + text + "' reads as '" + rebuilt + "'");
    value = *v;
  });
  convert(value);
  return 0;
}
