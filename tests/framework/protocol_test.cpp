// The line protocol of `aippms serve`: request by request through ProtocolServer::handle, every error code,
// isolation of sessions, replay of a history, and the world role.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <thread>

#include "aippms/host/protocol.hpp"
#include "aippms/run/simulator.hpp"
#include "aippms/run/session.hpp"
#include "support/plugins.hpp"

namespace aippms::test {
namespace {

using nlohmann::json;

json send(ProtocolServer& server, std::string_view line) {
  const std::string response = server.handle(line);
  EXPECT_EQ(response.find('\n'), std::string::npos) << "a response is one line";
  return json::parse(response);
}
json send(ProtocolServer& server, const char* line) { return send(server, std::string_view(line)); }
json send(ProtocolServer& server, const std::string& line) { return send(server, std::string_view(line)); }
json send(ProtocolServer& server, const json& request) { return send(server, std::string_view(request.dump())); }

// The error code of a refused request (and that it was refused).
std::string code_of(const json& response) {
  EXPECT_FALSE(response["ok"].get<bool>()) << response.dump();
  if (response["ok"].get<bool>()) return "";
  EXPECT_TRUE(response["error"]["message"].is_string());
  EXPECT_FALSE(response["error"]["message"].get<std::string>().empty());
  return response["error"]["code"];
}

json ok(const json& response) {
  EXPECT_TRUE(response["ok"].get<bool>()) << response.dump();
  return response;
}

std::string create_tiger(ProtocolServer& server, const json& extra = json::object()) {
  json request = {{"op", "create"}, {"problem", "tiger"}, {"seed", 3}};
  request.update(extra);
  return ok(send(server, request))["session"];
}

TEST(Protocol, PlaysATigerEpisodeAsAnAippmsRunTrial) {
  ProtocolServer planners(plugins()), worlds(plugins(), "world");
  const json created = ok(send(planners, json{{"op", "create"}, {"problem", "tiger"}, {"seed", 3}, {"trial", 2}, {"id", "c1"}}));
  EXPECT_EQ(created["id"], "c1");  // echoed
  EXPECT_EQ(created["role"], "planner");
  EXPECT_EQ(created["configuration"]["solver"], "pomcp");
  EXPECT_EQ(created["configuration"]["origins"]["pomcp.max_depth"], "suggested by tiger");
  EXPECT_EQ(created["feasible"].size(), 3u);
  const std::string p = created["session"];
  const std::string w = ok(send(worlds, json{{"op", "create"}, {"problem", "tiger"}, {"seed", 3}, {"trial", 2}}))["session"];

  const auto config = configure_run(plugins(), {"tiger", "", "", {}});
  const TrialResult expected = run_trial(config, 3, 2);
  ASSERT_EQ(expected.status, "ok");
  std::size_t step = 0;
  for (json world = {{"done", false}}; !world["done"].get<bool>(); ++step) {
    const json decision = ok(send(planners, json{{"op", "act"}, {"session", p}}));
    ASSERT_LT(step, expected.steps.size());
    EXPECT_EQ(decision["action"]["name"], expected.steps[step].action_name);
    EXPECT_EQ(decision["statistics"]["iterations"], expected.steps[step].statistics.iterations);
    world = ok(send(worlds, json{{"op", "step"}, {"session", w}, {"action", decision["action"]["name"]}}));
    EXPECT_EQ(world["reward"].get<double>(), expected.steps[step].reward);
    ok(send(planners, json{{"op", "observe"}, {"session", p}, {"action", decision["action"]}, {"observation", world["observation"]}}));
  }
  EXPECT_EQ(step, expected.steps.size());
  const json finish = ok(send(worlds, json{{"op", "finish"}, {"session", w}}));
  EXPECT_TRUE(finish["success"].get<bool>());
  // The end: both sides refuse another step.
  EXPECT_EQ(code_of(send(planners, json{{"op", "act"}, {"session", p}})), "episode_over");
  EXPECT_EQ(code_of(send(worlds, json{{"op", "step"}, {"session", w}, {"action", 0}})), "episode_over");
  EXPECT_EQ(code_of(send(planners, json{{"op", "observe"}, {"session", p}, {"action", 0}, {"observation", "left"}})),
            "episode_over");
  // reset starts the same episode again.
  ok(send(planners, json{{"op", "reset"}, {"session", p}}));
  EXPECT_EQ(ok(send(planners, json{{"op", "act"}, {"session", p}}))["action"]["name"], expected.steps[0].action_name);
}

TEST(Protocol, EveryBadRequestGetsItsErrorCodeAndTheServerGoesOn) {
  ProtocolServer server(plugins(), "planner", ProtocolLimits{.max_sessions = 3});
  const std::string p = create_tiger(server);
  EXPECT_EQ(code_of(send(server, "")), "bad_json");
  EXPECT_EQ(code_of(send(server, "{\"op\": \"act\"")), "bad_json");
  EXPECT_EQ(code_of(send(server, "{\"op\": NaN}")), "bad_json");
  EXPECT_EQ(code_of(send(server, "[1, 2]")), "bad_request");
  EXPECT_EQ(code_of(send(server, "{}")), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", 7}})), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "fly"}})), "unknown_op");
  EXPECT_EQ(code_of(send(server, json{{"op", "act"}})), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "act"}, {"session", "p999"}})), "unknown_session");
  EXPECT_EQ(code_of(send(server, json{{"op", "step"}, {"session", p}, {"action", 0}})), "wrong_role");
  EXPECT_EQ(code_of(send(server, json{{"op", "observe"}, {"session", p}, {"observation", "left"}})), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "observe"}, {"session", p}, {"action", "jump"}, {"observation", "left"}})),
            "bad_action");
  EXPECT_EQ(code_of(send(server, json{{"op", "observe"}, {"session", p}, {"action", 5}, {"observation", "left"}})),
            "bad_action");
  EXPECT_EQ(code_of(send(server, json{{"op", "observe"}, {"session", p}, {"action", 0}, {"observation", "NaN"}})),
            "bad_observation");
  EXPECT_EQ(code_of(send(server, json{{"op", "observe"}, {"session", p}, {"action", 0}, {"observation", {1, 2}}})),
            "bad_observation");
  EXPECT_EQ(code_of(send(server, json{{"op", "observe"}, {"session", p}, {"action", 0}})), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "belief"}, {"session", p}, {"samples", -1}})), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "belief"}, {"session", p}, {"samples", 5000}})), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "create"}, {"problem", "tigre"}})), "usage");
  EXPECT_EQ(code_of(send(server, json{{"op", "create"}, {"problem", "tiger"}, {"settings", {{"listen_accuracy", 2}}}})),
            "usage");
  EXPECT_EQ(code_of(send(server, json{{"op", "create"}, {"problem", "tiger"}, {"settings", {{"nonsense", 1}}}})), "usage");
  EXPECT_EQ(code_of(send(server, json{{"op", "create"}, {"problem", "tiger"}, {"settings", 5}})), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "create"}, {"problem", "tiger"}, {"settings", {{"horizon", {1}}}}})),
            "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "create"}, {"problem", "tiger"}, {"seed", -1}})), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "create"}, {"problem", "tiger"}, {"trial", 0}})), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "create"}, {"problem", "tiger"}, {"role", "judge"}})), "bad_request");
  EXPECT_EQ(code_of(send(server, json{{"op", "create"}, {"problem", "tiger"}, {"settings", {"planner_model=oracle"}}})),
            "usage");
  // 10,000 brackets: refused before the JSON parser (which recurses per level) sees them.
  EXPECT_EQ(code_of(send(server, std::string(10000, '[') + std::string(10000, ']'))), "too_deep");
  EXPECT_EQ(code_of(send(server, "{\"op\":\"create\",\"x\":" + std::string(10000, '{'))), "too_deep");
  // Brackets inside strings do not count.
  EXPECT_EQ(code_of(send(server, json{{"op", "fly"}, {"note", std::string(200, '[')}})), "unknown_op");
  // The session is untouched by all of that: it plays as a fresh one does.
  const std::string fresh = create_tiger(server);
  for (int i = 0; i < 3; ++i) {
    const json a = ok(send(server, json{{"op", "act"}, {"session", p}}));
    const json b = ok(send(server, json{{"op", "act"}, {"session", fresh}}));
    EXPECT_EQ(a["action"], b["action"]);
    ok(send(server, json{{"op", "observe"}, {"session", p}, {"action", "listen"}, {"observation", "left"}}));
    ok(send(server, json{{"op", "observe"}, {"session", fresh}, {"action", "listen"}, {"observation", "left"}}));
  }
  // The server holds at most max_sessions.
  create_tiger(server);
  EXPECT_EQ(code_of(send(server, json{{"op", "create"}, {"problem", "tiger"}})), "too_many_sessions");
  ok(send(server, json{{"op", "close"}, {"session", fresh}}));
  EXPECT_EQ(server.open_sessions(), 2u);
  EXPECT_EQ(code_of(send(server, json{{"op", "close"}, {"session", fresh}})), "unknown_session");
  create_tiger(server);
  EXPECT_EQ(ok(send(server, json{{"op", "sessions"}}))["sessions"].size(), 3u);
}

TEST(Protocol, RefusesInfeasibleActionsAndWrongReadingsOfAFieldProblem) {
  ProtocolServer server(plugins());
  const json created = ok(send(server, json{{"op", "create"}, {"problem", "rover"},
                                            {"settings", {"size=5", "budget=14", "iterations=10"}}}));
  const std::string p = created["session"];
  EXPECT_TRUE(created["field"].get<bool>());
  // From the bottom-left corner the rover cannot go down.
  EXPECT_EQ(code_of(send(server, json{{"op", "observe"}, {"session", p}, {"action", "down"},
                                      {"observation", {{"readings", {{{"value", 0.1}}}}}}})),
            "infeasible_action");
  for (const char* bad : {R"({"readings":[]})", R"({"readings":[{"value":0.1,"sensor":4}]})",
                          R"({"readings":[{"value":"NaN"}]})", R"({"readings":[{"value":0.1}],"colour":1})",
                          R"({"location":3,"readings":[{"value":0.1}]})"})
    EXPECT_EQ(code_of(send(server, json{{"op", "observe"}, {"session", p}, {"action", "up"}, {"observation", json::parse(bad)}})),
              "bad_observation")
        << bad;
  const json belief = ok(send(server, json{{"op", "belief"}, {"session", p}, {"samples", 2}}));
  EXPECT_EQ(belief["steps"], 0);
  ASSERT_EQ(belief["field"]["mean"].size(), 25u);
  double trace = 0.0;
  for (const auto& v : belief["field"]["variance"]) trace += v.get<double>();
  EXPECT_NEAR(belief["field"]["trace_sigma"].get<double>(), trace, 1e-9 * trace);
  ASSERT_EQ(belief["samples"].size(), 2u);
  EXPECT_EQ(belief["samples"][0]["field"].size(), 25u);
}

TEST(Protocol, AHistoryRebuildsTheBelief) {
  ProtocolServer server(plugins());
  const json settings = {"size=5", "budget=14", "iterations=10"};
  const std::string p = ok(send(server, json{{"op", "create"}, {"problem", "rover"}, {"settings", settings}}))["session"];
  json history = json::array();
  for (const auto& [action, value] : std::vector<std::pair<std::string, double>>{{"up", 0.4}, {"right", 0.9}, {"drill", 0.9}}) {
    const json observation = action == "drill" ? json{{"readings", {{{"sensor", 1}, {"value", value}}}}}
                                               : json{{"readings", {{{"sensor", 0}, {"value", value}}}}};
    ok(send(server, json{{"op", "observe"}, {"session", p}, {"action", action}, {"observation", observation}}));
    history.push_back({{"action", action}, {"observation", observation}});
  }
  const json rebuilt = ok(send(server, json{{"op", "create"}, {"problem", "rover"}, {"settings", settings}, {"history", history}}));
  EXPECT_EQ(rebuilt["steps"], 3);
  const json a = ok(send(server, json{{"op", "belief"}, {"session", p}}));
  const json b = ok(send(server, json{{"op", "belief"}, {"session", rebuilt["session"]}}));
  EXPECT_EQ(a["field"], b["field"]);
  // A history with a bad entry names it and opens nothing.
  history.push_back({{"action", "up"}, {"observation", {{"readings", json::array()}}}});
  const json refused = send(server, json{{"op", "create"}, {"problem", "rover"}, {"settings", settings}, {"history", history}});
  EXPECT_EQ(code_of(refused), "bad_observation");
  EXPECT_NE(refused["error"]["message"].get<std::string>().find("history entry 3"), std::string::npos);
  EXPECT_EQ(server.open_sessions(), 2u);
}

TEST(Protocol, AProblemWithoutObservationTextIsRefusedNamingTheCapability) {
  const Registry registry(std::vector<std::filesystem::path>{AIPPMS_TEST_PLUGIN_DIR, AIPPMS_TEST_FIXTURE_DIR "/mute"});
  ProtocolServer server(registry);
  const json refused = send(server, json{{"op", "create"}, {"problem", "fixture_mute_problem"}});
  ASSERT_EQ(code_of(refused), "no_observation_text") << refused.dump();
  EXPECT_NE(refused["error"]["message"].get<std::string>().find("ObservationText"), std::string::npos);
  EXPECT_EQ(server.open_sessions(), 0u);
}

TEST(Protocol, APluginThatThrowsIsAPluginErrorAndTheSessionGoesOn) {
  const Registry registry(std::vector<std::filesystem::path>{AIPPMS_TEST_PLUGIN_DIR, AIPPMS_TEST_FIXTURE_DIR "/good"});
  ProtocolServer server(registry);
  // The fixture rollout throws on its third call: the first act's rollouts reach it.
  const json created = send(server, json{{"op", "create"}, {"problem", "tiger"}, {"solver", "pomcp"},
                                         {"settings", {"rollout=fixture_failing_rollout", "tree_queries=20"}}});
  ASSERT_TRUE(created["ok"].get<bool>()) << created.dump();
  const json failed = send(server, json{{"op", "act"}, {"session", created["session"]}});
  EXPECT_EQ(code_of(failed), "plugin_error");
  EXPECT_NE(failed["error"]["message"].get<std::string>().find("fixture_failing_rollout"), std::string::npos)
      << failed.dump();
  // The session is still there and still takes observations.
  ok(send(server, json{{"op", "observe"}, {"session", created["session"]}, {"action", "listen"}, {"observation", "left"}}));
  // A solver that throws when it is made is refused at create, naming it.
  const json refused = send(server, json{{"op", "create"}, {"problem", "tiger"}, {"solver", "fixture_throwing"}});
  EXPECT_TRUE(code_of(refused) == "plugin_error" || code_of(refused) == "usage") << refused.dump();
  EXPECT_NE(refused["error"]["message"].get<std::string>().find("fixture_throwing"), std::string::npos) << refused.dump();
}

TEST(Protocol, SessionsOnSeveralThreadsAtOnceMakeTheirOwnEpisodes) {
  ProtocolServer server(plugins());
  auto episode = [&](const std::string& session) {
    std::vector<std::string> actions;
    for (int i = 0; i < 6; ++i) {
      const json d = ok(send(server, json{{"op", "act"}, {"session", session}}));
      actions.push_back(d["action"]["name"]);
      ok(send(server, json{{"op", "observe"}, {"session", session}, {"action", d["action"]["index"]},
                           {"observation", i % 3 ? "left" : "right"}}));
    }
    return actions;
  };
  const auto expected = episode(create_tiger(server));
  std::vector<std::vector<std::string>> got(4);
  std::vector<std::string> ids;
  for (int t = 0; t < 4; ++t) ids.push_back(create_tiger(server));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) threads.emplace_back([&, t] { got[t] = episode(ids[t]); });
  for (auto& t : threads) t.join();
  for (const auto& g : got) EXPECT_EQ(g, expected);
}

TEST(Protocol, TheWorldReportsTheEvaluationOfAFieldProblem) {
  ProtocolServer worlds(plugins(), "world");
  const json created = ok(send(worlds, json{{"op", "create"}, {"problem", "rover"},
                                            {"settings", {"size=5", "budget=14", "evaluation_every=2"}}}));
  EXPECT_EQ(created["evaluation"]["every"], 2);
  EXPECT_TRUE(created["evaluation"]["trace_sigma"].is_number());
  const std::string w = created["session"];
  EXPECT_EQ(code_of(send(worlds, json{{"op", "act"}, {"session", w}})), "wrong_role");
  EXPECT_EQ(code_of(send(worlds, json{{"op", "step"}, {"session", w}, {"action", "down"}})), "infeasible_action");
  const json first = ok(send(worlds, json{{"op", "step"}, {"session", w}, {"action", "up"}}));
  EXPECT_TRUE(first["trace_sigma"].is_null());  // measured every second step
  EXPECT_EQ(first["observation"]["readings"].size(), 1u);
  EXPECT_EQ(first["location"], first["observation"]["location"]);
  const json second = ok(send(worlds, json{{"op", "step"}, {"session", w}, {"action", "up"}}));
  EXPECT_TRUE(second["trace_sigma"].is_number());
  ok(send(worlds, json{{"op", "step"}, {"session", w}, {"action", "up"}}));
  const json finish = ok(send(worlds, json{{"op", "finish"}, {"session", w}}));
  EXPECT_TRUE(finish["trace_sigma"].is_number());  // the skipped last step, measured at the end
  EXPECT_EQ(finish["failure"], "ended away from the goal");
  EXPECT_FALSE(finish["success"].get<bool>());
}

}  // namespace
}  // namespace aippms::test
