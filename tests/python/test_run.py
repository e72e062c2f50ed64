"""aippms.run and aippms.experiment: the CLI's trials, data frames, and the CLI's errors."""
import json
import os

import numpy as np
import pytest

import aippms
from conftest import SOURCE, compare_trials


def test_a_run_is_the_cli_run_trial_for_trial(cli, tmp_path):
    settings = ["--set", "tree_queries=300"]
    cli("run", "--problem", "tiger", *settings, "--trials", "6", "--seed", "5", "--jobs", "2",
        "--out", str(tmp_path / "cli"))
    results = aippms.run(problem="tiger", settings={"tree_queries": 300}, trials=6, seed=5, jobs=2,
                         out=tmp_path / "python")
    assert compare_trials(str(tmp_path / "cli" / "trials.jsonl"), str(tmp_path / "python" / "trials.jsonl")) == ""
    with open(tmp_path / "python" / "trials.jsonl") as f:
        on_disk = sorted((json.loads(line) for line in f), key=lambda t: t["trial"])
    assert sorted(results.trials, key=lambda t: t["trial"]) == on_disk
    assert os.path.exists(tmp_path / "python" / "summary.json")


def test_a_data_frame_has_a_row_per_trial_and_arrays_per_step():
    results = aippms.run(problem="tiger", settings={"tree_queries": 50}, trials=4, seed=2, max_steps=6)
    frame = results.to_dataframe()
    assert frame.shape[0] == 4
    assert {"trial", "discounted_reward", "total_reward", "actions", "rewards", "planning_ms"} <= set(frame.columns)
    rewards = frame["rewards"].iloc[0]
    assert isinstance(rewards, np.ndarray) and rewards.dtype == np.float64 and rewards.shape == (6,)
    assert frame["actions"].iloc[0].shape == (6,)
    assert results.summary["trials"] == 4 and results.summary["planned"] == 4
    assert np.isclose(frame["discounted_reward"].mean(), results.summary["discounted_reward_mean"])


def test_field_problem_steps_carry_locations_and_trace():
    results = aippms.run(problem="rover", solver="raster", trials=1, seed=1, settings={"budget": 30})
    frame = results.to_dataframe()
    steps = frame["steps"].iloc[0]
    assert frame["locations"].iloc[0].shape == (steps,)
    assert frame["trace_sigma"].iloc[0].shape == (steps + 1,)


def cli_error(cli, *args):
    done = cli(*args, check=False)
    assert done.returncode == 2
    return done.stderr.strip().splitlines()[-1]


def test_an_unknown_solver_is_the_cli_message(cli, tmp_path):
    with pytest.raises(aippms.UsageError) as e:
        aippms.run(problem="tiger", solver="pomcpp")
    assert "aippms: " + str(e.value) == cli_error(cli, "run", "--problem", "tiger", "--solver", "pomcpp",
                                                  "--out", str(tmp_path))


@pytest.mark.parametrize("setting", ["tree_queries=0", "no_such_key=1", "pomcp.max_depth=x"])
def test_a_bad_setting_is_the_cli_message(cli, tmp_path, setting):
    key, value = setting.split("=")
    with pytest.raises(aippms.UsageError) as e:
        aippms.run(problem="tiger", settings={key: value})
    assert "aippms: " + str(e.value) == cli_error(cli, "run", "--problem", "tiger", "--set", setting,
                                                  "--out", str(tmp_path))


def test_bad_counts_are_the_cli_messages(cli, tmp_path):
    for option, value in (("trials", 0), ("jobs", 5000), ("seed", -1), ("max-steps", 0)):
        with pytest.raises(aippms.UsageError) as e:
            aippms.run(problem="tiger", **{option.replace("-", "_"): value})
        assert "aippms: " + str(e.value) == cli_error(cli, "run", "--problem", "tiger", f"--{option}", str(value),
                                                      "--out", str(tmp_path))


def test_a_results_folder_is_not_overwritten_without_fresh(tmp_path):
    aippms.run(problem="tiger", trials=1, out=tmp_path)
    with pytest.raises(aippms.UsageError, match="holds the results of an earlier run"):
        aippms.run(problem="tiger", trials=1, out=tmp_path)
    assert len(aippms.run(problem="tiger", trials=2, out=tmp_path, fresh=True)) == 2


def test_an_experiment_gives_its_table(tmp_path):
    experiment = tmp_path / "tiny.toml"
    experiment.write_text('name = "tiny"\nproblem = "tiger"\ntrials = 2\nseed = 3\n\n'
                          '[[configuration]]\nname = "POMCP"\nsolver = "pomcp"\n')
    results = aippms.experiment(experiment, out=tmp_path / "out")
    assert len(results.trials) == 2 and "POMCP" in results.table
    assert (tmp_path / "out" / "table.md").read_text().startswith("# tiny")
