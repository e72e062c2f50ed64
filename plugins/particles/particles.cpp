// `particles`: a weighted particle filter for any Problem, in the manner of ParticleFilters.jl.
//
// A belief is a set of states (particles), each with a positive weight; the weights sum to 1.
//   initial belief  `particles` draws of Problem::initial_state, equally weighted.
//   update(a, o)    two ways to bring in the observation, chosen by the `weighting` parameter:
//     likelihood    every particle s is cloned and stepped with a (the simulated observation is
//                   thrown away) to s', and its weight is multiplied by observation_likelihood(s, a, s', o)
//                   (sequential importance sampling with the transition as proposal);
//     rejection     particles of the current set are cloned and stepped one at a time, and a
//                   propagated particle is kept when its simulated observation equals() o, until
//                   `particles` are kept or rejection_attempts x particles propagations have been tried;
//                   the kept ones are equally weighted (fewer than `particles` if the attempts ran out,
//                   as in ParticleFilters.jl's unweighted filter). The current set is equally weighted
//                   too (the weighting is fixed for a chain of beliefs), so instead of drawing it with
//                   replacement we go through it in rounds, each in a fresh random order: every particle
//                   is tried as often as the others, give or take one, which is the same in expectation
//                   and spares the set a random resampling at every update (an update that accepts every
//                   propagation, such as a deterministic move, keeps each particle exactly once);
//     auto          the likelihood, unless the problem's observation_likelihood throws aippms::Error on
//                   the first try (the default of a problem that defines none): then rejection. The
//                   choice is made once, at the first update, and holds for every belief derived from
//                   the same initial belief.
//   Particles of weight 0 are dropped at once: they can never regain weight and would only cost
//   propagations. Likelihoods are taken relative to the largest one before they multiply the weights
//   (normalisation cancels the factor), so small densities do not underflow to an all-zero set.
//   Resampling: when the effective sample size 1 / sum(w^2) falls below resample_threshold x particles
//   (always, for a threshold of 1), `particles` particles are drawn by low-variance (systematic)
//   resampling and equally weighted. A particle drawn once is moved, not copied; only its further
//   copies are clones (each particle is owned once, so a propagation costs one allocation, the clone).
//   No surviving particle (every likelihood 0, or no simulated observation equal to o): the `depletion`
//   parameter says what then. auto (the default) and problem: a problem that is a ParticleReinvigoration
//   makes `particles` states consistent with o from propagated particles drawn by weight (equally
//   weighted); ignore: the propagated particles are kept without o, and a line on stderr says so; fail,
//   or auto without the interface: a UsageError, which fails the trial naming the step and the
//   observation. An empty or silently made-up belief would hide that the belief cannot represent what was
//   observed.
// sample() clones a particle drawn by weight. actions() are those of the first particle: the filter
// assumes what decides feasibility (the fully observed part of the state, such as a field problem's
// agent) is the same in every particle, which holds when that part follows from the actions and
// observations alone. is_terminal() holds when every particle is terminal.
//
// Beliefs are immutable: update() returns a new belief. Randomness comes only from the Rng it is given.
#include <algorithm>
#include <atomic>
#include <iostream>
#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/plugin.hpp"
#include "aippms/core/problem_interfaces.hpp"
#include "aippms/core/settings_descriptors.hpp"
#include "particle_belief.hpp"

namespace {

using aippms::Action;
using aippms::Observation;
using aippms::Problem;
using aippms::Rng;
using aippms::State;
using aippms::particles::Weighting;

constexpr const char* plugin_name = "particles";

enum class Mode { automatic, likelihood, rejection };

// What an update does when every particle contradicts the observation (see the top of this file).
enum class Depletion { automatic, problem, ignore, fail };

struct Settings {
  std::size_t particles = 1000;
  double resample_threshold = 0.5;
  std::int64_t rejection_attempts = 100;  // per particle wanted
  Mode mode = Mode::automatic;
  Depletion depletion = Depletion::automatic;
};

// What every belief derived from one initial belief shares.
struct Filter {
  Filter(std::shared_ptr<const Problem> problem, const Settings& settings)
      : problem(std::move(problem)), settings(settings), mode(settings.mode) {}
  std::shared_ptr<const Problem> problem;
  Settings settings;
  // `auto` becomes likelihood or rejection at the first update. Atomic because beliefs of one chain
  // may be updated from several threads; every thread reaches the same decision.
  mutable std::atomic<Mode> mode;
};

using Particles = std::vector<std::unique_ptr<const State>>;

class ParticleBelief final : public aippms::Belief, public aippms::particles::ParticleView {
 public:
  // `weights` are positive, not necessarily normalised; empty means equal weights.
  ParticleBelief(std::shared_ptr<const Filter> filter, Particles particles, std::vector<double> weights,
                 Weighting weighting, bool resampled)
      : filter_(std::move(filter)),
        particles_(std::move(particles)),
        weights_(std::move(weights)),
        weighting_(weighting),
        resampled_(resampled) {
    const std::size_t n = particles_.size();
    if (weights_.empty()) {
      effective_size_ = static_cast<double>(n);
      return;
    }
    double total = 0.0;
    for (double w : weights_) total += w;
    double squares = 0.0;
    cumulative_.resize(n);
    double running = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      weights_[i] /= total;
      squares += weights_[i] * weights_[i];
      running += weights_[i];
      cumulative_[i] = running;
    }
    effective_size_ = 1.0 / squares;
  }

  // ---- Belief ----
  std::unique_ptr<State> sample(Rng& rng) const override { return particles_[draw(rng)]->clone(); }

  std::shared_ptr<const Belief> update(Action action, const Observation& observation, Rng& rng) const override {
    const Mode mode = filter_->mode.load(std::memory_order_relaxed);
    if (mode != Mode::rejection) {
      if (auto weighed = weigh(action, observation, rng, mode == Mode::automatic)) return weighed;
    }
    return reject(action, observation, rng);
  }

  void actions(std::vector<Action>& out) const override { filter_->problem->actions(*particles_.front(), out); }

  bool is_terminal() const override {
    const Problem& problem = *filter_->problem;
    return std::all_of(particles_.begin(), particles_.end(),
                       [&](const std::unique_ptr<const State>& s) { return problem.is_terminal(*s); });
  }

  // ---- ParticleView ----
  std::size_t size() const override { return particles_.size(); }
  const State& particle(std::size_t index) const override { return *particles_.at(index); }
  double weight(std::size_t index) const override {
    if (index >= particles_.size())
      throw std::out_of_range(fmt::format("{}: particle {} of {}", plugin_name, index, particles_.size()));
    return weights_.empty() ? 1.0 / static_cast<double>(particles_.size()) : weights_[index];
  }
  double effective_sample_size() const override { return effective_size_; }
  Weighting weighting() const override { return weighting_; }
  bool resampled() const override { return resampled_; }

 private:
  // A particle index drawn by weight.
  std::size_t draw(Rng& rng) const {
    const std::size_t n = particles_.size();
    if (weights_.empty()) return static_cast<std::size_t>(rng.below(n));
    const double target = rng.uniform() * cumulative_.back();
    const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), target);
    return std::min(static_cast<std::size_t>(it - cumulative_.begin()), n - 1);
  }

  std::string action_text(Action action) const {
    return fmt::format("'{}'", filter_->problem->action_name(action));
  }

  // Likelihood weighting. Returns null when `probing` (weighting = auto) finds that the problem has no
  // observation likelihood; the chain then uses rejection from here on.
  std::shared_ptr<const Belief> weigh(Action action, const Observation& observation, Rng& rng, bool probing) const {
    const Problem& problem = *filter_->problem;
    const std::size_t n = particles_.size();
    const auto scratch = problem.make_observation();
    Particles next;
    std::vector<double> likelihoods, priors;  // of the particles that survive
    next.reserve(n);
    likelihoods.reserve(n);
    priors.reserve(n);
    double largest = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      std::unique_ptr<State> moved = particles_[i]->clone();
      problem.step(*moved, action, rng, *scratch);
      double likelihood;
      if (probing && i == 0) {
        try {
          likelihood = problem.observation_likelihood(*particles_[i], action, *moved, observation);
        } catch (const aippms::Error&) {
          filter_->mode.store(Mode::rejection, std::memory_order_relaxed);
          return nullptr;
        }
        filter_->mode.store(Mode::likelihood, std::memory_order_relaxed);
      } else {
        likelihood = problem.observation_likelihood(*particles_[i], action, *moved, observation);
      }
      if (!(likelihood >= 0.0) || !std::isfinite(likelihood))
        throw aippms::Error(fmt::format("{}: problem '{}' gave the observation likelihood {} after action {}",
                                        plugin_name, problem.name(), likelihood, action_text(action)));
      if (likelihood == 0.0) continue;
      largest = std::max(largest, likelihood);
      next.push_back(std::move(moved));
      likelihoods.push_back(likelihood);
      priors.push_back(weights_.empty() ? 1.0 : weights_[i]);  // the weights are normalised at the end
    }
    std::vector<double> weights(next.size());
    for (std::size_t j = 0; j < next.size(); ++j) weights[j] = priors[j] * (likelihoods[j] / largest);
    // The products can still underflow when a tiny prior weight meets a tiny relative likelihood.
    std::size_t kept = 0;
    for (std::size_t j = 0; j < next.size(); ++j) {
      if (!(weights[j] > 0.0)) continue;
      next[kept] = std::move(next[j]);
      weights[kept] = weights[j];
      ++kept;
    }
    next.resize(kept);
    weights.resize(kept);
    if (next.empty())
      return recover(action, observation, rng,
                     fmt::format("{}: every particle was inconsistent with the observation after action {} on problem "
                                 "'{}' (the observation likelihood was 0 for all {} particles)",
                                 plugin_name, action_text(action), problem.name(), n));
    return finish(std::move(next), std::move(weights), rng);
  }

  // Every particle contradicted the observation (`why` says how). depletion = auto or problem, with a
  // ParticleReinvigoration problem: `particles` states made consistent with the observation from
  // propagated particles drawn by weight, equally weighted. ignore: the propagated particles, equally
  // weighted, without the observation, said on stderr. Otherwise, or if the problem makes no state: a
  // UsageError.
  std::shared_ptr<const Belief> recover(Action action, const Observation& observation, Rng& rng,
                                        const std::string& why) const {
    const Problem& problem = *filter_->problem;
    const Settings& settings = filter_->settings;
    const auto* hook = aippms::problem_interface<aippms::ParticleReinvigoration>(problem);
    const auto scratch = problem.make_observation();
    const bool use_hook = hook && (settings.depletion == Depletion::automatic || settings.depletion == Depletion::problem);
    if (use_hook || settings.depletion == Depletion::ignore) {
      Particles made;
      made.reserve(settings.particles);
      for (std::size_t i = 0; i < settings.particles; ++i) {
        std::unique_ptr<State> moved = particles_[draw(rng)]->clone();
        problem.step(*moved, action, rng, *scratch);
        if (!use_hook) {
          made.push_back(std::move(moved));
          continue;
        }
        if (auto consistent = hook->consistent_state(*moved, action, observation, rng)) made.push_back(std::move(consistent));
      }
      if (!made.empty()) {
        if (!use_hook)
          std::cerr << fmt::format("{}; kept {} propagated particles without the observation (depletion = ignore)\n",
                                   why, made.size());
        return std::make_shared<ParticleBelief>(filter_, std::move(made), std::vector<double>{}, weighting_, false);
      }
    }
    if (use_hook) throw aippms::UsageError(why + "; the problem's reinvigoration made no consistent state either");
    if (settings.depletion == Depletion::problem)
      throw aippms::UsageError(why + "; depletion = problem, and the problem offers no reinvigoration "
                                     "(capability reinvigoration)");
    throw aippms::UsageError(why + "; use more particles, a problem with reinvigoration, or depletion = ignore");
  }

  // Rejection: keeps propagated particles whose simulated observation equals the real one.
  std::shared_ptr<const Belief> reject(Action action, const Observation& observation, Rng& rng) const {
    const Problem& problem = *filter_->problem;
    const Settings& settings = filter_->settings;
    const auto scratch = problem.make_observation();
    const std::int64_t attempts = settings.rejection_attempts * static_cast<std::int64_t>(settings.particles);
    Particles kept;
    kept.reserve(settings.particles);
    std::vector<std::size_t> order(particles_.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::int64_t tried = 0;
    while (tried < attempts && kept.size() < settings.particles) {
      for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
      for (std::size_t index : order) {
        if (tried == attempts || kept.size() == settings.particles) break;
        ++tried;
        std::unique_ptr<State> moved = particles_[index]->clone();
        problem.step(*moved, action, rng, *scratch);
        if (scratch->equals(observation)) kept.push_back(std::move(moved));
      }
    }
    if (kept.empty())
      return recover(action, observation, rng,
                     fmt::format("{}: every particle was inconsistent with the observation after action {} on problem "
                                 "'{}' (none of {} propagations reproduced it)",
                                 plugin_name, action_text(action), problem.name(), attempts));
    return std::make_shared<ParticleBelief>(filter_, std::move(kept), std::vector<double>{}, Weighting::rejection,
                                            false);
  }

  // The weighed set, resampled if its effective sample size has fallen too far.
  std::shared_ptr<const Belief> finish(Particles next, std::vector<double> weights, Rng& rng) const {
    const Settings& settings = filter_->settings;
    double total = 0.0, squares = 0.0;
    for (double w : weights) total += w;
    for (double w : weights) squares += (w / total) * (w / total);
    const double effective_size = 1.0 / squares;
    const bool resample = settings.resample_threshold >= 1.0 ||
                          effective_size < settings.resample_threshold * static_cast<double>(settings.particles);
    if (!resample)
      return std::make_shared<ParticleBelief>(filter_, std::move(next), std::move(weights), Weighting::likelihood,
                                              false);
    // Low-variance resampling: one uniform offset, then `particles` evenly spaced points on the
    // cumulative weights. Each particle is copied floor or ceil of its expected number of times.
    const std::size_t m = settings.particles;
    const double spacing = total / static_cast<double>(m);
    const double offset = rng.uniform() * spacing;
    Particles drawn;
    drawn.reserve(m);
    std::size_t i = 0;
    double cumulative = weights[0];
    bool taken = false;  // whether next[i] has been moved into `drawn` already
    for (std::size_t j = 0; j < m; ++j) {
      const double point = offset + static_cast<double>(j) * spacing;
      while (point >= cumulative && i + 1 < next.size()) {
        cumulative += weights[++i];
        taken = false;
      }
      // The points are increasing, so the copies of one particle are consecutive.
      drawn.push_back(taken ? drawn.back()->clone() : std::move(next[i]));
      taken = true;
    }
    return std::make_shared<ParticleBelief>(filter_, std::move(drawn), std::vector<double>{}, Weighting::likelihood,
                                            true);
  }

  std::shared_ptr<const Filter> filter_;
  Particles particles_;
  std::vector<double> weights_;     // normalised; empty when the weights are equal
  std::vector<double> cumulative_;  // running sums of weights_
  double effective_size_ = 0.0;
  Weighting weighting_;
  bool resampled_;
};

class ParticleBeliefModel final : public aippms::BeliefModel {
 public:
  explicit ParticleBeliefModel(const Settings& settings) : settings_(settings) {}

  std::shared_ptr<const aippms::Belief> initial_belief(std::shared_ptr<const Problem> problem,
                                                       Rng& rng) const override {
    if (!problem) throw aippms::UsageError(fmt::format("{}: no problem to make a belief for", plugin_name));
    auto filter = std::make_shared<const Filter>(problem, settings_);
    Particles particles;
    particles.reserve(settings_.particles);
    for (std::size_t i = 0; i < settings_.particles; ++i) particles.emplace_back(problem->initial_state(rng));
    return std::make_shared<ParticleBelief>(std::move(filter), std::move(particles), std::vector<double>{},
                                            Weighting::none, false);
  }

 private:
  Settings settings_;
};

// The parameters, each bound to its field of Settings (core/settings_schema.hpp).
void bind_parameters(aippms::SettingsSchema<Settings>& s) {
  s.bind("particles", &Settings::particles,
         "number of particles; also the count after resampling and the number a rejection update tries to keep")
      .at_least(1)
      .at_most(10000000);
  s.bind("resample_threshold", &Settings::resample_threshold,
         "resample when the effective sample size 1/sum(w^2) falls below this fraction of "
         "`particles` (1: after every likelihood update)")
      .above(0.0)
      .at_most(1.0);
  s.bind("rejection_attempts", &Settings::rejection_attempts,
         "rejection updates give up after this many propagations per particle wanted "
         "(rejection_attempts x particles in all)")
      .at_least(1)
      .at_most(1000000);
  s.bind_choice("weighting", &Settings::mode,
                {{"auto", Mode::automatic}, {"likelihood", Mode::likelihood}, {"rejection", Mode::rejection}},
                "likelihood: weigh by the problem's observation likelihood; rejection: keep particles whose "
                "simulated observation equals the real one; auto: the likelihood if the problem defines one, else "
                "rejection");
  s.bind_choice("depletion", &Settings::depletion,
                {{"auto", Depletion::automatic}, {"problem", Depletion::problem}, {"ignore", Depletion::ignore},
                 {"fail", Depletion::fail}},
                "when every particle contradicts an observation: problem = the problem's states consistent with "
                "it (capability reinvigoration); ignore = keep the propagated particles without it, said on "
                "stderr; fail = the trial fails naming the step; auto = problem if the problem has "
                "reinvigoration, else fail");
}

aippms::PluginDescriptor describe() {
  return aippms::belief_descriptor(
      plugin_name,
      "weighted particle filter for any problem (likelihood weighting or rejection, low-variance resampling)",
      bind_parameters, aippms::Requirements{.observation_model = true}, /*field_belief=*/false,
      [](const Settings& settings) { return std::make_shared<ParticleBeliefModel>(settings); });
}

}  // namespace

AIPPMS_PLUGIN(describe)
