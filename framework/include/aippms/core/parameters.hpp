#pragma once
// Typed plugin parameters: a schema (ParamSpec) declared by each plugin, and resolved values (ParamValues)
// checked against it. Values come from defaults, `--set key=value` and experiment files.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "aippms/core/export.hpp"

namespace aippms {

enum class ParamType { integer, real, boolean, text, choice };
AIPPMS_API const char* to_string(ParamType type);

using ParamValue = std::variant<std::int64_t, double, bool, std::string>;
AIPPMS_API std::string format_value(const ParamValue& value);

struct AIPPMS_API ParamSpec {
  std::string name;
  ParamType type = ParamType::real;
  ParamValue default_value;
  std::string help;
  std::optional<double> min;  // inclusive bounds for integer and real
  std::optional<double> max;
  bool min_exclusive = false;  // e.g. a length scale must be > 0
  std::vector<std::string> choices;  // for choice
  // For text parameters whose value may be either a number or a word (e.g. rollout_depth = remaining | 5).
  std::vector<std::string> words;
  bool words_or_integer = true;  // with words: the number must be an integer (false: any real)

  static ParamSpec integer(std::string name, std::int64_t value, std::string help);
  static ParamSpec real(std::string name, double value, std::string help);
  static ParamSpec boolean(std::string name, bool value, std::string help);
  static ParamSpec text(std::string name, std::string value, std::string help);
  static ParamSpec choice(std::string name, std::string value, std::vector<std::string> choices, std::string help);
  ParamSpec&& at_least(double bound) &&;
  ParamSpec&& above(double bound) &&;  // exclusive lower bound
  ParamSpec&& at_most(double bound) &&;
  // The same on a spec held elsewhere (SettingsSchema::bind hands out references).
  ParamSpec& at_least(double bound) &;
  ParamSpec& above(double bound) &;
  ParamSpec& at_most(double bound) &;

  // "integer in [1, 1000000]", "one of belief|oracle", ...
  std::string allowed() const;
  // Parses text into a checked value; throws UsageError naming `component`, the key and what is allowed.
  ParamValue parse(const std::string& component, const std::string& text) const;
  // Checks a typed value (from an experiment file, say); throws UsageError the same way.
  ParamValue check(const std::string& component, const ParamValue& value) const;
};

// The resolved parameters of one component: every declared key has a value.
class AIPPMS_API ParamValues {
 public:
  ParamValues() = default;
  // Defaults of the schema.
  explicit ParamValues(const std::vector<ParamSpec>& schema);
  void set(const std::string& key, ParamValue value) { values_[key] = std::move(value); }
  bool has(const std::string& key) const { return values_.count(key) != 0; }
  const ParamValue& get(const std::string& key) const;
  std::int64_t integer(const std::string& key) const;
  double real(const std::string& key) const;  // accepts integer values too
  bool boolean(const std::string& key) const;
  const std::string& text(const std::string& key) const;
  const std::map<std::string, ParamValue>& all() const { return values_; }

 private:
  std::map<std::string, ParamValue> values_;
};

}  // namespace aippms
