// session_loop: a planner session in a loop of one's own, through the installed aippms package.
//   session_loop [--problem NAME] [--set key=value]... [--seed S] [--trials N]
// Trial t makes the same decisions and returns as trial t of `aippms run --problem NAME --seed S`: the
// session and the world draw from the random streams of (S, t) (session.hpp, world.hpp).
#include <cstdint>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <aippms/core/error.hpp>
#include <aippms/core/observation_text.hpp>
#include <aippms/host/configuration.hpp>
#include <aippms/host/registry.hpp>
#include <aippms/run/session.hpp>
#include <aippms/run/world.hpp>

namespace {

struct Options {
  aippms::SessionRequest request{.problem = "tiger"};
  std::uint64_t seed = 1;  // the defaults of `aippms run`
  int trials = 1;
};

Options parse(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 == argc) throw aippms::UsageError("missing value after " + flag);
    const std::string value = argv[++i];
    try {
      if (flag == "--problem") options.request.problem = value;
      else if (flag == "--set") options.request.settings.push_back(aippms::parse_setting(value));
      else if (flag == "--seed") options.seed = std::stoull(value);
      else if (flag == "--trials") options.trials = std::stoi(value);
      else throw aippms::UsageError("unknown option " + flag);
    } catch (const std::logic_error&) {  // std::stoull and std::stoi: not a number
      throw aippms::UsageError(flag + " takes a number, not '" + value + "'");
    }
  }
  return options;
}

}  // namespace

int main(int argc, char** argv) try {
  const Options options = parse(argc, argv);
  // The installed plugins are found next to the installed libaippms; AIPPMS_PLUGIN_PATH adds others.
  const aippms::Registry registry(aippms::Registry::default_search_path({}));
  // Defaults, the problem's suggestions and every refusal, as `aippms run` resolves them. The registry
  // outlives the configuration, which outlives the sessions.
  const auto config =
      std::make_shared<const aippms::RunConfiguration>(aippms::configure_run(registry, options.request));

  for (int t = 1; t <= options.trials; ++t) {
    // The planner's side and the world's. The world stands in for a robot: a real robot would execute the
    // action and report its readings instead of SimulatedWorld::step.
    aippms::Session session(config, options.seed, t);
    aippms::SimulatedWorld world(*config, nullptr, options.seed, t);
    const aippms::Problem& problem = *session.problem();
    const auto observation = problem.make_observation();
    double total = 0.0, discounted = 0.0, weight = 1.0;  // weight: discount^step
    bool failed = false;
    while (!world.done()) {
      const aippms::Decision decision = session.act();
      if (decision.status == aippms::PlanStatus::mission_failure) {  // no action can end the episode well
        failed = true;
        break;
      }
      const aippms::WorldStep step = world.step(decision.action, *observation);
      total += step.reward;
      discounted += weight * step.reward;
      weight *= problem.discount();
      // What a robot would send: the action taken and its readings, as JSON (observation_text.hpp).
      const nlohmann::json reading = aippms::observation_to_json(problem, *observation);
      session.observe(aippms::action_to_json(problem, decision.action), reading);
    }
    std::cout.precision(17);  // the returns exactly, to compare them with `aippms run`'s
    std::cout << "trial=" << t << " steps=" << world.steps() << " total_reward=" << total
              << " discounted_reward=" << discounted;
    // A field belief knows how much is still unknown: the trace of its posterior covariance.
    if (const aippms::FieldBelief* belief = session.field_belief())
      std::cout << " TrSigma=" << belief->total_variance();
    std::cout << (failed ? " mission_failure\n" : "\n");
  }
  return 0;
} catch (const aippms::UsageError& e) {
  std::cerr << "session_loop: " << e.what() << "\n";
  return 2;
} catch (const std::exception& e) {  // a plugin's failure (PluginError) or the world's
  std::cerr << "session_loop: " << e.what() << "\n";
  return 1;
}
