#pragma once
// Explicit random generators. Every stochastic call takes an Rng&; there is no global generator.
// We use our own samplers because the standard library's distributions differ between implementations,
// and a trial must be the same trial on every machine.
#include <cstdint>
#include <span>

#include "aippms/core/export.hpp"

namespace aippms {

// SplitMix64 finaliser: a bijective mix used to derive independent seeds from one root seed.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Seed for one component of one trial: depends only on (root, trial, component).
constexpr std::uint64_t derive_seed(std::uint64_t root, std::uint64_t trial, std::uint64_t component = 0) {
  return splitmix64(splitmix64(splitmix64(root) ^ trial) ^ (component * 0xD1B54A32D192ED03ULL));
}

// Component tags for derive_seed, so that the world, the planner and the sensor draws never share a stream.
enum class SeedStream : std::uint64_t { instance = 1, world = 2, planner = 3, belief = 4, rollout = 5 };
constexpr std::uint64_t derive_seed(std::uint64_t root, std::uint64_t trial, SeedStream stream) {
  return derive_seed(root, trial, static_cast<std::uint64_t>(stream));
}

// xoshiro256** seeded through SplitMix64.
class AIPPMS_API Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) { reseed(seed); }
  void reseed(std::uint64_t seed);

  std::uint64_t next() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double low, double high) { return low + (high - low) * uniform(); }
  // Uniform integer in [0, n); n must be positive. Lemire's nearly-divisionless method (unbiased).
  std::uint64_t below(std::uint64_t n);
  int uniform_int(int n) { return static_cast<int>(below(static_cast<std::uint64_t>(n))); }
  // Standard normal (Marsaglia polar method; caches the second value).
  double normal();
  double normal(double mean, double sd) { return mean + sd * normal(); }
  bool bernoulli(double p) { return uniform() < p; }
  // Index drawn with probability proportional to the non-negative weights; -1 if they sum to zero.
  int categorical(std::span<const double> weights);

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t state_[4]{};
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace aippms
