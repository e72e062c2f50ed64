"""10,000 steps of a Python problem through a session: no reference leaks, bounded memory."""
import sys
import tracemalloc

import aippms
from tiger import Tiger


class Observed:
    """A hashable observation object whose references can be counted."""

    def __hash__(self):
        return 1

    def __eq__(self, other):
        return isinstance(other, Observed)


SEEN = Observed()


class CountedTiger(Tiger):
    def step(self, state, action, rng):
        next_state, reward, _ = super().step(state, action, rng)
        return next_state, reward, SEEN


def steps(session, world_of, count):
    world = world_of(session)
    for _ in range(count):
        if world.done() or session.done():
            session.reset(session.seed(), session.trial() + 1)
            world = world_of(session)
        decision = session.act()
        step = world.step(decision["action"])
        session.observe(decision["action"], step["observation"])


def test_ten_thousand_steps_leak_no_references_and_little_memory():
    problem = CountedTiger()
    session = aippms.Session(problem=problem, solver="pomcp", settings={"tree_queries": 8, "particles": 50}, seed=1)
    steps(session, aippms.World, 500)  # warm up caches
    problem_refs, seen_refs = sys.getrefcount(problem), sys.getrefcount(SEEN)
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    steps(session, aippms.World, 10000)
    grown = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    assert sys.getrefcount(problem) == problem_refs
    assert abs(sys.getrefcount(SEEN) - seen_refs) <= 10  # the live belief's particles' tree, not growth
    assert grown < 200_000, grown
