#pragma once
// A problem written in Python (a subclass of aippms.Problem) as a C++ Problem, so that the in-tree beliefs
// and solvers plan with it in the same process. States and observations are the Python objects the
// problem returns (PythonState, PythonObservation): equality and hash are Python's. Every call into Python
// holds the GIL; a run of a Python problem plays its trials on one thread. The first exception a Python
// method raises is kept (take_failure) so that the caller can raise it again, traceback and all, when the
// C++ side has unwound.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/pybind11.h>

#include "aippms/core/plugin.hpp"

namespace aippms::python {

namespace py = pybind11;

// The random stream handed to a Python problem's methods (aippms.Random), valid only during that call:
// the same Rng the C++ plugins draw from, so that a Python problem that draws as a C++ one does makes the
// same trials.
struct RandomSource {
  Rng* rng = nullptr;
  Rng& get() const;  // UsageError once the call it was given to has returned
};

struct PythonState final : State {
  py::object value;
  explicit PythonState(py::object v) : value(std::move(v)) {}
  ~PythonState() override;
  std::unique_ptr<State> clone() const override;
};

struct PythonObservation final : Observation {
  py::object value;
  std::size_t hash_value = 0;
  PythonObservation();
  ~PythonObservation() override;
  // Takes `v` as the observation; TypeError (a Python error) if it is not hashable. GIL held.
  void assign(py::object v);
  std::unique_ptr<Observation> clone() const override;
  std::size_t hash() const override { return hash_value; }
  bool equals(const Observation& other) const override;
};

class PythonProblem final : public Problem {
 public:
  // `problem`: an instance of aippms.Problem (TypeError otherwise). GIL held.
  explicit PythonProblem(py::object problem);
  ~PythonProblem() override;

  std::unique_ptr<State> initial_state(Rng& rng) const override;
  void actions(const State& state, std::vector<Action>& out) const override;
  double step(State& state, Action action, Rng& rng, Observation& observation) const override;
  std::unique_ptr<Observation> make_observation() const override;
  bool is_terminal(const State& state) const override;
  double discount() const override { return discount_; }
  double observation_likelihood(const State& state, Action action, const State& next_state,
                                const Observation& observation) const override;
  int action_count() const override { return static_cast<int>(action_names_.size()); }
  std::string action_name(Action action) const override;
  void preferred_actions(const State& state, std::vector<Action>& out) const override;
  std::string name() const override { return name_; }

  // The descriptor's capabilities: from the optional methods the subclass defines.
  ProblemCapabilities capabilities() const;
  // The subclass's suggested_settings and max_steps, as a plugin's suggest() makes them.
  ProblemSuggestions suggestions() const;
  const py::object& object() const { return problem_; }
  bool failed() const { return failure_.has_value(); }
  // The first Python exception since the last take_failure(); cleared.
  std::optional<py::error_already_set> take_failure() const;
  // Raises the kept Python exception, if any (call with the GIL held, after the C++ side unwound).
  void raise_failure() const;

 private:
  // Runs `work` with the GIL and `rng` as the aippms.Random handed to Python; a Python exception (or a
  // value of the wrong type) is kept and becomes a PluginError naming the method.
  template <class Work>
  auto guarded(const char* method, Rng* rng, Work&& work) const -> decltype(work());
  [[noreturn]] void type_error(const std::string& message) const;

  py::object problem_;
  py::object random_;          // one aippms.Random, pointed at the stream of the call in progress
  RandomSource* source_ = nullptr;
  py::object initial_state_, step_, actions_, is_terminal_, likelihood_, preferred_;
  std::string name_;
  std::vector<std::string> action_names_;
  double discount_ = 1.0;
  mutable std::optional<py::error_already_set> failure_;
};

// What the host resolves a configuration with (resolve_configuration's in-process problem): a record whose
// descriptor hands out `problem`. Keep it alive as long as any configuration made with it.
struct PythonProblemRecord {
  std::shared_ptr<PythonProblem> problem;
  PluginRecord record;
  ~PythonProblemRecord();
};
std::shared_ptr<PythonProblemRecord> python_problem_record(py::object problem);

// aippms._aippms.Random.
void bind_random(py::module_& module);

}  // namespace aippms::python
