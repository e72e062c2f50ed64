#include "aippms/parameters.hpp"

#include <gtest/gtest.h>

#include "aippms/error.hpp"

namespace aippms {
namespace {

std::string error_of(const ParamSpec& spec, const std::string& text) {
  try {
    spec.parse("comp", text);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(Parameters, ParsesEachTypeAndChecksRanges) {
  const auto count = ParamSpec::integer("count", 3, "").at_least(1).at_most(10);
  EXPECT_EQ(std::get<std::int64_t>(count.parse("c", "10")), 10);
  EXPECT_EQ(error_of(count, "11"), "comp: parameter 'count' = '11' is not allowed: expected an integer in [1, 10]");
  EXPECT_EQ(error_of(count, "2.5"), "comp: parameter 'count' = '2.5' is not allowed: expected an integer in [1, 10]");
  EXPECT_EQ(error_of(count, ""), "comp: parameter 'count' = '' is not allowed: expected an integer in [1, 10]");

  const auto scale = ParamSpec::real("scale", 1.0, "").above(0.0);
  EXPECT_DOUBLE_EQ(std::get<double>(scale.parse("c", "1e-3")), 1e-3);
  EXPECT_EQ(error_of(scale, "0"), "comp: parameter 'scale' = '0' is not allowed: expected a number in (0, inf)");
  EXPECT_EQ(error_of(scale, "nan"), "comp: parameter 'scale' = 'nan' is not allowed: expected a number in (0, inf)");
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

TEST(Parameters, ValuesStartAtDefaults) {
  ParamValues values({ParamSpec::integer("n", 7, ""), ParamSpec::text("s", "x", "")});
  EXPECT_EQ(values.integer("n"), 7);
  EXPECT_DOUBLE_EQ(values.real("n"), 7.0);
  EXPECT_EQ(values.text("s"), "x");
  EXPECT_THROW(values.get("missing"), Error);
}

}  // namespace
}  // namespace aippms
