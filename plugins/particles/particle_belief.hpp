#pragma once
// What a belief of the `particles` plugin shows of itself beyond the Belief interface: its particles,
// their weights and how the update that made it went. For tests and diagnostics; a solver needs only
// Belief. Reach it with dynamic_cast<const aippms::particles::ParticleView*>(belief).
//
// Header-only and without a key function, so that the plugin and whoever includes this header each
// emit its type information; default visibility lets the loader share it between them.
#include <cstddef>

#include "aippms/core/pomdp.hpp"

namespace aippms::particles {

// How the update that made a belief weighed its particles.
enum class Weighting {
  none,        // the initial belief: prior samples, equal weights
  likelihood,  // every particle propagated and weighed by the problem's observation likelihood
  rejection,   // propagated particles kept when their simulated observation equals the real one
};

class __attribute__((visibility("default"))) ParticleView {
 public:
  virtual ~ParticleView() = default;
  // Every particle has a positive weight; the weights sum to 1.
  virtual std::size_t size() const = 0;
  virtual const State& particle(std::size_t index) const = 0;
  virtual double weight(std::size_t index) const = 0;
  // 1 / sum of the squared weights: the number of equally weighted particles worth as much.
  virtual double effective_sample_size() const = 0;
  virtual Weighting weighting() const = 0;
  // Whether the update that made this belief resampled (false for the initial belief).
  virtual bool resampled() const = 0;
};

}  // namespace aippms::particles
