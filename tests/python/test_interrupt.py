"""Ctrl-C during a run: SIGINT stops it at the next planning iteration, raising aippms.Interrupted (a
KeyboardInterrupt) with the finished trials kept; the results folder has them, the summary is partial."""
import json
import os
import signal
import threading
import time

import pytest

import aippms
from tiger import Tiger


def interrupt_after(seconds):
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


@pytest.mark.parametrize("problem, queries", [("tiger", 20000), (Tiger(), 2000)], ids=["cpp", "python"])
def test_sigint_stops_a_run_and_keeps_the_finished_trials(tmp_path, problem, queries):
    timer = interrupt_after(1.0)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt) as caught:
        aippms.run(problem=problem, settings={"tree_queries": queries}, trials=100000, jobs=2, out=tmp_path)
    timer.join()
    assert time.monotonic() - start < 10
    assert isinstance(caught.value, aippms.Interrupted)
    results = caught.value.results
    assert results.interrupted and 0 < len(results.trials) < 100000
    with open(tmp_path / "trials.jsonl") as f:
        assert len(f.readlines()) == len(results.trials)
    with open(tmp_path / "summary.json") as f:
        summary = json.load(f)[0]
    assert summary["partial"] and summary["trials"] == len(results.trials)
    # The stop request is over: the next run runs.
    assert len(aippms.run(problem="tiger", trials=2)) == 2


@pytest.mark.parametrize("problem", ["tiger", Tiger()], ids=["cpp", "python"])
def test_sigint_stops_a_long_act(problem):
    session = aippms.Session(problem=problem, settings={"tree_queries": 2_000_000_000}, seed=1)
    timer = interrupt_after(0.5)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        session.act()
    timer.join()
    assert time.monotonic() - start < 10
    assert session.steps() == 0  # the belief is as it was
    assert len(aippms.run(problem="tiger", trials=2)) == 2
