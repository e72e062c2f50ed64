// Every parameter every plugin of the registry declares, checked against its own schema: the default is
// allowed and reads back as itself; a value just past each bound, a word that is not a choice, a number
// that is not finite, text where a number belongs, are refused, with a message naming the plugin and
// the parameter. Generated from the ParamSpecs, so a new plugin's parameters are checked the day it exists.
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <sstream>

#include "aippms/core/error.hpp"
#include "aippms/host/configuration.hpp"
#include "support/plugins.hpp"
#include "support/usage_error.hpp"

namespace aippms::test {
namespace {

struct Declared {
  const PluginRecord* plugin;
  ParamSpec spec;
};

std::vector<Declared> every_parameter() {
  std::vector<Declared> out;
  for (const auto& record : plugins().plugins())
    for (const auto& spec : record.descriptor.parameters) out.push_back({&record, spec});
  for (const auto& spec : run_parameters()) out.push_back({nullptr, spec});
  return out;
}

std::string owner(const Declared& d) { return d.plugin ? d.plugin->descriptor.name : "run"; }

// The refusal of `text`, or "" if it was accepted.
std::string refusal(const Declared& d, const std::string& text) {
  return test::usage_error_of([&] { d.spec.parse(owner(d), text); });
}

void expect_refused(const Declared& d, const std::string& text) {
  const std::string why = refusal(d, text);
  ASSERT_FALSE(why.empty()) << owner(d) << "." << d.spec.name << " accepted '" << text << "' (allowed: "
                            << d.spec.allowed() << ")";
  EXPECT_NE(why.find(owner(d)), std::string::npos) << why;
  EXPECT_NE(why.find(d.spec.name), std::string::npos) << why;
}

// A number as text, exactly.
std::string text_of(double v) { return fmt::format("{}", v); }

TEST(ParameterConformance, EveryParameterSaysWhatItIs) {
  for (const auto& d : every_parameter()) EXPECT_FALSE(d.spec.help.empty()) << owner(d) << "." << d.spec.name;
}

// The defaults that carry a meaning (the paper's settings, the classic problems' definitions), for the
// in-tree plugins, in one table: a changed default fails here.
TEST(ParameterConformance, InTreeDefaultsAreThePublishedOnes) {
  const std::vector<std::pair<std::string, std::string>> expected{
      {"mcts_dpw", "iterations=100 depth=5 exploration=1 k_action=10000 alpha_action=0.5 k_state=0.5 "
                   "alpha_state=0.5 rollout=random rollout_depth=remaining max_time_ms=0"},
      {"rover", "size=10 sample_types=10 budget=100 sigma_s=0.1 drill_cost=3 info_weight=0.1"},
      {"isrs", "size=10 rocks=10 beacons=10 good_probability=0.5 budget=100 info_weight=0.6 near_cost=0.5 "
               "near_efficiency=2.5 far_cost=2 far_efficiency=10"},
      {"survey", "graph= nodes=50 start=first goal=last sense_wide_cost=0.5 sense_point_cost=2 levels=11"},
      {"tiger", "listen_accuracy=0.85 discount=0.95 horizon=10"},
      {"rocksample", "size=4 rocks=4 half_efficiency_distance=20 layout=standard default_policy=checks knowledge=policy"},
      {"light_dark", "radius=60 light=10 min_noise=0.0001 initial_halfwidth=30 discount=0.95"},
      {"tag", "move_away_probability=0.8 upper_bound=mdp default_policy=sweep"},
  };
  for (const auto& [plugin, pairs] : expected) {
    const ParamValues defaults(plugins().require(plugin).descriptor.parameters);
    std::istringstream words(pairs);
    for (std::string pair; words >> pair;) {
      const std::string key = pair.substr(0, pair.find('=')), value = pair.substr(pair.find('=') + 1);
      ASSERT_TRUE(defaults.has(key)) << plugin << "." << key;
      EXPECT_EQ(format_value(defaults.get(key)), value) << plugin << "." << key;
    }
  }
  // planner_model is the run's, declared once for every problem.
  for (const PluginRecord* record : plugins().of_kind(PluginKind::problem))
    EXPECT_FALSE(ParamValues(record->descriptor.parameters).has("planner_model")) << record->descriptor.name;
  EXPECT_EQ(ParamValues(run_parameters()).text("planner_model"), "belief");
}

TEST(ParameterConformance, EveryDefaultIsAllowedAndReadsBackAsItself) {
  int parameters = 0;
  for (const auto& d : every_parameter()) {
    SCOPED_TRACE(owner(d) + "." + d.spec.name);
    const ParamValue checked = d.spec.check(owner(d), d.spec.default_value);
    EXPECT_EQ(format_value(d.spec.parse(owner(d), format_value(checked))), format_value(checked));
    ++parameters;
  }
  EXPECT_GT(parameters, 50);
}

TEST(ParameterConformance, EveryBoundIsEnforcedWithAMessageNamingThePluginAndTheParameter) {
  int bounds = 0;
  for (const auto& d : every_parameter()) {
    const ParamSpec& s = d.spec;
    const bool numeric = s.type == ParamType::integer || s.type == ParamType::real || !s.words.empty();
    if (!numeric) continue;
    SCOPED_TRACE(owner(d) + "." + s.name);
    const bool integral = s.type == ParamType::integer || (!s.words.empty() && s.words_or_integer);
    if (s.min) {
      // Below the bound: the bound itself when exclusive, else the next representable value below (one
      // below for integers).
      const double below = s.min_exclusive ? *s.min : integral ? std::floor(*s.min) - 1.0
                                                              : std::nextafter(*s.min, -std::numeric_limits<double>::infinity());
      if (std::abs(below) < 9e15) {
        expect_refused(d, integral ? fmt::format("{:.0f}", below) : text_of(below));
        ++bounds;
      }
      if (!s.min_exclusive && std::abs(*s.min) < 9e15) {
        EXPECT_EQ(refusal(d, integral ? fmt::format("{:.0f}", std::ceil(*s.min)) : text_of(*s.min)), "")
            << "the bound itself is allowed";
      }
    }
    if (s.max && std::abs(*s.max) < 9e15) {
      const double above = integral ? std::floor(*s.max) + 1.0 : std::nextafter(*s.max, std::numeric_limits<double>::infinity());
      expect_refused(d, integral ? fmt::format("{:.0f}", above) : text_of(above));
      EXPECT_EQ(refusal(d, integral ? fmt::format("{:.0f}", std::floor(*s.max)) : text_of(*s.max)), "")
          << "the bound itself is allowed";
      ++bounds;
    }
    for (const char* not_finite : {"nan", "inf", "-inf", "1e999"}) expect_refused(d, not_finite);
    if (s.words.empty()) expect_refused(d, "twelve");
    if (integral) expect_refused(d, "2.5");
  }
  EXPECT_GT(bounds, 30);
}

TEST(ParameterConformance, EveryChoiceRefusesAWordItDoesNotOffer) {
  for (const auto& d : every_parameter()) {
    if (d.spec.type != ParamType::choice) continue;
    SCOPED_TRACE(owner(d) + "." + d.spec.name);
    expect_refused(d, "no_such_choice");
    for (const auto& c : d.spec.choices) EXPECT_EQ(refusal(d, c), "") << c;
  }
}

TEST(ParameterConformance, EveryBooleanTakesTrueAndFalseOnly) {
  for (const auto& d : every_parameter()) {
    if (d.spec.type != ParamType::boolean) continue;
    SCOPED_TRACE(owner(d) + "." + d.spec.name);
    EXPECT_EQ(refusal(d, "true"), "");
    EXPECT_EQ(refusal(d, "false"), "");
    expect_refused(d, "maybe");
  }
}

}  // namespace
}  // namespace aippms::test
