#pragma once
// A plugin's parameters bound to the fields of its settings, so that each is written once: the field's
// default in the settings struct is the parameter's default, and one line gives its name, help and range
// and reads it back:
//
//   struct Settings { long iterations = 100; double exploration = 1.0; };
//   SettingsSchema<Settings> schema;
//   schema.bind("iterations", &Settings::iterations, "simulations per planning step").at_least(1);
//   schema.bind("exploration", &Settings::exploration, "UCB constant").at_least(0);
//   ... descriptor parameters: schema.parameters(); reading: schema.read(values)
//
// A plugin writes its bindings as one function (BindParameters) and hands it to its descriptor
// (core/settings_descriptors.hpp, solver_descriptor), which makes the schema once and reads the settings.
//
// A choice of words held as an enum, a bool or the word itself is bound with bind_choice. A parameter whose value the
// settings hold in another form (a word or a number, say) is added with its own reader; one that the
// framework reads itself (a solver's `rollout`) with none.
#include <algorithm>
#include <concepts>
#include <deque>
#include <stdexcept>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "aippms/core/parameters.hpp"

namespace aippms {

template <class Settings>
class SettingsSchema {
 public:
  using Reader = std::function<void(const ParamValues&, Settings&)>;

  // An integer, real, boolean or text parameter stored in `field` (of Settings or of a base of it); its
  // default is Settings{}.*field.
  template <class Owner, class Field>
    requires std::derived_from<Settings, Owner>
  ParamSpec& bind(std::string name, Field Owner::*field, std::string help) {
    const Field value = Settings{}.*field;
    if constexpr (std::same_as<Field, bool>) {
      return add(ParamSpec::boolean(name, value, std::move(help)), field);
    } else if constexpr (std::integral<Field>) {
      return add(ParamSpec::integer(name, static_cast<std::int64_t>(value), std::move(help)), field);
    } else if constexpr (std::floating_point<Field>) {
      return add(ParamSpec::real(name, static_cast<double>(value), std::move(help)), field);
    } else {
      static_assert(std::same_as<Field, std::string>, "a bound field is an integer, a real, a bool or a string");
      return add(ParamSpec::text(name, value, std::move(help)), field);
    }
  }

  // A probability stored in the real `field`: a real parameter in [0, 1].
  template <class Owner>
    requires std::derived_from<Settings, Owner>
  ParamSpec& bind_probability(std::string name, double Owner::*field, std::string help) {
    return bind(std::move(name), field, std::move(help)).at_least(0.0).at_most(1.0);
  }

  // A choice parameter whose words stand for values of `field` (an enum or a bool, say): `words` pairs each
  // allowed word, in the order help shows them, with its value; the default is the word of
  // Settings{}.*field (one of the words, else an Error when the schema is made).
  template <class Owner, class Field>
    requires std::derived_from<Settings, Owner> && (!std::same_as<Field, std::string>)
  ParamSpec& bind_choice(std::string name, Field Owner::*field, std::vector<std::pair<std::string, Field>> words,
                         std::string help) {
    const Field value = Settings{}.*field;
    std::vector<std::string> allowed;
    std::optional<std::string> default_word;
    for (const auto& [word, meaning] : words) {
      allowed.push_back(word);
      if (!default_word && meaning == value) default_word = word;
    }
    if (!default_word)
      throw std::logic_error("parameter '" + name + "': its settings field's default is none of its words");
    ParamSpec spec = ParamSpec::choice(name, *default_word, std::move(allowed), std::move(help));
    return add(std::move(spec), [field, name, words = std::move(words)](const ParamValues& values, Settings& s) {
      const std::string& given = values.text(name);
      for (const auto& [word, meaning] : words)
        if (word == given) s.*field = meaning;
    });
  }

  // A choice parameter held as its word (a std::string field): `words` are the allowed ones, in the order
  // help shows them; the default is Settings{}.*field (one of the words, else an Error when the schema is
  // made), so it is written once, in the settings.
  template <class Owner>
    requires std::derived_from<Settings, Owner>
  ParamSpec& bind_choice(std::string name, std::string Owner::*field, std::vector<std::string> words,
                         std::string help) {
    std::string value = Settings{}.*field;
    if (std::find(words.begin(), words.end(), value) == words.end())
      throw std::logic_error("parameter '" + name + "': its settings field's default is none of its words");
    return add(ParamSpec::choice(std::move(name), std::move(value), std::move(words), std::move(help)), field);
  }

  // A parameter made elsewhere (a helper's, such as max_time_parameter) stored in `field`. Its default must
  // be the field's: a mismatch is an Error when the schema is made.
  template <class Owner, class Field>
    requires std::derived_from<Settings, Owner>
  ParamSpec& add(ParamSpec spec, Field Owner::*field) {
    const std::string name = spec.name;
    ParamSpec& added = add(std::move(spec), [field, name](const ParamValues& values, Settings& s) {
      if constexpr (std::same_as<Field, bool>) s.*field = values.boolean(name);
      else if constexpr (std::integral<Field>) s.*field = static_cast<Field>(values.integer(name));
      else if constexpr (std::floating_point<Field>) s.*field = static_cast<Field>(values.real(name));
      else s.*field = values.text(name);
    });
    check_default(added, Settings{}.*field);
    return added;
  }

  // A parameter read by `read` (null: declared here, read by the framework).
  ParamSpec& add(ParamSpec spec, Reader read = {}) {
    specs_.push_back(std::move(spec));
    readers_.push_back(std::move(read));
    return specs_.back();
  }

  std::vector<ParamSpec> parameters() const { return {specs_.begin(), specs_.end()}; }

  // The settings of resolved values: the defaults of Settings, then every parameter read into them.
  Settings read(const ParamValues& values) const {
    Settings s{};
    for (const auto& reader : readers_)
      if (reader) reader(values, s);
    return s;
  }

 private:
  template <class Field>
  static void check_default(const ParamSpec& spec, const Field& value) {
    bool same = false;
    if constexpr (std::same_as<Field, bool>) same = std::get<bool>(spec.default_value) == value;
    else if constexpr (std::integral<Field>) same = std::cmp_equal(std::get<std::int64_t>(spec.default_value), value);
    else if constexpr (std::floating_point<Field>) same = std::get<double>(spec.default_value) == value;
    else same = std::get<std::string>(spec.default_value) == value;
    if (!same) throw std::logic_error("parameter '" + spec.name + "': its default is not its settings field's");
  }

  std::deque<ParamSpec> specs_;  // a deque: bind() hands out references that later adds must not move
  std::vector<Reader> readers_;
};

// A function that binds a plugin's parameters to the fields of its Settings.
template <class Settings>
using BindParameters = void (*)(SettingsSchema<Settings>&);

// The schema `bind` makes, made once and shared by a descriptor's factories.
template <class Settings>
std::shared_ptr<const SettingsSchema<Settings>> shared_schema(BindParameters<Settings> bind) {
  auto schema = std::make_shared<SettingsSchema<Settings>>();
  bind(*schema);
  return schema;
}

}  // namespace aippms
