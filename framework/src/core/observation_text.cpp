#include "aippms/core/observation_text.hpp"

#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <string>
#include <vector>

#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"

namespace aippms {

ObservationText::~ObservationText() = default;

namespace {

using nlohmann::json;

const ObservationText* text_of(const Problem& problem) { return dynamic_cast<const ObservationText*>(&problem); }

json field_observation_to_json(const FieldObservation& o) {
  json readings = json::array();
  for (const Measurement& m : o.measurements) {
    json reading = {{"sensor", m.sensor}};
    reading["value"] = std::isfinite(m.reading) ? json(m.reading) : json(nullptr);
    readings.push_back(std::move(reading));
  }
  return {{"location", o.location}, {"readings", std::move(readings)}};
}

std::string sensors_of(const FieldObservation& shape) {
  std::vector<int> sensors;
  for (const Measurement& m : shape.measurements) sensors.push_back(m.sensor);
  return sensors.empty() ? "none" : fmt::format("sensors [{}]", fmt::join(sensors, ", "));
}

// The measurements `action` takes from `belief`'s agent part: the problem's own step() on a state with that
// agent and a field of zeros (its readings are replaced; only their locations, noise and sensors are kept,
// which follow from the agent and the action alone).
FieldObservation field_shape(const FieldProblem& problem, const Belief& belief, Action action) {
  FieldState state;
  if (const auto* field_belief = dynamic_cast<const FieldBelief*>(&belief)) {
    state.agent = field_belief->agent();
    state.field.assign(static_cast<std::size_t>(problem.graph().size()), 0.0);
  } else {
    Rng rng(0);
    state = as_field_state(*belief.sample(rng));
  }
  FieldObservation shape;
  Rng rng(0);
  problem.step(state, action, rng, shape);
  return shape;
}

void field_observation_from_json(const FieldProblem& problem, const Belief& belief, Action action, const json& text,
                                 FieldObservation& out) {
  if (!text.is_object())
    throw UsageError(fmt::format("an observation of '{}' is an object {{\"readings\": [{{\"sensor\": id, \"value\": "
                                 "number}}, ...]}}, not {}", problem.name(), text.dump()));
  for (const auto& [key, value] : text.items())
    if (key != "location" && key != "readings")
      throw UsageError(fmt::format("an observation of '{}' has no field '{}' (it has location and readings)",
                                   problem.name(), key));
  FieldObservation shape = field_shape(problem, belief, action);
  const std::string action_name = problem.action_name(action);
  if (text.contains("location")) {
    const json& location = text["location"];
    if (!location.is_number_integer() || location.get<long long>() != shape.location)
      throw UsageError(fmt::format("the observation's location {} is not where '{}' leads ({})", location.dump(),
                                   action_name, shape.location));
  }
  if (!text.contains("readings") || !text["readings"].is_array())
    throw UsageError(fmt::format("an observation of '{}' needs \"readings\": an array of {} readings ({}) after '{}'",
                                 problem.name(), shape.measurements.size(), sensors_of(shape), action_name));
  const json& readings = text["readings"];
  if (readings.size() != shape.measurements.size())
    throw UsageError(fmt::format("'{}' takes {} readings ({}), not {}", action_name, shape.measurements.size(),
                                 sensors_of(shape), readings.size()));
  for (std::size_t i = 0; i < readings.size(); ++i) {
    const json& reading = readings[i];
    Measurement& m = shape.measurements[i];
    if (!reading.is_object() || !reading.contains("value"))
      throw UsageError(fmt::format("reading {} is an object {{\"sensor\": {}, \"value\": number}}, not {}", i,
                                   m.sensor, reading.dump()));
    for (const auto& [key, value] : reading.items())
      if (key != "sensor" && key != "value")
        throw UsageError(fmt::format("reading {} has no field '{}' (it has sensor and value)", i, key));
    if (reading.contains("sensor") &&
        (!reading["sensor"].is_number_integer() || reading["sensor"].get<long long>() != m.sensor))
      throw UsageError(fmt::format("reading {} after '{}' is from sensor {}, not {}", i, action_name, m.sensor,
                                   reading["sensor"].dump()));
    const json& value = reading["value"];
    if (!value.is_number() || !std::isfinite(value.get<double>()))
      throw UsageError(fmt::format("reading {} has value {}: expected a finite number", i, value.dump()));
    m.reading = value.get<double>();
  }
  out = std::move(shape);
}

}  // namespace

bool has_observation_text(const Problem& problem) {
  return dynamic_cast<const FieldProblem*>(&problem) != nullptr || text_of(problem) != nullptr;
}

void require_observation_text(const Problem& problem) {
  if (!has_observation_text(problem))
    throw UsageError(fmt::format("problem '{}' cannot read or write its observations as JSON (it is not a field "
                                 "problem and does not implement ObservationText)",
                                 problem.name()));
}

json observation_to_json(const Problem& problem, const Observation& observation) {
  if (dynamic_cast<const FieldProblem*>(&problem)) return field_observation_to_json(as_field_observation(observation));
  require_observation_text(problem);
  return text_of(problem)->observation_to_json(observation);
}

void observation_from_json(const Problem& problem, const Belief& belief, Action action, const json& text,
                           Observation& out) {
  if (const auto* field = dynamic_cast<const FieldProblem*>(&problem)) {
    field_observation_from_json(*field, belief, action, text, as_field_observation(out));
    return;
  }
  require_observation_text(problem);
  const auto* codec = text_of(problem);
  Rng rng(0);
  const std::unique_ptr<State> state = belief.sample(rng);
  codec->observation_from_json(text, *state, action, out);
}

json state_to_json(const Problem& problem, const State& state) {
  if (dynamic_cast<const FieldProblem*>(&problem)) {
    const FieldState& s = as_field_state(state);
    json field = json::array();
    for (double v : s.field) field.push_back(std::isfinite(v) ? json(v) : json(nullptr));
    return {{"location", s.agent.location}, {"spent", s.agent.spent}, {"field", std::move(field)}};
  }
  if (const auto* text = text_of(problem)) return text->state_to_json(state);
  return nullptr;
}

json action_to_json(const Problem& problem, Action action) {
  return {{"index", action}, {"name", problem.action_name(action)}};
}

Action action_from_json(const Problem& problem, const json& text) {
  const int count = problem.action_count();
  auto names = [&] {
    std::vector<std::string> all;
    for (Action a = 0; a < count && all.size() < 12; ++a) all.push_back(problem.action_name(a));
    return fmt::format("{}{}", fmt::join(all, ", "), count > 12 ? ", ..." : "");
  };
  const json* value = &text;
  if (text.is_object()) {
    if (text.size() == 1 && text.contains("index")) value = &text["index"];
    else if (text.size() == 1 && text.contains("name")) value = &text["name"];
    else if (text.size() == 2 && text.contains("index") && text.contains("name")) value = &text["index"];
    else throw UsageError(fmt::format("an action is an index, a name or {{\"index\": i}}, not {}", text.dump()));
  }
  if (value->is_number_integer()) {
    const long long index = value->get<long long>();
    if (index < 0 || index >= count)
      throw UsageError(fmt::format("problem '{}' has no action {} (its actions are 0 to {})", problem.name(), index,
                                   count - 1));
    const auto action = static_cast<Action>(index);
    if (text.is_object() && text.contains("name") && text["name"] != problem.action_name(action))
      throw UsageError(fmt::format("action {} of '{}' is '{}', not {}", index, problem.name(),
                                   problem.action_name(action), text["name"].dump()));
    return action;
  }
  if (value->is_string()) {
    const std::string& name = value->get_ref<const std::string&>();
    for (Action a = 0; a < count; ++a)
      if (problem.action_name(a) == name) return a;
    throw UsageError(fmt::format("problem '{}' has no action '{}' (its actions: {})", problem.name(), name, names()));
  }
  throw UsageError(fmt::format("an action is an index, a name or {{\"index\": i}}, not {}", text.dump()));
}

}  // namespace aippms
