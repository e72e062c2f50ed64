#pragma once
// The state and observation of the `tiger` problem plugin (tiger.cpp), in a header so that its tests can
// build states by hand. The problem hands these types out itself (initial_state, make_observation).
#include <cstddef>
#include <memory>

#include "aippms/core/pomdp.hpp"

namespace aippms::tiger {

struct TigerState final : State {
  bool tiger_left = true;  // the tiger is behind the left door
  int steps = 0;           // problem steps taken; terminal once steps == horizon (if horizon > 0)
  std::unique_ptr<State> clone() const override { return std::make_unique<TigerState>(*this); }
};

struct TigerObservation final : Observation {
  bool heard_left = true;  // the tiger was heard behind the left door
  std::unique_ptr<Observation> clone() const override { return std::make_unique<TigerObservation>(*this); }
  std::size_t hash() const override { return heard_left ? 1u : 2u; }
  bool equals(const Observation& other) const override {
    const auto* o = dynamic_cast<const TigerObservation*>(&other);
    return o && o->heard_left == heard_left;
  }
};

}  // namespace aippms::tiger
