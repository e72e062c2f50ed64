#include "python_problem.hpp"

#include <fmt/format.h>

#include "aippms/core/error.hpp"

namespace aippms::python {

Rng& RandomSource::get() const {
  if (!rng)
    throw UsageError("this aippms.Random is valid only during the call it was passed to; do not keep it");
  return *rng;
}

PythonState::~PythonState() {
  py::gil_scoped_acquire gil;
  value = py::object();
}

std::unique_ptr<State> PythonState::clone() const {
  py::gil_scoped_acquire gil;
  return std::make_unique<PythonState>(value);
}

PythonObservation::PythonObservation() {
  py::gil_scoped_acquire gil;
  value = py::none();
  hash_value = static_cast<std::size_t>(py::hash(value));
}

PythonObservation::~PythonObservation() {
  py::gil_scoped_acquire gil;
  value = py::object();
}

void PythonObservation::assign(py::object v) {
  const Py_hash_t h = PyObject_Hash(v.ptr());
  if (h == -1 && PyErr_Occurred()) throw py::error_already_set();
  value = std::move(v);
  hash_value = static_cast<std::size_t>(h);
}

std::unique_ptr<Observation> PythonObservation::clone() const {
  py::gil_scoped_acquire gil;
  auto copy = std::make_unique<PythonObservation>();
  copy->value = value;
  copy->hash_value = hash_value;
  return copy;
}

bool PythonObservation::equals(const Observation& other) const {
  const auto* o = dynamic_cast<const PythonObservation*>(&other);
  if (!o || o->hash_value != hash_value) return false;
  py::gil_scoped_acquire gil;
  const int equal = PyObject_RichCompareBool(value.ptr(), o->value.ptr(), Py_EQ);
  if (equal < 0) throw py::error_already_set();
  return equal == 1;
}

namespace {

const py::object& as_python(const State& state) { return static_cast<const PythonState&>(state).value; }

// Whether the subclass of `problem` replaces the base class's `method`.
bool overrides(const py::object& problem, const py::object& base, const char* method) {
  return !py::type::of(problem).attr(method).is(base.attr(method));
}

}  // namespace

PythonProblem::PythonProblem(py::object problem) : problem_(std::move(problem)) {
  const py::object base = py::module_::import("aippms").attr("Problem");
  if (!py::isinstance(problem_, base))
    throw py::type_error(fmt::format("problem= takes a plugin name (see aippms.list()) or an instance of a subclass "
                                     "of aippms.Problem, not {}",
                                     py::str(py::type::of(problem_).attr("__name__")).cast<std::string>()));
  random_ = py::cast(RandomSource{});
  source_ = random_.cast<RandomSource*>();
  const py::object type = py::type::of(problem_);
  name_ = py::str(problem_.attr("name")).cast<std::string>();
  discount_ = py::float_(problem_.attr("discount")).cast<double>();
  if (!(discount_ > 0.0 && discount_ <= 1.0))
    throw UsageError(fmt::format("problem '{}': discount {} is not allowed: expected a number in (0, 1]", name_,
                                 discount_));
  for (const py::handle n : py::iter(problem_.attr("action_names"))) action_names_.push_back(py::str(n));
  if (action_names_.empty())
    throw UsageError(fmt::format("problem '{}' names no actions (action_names is empty)", name_));
  initial_state_ = problem_.attr("initial_state");
  step_ = problem_.attr("step");
  if (overrides(problem_, base, "actions")) actions_ = problem_.attr("actions");
  if (overrides(problem_, base, "is_terminal")) is_terminal_ = problem_.attr("is_terminal");
  if (py::hasattr(problem_, "observation_likelihood")) likelihood_ = problem_.attr("observation_likelihood");
  if (py::hasattr(problem_, "preferred_actions")) preferred_ = problem_.attr("preferred_actions");
}

PythonProblem::~PythonProblem() {
  py::gil_scoped_acquire gil;
  failure_.reset();
  problem_ = random_ = initial_state_ = step_ = actions_ = is_terminal_ = likelihood_ = preferred_ = py::object();
}

void PythonProblem::type_error(const std::string& message) const {
  PyErr_SetString(PyExc_TypeError, message.c_str());
  throw py::error_already_set();
}

template <class Work>
auto PythonProblem::guarded(const char* method, Rng* rng, Work&& work) const -> decltype(work()) {
  py::gil_scoped_acquire gil;
  // Restored on the way out, so that a nested call (a Python method that calls into the planner) keeps its own.
  struct Pointing {
    RandomSource* source;
    Rng* previous;
    ~Pointing() { source->rng = previous; }
  } pointing{source_, source_->rng};
  if (rng) source_->rng = rng;
  try {
    return work();
  } catch (py::error_already_set& e) {
    if (!failure_) failure_ = e;
    throw PluginError(fmt::format("problem '{}': {} raised {}", name_, method, e.what()));
  } catch (const py::cast_error& e) {
    // A value of the wrong type (preferred_actions yielding a name, say): a TypeError in Python.
    PyErr_SetString(PyExc_TypeError, fmt::format("{}.{}: {}", name_, method, e.what()).c_str());
    py::error_already_set error;
    if (!failure_) failure_ = error;
    throw PluginError(fmt::format("problem '{}': {} raised {}", name_, method, error.what()));
  }
}

std::unique_ptr<State> PythonProblem::initial_state(Rng& rng) const {
  return guarded("initial_state", &rng, [&] { return std::make_unique<PythonState>(initial_state_(random_)); });
}

void PythonProblem::actions(const State& state, std::vector<Action>& out) const {
  out.clear();
  if (is_terminal(state)) return;
  if (!actions_) {
    for (int a = 0; a < action_count(); ++a) out.push_back(a);
    return;
  }
  guarded("actions", nullptr, [&] {
    const py::object chosen = actions_(as_python(state));
    for (const py::handle a : py::iter(chosen)) {
      const long index = PyLong_AsLong(a.ptr());
      if (index == -1 && PyErr_Occurred()) throw py::error_already_set();
      if (index < 0 || index >= action_count())
        type_error(fmt::format("{}.actions returned {}, which is not an action index in [0, {})", name_, index,
                               action_count()));
      out.push_back(static_cast<Action>(index));
    }
  });
}

double PythonProblem::step(State& state, Action action, Rng& rng, Observation& observation) const {
  return guarded("step", &rng, [&] {
    auto& s = static_cast<PythonState&>(state);
    const py::object result = step_(s.value, action, random_);
    if (!PyTuple_Check(result.ptr()) || PyTuple_GET_SIZE(result.ptr()) != 3)
      type_error(fmt::format("{}.step must return a tuple (next_state, reward, observation), not {}", name_,
                             py::repr(result).cast<std::string>()));
    const double reward = PyFloat_AsDouble(PyTuple_GET_ITEM(result.ptr(), 1));
    if (reward == -1.0 && PyErr_Occurred()) throw py::error_already_set();
    static_cast<PythonObservation&>(observation).assign(py::reinterpret_borrow<py::object>(PyTuple_GET_ITEM(result.ptr(), 2)));
    s.value = py::reinterpret_borrow<py::object>(PyTuple_GET_ITEM(result.ptr(), 0));
    return reward;
  });
}

std::unique_ptr<Observation> PythonProblem::make_observation() const { return std::make_unique<PythonObservation>(); }

bool PythonProblem::is_terminal(const State& state) const {
  if (!is_terminal_) return false;
  return guarded("is_terminal", nullptr, [&] {
    const int terminal = PyObject_IsTrue(is_terminal_(as_python(state)).ptr());
    if (terminal < 0) throw py::error_already_set();
    return terminal == 1;
  });
}

double PythonProblem::observation_likelihood(const State& state, Action action, const State& next_state,
                                             const Observation& observation) const {
  if (!likelihood_) return Problem::observation_likelihood(state, action, next_state, observation);
  return guarded("observation_likelihood", nullptr, [&] {
    const py::object p = likelihood_(as_python(state), action, as_python(next_state),
                                     static_cast<const PythonObservation&>(observation).value);
    const double value = PyFloat_AsDouble(p.ptr());
    if (value == -1.0 && PyErr_Occurred()) throw py::error_already_set();
    return value;
  });
}

std::string PythonProblem::action_name(Action action) const {
  if (action < 0 || action >= action_count()) throw Error(fmt::format("problem '{}': no action {}", name_, action));
  return action_names_[static_cast<std::size_t>(action)];
}

void PythonProblem::preferred_actions(const State& state, std::vector<Action>& out) const {
  out.clear();
  if (!preferred_) return;
  guarded("preferred_actions", nullptr, [&] {
    for (const py::handle a : py::iter(preferred_(as_python(state)))) out.push_back(a.cast<Action>());
  });
}

ProblemCapabilities PythonProblem::capabilities() const {
  ProblemCapabilities c;
  c.observation_likelihood = static_cast<bool>(likelihood_);
  c.observation_equality = true;  // observations are hashable Python objects, compared with ==
  c.preferred_actions = static_cast<bool>(preferred_);
  return c;
}

ProblemSuggestions PythonProblem::suggestions() const {
  py::gil_scoped_acquire gil;
  ProblemSuggestions s;
  for (const auto& [key, value] : py::dict(problem_.attr("suggested_settings"))) {
    ParamValue v;
    if (PyBool_Check(value.ptr())) v = value.cast<bool>();
    else if (PyLong_Check(value.ptr())) v = value.cast<std::int64_t>();
    else if (PyFloat_Check(value.ptr())) v = value.cast<double>();
    else v = py::str(value).cast<std::string>();
    s.settings.emplace_back(py::str(key).cast<std::string>(), std::move(v));
  }
  const py::object cap = problem_.attr("max_steps");
  if (!cap.is_none()) s.max_steps = cap.cast<int>();
  return s;
}

std::optional<py::error_already_set> PythonProblem::take_failure() const {
  std::optional<py::error_already_set> failure;
  failure.swap(failure_);
  return failure;
}

void PythonProblem::raise_failure() const {
  if (auto failure = take_failure()) {
    failure->restore();
    throw py::error_already_set();
  }
}

PythonProblemRecord::~PythonProblemRecord() {
  py::gil_scoped_acquire gil;
  record.descriptor.create_problem = nullptr;
  record.descriptor.suggest = nullptr;
  problem.reset();
}

std::shared_ptr<PythonProblemRecord> python_problem_record(py::object object) {
  auto made = std::make_shared<PythonProblemRecord>();
  made->problem = std::make_shared<PythonProblem>(std::move(object));
  PluginDescriptor& d = made->record.descriptor;
  d.kind = PluginKind::problem;
  d.name = made->problem->name();
  const py::object doc = made->problem->object().attr("__doc__");
  d.summary = doc.is_none() ? "a problem written in Python"
                            : py::str(doc).attr("strip")().attr("split")("\n")[py::int_(0)].cast<std::string>();
  d.capabilities = made->problem->capabilities();
  const std::weak_ptr<PythonProblem> problem = made->problem;  // the record owns it; no cycle
  d.create_problem = [problem](const ParamValues&, std::uint64_t) -> std::shared_ptr<Problem> {
    return problem.lock();  // one Python object: a Python problem has one instance
  };
  d.suggest = [problem](const ParamValues&) { return problem.lock()->suggestions(); };
  made->record.file = fmt::format("<python class {}>",
                                  py::str(py::type::of(made->problem->object()).attr("__qualname__")).cast<std::string>());
  return made;
}

void bind_random(py::module_& module) {
  py::class_<RandomSource>(module, "Random",
                           "The random stream of a call into a Python problem (xoshiro256**, the C++ plugins' "
                           "Rng): valid only during that call.")
      .def("uniform", [](const RandomSource& r) { return r.get().uniform(); }, "uniform in [0, 1)")
      .def("uniform", [](const RandomSource& r, double low, double high) { return r.get().uniform(low, high); },
           py::arg("low"), py::arg("high"))
      .def("below", [](const RandomSource& r, std::uint64_t n) {
             if (n == 0) throw UsageError("Random.below(n) needs n >= 1");
             return r.get().below(n);
           }, py::arg("n"), "a uniform integer in [0, n)")
      .def("bernoulli", [](const RandomSource& r, double p) { return r.get().bernoulli(p); }, py::arg("p"))
      .def("normal", [](const RandomSource& r, double mean, double sd) { return r.get().normal(mean, sd); },
           py::arg("mean") = 0.0, py::arg("sd") = 1.0)
      .def("categorical", [](const RandomSource& r, const std::vector<double>& weights) {
             return r.get().categorical(weights);
           }, py::arg("weights"), "an index drawn proportionally to the weights (-1 if they sum to zero)");
}

}  // namespace aippms::python
