"""Shared pieces of the Python package's tests: the build's CLI (AIPPMS_CLI, set by ctest), the examples'
problems (examples/python) on the path, and a CLI runner."""
import os
import subprocess
import sys

import pytest

SOURCE = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(SOURCE, "examples", "python"))


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("AIPPMS_CLI", os.path.join(SOURCE, "build", "bin", "aippms"))
    if not os.path.exists(path):
        pytest.skip(f"no aippms CLI at {path} (set AIPPMS_CLI)")

    def run(*args, check=True):
        done = subprocess.run([path, *args], capture_output=True, text=True)
        if check and done.returncode != 0:
            raise AssertionError(f"aippms {' '.join(args)} failed: {done.stderr}")
        return done
    return run


def compare_trials(old, new):
    """scripts/compare_trials.py on two trials.jsonl: '' if they hold the same trials but for timing."""
    done = subprocess.run([sys.executable, os.path.join(SOURCE, "scripts", "compare_trials.py"), old, new],
                          capture_output=True, text=True)
    return "" if done.returncode == 0 else done.stdout + done.stderr
