// rover_exact: the exact Bayes-optimal value of a small rover whose cells are independent
// (`field = independent`) and whose spectrometer noise is the discretized Gaussian (`noise =
// discretized`), by expectimax over every reachable belief.
//
// With independent cells the belief is a posterior per cell, P(v | readings) proportional to
// prior(v) * prod_i w(r_i - v), with w(k) proportional to exp(-k^2 / (2 s^2)) the noise law in tenths
// (s = 10 sigma_s). The product is exp((2 v S - m v^2 - sum r_i^2) / (2 s^2)): the posterior depends on
// the readings only through their number m and sum S (in tenths). A state of the search is the agent
// (location, spent, values drilled) and (m, S) of every cell not drilled yet; its value is the best
// expected sum of rewards to the end of the budget, over every policy that sees only its readings.
// With sigma_s = 0 a reading is the value. Everything but the noise law comes from the rover plugin itself:
// the feasible actions (its budget rule), their costs, the agent's moves and the drill's reward (by
// stepping the problem on a probe world), and the per-cell prior (value_prior).
//
// Outcomes of probability below --prune are not expanded; their branches are worth between 0 (a policy
// can always stop drilling) and the drills the budget still allows, so the value comes as an interval
// [lower, upper] that holds the exact value. Prune 0 expands everything: exact up to rounding.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include <boost/program_options.hpp>
#include <fmt/format.h>

#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/random.hpp"
#include "aippms/host/registry.hpp"

namespace {

using aippms::Action;
using aippms::AgentState;
using aippms::FieldProblem;

struct Interval {
  double lower = 0.0, upper = 0.0;
};

// The search state: the agent and, per cell, the value if it is known (drilled, certain a priori, or read
// without noise) or else the number and the sum of its readings.
struct Node {
  AgentState agent;
  std::vector<std::int8_t> known;     // value index, or -1
  std::vector<std::uint8_t> count;    // per cell: readings m
  std::vector<std::int16_t> sum;      // per cell: the readings' sum S, in tenths
  std::uint32_t collected = 0;        // bit t: value t drilled
};

class ExactRover {
 public:
  ExactRover(std::shared_ptr<const FieldProblem> problem, double sigma_s, double prune)
      : problem_(std::move(problem)),
        mdp_(aippms::require_problem_interface<aippms::BeliefMdpModel>(*problem_, "rover_exact")),
        values_(aippms::require_problem_interface<aippms::DiscreteField>(*problem_, "rover_exact")),
        prune_(prune) {
    cells_ = problem_->graph().size();
    const auto support = values_.value_support(0);
    types_ = static_cast<int>(support.size());
    if (types_ > 31) throw aippms::UsageError("rover_exact: at most 31 value types");
    for (int c = 0; c < cells_; ++c) {
      const auto p = values_.value_prior(c);
      if (static_cast<int>(p.size()) != types_)
        throw aippms::UsageError("rover_exact: the problem states no per-cell prior for these settings");
      prior_.insert(prior_.end(), p.begin(), p.end());
    }
    // The noise law in tenths, as the rover draws it (noise = discretized): weights exp(-k^2 / (2 s^2))
    // down to 1e-17 of the largest, normalised.
    spread_ = 10.0 * sigma_s;
    double total = 0.0;
    for (int k = 0; sigma_s > 0.0 ? std::exp(-0.5 * (k / spread_) * (k / spread_)) >= 1e-17 : k == 0; ++k) {
      half_.push_back(sigma_s > 0.0 ? std::exp(-0.5 * (k / spread_) * (k / spread_)) : 1.0);
      total += k == 0 ? half_.back() : 2.0 * half_.back();
    }
    for (double& w : half_) w /= total;
    noise_reach_ = static_cast<int>(half_.size()) - 1;
    const aippms::SweepActions sweep =
        aippms::require_problem_interface<aippms::GridSweep>(*problem_, "rover_exact").sweep_actions();
    if (sweep.sample == aippms::no_action) throw aippms::UsageError("rover_exact: the problem has no sample action");
    drill_ = sweep.sample;
    drill_cost_ = problem_->action_cost(problem_->initial_agent(), drill_);
  }

  Interval solve_from_start() {
    Node root;
    root.agent = problem_->initial_agent();
    root.known.assign(cells_, -1);
    root.count.assign(cells_, 0);
    root.sum.assign(cells_, 0);
    for (int c = 0; c < cells_; ++c) {
      const double* p = &prior_[static_cast<std::size_t>(c) * types_];
      for (int t = 0; t < types_; ++t)
        if (p[t] == 1.0) root.known[c] = static_cast<std::int8_t>(t);
    }
    return value(root);
  }

  std::size_t states() const { return memo_.size(); }

 private:
  double noise(int k) const {
    k = std::abs(k);
    return k <= noise_reach_ ? half_[k] : 0.0;
  }
  // prior(v) exp((2 v S - m v^2) / (2 s^2)), normalised (v in tenths: the value index); in logarithms,
  // shifted by the largest, so that many readings do not underflow.
  std::vector<double> posterior(const Node& n, int cell) const {
    const double* prior = &prior_[static_cast<std::size_t>(cell) * types_];
    const double m = n.count[cell], sum = n.sum[cell];
    std::vector<double> log_p(types_, -std::numeric_limits<double>::infinity());
    double top = -std::numeric_limits<double>::infinity();
    for (int t = 0; t < types_; ++t) {
      if (prior[t] <= 0.0) continue;
      log_p[t] = std::log(prior[t]);
      if (m > 0) log_p[t] += (2.0 * t * sum - m * t * t) / (2.0 * spread_ * spread_);  // (noise-free: m = 0)
      top = std::max(top, log_p[t]);
    }
    std::vector<double> p(types_);
    double total = 0.0;
    for (int t = 0; t < types_; ++t) total += p[t] = std::exp(log_p[t] - top);
    for (double& x : p) x /= total;
    return p;
  }

  // Whether a drill at `cell` can still happen: walking there, drilling and walking on to the goal
  // within the budget (the problem's own feasibility test, with the shortest walk there).
  bool drillable(const Node& n, int cell) const {
    const double walk = problem_->graph().distance(n.agent.location, cell);
    AgentState there = n.agent;
    there.spent += walk;
    return problem_->feasible(there, drill_cost_, cell);
  }

  // Drills the budget still allows on any way to the goal, capped by the values not drilled yet: what
  // any continuation can earn (the walk from here to the goal passes through every cell it drills at,
  // and is at least the shortest one).
  double most_reward(const Node& n) const {
    const double to_goal = problem_->distance_to_goal(n.agent.location);
    int drills = 0;
    while (drills < types_ - std::popcount(n.collected) &&
           aippms::within_budget(n.agent.spent, drill_cost_ * (drills + 1), to_goal, problem_->budget(),
                                 problem_->budget_rule()))
      ++drills;
    return drills;
  }

  std::string key(const Node& n) const {
    std::string k;
    auto put = [&k](const void* p, std::size_t size) { k.append(static_cast<const char*>(p), size); };
    const std::int32_t location = n.agent.location;
    const std::int64_t spent = std::llround(n.agent.spent * 1e6);
    put(&location, sizeof location);
    put(&spent, sizeof spent);
    put(&n.collected, sizeof n.collected);
    for (int c = 0; c < cells_; ++c) {
      if (n.known[c] >= 0) {
        k.push_back(static_cast<char>(0x80 | n.known[c]));
        continue;
      }
      if (!drillable(n, c)) {  // its readings can no longer change what the agent earns
        k.push_back(static_cast<char>(0x7f));
        continue;
      }
      k.push_back(static_cast<char>(n.count[c]));
      put(&n.sum[c], sizeof n.sum[c]);
    }
    return k;
  }

  // The problem's own step on a probe world holding `value` at the cell the action reads: the reward and
  // the agent after it (the noise it draws is discarded; the search branches on every reading instead).
  double step(const AgentState& agent, Action action, int cell, double value, AgentState& after) {
    aippms::FieldState probe;
    probe.agent = agent;
    probe.field.assign(cells_, 0.0);
    probe.field[cell] = value;
    const double reward = problem_->step(probe, action, rng_, *observation_);
    after = probe.agent;
    return reward;
  }

  Interval value(const Node& n) {
    if (most_reward(n) == 0) return {0.0, 0.0};  // no drill fits any more: nothing left to earn
    const std::string k = key(n);
    if (const auto it = memo_.find(k); it != memo_.end()) return it->second;
    std::vector<Action> actions;
    problem_->feasible_actions(n.agent, actions);
    Interval best{0.0, 0.0};
    bool any = false;
    std::vector<int> where;
    const auto support = values_.value_support(0);
    for (Action a : actions) {
      mdp_.observed_locations(n.agent, a, where);
      const int cell = where.front();
      Interval q;
      if (a == drill_) {
        // Drilling a value already drilled pays -1 and teaches nothing: waiting (cheaper, reward 0) is better.
        if (n.known[cell] >= 0 && (n.collected >> n.known[cell] & 1u)) continue;
        const std::vector<double> p = n.known[cell] >= 0 ? std::vector<double>{} : posterior(n, cell);
        double skipped = 0.0;
        for (int t = 0; t < types_; ++t) {
          const double pt = n.known[cell] >= 0 ? (t == n.known[cell] ? 1.0 : 0.0) : p[t];
          if (pt == 0.0) continue;
          if (pt < prune_) {
            skipped += pt;
            continue;
          }
          Node child = n;
          const double reward = step(n.agent, a, cell, support[t], child.agent);
          child.known[cell] = static_cast<std::int8_t>(t);
          child.count[cell] = 0;
          child.sum[cell] = 0;
          child.collected |= 1u << t;
          const Interval v = value(child);
          q.lower += pt * (reward + v.lower);
          q.upper += pt * (reward + v.upper);
        }
        q.upper += skipped * most_reward(n);
      } else {
        Node child = n;
        step(n.agent, a, cell, 0.0, child.agent);
        if (n.known[cell] >= 0 || !drillable(child, cell)) {
          q = value(child);
        } else {
          const std::vector<double> p = posterior(n, cell);
          double skipped = 0.0;
          for (int r = -noise_reach_; r < types_ + noise_reach_; ++r) {
            double pr = 0.0;
            for (int t = 0; t < types_; ++t) pr += p[t] * noise(r - t);
            if (pr == 0.0) continue;
            if (pr < prune_) {
              skipped += pr;
              continue;
            }
            if (spread_ == 0.0) {
              child.known[cell] = static_cast<std::int8_t>(r);  // a noise-free reading is the value
            } else {
              if (n.count[cell] == 255) throw aippms::Error("rover_exact: more than 255 readings of one cell");
              child.count[cell] = static_cast<std::uint8_t>(n.count[cell] + 1);
              child.sum[cell] = static_cast<std::int16_t>(n.sum[cell] + r);
            }
            const Interval v = value(child);
            child.known[cell] = n.known[cell];
            child.count[cell] = n.count[cell];
            child.sum[cell] = n.sum[cell];
            q.lower += pr * v.lower;
            q.upper += pr * v.upper;
          }
          q.upper += skipped * most_reward(child);
        }
      }
      if (!any || q.lower > best.lower) best.lower = q.lower;
      if (!any || q.upper > best.upper) best.upper = q.upper;
      any = true;
    }
    memo_.emplace(k, best);
    return best;
  }

  std::shared_ptr<const FieldProblem> problem_;
  const aippms::BeliefMdpModel& mdp_;
  const aippms::DiscreteField& values_;
  double prune_;
  int cells_ = 0, types_ = 0, noise_reach_ = 0;
  std::vector<double> prior_;  // cells x types
  std::vector<double> half_;   // w(0), w(1), ...: the noise law in tenths (symmetric), normalised
  double spread_ = 0.0;        // s = 10 sigma_s, the noise's standard deviation in tenths
  Action drill_ = aippms::no_action;
  double drill_cost_ = 1.0;
  std::unordered_map<std::string, Interval> memo_;
  aippms::Rng rng_{1};
  std::unique_ptr<aippms::Observation> observation_ = problem_->make_observation();
};

}  // namespace

int main(int argc, char** argv) {
  namespace po = boost::program_options;
  po::options_description options("rover_exact options");
  options.add_options()("size", po::value<int>()->default_value(3), "grid side n")(
      "budget", po::value<double>()->default_value(12.0), "travel budget B")(
      "sigma-s", po::value<double>()->default_value(0.1), "spectrometer noise standard deviation")(
      "drill-cost", po::value<double>()->default_value(3.0), "cost of a drill")(
      "prune", po::value<double>()->default_value(0.0),
      "outcomes less likely than this are bounded, not expanded (0: expand all)")(
      "plugin-path", po::value<std::vector<std::string>>()->composing(), "also load plugins from this folder")(
      "help,h", "show this help");
  try {
    po::variables_map values;
    po::store(po::parse_command_line(argc, argv, options), values);
    po::notify(values);
    if (values.count("help")) {
      std::cout << "usage: rover_exact [options]\n" << options;
      return 0;
    }
    std::vector<std::filesystem::path> extra;
    if (values.count("plugin-path"))
      for (const auto& p : values["plugin-path"].as<std::vector<std::string>>()) extra.emplace_back(p);
    const aippms::Registry registry(aippms::Registry::default_search_path(extra));
    const aippms::PluginRecord& record = registry.require("rover", aippms::PluginKind::problem);
    aippms::Component component{&record, aippms::ParamValues(record.descriptor.parameters), {}};
    auto set = [&](const std::string& key, const std::string& text) {
      for (const auto& spec : record.descriptor.parameters)
        if (spec.name == key) return component.values.set(key, spec.parse("rover", text));
      throw aippms::UsageError("rover_exact: the rover plugin found has no parameter '" + key + "' (an older build?)");
    };
    set("size", std::to_string(values["size"].as<int>()));
    set("budget", fmt::format("{}", values["budget"].as<double>()));
    set("sigma_s", fmt::format("{}", values["sigma-s"].as<double>()));
    set("drill_cost", fmt::format("{}", values["drill-cost"].as<double>()));
    set("field", "independent");
    set("noise", "discretized");
    const double prune = values["prune"].as<double>();
    if (!(prune >= 0.0 && prune < 1.0)) throw aippms::UsageError("rover_exact: --prune must be in [0, 1)");
    auto problem = std::dynamic_pointer_cast<const FieldProblem>(aippms::make_problem(component, 1));
    const auto start = std::chrono::steady_clock::now();
    ExactRover exact(problem, values["sigma-s"].as<double>(), prune);
    const Interval v = exact.solve_from_start();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("rover %dx%d, field = independent, noise = discretized, budget %g, sigma_s %g, drill cost %g\n", values["size"].as<int>(),
                values["size"].as<int>(), values["budget"].as<double>(), values["sigma-s"].as<double>(),
                values["drill-cost"].as<double>());
    std::printf("Bayes-optimal value: %.10f (exact within [%.10f, %.10f]); %zu belief states, %.1f s\n", v.lower,
                v.lower, v.upper, exact.states(), seconds);
    std::fflush(stdout);
    return 0;
  } catch (const po::error& e) {
    std::fprintf(stderr, "rover_exact: %s\n", e.what());
    return 2;
  } catch (const aippms::UsageError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rover_exact: %s\n", e.what());
    return 1;
  }
}
