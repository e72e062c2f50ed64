#pragma once
// Observations, actions and states as JSON, so that a planner can be driven from outside the framework
// (session.hpp, `aippms serve`, docs/in_the_loop.md).
//
// Field problems get this from the framework: an observation is its location and its readings, one
// {"sensor": id, "value": reading} per measurement, in the order the problem's step() takes them. Which
// locations a reading covers and with which noise follow from the problem's own sensor model, given the
// agent part and the action (read_observation asks the problem's step() for the measurements' shape), so a
// robot sends only what its sensors returned. Any other problem opts in by also deriving from
// ObservationText, as `tiger` and `rocksample` do; a problem that does neither cannot be driven from
// outside, and a session refuses it naming the missing capability.
#include <nlohmann/json.hpp>

#include "aippms/core/export.hpp"
#include "aippms/core/pomdp.hpp"

namespace aippms {

class AIPPMS_API ObservationText {
 public:
  virtual ~ObservationText();
  virtual nlohmann::json observation_to_json(const Observation& observation) const = 0;
  // Fills `out` (from the problem's make_observation()) from `text`, or throws UsageError saying what
  // shape was expected. `state` is a state the belief holds possible before `action` (its fully
  // observed part is the agent's), for problems whose observation's shape depends on it.
  virtual void observation_from_json(const nlohmann::json& text, const State& state, Action action,
                                     Observation& out) const = 0;
  // A state as JSON, for the belief samples a session reports; null: the problem does not write states.
  virtual nlohmann::json state_to_json(const State& /*state*/) const { return nullptr; }
};

class Belief;
class FieldProblem;

// Whether the problem's observations can cross the boundary as JSON (a field problem, or an
// ObservationText).
AIPPMS_API bool has_observation_text(const Problem& problem);
// A UsageError naming the problem and the missing capability unless it has_observation_text.
AIPPMS_API void require_observation_text(const Problem& problem);
// The observation as JSON; throws UsageError naming the problem if it has no observation text.
AIPPMS_API nlohmann::json observation_to_json(const Problem& problem, const Observation& observation);
// The observation of taking `action` from `belief`, read from `text` into `out` (from make_observation()).
// Throws UsageError for text of the wrong shape: not an object, a reading missing or extra, a sensor the
// step does not take, a value that is not a finite number, a location where the action does not lead.
AIPPMS_API void observation_from_json(const Problem& problem, const Belief& belief, Action action,
                                      const nlohmann::json& text, Observation& out);
// A state as JSON (field problems: {"location", "spent", "field"}); null if the problem writes none.
AIPPMS_API nlohmann::json state_to_json(const Problem& problem, const State& state);

// An action as {"index": i, "name": "..."}.
AIPPMS_API nlohmann::json action_to_json(const Problem& problem, Action action);
// An action from its index (a number), its name (a string) or {"index": i} / {"name": "..."}; throws
// UsageError for an unknown one, naming the problem's actions.
AIPPMS_API Action action_from_json(const Problem& problem, const nlohmann::json& text);

}  // namespace aippms
