"""Problems written in Python: with particles and POMCP or POMCPOW, the same trials as the C++ plugins they
mirror; the refusals of C++ plugins; a Python exception inside step raised again, with its traceback."""
import traceback

import pytest

import aippms
from rocksample import RockSample
from tiger import Tiger


def steps_of(results):
    return [(t["trial"], t["actions"], t["rewards"], t["discounted_reward"]) for t in results.trials]


@pytest.mark.parametrize("solver", ["pomcp", "pomcpow"])
def test_python_tiger_makes_the_trials_of_the_cpp_tiger(solver):
    settings = {"tree_queries": 300}
    python = aippms.run(problem=Tiger(), solver=solver, settings=settings, trials=8, seed=3)
    cpp = aippms.run(problem="tiger", solver=solver, settings=settings, trials=8, seed=3)
    assert steps_of(python) == steps_of(cpp)
    assert python.trials[0]["problem"] == "python_tiger"


def test_python_rocksample_makes_the_trials_of_the_cpp_rocksample():
    # The random rollout and no prior in both: the plugin suggests its own default policy (the `problem`
    # rollout) and a prior from its history knowledge, which a Python problem does not offer.
    settings = {"tree_queries": 100, "rollout": "random", "preferred_actions": False}
    python = aippms.run(problem=RockSample(), solver="pomcp", settings=settings, trials=2, seed=1, max_steps=40)
    cpp = aippms.run(problem="rocksample", solver="pomcp", settings={"size": 7, "rocks": 8, **settings}, trials=2,
                     seed=1, max_steps=40)
    assert steps_of(python) == steps_of(cpp)


class Blind(aippms.Problem):
    """Two actions, a coin for a state, and no observation likelihood."""
    action_names = ["stay", "go"]
    discount = 0.9
    max_steps = 5

    def initial_state(self, rng):
        return rng.below(2)

    def step(self, state, action, rng):
        return state, float(action == state), None


def test_pomcpow_refuses_a_python_problem_without_a_likelihood_before_any_trial():
    with pytest.raises(aippms.UsageError) as e:
        aippms.run(problem=Blind(), solver="pomcpow", trials=3)
    assert str(e.value) == ("solver 'pomcpow' cannot run on problem 'Blind' with belief 'particles': the problem "
                            "defines no observation likelihood")
    assert len(aippms.run(problem=Blind(), solver="pomcp", trials=3)) == 3


class Broken(Blind):
    def __init__(self, after):
        self.after, self.calls = after, 0

    def step(self, state, action, rng):
        self.calls += 1
        if self.calls > self.after:
            raise ValueError(f"broken after {self.after} steps")
        return super().step(state, action, rng)


@pytest.mark.parametrize("after", [0, 500])
def test_an_exception_inside_step_stops_the_run_with_its_traceback(tmp_path, after):
    problem = Broken(after)
    with pytest.raises(ValueError, match=f"broken after {after} steps") as e:
        aippms.run(problem=problem, trials=50, out=tmp_path)
    assert "in step" in "".join(traceback.format_tb(e.value.__traceback__))
    assert problem.calls == after + 1  # nothing ran after the exception
    assert aippms.run(problem=Blind(), trials=1).trials[0]["status"] == "ok"


def test_an_exception_in_initial_state_is_raised_before_any_trial():
    class NoStart(Blind):
        def initial_state(self, rng):
            raise RuntimeError("no start")
    with pytest.raises(RuntimeError, match="no start"):
        aippms.run(problem=NoStart(), trials=2)


def test_wrong_return_values_are_type_errors():
    class NotATuple(Blind):
        def step(self, state, action, rng):
            return state
    with pytest.raises(TypeError, match=r"NotATuple.step must return a tuple \(next_state, reward, observation\)"):
        aippms.run(problem=NotATuple(), trials=1)

    class Unhashable(Blind):
        def step(self, state, action, rng):
            return state, 0.0, [action]
    with pytest.raises(TypeError, match="unhashable"):
        aippms.run(problem=Unhashable(), trials=1)


def test_a_kept_random_is_refused_after_its_call():
    class Keeper(Blind):
        kept = None

        def initial_state(self, rng):
            Keeper.kept = rng
            return 0
    aippms.run(problem=Keeper(), trials=1)
    with pytest.raises(aippms.UsageError, match="valid only during the call"):
        Keeper.kept.uniform()


def test_problem_must_be_a_name_or_a_problem():
    with pytest.raises(TypeError, match="aippms.Problem"):
        aippms.run(problem=42)


def test_an_exception_inside_step_during_act_is_raised_by_act():
    session = aippms.Session(problem=Broken(3), seed=1)
    with pytest.raises(ValueError, match="broken after 3 steps"):
        session.act()
    healthy = aippms.Session(problem=Blind(), seed=1)
    assert healthy.act()["status"] == "ok"
