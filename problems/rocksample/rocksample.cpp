// `rocksample`: RockSample(n, k) of Smith and Simmons (2004), "Heuristic Search Value Iteration for POMDPs".
//
// A rover on an n x n grid knows where k rocks lie but not which of them are good (each is good with
// probability 1/2, independently). Cell (x, y): column x from 0 at the west edge, row y from 0 at the south
// edge. The rover starts at (0, n/2) (integer division) on the west edge. Actions, by id:
//   0 north, 1 south, 2 east, 3 west: move one cell, reward 0; moving east from the east column leaves the
//            grid: reward +10 and the state is terminal (the exit);
//   4 sample: sample the rock in the rover's cell: +10 if it is good, and it is bad from then on; -10 if it
//            is bad; either way the rock is retired (see Walls);
//   5 + i check_{i+1} (i = 0..k-1): reward 0; observe rock i: the reading is right (good for a good rock,
//            bad for a bad one) with probability 0.5 (1 + 2^(-d / d0)), d the Euclidean distance from the
//            rover's cell to the rock, d0 the half-efficiency distance (20 by default, as in the POMCP and
//            DESPOT code): 1 on the rock, 3/4 at distance d0, 1/2 far away.
// Moves and sample observe `none`. Discount 0.95.
//
// Walls: moving north, south or west off the grid, sampling where no rock lies or where the rock is retired,
// and checking a retired rock, are not feasible:
// actions() leaves them out and step() refuses them. Smith and Simmons give every move but the exit no
// reward; the POMCP and DESPOT code penalise these actions with -100 and leave the rover where it is.
// Under every convention such an action leaves the state as it is, as a check does, while a check also
// tells something, so they are never better than a check and the optimal value is the same (without rocks,
// standing still only delays the exit); leaving them out saves the planner simulations. A retired rock is
// bad and known to be (its sample paid or cost once), so sampling it again only costs -10 and checking it
// tells nothing: POMCP's own RockSample (Silver and Veness 2010) leaves both out of its legal actions too,
// and random rollouts that may take them mostly check (8 of 13 actions) and collect -10 repeatedly.
//
// Observation likelihood, p(o | s, a, s'): for check_{i+1}, the accuracy above if o reports rock i's value
// in s' (a check changes nothing), one minus it for the other reading, 0 for `none`; for every other
// action 1 for `none` and 0 for a reading.
//
// Layout. `layout = standard` with (n, k) = (7, 8) or (11, 11): the layout of the POMCP (Silver and Veness
// 2010) and DESPOT (Somani et al. 2013) code, which DESPOT's source says equals APPL's RockSample_7_8 and
// RockSample_11_11 files; the instance seed is then unused. Any other (n, k), or `layout = random`: the
// rocks lie on k distinct cells drawn from the instance seed: Rng(instance_seed), over the cells numbered
// y n + x in increasing order a partial Fisher-Yates shuffle (for i = 0..k-1: j = i + below(n^2 - i), swap,
// take cell i), the k cells then sorted by number; rock i is the i-th of them. A rock may lie on the start
// cell. initial_state draws the rocks' values in rock order, one Bernoulli(1/2) each; a check draws one
// Bernoulli(accuracy) (the reading is right).
// Public codes disagree about the RockSample(4,4) and (5,5) layouts, so those are drawn like any other.
//
// Reference values (expected discounted return from the start, discount 0.95, d0 = 20), as reported in the
// literature for the published layouts: RockSample(4,4) about 18.0 (HSVI, Smith and Simmons 2004; HSVI2 and
// SARSOP, Kurniawati, Hsu and Lee 2008), RockSample(7,8) about 21.3 (SARSOP, ibid.). They are quoted to about
// 0.1 from those papers' tables, not re-derived here; 21.3 applies to our standard (7,8) layout, while our
// (4,4) instances are random layouts, whose values lie near 18.0 but not at it.
//
// Preferred actions (domain knowledge for POMCP's prior and the `preferred` rollout), a function of the
// state, which for a planner is a sample of its belief: on a good rock, sample; otherwise, if a good rock
// remains, the moves that bring the rover closer (Manhattan distance) to a nearest good rock; otherwise
// east, towards the exit. It is the greedy policy of the fully observed problem: as a rollout it values a
// sampled state as if the rover knew the rocks (optimistic, like QMDP); as a prior it favours what is good
// for the sample that created a node.
//
// History knowledge (HistoryKnowledge: POMCP's and POMCPOW's prior) reads the check readings of the history
// instead; `knowledge`:
//   policy (default): the `checks` default policy's one action for the history (below), at every node:
//            the prior leads the tree to what that policy would do after the node's history, and the
//            rollouts then value it. RockSample(7,8), POMCP, 50 trials, --max-steps 89, prior against no
//            prior per trial on the same worlds: at 16384 queries +0.97 +- 0.35 with the checks rollout
//            (20.34), +0.68 +- 0.43 with the preferred one (19.49), +4.12 +- 0.67 with the random one
//            (17.85); at 1000 queries +0.25, +3.72 and +4.15.
//   readings: Silver and Veness's kind, a rock's net reading being its good readings minus its bad: on
//            an unsampled rock whose net reading is positive, sample; otherwise, if no unsampled rock has a
//            net reading >= 0, east; otherwise the feasible moves towards any such rock (north if one lies
//            north, ...) and the checks of the unsampled rocks checked fewer than 5 times whose net
//            reading is -1, 0 or 1. It never samples without evidence, but a net reading counts a far,
//            unreliable reading as much as a near one (the same runs: -0.81 +- 0.44 with the checks rollout
//            at 16384 queries, +1.51 with the random one).
// Both read of the state only the rover's cell and the sampled rocks.
//
// Reinvigoration (ParticleReinvigoration, when every particle contradicts an observation): only a check
// on the rock itself (accuracy 1) can contradict a particle, so the particle with that rock made what the
// reading says (after any other reading the particle itself; none for a reading of a sampled rock or
// after a move); the other rocks keep the particle's values (with 15 rocks and 1000 particles, 2 of 50
// POMCP and POMCPOW trials of RockSample(15,15) lost every particle to such a check before this).
//
// Upper bound (ValueBound, DESPOT's): the perfect-information value of the state, exact. Moves are
// deterministic and only good rocks pay, so the best a rover that knew the rocks could do from cell c with
// the good rocks G is W(c, G) = max(exit(c), max over i in G of gamma^d(c, i) (10 + gamma W(rock i, G - i))),
// d the Manhattan distance (the moves to the rock; the sample is the step after them) and exit(c) =
// 10 gamma^(n - 1 - x) (east moves to the last column, then the exit). W is tabulated once per instance for
// every rock and subset (k 2^k values) when k <= 14; with more rocks the bound is exit(c) + the sum over i in
// G of 10 gamma^d(c, i) (every reward counted at the earliest step it could come), looser but still an
// upper bound.
//
// Default policy (DefaultPolicy, the `problem` rollout; DESPOT's lower bound), `default_policy`:
//   checks (default): the check readings of the history make each rock's odds of being good (a reading
//            right with probability a multiplies them by a / (1 - a) or its inverse, a the check's accuracy
//            from where it was made; a check on the rock decides). On an unsampled rock: sample if its odds
//            are 20:1 or more, check it (a check there decides) if they are above 1:4. Otherwise check the
//            nearest unsampled rock whose odds lie between 1:4 and 4:1 and that was read fewer than 3
//            times (Manhattan distance, ties: the lower rock number); with none, move to the nearest
//            unsampled rock with odds above 1 (along x first, then y); with none, east to the exit. Its
//            memory of a history is the odds and the count of readings of each rock (the cells of the
//            history's checks are found by undoing its moves from the state's cell). As DESPOT's lower
//            bound it values what checking and collecting earn, which east alone
//            never does (RockSample(7,8), DESPOT at 20 ms per step, 50 trials: 21.71 against 20.74 with
//            east; an exploiting variant that never checks, 19.11).
//   east:    move east until the exit, the lower bound of the DESPOT code and paper; its return is
//            10 gamma^(n - 1 - x).
// Both read only the rover's position, the sampled rocks and the history, so their return is a value the
// agent can collect.
//
// Suggested settings: rollout `problem`, the default policy above (POMCP at 16384 queries without the
// prior, RockSample(7,8), 50 trials, --max-steps 89: 19.37 +- 0.76 with `checks`, 13.73 +- 0.70 with
// `random`, 18.82 +- 0.91 with `preferred`, which plays each sample's fully observed greedy move; 20.34,
// 17.85 and 19.49 with the suggested prior); exploration = 20, the range of one
// step's reward (-10 .. 10), as POMCP's own code sets it (with the default 1 the UCB term is small against
// return differences of several units, so the first rollouts' luck decides a node for good and more
// queries change little: POMCP with random rollouts at 16384 queries, RockSample(7,8), 50 trials: 12.3
// with 1, 13.7 with 20); max_depth =
// max(30, 2 (n + k)): leaving the grid takes up to n moves and each rock adds about a detour and a check,
// and 30 steps (0.95^30 = 0.21) cover a run on the classic instances; max_steps = 200, since rewards are
// at most 10 in size, the return after step 200 is at most 10 * 0.95^200 / 0.05 < 0.01 in size, so the cap
// changes a trial's discounted return by less; preferred_actions = true with preferred_value = 30, the
// prior from the history knowledge above (see suggested_preferred_value; POMCP at 20 ms of CPU per step,
// RockSample(7,8), 50 trials: 20.16 with it, 17.78 without, +2.38 +- 0.39 per trial; POMCPOW 17.22 and
// 16.47, +0.74 +- 0.41).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/observation_text.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/settings_descriptors.hpp"
#include "rocksample_state.hpp"

namespace {

using aippms::Action;
using aippms::rocksample::max_rocks;
using aippms::rocksample::Reading;
using aippms::rocksample::RockSampleObservation;
using aippms::rocksample::RockSampleState;

enum RockSampleAction : Action { north, south, east, west, sample, first_check };
constexpr std::array<const char*, first_check> named_actions{"north", "south", "east", "west", "sample"};
constexpr double exit_reward = 10.0;
constexpr double good_rock_reward = 10.0;
constexpr double bad_rock_reward = -10.0;
constexpr double rocksample_discount = 0.95;
constexpr int suggested_max_steps = 200;
constexpr int minimum_suggested_depth = 30;
// The `readings` history knowledge (see the top of this file): a rock checked this often, or whose net
// reading is this far from 0, has told enough.
constexpr int history_most_checks = 5;
constexpr int history_decided_net = 2;
// The `checks` default policy checks a rock until its odds of being good are 4 to 1 or 1 to 4, three
// times at most: readings from far away, where a check is right with probability near 1/2, barely move
// the odds, and without the limit it would check the same rock until its rollout ends.
const double checked_log_odds = std::log(4.0);
constexpr int most_policy_checks = 3;
// It samples a rock without checking it on the spot when its odds are 20 to 1 or more: checking first,
// worth gamma 10 p against 10 (2 p - 1) for sampling now, is better for p < 1 / (2 - gamma) = 0.952.
const double sampled_log_odds = std::log(20.0);
// The prior's value (preferred_actions is suggested too): above what the search finds (its discounted
// returns stay below 30), so that it draws the search to the preferred actions rather than holding them
// back (RockSample(7,8), 1000 queries, preferred rollout, the `readings` knowledge at every depth: 0.00
// with the default value 0, 15.46 with 30).
constexpr double suggested_preferred_value = 30.0;

struct Cell {
  int x = 0;
  int y = 0;
};

// The `checks` default policy's memory of a history: each rock's log odds of being good, and what they
// make of it as bits (a rollout asks at every step, and bits are cheaper to scan than odds).
struct ReadingOdds final : aippms::RolloutMemory {
  std::array<double, max_rocks> log_odds{};
  std::array<std::uint8_t, max_rocks> checks{};  // readings of each rock (saturating)
  std::uint64_t uncertain = 0;  // bit i: rock i's odds lie between 1:4 and 4:1 and it was read fewer than 3 times
  std::uint64_t favoured = 0;   // bit i: rock i's odds are above 1
  std::unique_ptr<aippms::RolloutMemory> clone() const override { return std::make_unique<ReadingOdds>(*this); }
};

// The standard layouts (see the top of this file), rock i at index i.
struct StandardLayout {
  int size;
  std::vector<Cell> rocks;
};
const std::vector<StandardLayout>& standard_layouts() {
  static const std::vector<StandardLayout> layouts{
      {7, {{2, 0}, {0, 1}, {3, 1}, {6, 3}, {2, 4}, {3, 4}, {5, 5}, {1, 6}}},
      {11, {{0, 3}, {0, 7}, {1, 8}, {2, 4}, {3, 3}, {3, 8}, {4, 3}, {5, 8}, {6, 1}, {9, 3}, {9, 9}}},
  };
  return layouts;
}

// k distinct cells of an n x n grid from Rng(seed), in the draw order stated at the top of this file.
std::vector<Cell> random_layout(int size, int rock_count, std::uint64_t seed) {
  aippms::Rng rng(seed);
  std::vector<int> cells(static_cast<std::size_t>(size) * size);
  for (std::size_t c = 0; c < cells.size(); ++c) cells[c] = static_cast<int>(c);
  for (std::size_t i = 0; i < static_cast<std::size_t>(rock_count); ++i) {
    const std::size_t j = i + static_cast<std::size_t>(rng.below(cells.size() - i));
    std::swap(cells[i], cells[j]);
  }
  cells.resize(static_cast<std::size_t>(rock_count));
  std::sort(cells.begin(), cells.end());
  std::vector<Cell> rocks;
  for (int c : cells) rocks.push_back({c % size, c / size});
  return rocks;
}

const RockSampleState& as_rocksample(const aippms::State& state) {
  return static_cast<const RockSampleState&>(state);
}

// The most rocks for which the perfect-information value is tabulated (k 2^k doubles: 1.8 MB at 14).
constexpr int max_tabulated_rocks = 14;
// The most values of W(c, G) tabulated for every cell (8 MB).
constexpr std::size_t max_cell_values = std::size_t{1} << 20;

class RockSampleProblem final : public aippms::Problem,
                                public aippms::ObservationText,
                                public aippms::ValueBound,
                                public aippms::DefaultPolicy,
                                public aippms::HistoryKnowledge,
                                public aippms::ParticleReinvigoration {
 public:
  RockSampleProblem(int size, std::vector<Cell> rocks, double half_efficiency_distance, bool policy_reads_history,
                    bool knowledge_is_policy)
      : size_(size),
        rocks_(std::move(rocks)),
        half_efficiency_distance_(half_efficiency_distance),
        policy_reads_history_(policy_reads_history),
        knowledge_is_policy_(knowledge_is_policy),
        rock_at_(static_cast<std::size_t>(size) * size, -1) {
    for (std::size_t i = 0; i < rocks_.size(); ++i)
      rock_at_[cell_number(rocks_[i].x, rocks_[i].y)] = static_cast<int>(i);
    accuracy_.resize(static_cast<std::size_t>(size) * size * rocks_.size());
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x)
        for (int i = 0; i < rock_count(); ++i)
          accuracy_[cell_number(x, y) * rocks_.size() + static_cast<std::size_t>(i)] = computed_check_accuracy(x, y, i);
    if (policy_reads_history_ || knowledge_is_policy_) tabulate_policy();
    if (rock_count() <= max_tabulated_rocks) tabulate_perfect_information();
  }

  // The `checks` policy's tables: each cell's rocks by distance, each reading's weight.
  void tabulate_policy() {
    rocks_by_distance_.resize(accuracy_.size());
    for (int y = 0; y < size_; ++y)
      for (int x = 0; x < size_; ++x) {
        const auto order = rocks_by_distance_.begin() + static_cast<std::ptrdiff_t>(cell_number(x, y) * rocks_.size());
        for (int i = 0; i < rock_count(); ++i) order[i] = i;
        std::stable_sort(order, order + rock_count(),
                         [&](int a, int b) { return distance(x, y, rocks_[a]) < distance(x, y, rocks_[b]); });
      }
    reading_weight_.resize(accuracy_.size());
    for (std::size_t c = 0; c < accuracy_.size(); ++c)
      reading_weight_[c] = accuracy_[c] >= 1.0 ? std::numeric_limits<double>::infinity()
                                               : std::log(accuracy_[c] / (1.0 - accuracy_[c]));
  }

  // See the top of this file.
  double upper_bound(const aippms::State& state) const override {
    const auto& s = as_rocksample(state);
    if (s.exited) return 0.0;
    if (rock_count() > max_tabulated_rocks) {
      double bound = exit_value(s.x);
      for (int i = 0; i < rock_count(); ++i)
        if (s.is_good(i))
          bound += good_rock_reward * std::pow(rocksample_discount, distance(s.x, s.y, rocks_[i]));
      return bound;
    }
    if (!cell_values_.empty()) return cell_values_[cell_number(s.x, s.y) * (std::size_t{1} << rock_count()) + s.good];
    return perfect_information_value(s.x, s.y, s.good);
  }

  // See the top of this file.
  aippms::Action default_action(const aippms::State& state, const aippms::RolloutMemory* memory,
                                aippms::Rng& /*rng*/) const override {
    if (!memory) return east;
    return checks_action(as_rocksample(state), static_cast<const ReadingOdds&>(*memory));
  }
  // The cells of the history's checks, by undoing its moves from `state`'s cell backwards.
  std::unique_ptr<aippms::RolloutMemory> remember(const aippms::State& state,
                                                  std::span<const aippms::HistoryStep> history) const override {
    if (!policy_reads_history_) return nullptr;
    return std::make_unique<ReadingOdds>(reading_odds(state, history));
  }
  void observe(aippms::RolloutMemory& memory, const aippms::State& state, Action action,
               const aippms::Observation& observation) const override {
    if (!is_check(action)) return;
    const auto& s = as_rocksample(state);  // a check does not move the rover
    add_reading(static_cast<ReadingOdds&>(memory), s.x, s.y, action, observation);
  }

  // The checks policy's action (see the top of this file).
  aippms::Action checks_action(const RockSampleState& s, const ReadingOdds& odds) const {
    const std::uint64_t uncertain = odds.uncertain & ~s.sampled, favoured = odds.favoured & ~s.sampled;
    // On a rock a check decides for free but a step: sample at once only when the odds are 20:1 or more.
    if (const int here = rock_here(s); here >= 0 && !s.is_sampled(here)) {
      const double here_odds = odds.log_odds[static_cast<std::size_t>(here)];
      if (here_odds >= sampled_log_odds) return sample;
      if (here_odds > -checked_log_odds) return first_check + here;
    }
    // The rocks from the nearest, so that the first one that qualifies is the nearest one.
    auto nearest = [&](std::uint64_t rocks) {
      const int* order = rocks_by_distance_.data() + cell_number(s.x, s.y) * rocks_.size();
      for (std::size_t k = 0; k < rocks_.size(); ++k)
        if ((rocks >> order[k]) & 1u) return order[k];
      return -1;
    };
    if (uncertain) return first_check + nearest(uncertain);
    if (!favoured) return east;
    const int target = nearest(favoured);
    const Cell& rock = rocks_[static_cast<std::size_t>(target)];
    if (rock.x != s.x) return rock.x > s.x ? east : west;
    return rock.y > s.y ? north : south;
  }
  // The odds of the history's check readings; the cells of its checks are found by undoing its moves from
  // `state`'s cell backwards.
  ReadingOdds reading_odds(const aippms::State& state, std::span<const aippms::HistoryStep> history) const {
    ReadingOdds memory;
    memory.uncertain = rock_count() == max_rocks ? ~std::uint64_t{0} : (std::uint64_t{1} << rock_count()) - 1;
    const auto& s = as_rocksample(state);
    int x = s.x, y = s.y;
    for (std::size_t k = history.size(); k-- > 0;) {
      const aippms::HistoryStep& step = history[k];
      if (is_check(step.action)) {
        if (step.observation) add_reading(memory, x, y, step.action, *step.observation);
        continue;
      }
      const bool exit = s.exited && k + 1 == history.size();  // the step that left the grid moved nothing
      if (exit) continue;
      x -= step.action == east ? 1 : step.action == west ? -1 : 0;
      y -= step.action == north ? 1 : step.action == south ? -1 : 0;
    }
    return memory;
  }

  std::unique_ptr<aippms::State> initial_state(aippms::Rng& rng) const override {
    auto state = std::make_unique<RockSampleState>();
    state->x = 0;
    state->y = size_ / 2;
    for (int i = 0; i < rock_count(); ++i)
      if (rng.bernoulli(0.5)) state->good |= std::uint64_t{1} << i;
    return state;
  }

  void actions(const aippms::State& state, std::vector<Action>& out) const override {
    out.clear();
    const auto& s = as_rocksample(state);
    if (s.exited) return;
    for (Action move : {north, south, east, west})
      if (move_is_feasible(s, move)) out.push_back(move);
    if (const int here = rock_here(s); here >= 0 && !s.is_sampled(here)) out.push_back(sample);
    for (int i = 0; i < rock_count(); ++i)
      if (!s.is_sampled(i)) out.push_back(first_check + i);
  }

  double step(aippms::State& state, Action action, aippms::Rng& rng, aippms::Observation& observation) const override {
    auto& s = static_cast<RockSampleState&>(state);
    auto& o = static_cast<RockSampleObservation&>(observation);
    if (s.exited) throw aippms::Error("rocksample: step from a terminal state");
    o.reading = Reading::none;
    if (is_check(action)) {
      const int rock = action - first_check;
      if (rock >= rock_count()) throw aippms::Error(fmt::format("rocksample: no action {}", action));
      if (s.is_sampled(rock)) throw aippms::Error(fmt::format("rocksample: rock {} is sampled already", rock + 1));
      const bool right = rng.bernoulli(check_accuracy(s.x, s.y, rock));
      o.reading = right == s.is_good(rock) ? Reading::good : Reading::bad;
      return 0.0;
    }
    if (action == sample) {
      const int rock = rock_here(s);
      if (rock < 0) throw aippms::Error(fmt::format("rocksample: no rock to sample at ({}, {})", s.x, s.y));
      if (s.is_sampled(rock)) throw aippms::Error(fmt::format("rocksample: rock {} is sampled already", rock + 1));
      s.sampled |= std::uint64_t{1} << rock;
      if (!s.is_good(rock)) return bad_rock_reward;
      s.good &= ~(std::uint64_t{1} << rock);
      return good_rock_reward;
    }
    if (action < north || action > west) throw aippms::Error(fmt::format("rocksample: no action {}", action));
    if (!move_is_feasible(s, action))
      throw aippms::Error(fmt::format("rocksample: {} from ({}, {}) leaves the grid", action_name(action), s.x, s.y));
    if (action == east && s.x == size_ - 1) {
      s.exited = true;
      return exit_reward;
    }
    s.x += action == east ? 1 : action == west ? -1 : 0;
    s.y += action == north ? 1 : action == south ? -1 : 0;
    return 0.0;
  }

  std::unique_ptr<aippms::Observation> make_observation() const override {
    return std::make_unique<RockSampleObservation>();
  }

  bool is_terminal(const aippms::State& state) const override { return as_rocksample(state).exited; }

  double discount() const override { return rocksample_discount; }

  double observation_likelihood(const aippms::State& /*state*/, Action action, const aippms::State& next_state,
                                const aippms::Observation& observation) const override {
    const Reading reading = static_cast<const RockSampleObservation&>(observation).reading;
    if (!is_check(action)) {
      if (action < north || action > sample) throw aippms::Error(fmt::format("rocksample: no action {}", action));
      return reading == Reading::none ? 1.0 : 0.0;
    }
    if (reading == Reading::none) return 0.0;
    const auto& s = as_rocksample(next_state);
    const int rock = action - first_check;
    const double accuracy = check_accuracy(s.x, s.y, rock);
    return (reading == Reading::good) == s.is_good(rock) ? accuracy : 1.0 - accuracy;
  }

  int action_count() const override { return first_check + rock_count(); }

  // See the top of this file.
  std::unique_ptr<aippms::State> consistent_state(const aippms::State& particle, Action action,
                                                  const aippms::Observation& observation,
                                                  aippms::Rng& /*rng*/) const override {
    const Reading reading = static_cast<const RockSampleObservation&>(observation).reading;
    if (!is_check(action)) return reading == Reading::none ? particle.clone() : nullptr;
    const auto& s = as_rocksample(particle);
    const int rock = action - first_check;
    if (reading == Reading::none || s.is_sampled(rock)) return nullptr;
    if (check_accuracy(s.x, s.y, rock) < 1.0) return particle.clone();  // a noisy reading contradicts nothing
    auto state = std::make_unique<RockSampleState>(s);
    const std::uint64_t bit = std::uint64_t{1} << rock;
    state->good = reading == Reading::good ? state->good | bit : state->good & ~bit;
    return state;
  }

  // As JSON: an observation is "good" or "bad" after a check and "none" after any other action; a state
  // {"x", "y", "exited", "good": [one boolean per rock], "sampled": [one boolean per rock]}.
  nlohmann::json observation_to_json(const aippms::Observation& observation) const override {
    switch (static_cast<const RockSampleObservation&>(observation).reading) {
      case Reading::good: return "good";
      case Reading::bad: return "bad";
      default: return "none";
    }
  }
  void observation_from_json(const nlohmann::json& text, const aippms::State& /*state*/, Action action,
                             aippms::Observation& out) const override {
    auto& o = static_cast<RockSampleObservation&>(out);
    if (is_check(action)) {
      if (text != "good" && text != "bad")
        throw aippms::UsageError(
            fmt::format("after {} the observation is \"good\" or \"bad\", not {}", action_name(action), text.dump()));
      o.reading = text == "good" ? Reading::good : Reading::bad;
      return;
    }
    if (text != "none")
      throw aippms::UsageError(
          fmt::format("after {} the observation is \"none\", not {}", action_name(action), text.dump()));
    o.reading = Reading::none;
  }
  nlohmann::json state_to_json(const aippms::State& state) const override {
    const auto& s = as_rocksample(state);
    nlohmann::json good = nlohmann::json::array(), sampled = nlohmann::json::array();
    for (int i = 0; i < rock_count(); ++i) {
      good.push_back(s.is_good(i));
      sampled.push_back(s.is_sampled(i));
    }
    return {{"x", s.x}, {"y", s.y}, {"exited", s.exited}, {"good", std::move(good)}, {"sampled", std::move(sampled)}};
  }

  std::string action_name(Action action) const override {
    if (action >= north && action < first_check) return named_actions[action];
    if (is_check(action)) return fmt::format("check_{}", action - first_check + 1);
    throw aippms::Error(fmt::format("rocksample: no action {}", action));
  }

  // See the top of this file.
  void preferred_actions(const aippms::State& state, std::vector<Action>& out) const override {
    out.clear();
    const auto& s = as_rocksample(state);
    if (s.exited) return;
    const int here = rock_here(s);
    if (here >= 0 && s.is_good(here)) {
      out.push_back(sample);
      return;
    }
    int nearest = std::numeric_limits<int>::max();
    for (int i = 0; i < rock_count(); ++i)
      if (s.is_good(i)) nearest = std::min(nearest, manhattan_distance(s, rocks_[i]));
    if (nearest == std::numeric_limits<int>::max()) {
      out.push_back(east);
      return;
    }
    bool towards_north = false, towards_south = false, towards_east = false, towards_west = false;
    for (int i = 0; i < rock_count(); ++i) {
      if (!s.is_good(i) || manhattan_distance(s, rocks_[i]) != nearest) continue;
      towards_north |= rocks_[i].y > s.y;
      towards_south |= rocks_[i].y < s.y;
      towards_east |= rocks_[i].x > s.x;
      towards_west |= rocks_[i].x < s.x;
    }
    if (towards_north) out.push_back(north);
    if (towards_south) out.push_back(south);
    if (towards_east) out.push_back(east);
    if (towards_west) out.push_back(west);
  }

  // See the top of this file.
  void history_preferred_actions(const aippms::State& state, std::span<const aippms::HistoryStep> history,
                                 std::vector<Action>& out) const override {
    out.clear();
    const auto& s = as_rocksample(state);
    if (s.exited) return;
    if (knowledge_is_policy_) {
      out.push_back(checks_action(s, reading_odds(state, history)));  // no heap copy per node expanded
      return;
    }
    thread_local std::vector<int> net, checks;
    net.assign(rocks_.size(), 0);
    checks.assign(rocks_.size(), 0);
    for (const aippms::HistoryStep& step : history) {
      if (!is_check(step.action) || !step.observation) continue;
      const int rock = step.action - first_check;
      const Reading reading = static_cast<const RockSampleObservation&>(*step.observation).reading;
      net[rock] += reading == Reading::good ? 1 : reading == Reading::bad ? -1 : 0;
      ++checks[rock];
    }
    if (const int here = rock_here(s); here >= 0 && !s.is_sampled(here) && net[here] > 0) {
      out.push_back(sample);
      return;
    }
    bool towards_north = false, towards_south = false, towards_east = false, towards_west = false, any = false;
    for (int i = 0; i < rock_count(); ++i) {
      if (s.is_sampled(i) || net[i] < 0) continue;
      any = true;
      towards_north |= rocks_[i].y > s.y;
      towards_south |= rocks_[i].y < s.y;
      towards_east |= rocks_[i].x > s.x;
      towards_west |= rocks_[i].x < s.x;
    }
    if (!any) {
      out.push_back(east);
      return;
    }
    if (towards_north && move_is_feasible(s, north)) out.push_back(north);
    if (towards_south && move_is_feasible(s, south)) out.push_back(south);
    if (towards_east) out.push_back(east);
    if (towards_west && move_is_feasible(s, west)) out.push_back(west);
    for (int i = 0; i < rock_count(); ++i)
      if (!s.is_sampled(i) && checks[i] < history_most_checks && std::abs(net[i]) < history_decided_net)
        out.push_back(first_check + i);
  }

  std::string name() const override { return "rocksample"; }

 private:
  int rock_count() const { return static_cast<int>(rocks_.size()); }
  std::size_t cell_number(int x, int y) const { return static_cast<std::size_t>(y) * size_ + x; }
  int rock_here(const RockSampleState& s) const { return rock_at_[cell_number(s.x, s.y)]; }
  bool is_check(Action action) const { return action >= first_check && action < first_check + rock_count(); }

  // East is always feasible: from the east column it is the exit.
  bool move_is_feasible(const RockSampleState& s, Action move) const {
    switch (move) {
      case north: return s.y + 1 < size_;
      case south: return s.y > 0;
      case west: return s.x > 0;
      default: return true;
    }
  }

  static int manhattan_distance(const RockSampleState& s, const Cell& c) {
    return std::abs(c.x - s.x) + std::abs(c.y - s.y);
  }
  static int distance(int x, int y, const Cell& c) { return std::abs(c.x - x) + std::abs(c.y - y); }

  double exit_value(int x) const {
    return rock_discount_.empty() ? exit_reward * std::pow(rocksample_discount, size_ - 1 - x)
                                  : exit_reward * rock_discount_[static_cast<std::size_t>(size_ - 1 - x)];
  }

  // W(c, G) of the top of this file, from the table of W(rock i, G') for G' without i.
  double perfect_information_value(int x, int y, std::uint64_t good) const {
    double best = exit_value(x);
    const std::size_t subsets = std::size_t{1} << rock_count();
    for (int i = 0; i < rock_count(); ++i) {
      if (!((good >> i) & 1u)) continue;
      const std::uint64_t rest = good & ~(std::uint64_t{1} << i);
      const double after = perfect_information_[static_cast<std::size_t>(i) * subsets + rest];
      best = std::max(best, rock_discount_[static_cast<std::size_t>(distance(x, y, rocks_[i]))] *
                                (good_rock_reward + rocksample_discount * after));
    }
    return best;
  }

  // W(rock i, G) for every rock i and subset G, in increasing G (a subset's proper subsets come first).
  void tabulate_perfect_information() {
    rock_discount_.resize(static_cast<std::size_t>(2 * size_));
    for (std::size_t d = 0; d < rock_discount_.size(); ++d)
      rock_discount_[d] = std::pow(rocksample_discount, static_cast<double>(d));
    const std::size_t subsets = std::size_t{1} << rock_count();
    perfect_information_.assign(static_cast<std::size_t>(rock_count()) * subsets, 0.0);
    for (std::uint64_t good = 0; good < subsets; ++good)
      for (int i = 0; i < rock_count(); ++i)
        perfect_information_[static_cast<std::size_t>(i) * subsets + good] =
            perfect_information_value(rocks_[i].x, rocks_[i].y, good);
    // And W(c, G) for every cell when that table is small (8 MB at most), for DESPOT's many lookups.
    const std::size_t cells = static_cast<std::size_t>(size_) * size_;
    if (cells * subsets > max_cell_values) return;
    cell_values_.resize(cells * subsets);
    for (int y = 0; y < size_; ++y)
      for (int x = 0; x < size_; ++x)
        for (std::uint64_t good = 0; good < subsets; ++good)
          cell_values_[cell_number(x, y) * subsets + good] = perfect_information_value(x, y, good);
  }

  // A check's reading from (x, y) in the default policy's odds: log(a / (1 - a)) up or down, a the
  // accuracy; on the rock (a = 1) it decides, as an infinite log odds.
  void add_reading(ReadingOdds& memory, int x, int y, Action check, const aippms::Observation& observation) const {
    const Reading reading = static_cast<const RockSampleObservation&>(observation).reading;
    if (reading == Reading::none) return;
    const int rock = check - first_check;
    const double weight = reading_weight_[cell_number(x, y) * rocks_.size() + static_cast<std::size_t>(rock)];
    std::uint8_t& checks = memory.checks[static_cast<std::size_t>(rock)];
    if (checks < std::numeric_limits<std::uint8_t>::max()) ++checks;
    double& odds = memory.log_odds[static_cast<std::size_t>(rock)];
    if (!std::isinf(odds)) odds += reading == Reading::good ? weight : -weight;
    const std::uint64_t bit = std::uint64_t{1} << rock;
    memory.favoured = odds > 0.0 ? memory.favoured | bit : memory.favoured & ~bit;
    const bool uncertain = std::abs(odds) < checked_log_odds && checks < most_policy_checks;
    memory.uncertain = uncertain ? memory.uncertain | bit : memory.uncertain & ~bit;
  }

  // Tabulated per (cell, rock): every check asks, and planners check millions of times.
  double check_accuracy(int x, int y, int rock) const {
    return accuracy_[cell_number(x, y) * rocks_.size() + static_cast<std::size_t>(rock)];
  }
  double computed_check_accuracy(int x, int y, int rock) const {
    const double distance = std::hypot(rocks_[rock].x - x, rocks_[rock].y - y);
    return 0.5 * (1.0 + std::exp2(-distance / half_efficiency_distance_));
  }

  int size_;
  std::vector<Cell> rocks_;
  double half_efficiency_distance_;
  bool policy_reads_history_;  // default_policy = checks
  bool knowledge_is_policy_;   // knowledge = policy
  std::vector<int> rock_at_;  // per cell y n + x: the rock there, or -1
  std::vector<double> rock_discount_;         // gamma^d for the distances d on the grid
  std::vector<double> perfect_information_;  // W(rock i, G) at i 2^k + G (empty with more than 14 rocks)
  std::vector<double> cell_values_;          // W(c, G) at (y n + x) 2^k + G, when small enough (else empty)
  std::vector<double> accuracy_;             // check accuracy at (y n + x) k + rock
  std::vector<double> reading_weight_;       // log(a / (1 - a)) of that accuracy a (infinite on the rock)
  std::vector<int> rocks_by_distance_;       // at (y n + x) k: the rocks by Manhattan distance, ties by number
};

struct RockSampleSettings {
  int size = 4;
  int rocks = 4;
  double half_efficiency_distance = 20.0;
  std::string layout = "standard";
  std::string default_policy = "checks";
  std::string knowledge = "policy";
};

// The parameters, each bound to its field of RockSampleSettings (core/settings_schema.hpp).
void bind_parameters(aippms::SettingsSchema<RockSampleSettings>& s) {
  s.bind("size", &RockSampleSettings::size, "grid side n; the rover starts at (0, n/2) on the west edge")
      .at_least(1)
      .at_most(1000);
  s.bind("rocks", &RockSampleSettings::rocks, "number of rocks k, on distinct cells (k <= n*n)")
      .at_least(0)
      .at_most(max_rocks);
  s.bind("half_efficiency_distance", &RockSampleSettings::half_efficiency_distance,
         "d0: a check at distance d is right with probability 0.5 (1 + 2^(-d / d0))")
      .above(0.0);
  s.bind_choice("layout", &RockSampleSettings::layout, {"standard", "random"},
                "standard = the published rock layout for (n, k) = (7, 8) and (11, 11), otherwise drawn "
                "from the instance seed; random = always drawn from the instance seed");
  s.bind_choice("default_policy", &RockSampleSettings::default_policy, {"checks", "east"},
                "the default policy (the problem rollout, DESPOT's lower bound): checks = check the "
                "rocks the history's readings leave uncertain, nearest first, then collect those they "
                "favour, nearest first (checking on the rock below odds of 20:1), then east; east = east "
                "to the exit");
  s.bind_choice("knowledge", &RockSampleSettings::knowledge, {"policy", "readings"},
                "the history knowledge (the preferred-action prior of POMCP and POMCPOW): policy = the "
                "checks policy's action; readings = Silver and Veness's set from the net readings (moves "
                "towards rocks not read bad, checks of undecided rocks, sample on a positive net reading)");
}

aippms::PluginDescriptor describe() {
  auto d = aippms::problem_descriptor(
      "rocksample",
      "RockSample(n, k) (Smith and Simmons 2004): sample the good rocks on an n x n grid, checking them with a "
      "noisy long-range sensor, and leave by the east edge",
      bind_parameters,
      [](const RockSampleSettings& settings, std::uint64_t instance_seed) {
        const int size = settings.size;
        const int rock_count = settings.rocks;
        const std::int64_t cells = static_cast<std::int64_t>(size) * size;
        if (rock_count > cells)
          throw aippms::UsageError(fmt::format(
              "rocksample: {} rocks do not fit on a {} x {} grid (at most {}, one per cell)", rock_count, size, size, cells));
        std::vector<Cell> rocks;
        if (settings.layout == "standard")
          for (const auto& layout : standard_layouts())
            if (layout.size == size && static_cast<int>(layout.rocks.size()) == rock_count) rocks = layout.rocks;
        if (rocks.size() != static_cast<std::size_t>(rock_count)) rocks = random_layout(size, rock_count, instance_seed);
        return std::make_shared<RockSampleProblem>(size, std::move(rocks), settings.half_efficiency_distance,
                                                   settings.default_policy == "checks",
                                                   settings.knowledge == "policy");
      }, aippms::ProblemTraits{.observation_equality = true});
  d.suggest = [](const aippms::ParamValues& values) {
    const std::int64_t depth = std::max<std::int64_t>(minimum_suggested_depth,
                                                      2 * (values.integer("size") + values.integer("rocks")));
    auto suggestions = aippms::tree_search_suggestions(depth, "problem", good_rock_reward - bad_rock_reward,
                                                       suggested_max_steps);
    suggestions.settings.emplace_back("preferred_actions", true);
    suggestions.settings.emplace_back("preferred_value", suggested_preferred_value);
    return suggestions;
  };
  return d;
}

}  // namespace

AIPPMS_PLUGIN(describe)
