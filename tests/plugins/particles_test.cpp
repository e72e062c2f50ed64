// The `particles` belief plugin: on Tiger, both ways of weighing (the observation likelihood and
// rejection) against the exact Bayes filter of support/tiger.hpp, within a tolerance that follows from
// the particle count; resets, reproducibility, immutability, resampling, particle depletion, and a
// few real steps of the isrs field problem.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "../../plugins/particles/particle_belief.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "support/plugins.hpp"
#include "support/tiger.hpp"

namespace aippms {
namespace {

using particles::ParticleView;
using particles::Weighting;
using test::TigerBelief;
using test::TigerObservation;
using test::TigerProblem;

std::shared_ptr<BeliefModel> particle_model(const std::vector<std::string>& texts = {}) {
  return make_belief_model(test::component("particles", texts));
}

const ParticleView& view(const Belief& belief) {
  const auto* v = dynamic_cast<const ParticleView*>(&belief);
  if (!v) throw std::logic_error("not a belief of the particles plugin");
  return *v;
}

// P(tiger left) under the particle weights.
double p_left(const Belief& belief) {
  const ParticleView& v = view(belief);
  double p = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (test::as_tiger(v.particle(i)).tiger_left) p += v.weight(i);
  return p;
}

// Five standard deviations of a proportion p estimated from n independent draws.
double tolerance(double p, double n) { return 5.0 * std::sqrt(p * (1.0 - p) / n); }

// The spread of a filter's P(tiger left), tracked in log-odds: a Bayes update of Tiger's listening adds
// a constant to the log-odds, so it carries an error over unchanged, and drawing n particles afresh at
// probability p (the prior samples, a resampling) adds about 1 / (n p (1 - p)) (the binomial variance,
// by the delta method); a rejection update, which keeps each tried particle or not, adds at most that.
// The tolerance is five of its standard deviations, mapped back to a probability. An error made near 0
// or 1 is large in log-odds and stays, so the tolerance of a later step is not the binomial one of that
// step.
struct Spread {
  double log_odds_variance = 0.0;
  void draw(double p, double n) { log_odds_variance += 1.0 / (n * p * (1.0 - p)); }
  double tolerance(double p) const { return 5.0 * p * (1.0 - p) * std::sqrt(log_odds_variance); }
};

TigerObservation heard(bool left) {
  TigerObservation o;
  o.heard_left = left;
  return o;
}

// The hearings a test listens to: P(tiger left) goes 0.85, 0.97, 0.85, 0.97, 0.85, 0.5, 0.15, 0.03, 0.15,
// far from 0.5 on both sides and back, but not so far that 2000 particles hold none on the rarer side.
const std::vector<bool> hearings{true, true, false, true, false, false, false, false, true};

// A Tiger whose problem defines no observation likelihood (Problem's default throws Error).
class TigerWithoutLikelihood final : public TigerProblem {
 public:
  double observation_likelihood(const State& state, Action action, const State& next_state,
                                const Observation& observation) const override {
    return Problem::observation_likelihood(state, action, next_state, observation);
  }
};

// A Tiger that counts the likelihoods asked of it.
class CountingTiger final : public TigerProblem {
 public:
  double observation_likelihood(const State& state, Action action, const State& next_state,
                                const Observation& observation) const override {
    ++calls;
    return TigerProblem::observation_likelihood(state, action, next_state, observation);
  }
  mutable std::atomic<long> calls{0};
};

// A Tiger whose initial tiger is already done (terminal) with probability `done_probability`.
class EndingTiger final : public TigerProblem {
 public:
  explicit EndingTiger(double done_probability) : done_probability_(done_probability) {}
  std::unique_ptr<State> initial_state(Rng& rng) const override {
    auto s = std::make_unique<test::TigerState>();
    s->tiger_left = rng.bernoulli(0.5);
    s->done = rng.bernoulli(done_probability_);
    return s;
  }

 private:
  double done_probability_;
};

// A problem that always observes 0: an observation of 1 is impossible for every particle.
struct CountState final : State {
  int count = 0;
  std::unique_ptr<State> clone() const override { return std::make_unique<CountState>(*this); }
};
struct DigitObservation final : Observation {
  int digit = 0;
  std::unique_ptr<Observation> clone() const override { return std::make_unique<DigitObservation>(*this); }
  std::size_t hash() const override { return static_cast<std::size_t>(digit); }
  bool equals(const Observation& other) const override {
    const auto* o = dynamic_cast<const DigitObservation*>(&other);
    return o && o->digit == digit;
  }
};
class ZeroProblem final : public Problem {
 public:
  std::unique_ptr<State> initial_state(Rng&) const override { return std::make_unique<CountState>(); }
  void actions(const State&, std::vector<Action>& out) const override { out.assign({0}); }
  double step(State& state, Action, Rng&, Observation& observation) const override {
    static_cast<CountState&>(state).count += 1;
    static_cast<DigitObservation&>(observation).digit = 0;
    return 0.0;
  }
  std::unique_ptr<Observation> make_observation() const override { return std::make_unique<DigitObservation>(); }
  bool is_terminal(const State&) const override { return false; }
  double observation_likelihood(const State&, Action, const State&, const Observation& observation) const override {
    return static_cast<const DigitObservation&>(observation).digit == 0 ? 1.0 : 0.0;
  }
  int action_count() const override { return 1; }
  std::string action_name(Action) const override { return "wait"; }
  std::string name() const override { return "zero"; }
};

// Listens through `hearings`, comparing every step with the exact filter.
void expect_exact_listening(const std::shared_ptr<const Problem>& problem, const std::vector<std::string>& texts,
                            Weighting expected_weighting) {
  const std::size_t n = 2000;
  std::vector<std::string> settings = texts;
  settings.push_back("particles=" + std::to_string(n));
  auto model = particle_model(settings);
  Rng rng(11);
  std::shared_ptr<const Belief> belief = model->initial_belief(problem, rng);
  std::shared_ptr<const Belief> exact = std::make_shared<TigerBelief>();
  Spread spread;
  spread.draw(0.5, n);
  EXPECT_NEAR(p_left(*belief), 0.5, spread.tolerance(0.5));
  for (std::size_t k = 0; k < hearings.size(); ++k) {
    const TigerObservation o = heard(hearings[k]);
    belief = belief->update(TigerProblem::listen, o, rng);
    exact = exact->update(TigerProblem::listen, o, rng);
    const double p = static_cast<const TigerBelief&>(*exact).p_left();
    const ParticleView& v = view(*belief);
    if (v.weighting() == Weighting::rejection || v.resampled()) spread.draw(p, static_cast<double>(v.size()));
    EXPECT_NEAR(p_left(*belief), p, spread.tolerance(p)) << "after " << k + 1 << " listens";
    EXPECT_EQ(v.weighting(), expected_weighting);
  }
}

TEST(ParticleBelief, DescriptorDeclaresParametersAndNeedsAnObservationModel) {
  const auto& d = test::plugins().require("particles", PluginKind::belief).descriptor;
  EXPECT_EQ(d.kind, PluginKind::belief);
  EXPECT_FALSE(d.field_belief);
  EXPECT_TRUE(d.requirements.observation_model);
  EXPECT_FALSE(d.requirements.field_problem);
  const ParamValues defaults(d.parameters);
  EXPECT_EQ(defaults.integer("particles"), 1000);
  EXPECT_DOUBLE_EQ(defaults.real("resample_threshold"), 0.5);
  EXPECT_EQ(defaults.integer("rejection_attempts"), 100);
  EXPECT_EQ(defaults.text("weighting"), "auto");
  EXPECT_THROW(test::component("particles", {"particles=0"}), UsageError);
  EXPECT_THROW(test::component("particles", {"resample_threshold=0"}), UsageError);
  EXPECT_THROW(test::component("particles", {"resample_threshold=1.5"}), UsageError);
  EXPECT_THROW(test::component("particles", {"weighting=exact"}), UsageError);
}

TEST(ParticleBelief, InitialBeliefIsEquallyWeightedPriorSamples) {
  auto problem = test::make_tiger();
  Rng rng(1);
  auto belief = particle_model({"particles=500"})->initial_belief(problem, rng);
  const ParticleView& v = view(*belief);
  ASSERT_EQ(v.size(), 500u);
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_DOUBLE_EQ(v.weight(i), 1.0 / 500.0);
  EXPECT_NEAR(v.effective_sample_size(), 500.0, 1e-9);
  EXPECT_EQ(v.weighting(), Weighting::none);
  EXPECT_FALSE(v.resampled());
  EXPECT_NEAR(p_left(*belief), 0.5, tolerance(0.5, 500));
  std::vector<Action> actions;
  belief->actions(actions);
  EXPECT_EQ(actions, (std::vector<Action>{TigerProblem::listen, TigerProblem::open_left, TigerProblem::open_right}));
  EXPECT_FALSE(belief->is_terminal());
}

TEST(ParticleBelief, LikelihoodWeightingMatchesTheExactFilter) {
  // At threshold 0.5 these hearings never resample (at most two more on one side than on the other
  // leave an effective size of about 0.53 n); at 1 every update resamples.
  for (const std::string threshold : {"0.5", "1"}) {
    SCOPED_TRACE("resample_threshold = " + threshold);
    expect_exact_listening(test::make_tiger(), {"weighting=likelihood", "resample_threshold=" + threshold},
                           Weighting::likelihood);
  }
}

TEST(ParticleBelief, RejectionMatchesTheExactFilter) {
  expect_exact_listening(test::make_tiger(), {"weighting=rejection"}, Weighting::rejection);
}

TEST(ParticleBelief, AutoUsesTheLikelihoodWhenTheProblemDefinesOne) {
  auto counting = std::make_shared<CountingTiger>();
  expect_exact_listening(counting, {"weighting=auto"}, Weighting::likelihood);
  EXPECT_EQ(counting->calls.load(), static_cast<long>(2000 * hearings.size()));
}

TEST(ParticleBelief, AutoFallsBackToRejectionWithoutALikelihood) {
  expect_exact_listening(std::make_shared<TigerWithoutLikelihood>(), {}, Weighting::rejection);
}

TEST(ParticleBelief, RejectionNeverAsksForTheLikelihood) {
  auto counting = std::make_shared<CountingTiger>();
  expect_exact_listening(counting, {"weighting=rejection"}, Weighting::rejection);
  EXPECT_EQ(counting->calls.load(), 0);
}

TEST(ParticleBelief, LikelihoodWeightingOnAProblemWithoutOneIsAnError) {
  auto problem = std::make_shared<TigerWithoutLikelihood>();
  Rng rng(2);
  auto belief = particle_model({"particles=50", "weighting=likelihood"})->initial_belief(problem, rng);
  EXPECT_THROW(belief->update(TigerProblem::listen, heard(true), rng), Error);
}

TEST(ParticleBelief, OpeningADoorResetsToOneHalf) {
  for (const std::string weighting : {"likelihood", "rejection"}) {
    SCOPED_TRACE(weighting);
    const std::size_t n = 2000;
    Rng rng(3);
    auto belief = particle_model({"particles=" + std::to_string(n), "weighting=" + weighting})
                      ->initial_belief(test::make_tiger(), rng);
    for (int k = 0; k < 4; ++k) belief = belief->update(TigerProblem::listen, heard(true), rng);
    ASSERT_GT(p_left(*belief), 0.99);
    // Every particle's tiger is placed afresh, so what was learnt is gone; unequal weights (likelihood
    // weighting, not resampled) count as their effective sample size.
    belief = belief->update(TigerProblem::open_right, heard(false), rng);
    const double effective = view(*belief).effective_sample_size();
    EXPECT_NEAR(p_left(*belief), 0.5, tolerance(0.5, effective));
    // And the filter goes on from there like the exact one from 0.5.
    Spread spread;
    spread.draw(0.5, effective);
    belief = belief->update(TigerProblem::listen, heard(false), rng);
    const ParticleView& v = view(*belief);
    if (v.weighting() == Weighting::rejection || v.resampled()) spread.draw(0.15, static_cast<double>(v.size()));
    EXPECT_NEAR(p_left(*belief), 0.15, spread.tolerance(0.15));
  }
}

// Everything a Tiger particle belief holds.
struct Snapshot {
  std::vector<bool> left;
  std::vector<int> steps;
  std::vector<double> weights;
  bool operator==(const Snapshot&) const = default;
};
Snapshot snapshot(const Belief& belief) {
  const ParticleView& v = view(belief);
  Snapshot s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    s.left.push_back(test::as_tiger(v.particle(i)).tiger_left);
    s.steps.push_back(test::as_tiger(v.particle(i)).steps);
    s.weights.push_back(v.weight(i));
  }
  return s;
}

Snapshot run_listening(std::uint64_t seed, const std::string& weighting) {
  Rng rng(seed);
  auto belief = particle_model({"particles=300", "weighting=" + weighting})->initial_belief(test::make_tiger(), rng);
  for (bool left : hearings) belief = belief->update(TigerProblem::listen, heard(left), rng);
  return snapshot(*belief);
}

TEST(ParticleBelief, SameSeedSameBeliefOtherSeedOtherBelief) {
  for (const std::string weighting : {"likelihood", "rejection"}) {
    SCOPED_TRACE(weighting);
    EXPECT_EQ(run_listening(5, weighting), run_listening(5, weighting));
    EXPECT_NE(run_listening(5, weighting), run_listening(6, weighting));
  }
}

TEST(ParticleBelief, UpdateLeavesTheParentAsItWas) {
  for (const std::string weighting : {"likelihood", "rejection"}) {
    SCOPED_TRACE(weighting);
    Rng rng(7);
    auto parent = particle_model({"particles=400", "weighting=" + weighting})->initial_belief(test::make_tiger(), rng);
    parent = parent->update(TigerProblem::listen, heard(true), rng);
    const Snapshot before = snapshot(*parent);
    const double p = p_left(*parent);
    auto left = parent->update(TigerProblem::listen, heard(true), rng);
    auto right = parent->update(TigerProblem::listen, heard(false), rng);
    EXPECT_EQ(snapshot(*parent), before);
    // The siblings are independent of each other and each follows its own observation.
    EXPECT_GT(p_left(*left), p);
    EXPECT_LT(p_left(*right), p);
    for (int step : snapshot(*left).steps) EXPECT_EQ(step, 2);
  }
}

TEST(ParticleBelief, SamplesFollowTheWeightsAndAreCopies) {
  const std::size_t n = 1000;
  Rng rng(9);
  // One listen at threshold 0.5 leaves the weights unequal (effective size about 0.67 n).
  auto belief = particle_model({"particles=" + std::to_string(n), "weighting=likelihood"})
                    ->initial_belief(test::make_tiger(), rng);
  belief = belief->update(TigerProblem::listen, heard(true), rng);
  ASSERT_FALSE(view(*belief).resampled());
  const double p = p_left(*belief);
  const int draws = 20000;
  int left = 0;
  for (int i = 0; i < draws; ++i) {
    auto s = belief->sample(rng);
    if (test::as_tiger(*s).tiger_left) ++left;
    static_cast<test::TigerState&>(*s).tiger_left = !test::as_tiger(*s).tiger_left;  // a copy: harmless
  }
  EXPECT_NEAR(static_cast<double>(left) / draws, p, tolerance(p, static_cast<double>(draws)));
  EXPECT_DOUBLE_EQ(p_left(*belief), p);
}

TEST(ParticleBelief, ResamplesWhenTheEffectiveSampleSizeDrops) {
  const std::size_t n = 1000;
  auto listen_once = [&](const std::string& threshold) {
    Rng rng(13);
    auto b = particle_model({"particles=" + std::to_string(n), "weighting=likelihood", "resample_threshold=" + threshold})
                 ->initial_belief(test::make_tiger(), rng);
    return b->update(TigerProblem::listen, heard(true), rng);
  };
  // Hearing left from equal weights: weights 0.85 and 0.15, effective size (0.85 q + 0.15 (1 - q))^2 /
  // (0.85^2 q + 0.15^2 (1 - q)) n, about 0.67 n for q = 1/2 of the particles on the left.
  auto kept = listen_once("0.5");
  const ParticleView& k = view(*kept);
  EXPECT_FALSE(k.resampled());
  ASSERT_EQ(k.size(), n);
  double squares = 0.0;
  for (std::size_t i = 0; i < n; ++i) squares += k.weight(i) * k.weight(i);
  EXPECT_NEAR(k.effective_sample_size(), 1.0 / squares, 1e-9);
  EXPECT_NEAR(k.effective_sample_size() / n, 0.67, 0.03);
  for (std::size_t i = 0; i < n; ++i)
    EXPECT_NEAR(k.weight(i) / k.weight(0),
                test::as_tiger(k.particle(i)).tiger_left == test::as_tiger(k.particle(0)).tiger_left ? 1.0
                : test::as_tiger(k.particle(0)).tiger_left                                             ? 0.15 / 0.85
                                                                                                       : 0.85 / 0.15,
                1e-12);

  auto resampled = listen_once("0.8");
  const ParticleView& r = view(*resampled);
  EXPECT_TRUE(r.resampled());
  ASSERT_EQ(r.size(), n);
  for (std::size_t i = 0; i < n; ++i) EXPECT_DOUBLE_EQ(r.weight(i), 1.0 / n);
  EXPECT_NEAR(r.effective_sample_size(), static_cast<double>(n), 1e-9);
  // The same propagation (the same seed) before resampling, so the share on the left moves only by what
  // low-variance resampling adds, which is less than multinomial resampling's binomial spread.
  EXPECT_NEAR(p_left(*resampled), p_left(*kept), tolerance(p_left(*kept), n));

  // Threshold 1 resamples after every update, even one that leaves the weights equal.
  Rng rng(17);
  auto always = particle_model({"particles=200", "weighting=likelihood", "resample_threshold=1"})
                    ->initial_belief(test::make_tiger(), rng);
  always = always->update(TigerProblem::open_left, heard(true), rng);
  EXPECT_TRUE(view(*always).resampled());

  // Along a run at 0.6: every kept set is at least 0.6 effective, and some updates resample (two
  // hearings on one side bring the effective size to about 0.53 n).
  auto belief = particle_model({"particles=" + std::to_string(n), "weighting=likelihood", "resample_threshold=0.6"})
                    ->initial_belief(test::make_tiger(), rng);
  int resamplings = 0;
  for (bool left : hearings) {
    belief = belief->update(TigerProblem::listen, heard(left), rng);
    const ParticleView& v = view(*belief);
    if (v.resampled()) {
      ++resamplings;
      EXPECT_EQ(v.size(), n);
      EXPECT_NEAR(v.effective_sample_size(), static_cast<double>(n), 1e-9);
    } else {
      EXPECT_GE(v.effective_sample_size(), 0.6 * n);
    }
  }
  EXPECT_GT(resamplings, 0);
}

TEST(ParticleBelief, RejectionKeepsWhatItFoundWhenTheAttemptsRunOut) {
  // One attempt per particle: about half of the 1000 propagations hear left from P(left) = 1/2.
  Rng rng(19);
  auto belief = particle_model({"particles=1000", "weighting=rejection", "rejection_attempts=1"})
                    ->initial_belief(test::make_tiger(), rng);
  belief = belief->update(TigerProblem::listen, heard(true), rng);
  const ParticleView& v = view(*belief);
  EXPECT_GT(v.size(), 400u);
  EXPECT_LT(v.size(), 600u);
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_DOUBLE_EQ(v.weight(i), 1.0 / v.size());
  EXPECT_NEAR(p_left(*belief), 0.85, tolerance(0.85, v.size()));
  // The next update tries to keep 1000 again.
  belief = belief->update(TigerProblem::open_left, heard(true), rng);
  EXPECT_GT(view(*belief).size(), 400u);
}

TEST(ParticleBelief, AnObservationNoParticleExplainsIsAUsageError) {
  auto problem = std::make_shared<ZeroProblem>();
  DigitObservation one;
  one.digit = 1;
  for (const std::string weighting : {"likelihood", "rejection", "auto"}) {
    SCOPED_TRACE(weighting);
    Rng rng(23);
    auto belief = particle_model({"particles=100", "weighting=" + weighting})->initial_belief(problem, rng);
    try {
      belief->update(0, one, rng);
      ADD_FAILURE() << "no error";
    } catch (const UsageError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("particles: every particle was inconsistent with the observation"), std::string::npos)
          << message;
      EXPECT_NE(message.find("'wait'"), std::string::npos) << message;
      EXPECT_NE(message.find("use more particles"), std::string::npos) << message;
    }
    DigitObservation zero;
    EXPECT_EQ(view(*belief->update(0, zero, rng)).size(), 100u);
  }
}

TEST(ParticleBelief, IsTerminalWhenEveryParticleIs) {
  Rng rng(29);
  auto all = particle_model({"particles=50"})->initial_belief(std::make_shared<EndingTiger>(1.0), rng);
  EXPECT_TRUE(all->is_terminal());
  std::vector<Action> actions{TigerProblem::listen};
  all->actions(actions);
  EXPECT_TRUE(actions.empty());
  auto some = particle_model({"particles=50"})->initial_belief(std::make_shared<EndingTiger>(0.5), rng);
  EXPECT_FALSE(some->is_terminal());
}

// A few real steps of an ISRS world: the belief follows the agent, and what the world showed exactly (a
// rock entered is bad from then on) holds in every particle. With a single rock the filter is a
// two-hypothesis filter like Tiger's, and its P(rock good) follows the exact Bayes filter (prior 1/2, a
// reading right with probability p) within the spread of its error in log-odds. (With several rocks a
// reading of one rock also moves the estimates of the others through chance correlations among the
// particles, which that spread does not count.)
TEST(ParticleBelief, FollowsTheAgentOnTheIsrsFieldProblem) {
  for (const auto& [rock_count, weighting] : std::vector<std::pair<int, std::string>>{
           {1, "likelihood"}, {1, "rejection"}, {3, "likelihood"}, {3, "rejection"}}) {
    SCOPED_TRACE(std::to_string(rock_count) + " rocks, weighting = " + weighting);
    auto problem =
        test::make_problem("isrs", {"size=5", "rocks=" + std::to_string(rock_count), "beacons=6", "budget=40"});
    const auto is_sense = [&](Action a) { return problem->action_name(a).rfind("sense", 0) == 0; };
    const std::size_t n = 1000;
    Rng world_rng(31), belief_rng(37), choice_rng(41);
    auto world = problem->initial_state(world_rng);
    auto observation = problem->make_observation();
    auto belief = particle_model({"particles=" + std::to_string(n), "weighting=" + weighting})
                      ->initial_belief(problem, belief_rng);
    struct Rock {
      double log_odds = 0.0;
      bool entered = false;
      Spread spread;
    };
    std::map<int, Rock> rocks;  // by location, as the sensing readings name them
    Spread unsensed;            // of a rock no reading has named yet, at its prior 1/2
    unsensed.draw(0.5, static_cast<double>(n));
    std::vector<Action> actions;
    int sensings = 0;
    bool sensed = false;
    for (int step = 0; step < 25 && !belief->is_terminal(); ++step) {
      belief->actions(actions);
      ASSERT_FALSE(actions.empty());
      // Sense once wherever the agent can, so that the weights have something to learn from, then move on.
      Action action = actions[choice_rng.below(actions.size())];
      for (Action a : actions)
        if (!sensed && is_sense(a)) action = a;
      sensed = is_sense(action);
      sensings += sensed ? 1 : 0;
      problem->step(*world, action, world_rng, *observation);
      belief = belief->update(action, *observation, belief_rng);
      const ParticleView& v = view(*belief);
      const bool drew = v.weighting() == Weighting::rejection || v.resampled();

      for (const Measurement& m : as_field_observation(*observation).measurements) {
        if (!rocks.count(m.location())) rocks[m.location()].spread = unsensed;
        Rock& rock = rocks[m.location()];
        if (m.noise.kind == NoiseKind::exact) {
          rock.entered = true;
        } else {
          const double p = m.noise.parameter;
          rock.log_odds += (m.reading > 0.5 ? 1.0 : -1.0) * std::log(p / (1.0 - p));
        }
      }
      for (auto& [location, rock] : rocks) {
        double good = 0.0;
        for (std::size_t i = 0; i < v.size(); ++i)
          if (as_field_state(v.particle(i)).field[location] > 0.5) good += v.weight(i);
        if (rock.entered) {
          EXPECT_EQ(good, 0.0) << "rock at " << location << " was entered";
          continue;
        }
        const double exact = 1.0 / (1.0 + std::exp(-rock.log_odds));
        if (drew) rock.spread.draw(exact, static_cast<double>(v.size()));
        if (rock_count == 1) {
          EXPECT_NEAR(good, exact, rock.spread.tolerance(exact)) << "rock at " << location << ", step " << step;
        }
      }
      if (drew) unsensed.draw(0.5, static_cast<double>(v.size()));

      const AgentState& agent = as_field_state(*world).agent;
      EXPECT_EQ(belief->is_terminal(), problem->is_terminal(*world));
      for (int draw = 0; draw < 20; ++draw) {
        auto sample = belief->sample(belief_rng);
        const FieldState& s = as_field_state(*sample);
        ASSERT_EQ(s.agent.location, agent.location) << "step " << step;
        EXPECT_DOUBLE_EQ(s.agent.spent, agent.spent);
        EXPECT_EQ(s.agent.steps, agent.steps);
      }
    }
    EXPECT_GT(sensings, 0);
    EXPECT_GT(as_field_state(*world).agent.steps, 5);
  }
}

}  // namespace
}  // namespace aippms
