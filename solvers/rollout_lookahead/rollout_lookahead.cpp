// `rollout_lookahead`: one-step lookahead over honest rollouts of read-then-drill policies (README.md).
//
// The base policy sees only the belief (one probability vector over the values per location: the
// `discrete` belief's, or a GP's marginals weighed at the values) and its own simulated readings. At the
// agent's cell it drills (the problem's sample action) when the expected reward of a drill is at least
// `drill_threshold`; else, when the probability that a drill pays is at least `confirm_threshold`, it waits
// to read the cell again, up to `confirm_readings` extra readings; else it walks a shortest path towards
// the cell of the best p / (distance + drill cost) (p: the probability that drilling there pays, at least
// `target_threshold` if any cell has that much; with `route = detour` the distance is what going there adds
// to the way to the goal) whose drill leaves the goal reachable, stepping into the
// cell of highest p on the way; with no such cell it drills if that is expected to gain, else walks to the
// goal and stops.
//
// The lookahead (`lookahead = policies`, the default) rolls out a family of such policies, the base one and
// the `alternatives` (other thresholds), each from its own first action to the end of the budget, in
// `samples` worlds drawn from the belief, stepping the problem itself on each world (its rewards and its
// sensor noise), the same world and noise seed for every member (common random numbers), and takes the
// first action of the member with the best mean return: policy switching, as in Chang, Givan and Chong's
// parallel rollout, which is at least as good as the best member where the worlds are the posterior's.
// Where every member would take the same action no world is drawn. `lookahead = actions` rolls out every
// feasible action followed by the base policy instead, and keeps the base policy's action unless another's
// paired gain exceeds `override_margin` standard errors. It never reads the true world. `samples = 0` acts
// with the base policy alone.
//
// What it needs: a field problem with sweep actions (the sample action and a wait: the rover) and one
// value support shared by every location. A drill's reward is learnt by stepping the problem on a probe
// state, so the policy knows which values pay without reading the problem's books.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/settings_schema.hpp"
#include "aippms/search/solver_support.hpp"
#include "aippms/core/stop.hpp"

namespace {

using namespace aippms;

// The base policy's four thresholds (see the header).
struct Thresholds {
  double drill = 0.5;    // drill where the expected reward of a drill is at least this
  double confirm = 0.3;  // re-read where the probability that a drill pays is at least this
  long readings = 2;     // extra readings of one cell at most
  double target = 0.3;   // head first for cells whose probability that a drill pays is at least this
  bool detour = false;   // route = detour: rank targets by the detour they add to the way to the goal
};

// The thresholds' allowed ranges, for the parameters and for the entries of `alternatives` alike.
constexpr double drill_least = -1.0, drill_most = 1.0;  // an expected reward
constexpr double probability_least = 0.0, probability_most = 1.0;
constexpr long readings_most = 100;

enum class Lookahead { policies, actions };

struct Settings {
  WorldBatches worlds{.samples = 64};  // samples 0: act with the base policy alone; max_time_ms 0: one batch
  Thresholds base;
  std::vector<Thresholds> alternatives;  // the other members of the policy family
  Lookahead lookahead = Lookahead::policies;
  double override_margin = 3.0;  // lookahead = actions
};

// One rollout candidate: the first action, then the policy with these thresholds.
struct Candidate {
  Action first;
  const Thresholds* policy;
};

// The policy's view of the field: per location a probability vector over the shared support, and under
// the current reward table (the reward of drilling each value) the probability that a drill there pays
// and its expected reward.
class CellBelief {
 public:
  CellBelief(const FieldBelief& belief, std::span<const double> support) : support_(support), k_(support.size()) {
    const int cells = belief.problem().graph().size();
    weights_.reserve(static_cast<std::size_t>(cells) * k_);
    for (int v = 0; v < cells; ++v) {
      const std::span<const double> p = belief.probabilities(v);
      if (p.size() == k_) {
        weights_.insert(weights_.end(), p.begin(), p.end());
        continue;
      }
      // A belief without per-location probabilities (a GP): its marginal N(mean, variance) weighed at each
      // support value (as the rover's expected_reward does), or all weight on the nearest value if certain.
      const double mean = belief.mean(v), variance = belief.variance(v);
      std::size_t nearest = 0;
      for (std::size_t j = 1; j < k_; ++j)
        if (std::abs(support[j] - mean) < std::abs(support[nearest] - mean)) nearest = j;
      const std::size_t first = weights_.size();
      weights_.insert(weights_.end(), k_, 0.0);
      double total = 0.0;
      for (std::size_t j = 0; j < k_ && variance > 1e-12; ++j) {
        const double d = support[j] - mean, closest = support[nearest] - mean;
        total += weights_[first + j] = std::exp(-0.5 * (d * d - closest * closest) / variance);
      }
      if (!(total > 0.0)) {
        weights_[first + nearest] = 1.0;
        continue;
      }
      for (std::size_t j = 0; j < k_; ++j) weights_[first + j] /= total;
    }
    pays_.assign(static_cast<std::size_t>(cells), 0.0);
    expected_.assign(static_cast<std::size_t>(cells), 0.0);
  }

  double pays(int v) const { return pays_[v]; }
  double expected(int v) const { return expected_[v]; }

  void set_rewards(std::span<const double> rewards) {
    rewards_.assign(rewards.begin(), rewards.end());
    for (int v = 0; v < static_cast<int>(pays_.size()); ++v) refresh(v);
  }

  // Bayes on a point reading with the problem's likelihood; an impossible reading leaves the cell as it was.
  void observe(const FieldProblem& problem, const Measurement& m) {
    if (m.terms.size() != 1) return;
    const int v = m.location();
    double* w = &weights_[v * k_];
    double posterior[max_values];
    double total = 0.0;
    for (std::size_t j = 0; j < k_; ++j)
      total += posterior[j] = w[j] > 0.0 ? w[j] * problem.reading_likelihood(m, support_[j]) : 0.0;
    if (!(total > 0.0) || !std::isfinite(total)) return;
    for (std::size_t j = 0; j < k_; ++j) w[j] = posterior[j] / total;
    refresh(v);
  }

  static constexpr std::size_t max_values = 64;

 private:
  void refresh(int v) {
    const double* w = &weights_[v * k_];
    double pays = 0.0, expected = 0.0;
    for (std::size_t j = 0; j < k_; ++j) {
      pays += rewards_[j] > 0.0 ? w[j] : 0.0;
      expected += w[j] * rewards_[j];
    }
    pays_[v] = pays;
    expected_[v] = expected;
  }

  std::span<const double> support_;
  std::size_t k_;
  std::vector<double> weights_;  // locations x k
  std::vector<double> rewards_;  // the reward of drilling each support value, for the current agent
  std::vector<double> pays_, expected_;
};

class LookaheadPlanner final : public Planner {
 public:
  LookaheadPlanner(Settings settings, std::shared_ptr<const FieldProblem> problem, SweepActions sweep,
                   std::uint64_t seed)
      : settings_(settings),
        problem_(std::move(problem)),
        mdp_(require_problem_interface<BeliefMdpModel>(*problem_, "rollout_lookahead")),
        values_(require_problem_interface<DiscreteField>(*problem_, "rollout_lookahead")),
        sweep_(sweep),
        rng_(seed) {
    const auto support = values_.value_support(0);
    support_.assign(support.begin(), support.end());
    for (int v = 1; v < problem_->graph().size(); ++v) {
      const auto s = values_.value_support(v);
      if (!std::equal(s.begin(), s.end(), support_.begin(), support_.end()))
        throw UsageError(fmt::format("rollout_lookahead: problem '{}' has different values at different locations",
                                     problem_->name()));
    }
    if (support_.size() > CellBelief::max_values)
      throw UsageError(fmt::format("rollout_lookahead: at most {} values per location (problem '{}' has {})",
                                   CellBelief::max_values, problem_->name(), support_.size()));
  }

  Plan plan(const Belief& belief, const State* /*world: never read, see the header*/) override {
    const PlanningClock clock;
    const FieldBelief& b = as_field_belief(belief);
    if (b.is_terminal()) throw Error("rollout_lookahead: called on a terminal belief (no feasible action remains)");
    const AgentState& agent = b.agent();
    if (agent.location != last_location_ || agent.steps < last_steps_) readings_here_ = agent.steps == 0 ? 0 : 1;
    b.actions(actions_);
    CellBelief root(b, support_);
    root.set_rewards(rewards_of(agent));

    // The candidates, the base policy's own choice first. With lookahead = actions, every feasible action
    // followed by the base policy; the base action is replaced only by one better by more than
    // override_margin standard errors of the paired difference (the same worlds), since with few worlds
    // the plain argmax over ten noisy means picks noise and makes the agent dither. With lookahead =
    // policies, each member of the family from its own first action, and the best mean wins.
    // A policy with nothing left to do waits where it can (fallback_index).
    const auto first_action = [&](const Thresholds& thresholds) {
      const Action a = policy(thresholds, agent, root, readings_here_);
      return a == no_action ? actions_[fallback_index()] : a;
    };
    const Action own = first_action(settings_.base);
    candidates_.assign(1, Candidate{own, &settings_.base});
    double margin = 0.0;
    if (settings_.lookahead == Lookahead::actions) {
      margin = settings_.override_margin;
      for (Action a : actions_)
        if (a != own) candidates_.push_back(Candidate{a, &settings_.base});
    } else {
      for (const Thresholds& member : settings_.alternatives) candidates_.push_back(Candidate{first_action(member), &member});
    }
    const bool undecided = std::any_of(candidates_.begin(), candidates_.end(),
                                       [&](const Candidate& c) { return c.first != own; });
    std::size_t best = 0;
    long worlds = 0;
    const std::size_t n = candidates_.size();
    std::vector<double> q(n, 0.0), gain(n, 0.0), gain_squares(n, 0.0);
    if (settings_.worlds.samples > 0 && undecided) {
      auto observation = problem_->make_observation();
      std::vector<double> returns(n);
      worlds = draw_world_batches(settings_.worlds, clock, [&] {
        const std::unique_ptr<State> world = b.sample(rng_);
        const std::uint64_t noise_seed = rng_.next();
        for (std::size_t i = 0; i < n; ++i)
          returns[i] = rollout(as_field_state(*world), candidates_[i], root, noise_seed, *observation);
        for (std::size_t i = 0; i < n; ++i) {
          q[i] += returns[i];
          gain[i] += returns[i] - returns[0];
          gain_squares[i] += (returns[i] - returns[0]) * (returns[i] - returns[0]);
        }
      });
      const double w = static_cast<double>(std::max(worlds, 1L));
      double best_gain = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        q[i] /= w;
        const double mean = gain[i] / w;
        const double se = std::sqrt(std::max(gain_squares[i] / w - mean * mean, 0.0) / std::max(w - 1.0, 1.0));
        // One world has no spread to judge by: it never overrides.
        if (worlds >= 2 && mean > margin * se && mean > best_gain) {
          best_gain = mean;
          best = i;
        }
      }
    }
    const Action chosen = candidates_[best].first;
    readings_here_ = next_readings(chosen, readings_here_);
    observed_.clear();
    if (chosen != sweep_.sample) mdp_.observed_locations(agent, chosen, observed_);
    last_location_ = observed_.empty() ? agent.location : observed_.front();
    last_steps_ = agent.steps + 1;
    std::vector<std::pair<std::string, double>> values{{"overridden", chosen == own ? 0.0 : 1.0}};
    if (worlds > 0) values.emplace_back("q_best", q[best]);  // no rollout, no estimate
    return world_batches_plan(chosen, worlds, clock, std::move(values));
  }

 private:
  // A wait where the policy has nothing left to do (at the goal), else the first feasible action.
  std::size_t fallback_index() const {
    const auto it = std::find(actions_.begin(), actions_.end(), sweep_.wait);
    return it == actions_.end() ? 0 : static_cast<std::size_t>(it - actions_.begin());
  }

  // The reward of drilling each support value at the agent's cell, from the problem's own step().
  std::vector<double> rewards_of(const AgentState& agent) {
    std::vector<double> rewards(support_.size());
    FieldState probe;
    probe.field.assign(static_cast<std::size_t>(problem_->graph().size()), support_[0]);
    auto observation = problem_->make_observation();
    Rng unused(0);  // a drill is exact
    for (std::size_t j = 0; j < support_.size(); ++j) {
      probe.agent = agent;
      probe.field[agent.location] = support_[j];
      rewards[j] = problem_->step(probe, sweep_.sample, unused, *observation);
    }
    return rewards;
  }

  // r(first) plus the candidate policy's return after it, all on a copy of `world` with its own noise stream.
  double rollout(const FieldState& world, const Candidate& candidate, const CellBelief& root,
                 std::uint64_t noise_seed, Observation& observation) {
    FieldState s = world;
    CellBelief cells = root;
    Rng noise(noise_seed);
    int readings = readings_here_;
    double total = 0.0;
    for (Action a = candidate.first; a != no_action; a = policy(*candidate.policy, s.agent, cells, readings)) {
      total += problem_->step(s, a, noise, observation);
      for (const Measurement& m : as_field_observation(observation).measurements) cells.observe(*problem_, m);
      if (a == sweep_.sample) cells.set_rewards(rewards_of(s.agent));
      readings = next_readings(a, readings);
      if (problem_->is_terminal(s.agent)) break;
    }
    return total;
  }

  // The base policy (see the header); no_action when it has nothing left to do. `readings`: how often
  // the agent has read its cell since it arrived (the start counts 0).
  Action policy(const Thresholds& thresholds, const AgentState& agent, const CellBelief& cells, int readings) {
    problem_->feasible_actions(agent, feasible_);
    const auto can = [&](Action a) { return std::find(feasible_.begin(), feasible_.end(), a) != feasible_.end(); };
    const int here = agent.location;
    const double drill_cost = problem_->action_cost(agent, sweep_.sample);
    if (can(sweep_.sample) && cells.expected(here) >= thresholds.drill) return sweep_.sample;
    if (can(sweep_.wait) && cells.pays(here) >= thresholds.confirm && readings < 1 + thresholds.readings &&
        within_budget(agent.spent + problem_->action_cost(agent, sweep_.wait), drill_cost,
                      problem_->distance_to_goal(here), problem_->budget(), problem_->budget_rule()))
      return sweep_.wait;
    // The best target: p / (distance + drill cost), its drill leaving the goal reachable; among the cells of
    // p >= target_threshold, else (the budget has no better use) among all. With route = detour the
    // distance is what going there adds to the way to the goal (where the budget is tight, a cell on the
    // way beats a nearer one off it).
    const std::vector<double>& to_here = problem_->graph().distances_to(here);
    const double here_to_goal = problem_->distance_to_goal(here);
    const auto best_target = [&](double least_p) {
      int target = -1;
      double best_score = 0.0;
      for (int t = 0; t < static_cast<int>(to_here.size()); ++t) {
        const double p = cells.pays(t);
        if (t == here || p < least_p || !(p > 0.0)) continue;
        if (!within_budget(agent.spent + to_here[t], drill_cost, problem_->distance_to_goal(t), problem_->budget(),
                           problem_->budget_rule()))
          continue;
        const double walk = thresholds.detour ? to_here[t] + problem_->distance_to_goal(t) - here_to_goal : to_here[t];
        const double score = p / (walk + drill_cost);
        if (score > best_score) {
          best_score = score;
          target = t;
        }
      }
      return target;
    };
    int target = best_target(thresholds.target);
    if (target < 0) target = best_target(0.0);
    // Nothing left worth a walk: the budget has no other use, so any drill expected to gain is taken.
    if (target < 0 && can(sweep_.sample) && cells.expected(here) > 0.0) return sweep_.sample;
    if (target < 0 && here == problem_->goal()) return no_action;
    return step_towards(agent, target < 0 ? problem_->goal() : target, cells);
  }

  // Readings of the agent's cell after `action`: a move reads the new cell once, a wait once more.
  int next_readings(Action action, int readings) const {
    if (action == sweep_.wait) return readings + 1;
    if (action == sweep_.sample) return readings;
    return 1;
  }

  // A feasible move on a shortest path to `target`, into the cell of highest p (no_action if none).
  Action step_towards(const AgentState& agent, int target, const CellBelief& cells) {
    const std::vector<double>& to_target = problem_->graph().distances_to(target);
    Action best = no_action;
    double best_value = -1.0;
    for (Action a : feasible_) {
      if (a == sweep_.wait || a == sweep_.sample) continue;
      observed_.clear();
      mdp_.observed_locations(agent, a, observed_);
      if (observed_.empty()) continue;
      const int next = observed_.front();
      if (std::abs(problem_->action_cost(agent, a) + to_target[next] - to_target[agent.location]) > 1e-9) continue;
      if (cells.pays(next) > best_value) {
        best_value = cells.pays(next);
        best = a;
      }
    }
    return best;
  }

  Settings settings_;
  std::shared_ptr<const FieldProblem> problem_;
  const BeliefMdpModel& mdp_;
  const DiscreteField& values_;
  SweepActions sweep_;
  Rng rng_;
  std::vector<double> support_;
  std::vector<Action> actions_, feasible_;
  std::vector<Candidate> candidates_;
  std::vector<int> observed_;
  // The agent's readings of its cell, tracked from the planner's own actions (reset when the agent is
  // not where they would have taken it).
  int last_location_ = -1, last_steps_ = 0, readings_here_ = 0;
};

// The family's other members: "drill/confirm/readings/target[/route]" entries separated by commas (none:
// empty); route is walk (the default) or detour.
std::vector<Thresholds> alternatives_from(const std::string& text) {
  std::vector<Thresholds> members;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    const std::string entry = text.substr(start, end - start);
    start = end + 1;
    if (entry.find_first_not_of(' ') == std::string::npos) continue;
    Thresholds t;
    int used = 0;
    const auto bad = [&](const std::string& why) {
      return UsageError(fmt::format("rollout_lookahead: alternatives entry '{}' {}", entry, why));
    };
    const auto malformed = [&] {
      return bad("is not drill/confirm/readings/target[/route] (four numbers and walk or detour, separated by '/')");
    };
    if (std::sscanf(entry.c_str(), " %lf / %lf / %ld / %lf %n", &t.drill, &t.confirm, &t.readings, &t.target, &used) != 4 ||
        used == 0)
      throw malformed();
    std::string route = entry.substr(static_cast<std::size_t>(used));
    if (!route.empty()) {
      if (route.front() != '/') throw malformed();
      route.erase(0, 1);
      route.erase(0, route.find_first_not_of(' '));
      route.erase(route.find_last_not_of(' ') + 1);
      if (route != "walk" && route != "detour") throw malformed();
      t.detour = route == "detour";
    }
    const auto probability = [](double p) { return p >= probability_least && p <= probability_most; };
    if (!(t.drill >= drill_least && t.drill <= drill_most))
      throw bad(fmt::format("has a drill threshold outside [{}, {}]", drill_least, drill_most));
    if (!probability(t.confirm) || !probability(t.target))
      throw bad(fmt::format("has a confirm or target threshold outside [{}, {}]", probability_least, probability_most));
    if (t.readings < 0 || t.readings > readings_most)
      throw bad(fmt::format("has confirm readings outside 0..{}", readings_most));
    members.push_back(t);
  }
  return members;
}

// The planner of a field problem with sample and wait actions (the rover).
std::unique_ptr<Planner> make_planner(const Settings& settings, const PlanningContext& context) {
  auto field = require_field_problem("rollout_lookahead", context);
  const SweepActions sweep = require_problem_interface<GridSweep>(*field, "rollout_lookahead").sweep_actions();
  if (sweep.sample == no_action || sweep.wait == no_action)
    throw UsageError(fmt::format("rollout_lookahead: problem '{}' has no sample and wait actions", field->name()));
  return std::make_unique<LookaheadPlanner>(settings, std::move(field), sweep, context.seed);
}

// Eager (drill at 0.3, one re-reading), careful (drill at 0.7, up to three), never re-reading, and picky
// about targets (0.5, up to three re-readings).
constexpr const char* default_alternatives = "0.3/0.3/1/0.3, 0.7/0.2/3/0.3, 0.5/1/0/0.3, 0.5/0.35/3/0.5";

// The parameters, each bound to its field of Settings (core/settings_schema.hpp); the base policy's
// thresholds, the route, the lookahead and the alternatives are read into their fields by readers.
void bind_parameters(SettingsSchema<Settings>& s) {
  const Thresholds base{};
  bind_world_batches(s, &Settings::worlds,
                     "worlds drawn from the belief per planning step, each rolled out with every candidate "
                     "(the primary budget); 0 = act with the base policy alone",
                     0);
  s.add(ParamSpec::real("drill_threshold", base.drill,
                        "the policy drills where the expected reward of a drill is at least this"),
        [](const ParamValues& values, Settings& t) { t.base.drill = values.real("drill_threshold"); })
      .at_least(drill_least)
      .at_most(drill_most);
  s.add(ParamSpec::real("confirm_threshold", base.confirm,
                        "the policy re-reads (waits) where the probability that a drill pays is at least this"),
        [](const ParamValues& values, Settings& t) { t.base.confirm = values.real("confirm_threshold"); })
      .at_least(probability_least)
      .at_most(probability_most);
  s.add(ParamSpec::integer("confirm_readings", base.readings,
                           "extra readings of one cell the policy takes at most before leaving"),
        [](const ParamValues& values, Settings& t) { t.base.readings = values.integer("confirm_readings"); })
      .at_least(0)
      .at_most(readings_most);
  s.add(ParamSpec::real("target_threshold", base.target,
                        "the policy heads first for cells where the probability that a drill pays is at least this "
                        "(for any other only when none has that much)"),
        [](const ParamValues& values, Settings& t) { t.base.target = values.real("target_threshold"); })
      .at_least(probability_least)
      .at_most(probability_most);
  s.add(ParamSpec::choice("route", base.detour ? "detour" : "walk", {"walk", "detour"},
                          "how the policy ranks the cells it heads for: walk = p / (distance + drill cost); detour = "
                          "p / (what going there adds to the way to the goal + drill cost)"),
        [](const ParamValues& values, Settings& t) { t.base.detour = values.text("route") == "detour"; });
  s.bind_choice("lookahead", &Settings::lookahead, {{"policies", Lookahead::policies}, {"actions", Lookahead::actions}},
                "policies: take the first action of the best of the policy family (the base policy and the "
                "alternatives); actions: the best first action followed by the base policy");
  s.add(ParamSpec::text("alternatives", default_alternatives,
                        "the policy family's other members, drill/confirm/readings/target thresholds each, "
                        "optionally /walk or /detour (the route), separated by commas (lookahead = policies)"),
        [](const ParamValues& values, Settings& t) { t.alternatives = alternatives_from(values.text("alternatives")); });
  s.bind("override_margin", &Settings::override_margin,
         "lookahead = actions: the policy's action is replaced only by one better by more than this "
         "many standard errors of the paired difference")
      .at_least(0.0);
}

PluginDescriptor describe() {
  return solver_descriptor("rollout_lookahead",
                           "one-step lookahead over rollouts of honest read-then-drill policies in worlds sampled "
                           "from the belief: the best of a family of them (policy switching) or the best first "
                           "action (best: discrete with prior = problem; never reads the true world)",
                           bind_parameters,
                           Requirements{.field_problem = true, .field_belief = true, .belief_mdp = true, .discrete_field = true, .sweep = true},
                           make_planner);
}

}  // namespace

AIPPMS_PLUGIN(describe)
