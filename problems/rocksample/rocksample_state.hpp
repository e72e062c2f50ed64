#pragma once
// The state and observation of the `rocksample` problem plugin (rocksample.cpp), in a header so that its
// tests can build states by hand. The problem hands these types out itself (initial_state,
// make_observation).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <typeinfo>

#include "aippms/core/pomdp.hpp"

namespace aippms::rocksample {

// At most this many rocks: their values are the bits of one word, so a state copies in a few bytes.
constexpr int max_rocks = 64;

struct RockSampleState final : State {
  int x = 0;                // column, 0 at the west edge
  int y = 0;                // row, 0 at the south edge
  bool exited = false;      // left the grid by the east edge: terminal
  std::uint64_t good = 0;   // bit i: rock i (0-based; action check_{i+1}) is good
  std::uint64_t sampled = 0;  // bit i: rock i has been sampled (it is bad from then on)
  bool is_good(int rock) const { return (good >> rock) & 1u; }
  bool is_sampled(int rock) const { return (sampled >> rock) & 1u; }
  std::unique_ptr<State> clone() const override { return std::make_unique<RockSampleState>(*this); }
};

// What a check reports; every other action observes `none`.
enum class Reading : std::uint8_t { none, good, bad };

struct RockSampleObservation final : Observation {
  Reading reading = Reading::none;
  std::unique_ptr<Observation> clone() const override { return std::make_unique<RockSampleObservation>(*this); }
  std::size_t hash() const override { return static_cast<std::size_t>(reading) + 1; }
  // typeid rather than dynamic_cast: tree searches compare observations millions of times, and a
  // dynamic_cast is a walk of the type hierarchy.
  bool equals(const Observation& other) const override {
    return typeid(other) == typeid(RockSampleObservation) &&
           static_cast<const RockSampleObservation&>(other).reading == reading;
  }
};

}  // namespace aippms::rocksample
