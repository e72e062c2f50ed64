#include "aippms/core/parameters.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "aippms/core/error.hpp"
#include "aippms/core/settings_schema.hpp"
#include "support/usage_error.hpp"

namespace aippms {
namespace {

std::string error_of(const ParamSpec& spec, const std::string& text) {
  return test::usage_error_of([&] { spec.parse("comp", text); });
}

TEST(Parameters, ParsesEachTypeAndChecksRanges) {
  const auto count = ParamSpec::integer("count", 3, "").at_least(1).at_most(10);
  EXPECT_EQ(std::get<std::int64_t>(count.parse("c", "10")), 10);
  EXPECT_EQ(error_of(count, "11"), "comp: parameter 'count' = '11' is not allowed: expected an integer in [1, 10]");
  EXPECT_EQ(error_of(count, "2.5"), "comp: parameter 'count' = '2.5' is not allowed: expected an integer in [1, 10], "
                                    "written in digits (no decimal point, exponent, nan or inf)");
  EXPECT_EQ(error_of(count, ""), "comp: parameter 'count' = '' is not allowed: expected an integer in [1, 10]");

  const auto scale = ParamSpec::real("scale", 1.0, "").above(0.0);
  EXPECT_DOUBLE_EQ(std::get<double>(scale.parse("c", "1e-3")), 1e-3);
  EXPECT_EQ(error_of(scale, "0"), "comp: parameter 'scale' = '0' is not allowed: expected a number in (0, inf)");
  EXPECT_EQ(error_of(scale, "nan"),
            "comp: parameter 'scale' = 'nan' is not allowed: expected a finite number in (0, inf)");
  EXPECT_NE(error_of(scale, "abc"), "");

  const auto flag = ParamSpec::boolean("flag", false, "");
  EXPECT_TRUE(std::get<bool>(flag.parse("c", "true")));
  EXPECT_FALSE(std::get<bool>(flag.parse("c", "0")));
  EXPECT_EQ(error_of(flag, "maybe"), "comp: parameter 'flag' = 'maybe' is not allowed: expected true or false");

  const auto mode = ParamSpec::choice("mode", "a", {"a", "b"}, "");
  EXPECT_EQ(std::get<std::string>(mode.parse("c", "b")), "b");
  EXPECT_EQ(error_of(mode, "c"), "comp: parameter 'mode' = 'c' is not allowed: expected one of a|b");
}

TEST(Parameters, TextWithWordsTakesAWordOrABoundedInteger) {
  auto depth = ParamSpec::text("rollout_depth", "remaining", "").at_least(0);
  depth.words = {"remaining"};
  EXPECT_EQ(std::get<std::string>(depth.parse("c", "remaining")), "remaining");
  EXPECT_EQ(std::get<std::string>(depth.parse("c", "50")), "50");
  EXPECT_EQ(depth.allowed(), "remaining or an integer in [0, inf)");
  EXPECT_NE(error_of(depth, "-1"), "");
  EXPECT_NE(error_of(depth, "soon"), "");
}

TEST(Parameters, CheckAcceptsTypedValuesFromFiles) {
  const auto budget = ParamSpec::real("budget", 100.0, "").above(0.0);
  EXPECT_DOUBLE_EQ(std::get<double>(budget.check("c", std::int64_t{30})), 30.0);
  EXPECT_THROW(budget.check("c", std::string("thirty")), UsageError);
  const auto size = ParamSpec::integer("size", 10, "").at_least(2);
  EXPECT_EQ(std::get<std::int64_t>(size.check("c", 4.0)), 4);
  EXPECT_THROW(size.check("c", 4.5), UsageError);
}

// Plugins keep integer parameters in an int: a value past int's range would wrap there (4294967297 -> 1).
TEST(Parameters, AnIntegerWithoutADeclaredBoundStaysWithinInt) {
  const auto depth = ParamSpec::integer("depth", 5, "").at_least(1);
  EXPECT_EQ(std::get<std::int64_t>(depth.parse("c", "2147483647")), 2147483647);
  const std::string limit = "is not allowed: expected an integer in [1, 2147483647] (an integer parameter without a "
                            "declared bound is limited to 32 bits)";
  for (const char* text : {"2147483648", "4294967297", "9223372036854775807", "99999999999999999999"})
    EXPECT_EQ(error_of(depth, text), std::string("comp: parameter 'depth' = '") + text + "' " + limit) << text;
  EXPECT_THROW(depth.check("c", std::int64_t{4294967297}), UsageError);
  EXPECT_THROW(depth.check("c", 4294967297.0), UsageError);
  EXPECT_EQ(error_of(depth, "-99999999999999999999"),
            "comp: parameter 'depth' = '-99999999999999999999' is not allowed: expected an integer in [1, 2147483647]");

  const auto offset = ParamSpec::integer("offset", 0, "");
  EXPECT_EQ(std::get<std::int64_t>(offset.parse("c", "-2147483648")), -2147483648);
  EXPECT_EQ(error_of(offset, "-2147483649"),
            "comp: parameter 'offset' = '-2147483649' is not allowed: expected an integer in [-2147483648, "
            "2147483647] (an integer parameter without a declared bound is limited to 32 bits)");
  // A declared bound is the plugin's word: it may be wider than int, and its message is the declared range.
  const auto wide = ParamSpec::integer("count", 1, "").at_least(0).at_most(1e12);
  EXPECT_EQ(std::get<std::int64_t>(wide.parse("c", "4294967297")), 4294967297);
  const auto size = ParamSpec::integer("size", 10, "").at_least(2).at_most(1000);
  EXPECT_EQ(error_of(size, "99999999999999999999"),
            "comp: parameter 'size' = '99999999999999999999' is not allowed: expected an integer in [2, 1000]");
}

TEST(Parameters, AnIntegerIsWrittenInDigits) {
  const auto size = ParamSpec::integer("size", 10, "").at_least(2).at_most(1000);
  for (const char* text : {"1e3", "10.0", "inf", "nan"})
    EXPECT_EQ(error_of(size, text), std::string("comp: parameter 'size' = '") + text +
                                        "' is not allowed: expected an integer in [2, 1000], written in digits (no "
                                        "decimal point, exponent, nan or inf)")
        << text;
  EXPECT_EQ(error_of(size, "ten"), "comp: parameter 'size' = 'ten' is not allowed: expected an integer in [2, 1000]");
}

TEST(Parameters, ANumberMustBeFinite) {
  const auto weight = ParamSpec::real("weight", 1.0, "");
  for (const char* text : {"nan", "inf", "-inf", "infinity"})
    EXPECT_EQ(error_of(weight, text),
              std::string("comp: parameter 'weight' = '") + text + "' is not allowed: expected a finite number")
        << text;
  EXPECT_THROW(weight.check("c", std::numeric_limits<double>::infinity()), UsageError);
  for (const char* text : {"1e999", "-1e999", "1e-999"})
    EXPECT_EQ(error_of(weight, text), std::string("comp: parameter 'weight' = '") + text +
                                          "' is not allowed: it is beyond the range of a double (magnitudes from "
                                          "about 2.2e-308 to 1.8e308, or 0); expected a number")
        << text;
  auto scale = ParamSpec::text("length_scale", "problem", "");
  scale.words = {"problem"};
  scale.words_or_integer = false;
  scale.min = 0.0;
  scale.min_exclusive = true;
  EXPECT_EQ(error_of(scale, "inf"),
            "comp: parameter 'length_scale' = 'inf' is not allowed: expected problem or a finite number in (0, inf)");
  EXPECT_EQ(std::get<std::string>(scale.parse("c", "1e-3")), "1e-3");
}

// A word-or-integer text is read by the plugin as an integer: "1e3" must not reach it as "1".
TEST(Parameters, AWordOrIntegerTextIsHandedOnInDigits) {
  auto depth = ParamSpec::text("rollout_depth", "remaining", "").at_least(0);
  depth.words = {"remaining"};
  EXPECT_EQ(std::get<std::string>(depth.parse("c", "1e3")), "1000");
  EXPECT_EQ(std::get<std::string>(depth.parse("c", "5.0")), "5");
  EXPECT_EQ(std::get<std::string>(depth.check("c", 7.0)), "7");
  EXPECT_EQ(std::get<std::string>(depth.parse("c", "9007199254740993")), "9007199254740993");  // digits as given
  EXPECT_NE(error_of(depth, "1e20"), "");
  EXPECT_NE(error_of(depth, "inf"), "");
}

TEST(Parameters, ValuesStartAtDefaults) {
  ParamValues values({ParamSpec::integer("n", 7, ""), ParamSpec::text("s", "x", "")});
  EXPECT_EQ(values.integer("n"), 7);
  EXPECT_DOUBLE_EQ(values.real("n"), 7.0);
  EXPECT_EQ(values.text("s"), "x");
  EXPECT_THROW(values.get("missing"), Error);
}

enum class Shade { light, dark };
struct ShadeSettings {
  Shade shade = Shade::dark;
};

TEST(Parameters, ABoundChoiceDefaultsToTheFieldsWordAndReadsEachWordIntoItsValue) {
  SettingsSchema<ShadeSettings> schema;
  schema.bind_choice("shade", &ShadeSettings::shade, {{"light", Shade::light}, {"dark", Shade::dark}}, "help");
  const ParamSpec spec = schema.parameters().front();
  EXPECT_EQ(spec.type, ParamType::choice);
  EXPECT_EQ(spec.choices, (std::vector<std::string>{"light", "dark"}));
  EXPECT_EQ(std::get<std::string>(spec.default_value), "dark");
  ParamValues values(schema.parameters());
  EXPECT_EQ(schema.read(values).shade, Shade::dark);
  values.set("shade", std::string("light"));
  EXPECT_EQ(schema.read(values).shade, Shade::light);
  // A default that no word stands for is a mistake in the plugin, found when its schema is made.
  SettingsSchema<ShadeSettings> unlisted;
  EXPECT_THROW(unlisted.bind_choice("shade", &ShadeSettings::shade, {{"light", Shade::light}}, "help"), std::logic_error);
}

TEST(Parameters, AChoiceHeldAsItsWordDefaultsToTheFieldsWord) {
  struct Paint {
    std::string colour = "green";
  };
  SettingsSchema<Paint> schema;
  schema.bind_choice("colour", &Paint::colour, {"red", "green"}, "help");
  const ParamSpec spec = schema.parameters().front();
  EXPECT_EQ(spec.type, ParamType::choice);
  EXPECT_EQ(spec.choices, (std::vector<std::string>{"red", "green"}));
  EXPECT_EQ(std::get<std::string>(spec.default_value), "green");
  ParamValues values(schema.parameters());
  EXPECT_EQ(schema.read(values).colour, "green");
  values.set("colour", std::string("red"));
  EXPECT_EQ(schema.read(values).colour, "red");
  EXPECT_NE(error_of(spec, "blue"), "");
  SettingsSchema<Paint> unlisted;
  EXPECT_THROW(unlisted.bind_choice("colour", &Paint::colour, {"red"}, "help"), std::logic_error);
}

TEST(Parameters, ABoundProbabilityIsARealInZeroOne) {
  struct Odds {
    double p = 0.25;
  };
  SettingsSchema<Odds> schema;
  const ParamSpec& spec = schema.bind_probability("p", &Odds::p, "help");
  EXPECT_EQ(std::get<double>(spec.default_value), 0.25);
  EXPECT_EQ(std::get<double>(spec.parse("c", "1")), 1.0);
  EXPECT_NE(error_of(spec, "1.5"), "");
  EXPECT_NE(error_of(spec, "-0.1"), "");
}

}  // namespace
}  // namespace aippms
