#include "aippms/core/parameters.hpp"

#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "aippms/core/error.hpp"

namespace aippms {

const char* to_string(ParamType type) {
  switch (type) {
    case ParamType::integer: return "integer";
    case ParamType::real: return "real";
    case ParamType::boolean: return "bool";
    case ParamType::text: return "string";
    case ParamType::choice: return "enum";
  }
  return "?";
}

std::string format_value(const ParamValue& value) {
  struct Visitor {
    std::string operator()(std::int64_t v) const { return std::to_string(v); }
    std::string operator()(double v) const { return fmt::format("{}", v); }
    std::string operator()(bool v) const { return v ? "true" : "false"; }
    std::string operator()(const std::string& v) const { return v; }
  };
  return std::visit(Visitor{}, value);
}

ParamSpec ParamSpec::integer(std::string name, std::int64_t value, std::string help) {
  return ParamSpec{std::move(name), ParamType::integer, value, std::move(help), {}, {}, false, {}, {}};
}
ParamSpec ParamSpec::real(std::string name, double value, std::string help) {
  return ParamSpec{std::move(name), ParamType::real, value, std::move(help), {}, {}, false, {}, {}};
}
ParamSpec ParamSpec::boolean(std::string name, bool value, std::string help) {
  return ParamSpec{std::move(name), ParamType::boolean, value, std::move(help), {}, {}, false, {}, {}};
}
ParamSpec ParamSpec::text(std::string name, std::string value, std::string help) {
  return ParamSpec{std::move(name), ParamType::text, std::move(value), std::move(help), {}, {}, false, {}, {}};
}
ParamSpec ParamSpec::choice(std::string name, std::string value, std::vector<std::string> choices, std::string help) {
  return ParamSpec{std::move(name), ParamType::choice, std::move(value), std::move(help), {}, {}, false,
                   std::move(choices), {}};
}
ParamSpec& ParamSpec::at_least(double bound) & {
  min = bound;
  min_exclusive = false;
  return *this;
}
ParamSpec& ParamSpec::above(double bound) & {
  min = bound;
  min_exclusive = true;
  return *this;
}
ParamSpec& ParamSpec::at_most(double bound) & {
  max = bound;
  return *this;
}
ParamSpec&& ParamSpec::at_least(double bound) && { return std::move(at_least(bound)); }
ParamSpec&& ParamSpec::above(double bound) && { return std::move(above(bound)); }
ParamSpec&& ParamSpec::at_most(double bound) && { return std::move(at_most(bound)); }

std::string ParamSpec::allowed() const {
  auto number = [](double v) { return fmt::format("{}", v); };
  std::string range;
  if (type == ParamType::integer) {
    // A side without a declared bound is int's (see fits_implicit_bounds): say so rather than "inf".
    range = fmt::format(" in {}{}, {}]", min && min_exclusive ? "(" : "[",
                        min ? number(*min) : std::to_string(std::numeric_limits<int>::min()),
                        max ? number(*max) : std::to_string(std::numeric_limits<int>::max()));
  } else if (min || max) {
    range = fmt::format(" in {}{}, {}]", min_exclusive ? "(" : "[", min ? number(*min) : "-inf",
                        max ? number(*max) : "inf");
    if (!max) range.back() = ')';
  }
  switch (type) {
    case ParamType::integer: return "an integer" + range;
    case ParamType::real: return "a number" + range;
    case ParamType::boolean: return "true or false";
    case ParamType::text: {
      if (words.empty()) return "a string";
      std::string s = words.size() == 1 ? words[0] : "one of ";
      for (std::size_t i = 0; words.size() > 1 && i < words.size(); ++i) s += (i ? "|" : "") + words[i];
      return s + (words_or_integer ? " or an integer" : " or a number") + range;
    }
    case ParamType::choice: {
      std::string s = "one of ";
      for (std::size_t i = 0; i < choices.size(); ++i) s += (i ? "|" : "") + choices[i];
      return s;
    }
  }
  return "?";
}

namespace {

[[noreturn]] void reject(const std::string& component, const ParamSpec& spec, const std::string& shown) {
  throw UsageError(fmt::format("{}: parameter '{}' = '{}' is not allowed: expected {}", component, spec.name, shown,
                               spec.allowed()));
}

// Plugins keep integer parameters in an int (depths, step caps, sizes): a value past int's range would
// wrap there without a word (4294967297 -> 1). So a side without a declared bound is bounded by int's.
constexpr std::int64_t int_min = std::numeric_limits<int>::min();
constexpr std::int64_t int_max = std::numeric_limits<int>::max();

bool fits_implicit_bounds(const ParamSpec& spec, std::int64_t v) {
  return (spec.min || v >= int_min) && (spec.max || v <= int_max);
}

[[noreturn]] void reject_wide(const std::string& component, const ParamSpec& spec, const std::string& shown) {
  auto number = [](double v) { return fmt::format("{}", v); };
  throw UsageError(fmt::format(
      "{}: parameter '{}' = '{}' is not allowed: expected an integer in {}{}, {}] (an integer parameter without a "
      "declared bound is limited to 32 bits)",
      component, spec.name, shown, spec.min && spec.min_exclusive ? "(" : "[",
      spec.min ? number(*spec.min) : std::to_string(int_min), spec.max ? number(*spec.max) : std::to_string(int_max)));
}

// nan, inf and 1e999 are numbers to the parser: "expected a number" alone would not say what is wrong.
[[noreturn]] void reject_not_finite(const std::string& component, const ParamSpec& spec, const std::string& shown) {
  std::string allowed = spec.allowed();
  if (const auto at = allowed.find("a number"); at != std::string::npos) allowed.insert(at + 2, "finite ");
  throw UsageError(
      fmt::format("{}: parameter '{}' = '{}' is not allowed: expected {}", component, spec.name, shown, allowed));
}
[[noreturn]] void reject_unrepresentable(const std::string& component, const ParamSpec& spec, const std::string& shown) {
  throw UsageError(fmt::format("{}: parameter '{}' = '{}' is not allowed: it is beyond the range of a double "
                               "(magnitudes from about 2.2e-308 to 1.8e308, or 0); expected {}",
                               component, spec.name, shown, spec.allowed()));
}

// Full text parsed as a double; a literal past the range of a double (1e999, 1e-999) is refused by name.
double parse_double(const std::string& component, const ParamSpec& spec, const std::string& text) {
  double v = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  const bool whole = !text.empty() && end == text.data() + text.size();
  if (ec == std::errc::result_out_of_range && whole) reject_unrepresentable(component, spec, text);
  if (ec != std::errc() || !whole) reject(component, spec, text);
  return v;
}

bool in_range(const ParamSpec& spec, double v) {
  if (!std::isfinite(v)) return false;
  if (spec.min && (spec.min_exclusive ? v <= *spec.min : v < *spec.min)) return false;
  if (spec.max && v > *spec.max) return false;
  return true;
}

}  // namespace

ParamValue ParamSpec::check(const std::string& component, const ParamValue& value) const {
  const std::string shown = format_value(value);
  switch (type) {
    case ParamType::integer: {
      std::int64_t v;
      if (auto* i = std::get_if<std::int64_t>(&value)) {
        v = *i;
      } else if (auto* d = std::get_if<double>(&value); d && std::floor(*d) == *d && std::abs(*d) < 9e15) {
        v = static_cast<std::int64_t>(*d);
      } else {
        reject(component, *this, shown);
      }
      if (!in_range(*this, static_cast<double>(v))) reject(component, *this, shown);
      if (!fits_implicit_bounds(*this, v)) reject_wide(component, *this, shown);
      return v;
    }
    case ParamType::real: {
      double v;
      if (auto* d = std::get_if<double>(&value)) v = *d;
      else if (auto* i = std::get_if<std::int64_t>(&value)) v = static_cast<double>(*i);
      else reject(component, *this, shown);
      if (!std::isfinite(v)) reject_not_finite(component, *this, shown);
      if (!in_range(*this, v)) reject(component, *this, shown);
      return v;
    }
    case ParamType::boolean:
      if (auto* b = std::get_if<bool>(&value)) return *b;
      reject(component, *this, shown);
    case ParamType::text: {
      if (auto* i = std::get_if<std::int64_t>(&value); i && !words.empty()) return parse(component, std::to_string(*i));
      if (auto* d = std::get_if<double>(&value); d && !words.empty()) return parse(component, shown);
      auto* s = std::get_if<std::string>(&value);
      if (!s) reject(component, *this, shown);
      if (!words.empty()) return parse(component, *s);
      return *s;
    }
    case ParamType::choice: {
      auto* s = std::get_if<std::string>(&value);
      if (!s) reject(component, *this, shown);
      for (const auto& c : choices)
        if (c == *s) return *s;
      reject(component, *this, shown);
    }
  }
  reject(component, *this, shown);
}

ParamValue ParamSpec::parse(const std::string& component, const std::string& text) const {
  switch (type) {
    case ParamType::integer: {
      std::int64_t v = 0;
      auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
      // All digits, but past 64 bits: past int's range too, on the side of its sign.
      if (ec == std::errc::result_out_of_range && end == text.data() + text.size()) {
        if (text[0] == '-' ? min.has_value() : max.has_value()) reject(component, *this, text);
        reject_wide(component, *this, text);
      }
      if (ec != std::errc() || end != text.data() + text.size() || text.empty()) {
        double real = 0;
        const auto [real_end, real_ec] = std::from_chars(text.data(), text.data() + text.size(), real);
        if (!text.empty() && real_ec == std::errc() && real_end == text.data() + text.size())
          throw UsageError(fmt::format("{}: parameter '{}' = '{}' is not allowed: expected {}, written in digits "
                                       "(no decimal point, exponent, nan or inf)",
                                       component, name, text, allowed()));
        reject(component, *this, text);
      }
      return check(component, v);
    }
    case ParamType::real: {
      const double v = parse_double(component, *this, text);
      if (!std::isfinite(v)) reject_not_finite(component, *this, text);  // as typed: "infinity", not "inf"
      return check(component, v);
    }
    case ParamType::boolean:
      if (text == "true" || text == "1" || text == "yes" || text == "on") return true;
      if (text == "false" || text == "0" || text == "no" || text == "off") return false;
      reject(component, *this, text);
    case ParamType::text: {
      if (words.empty()) return text;
      for (const auto& w : words)
        if (w == text) return text;
      const double v = parse_double(component, *this, text);
      if (!std::isfinite(v)) reject_not_finite(component, *this, text);
      if (!in_range(*this, v) || (words_or_integer && std::floor(v) != v)) reject(component, *this, text);
      if (words_or_integer) {
        // The plugin reads the text as an integer: "1e3" or "5.0" would read as 1 or 5 (or not at all),
        // so a number written otherwise than in digits is handed on in digits.
        std::int64_t i = 0;
        const auto [int_end, int_ec] = std::from_chars(text.data(), text.data() + text.size(), i);
        if (int_ec == std::errc() && int_end == text.data() + text.size()) return text;
        if (!(std::abs(v) < 9e15)) reject(component, *this, text);
        return std::to_string(static_cast<std::int64_t>(v));
      }
      return text;
    }
    case ParamType::choice:
      return check(component, text);
  }
  reject(component, *this, text);
}

ParamValues::ParamValues(const std::vector<ParamSpec>& schema) {
  for (const auto& spec : schema) values_[spec.name] = spec.default_value;
}

const ParamValue& ParamValues::get(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end()) throw Error(fmt::format("parameter '{}' is not declared", key));
  return it->second;
}

std::int64_t ParamValues::integer(const std::string& key) const {
  const auto& v = get(key);
  if (auto* i = std::get_if<std::int64_t>(&v)) return *i;
  throw Error(fmt::format("parameter '{}' is not an integer", key));
}

double ParamValues::real(const std::string& key) const {
  const auto& v = get(key);
  if (auto* d = std::get_if<double>(&v)) return *d;
  if (auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  throw Error(fmt::format("parameter '{}' is not a number", key));
}

bool ParamValues::boolean(const std::string& key) const {
  const auto& v = get(key);
  if (auto* b = std::get_if<bool>(&v)) return *b;
  throw Error(fmt::format("parameter '{}' is not a bool", key));
}

const std::string& ParamValues::text(const std::string& key) const {
  const auto& v = get(key);
  if (auto* s = std::get_if<std::string>(&v)) return *s;
  throw Error(fmt::format("parameter '{}' is not a string", key));
}

}  // namespace aippms
