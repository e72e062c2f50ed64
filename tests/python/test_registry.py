"""aippms.list and aippms.describe: the registry as `aippms list` and `aippms describe` show it."""
import os

import pytest

import aippms
from tiger import Tiger


def test_list_has_every_kind_and_the_cli_names(cli):
    names = {(p["kind"], p["name"]) for p in aippms.list()}
    cli_names = {tuple(line.split()[:2]) for line in cli("list").stdout.splitlines()}
    assert names == cli_names
    assert {p["name"] for p in aippms.list("solver")} >= {"pomcp", "pomcpow", "mcts_dpw"}
    assert all(p["kind"] == "belief" and "needs" in p for p in aippms.list("belief"))


def test_list_refuses_an_unknown_kind_with_the_cli_message(cli):
    with pytest.raises(aippms.UsageError) as e:
        aippms.list("planner")
    assert "aippms: " + str(e.value) == cli("list", "--kind", "planner", check=False).stderr.strip()


def test_describe_gives_parameters_with_types_defaults_and_ranges():
    d = aippms.describe("pomcp")
    assert d["kind"] == "solver"
    queries = next(p for p in d["parameters"] if p["name"] == "tree_queries")
    assert queries["type"] == "integer" and queries["default"] == 100 and queries["min"] == 1
    assert "effective" not in queries


def test_describe_in_a_run_gives_effective_values_and_origins():
    d = aippms.describe("pomcp", problem="tiger", settings={"tree_queries": 7})
    values = {p["name"]: (p["effective"], p["origin"]) for p in d["parameters"]}
    assert values["tree_queries"] == (7, "--set")
    assert values["max_depth"] == (10, "suggested by tiger")
    assert d["configuration"] == "tiger+particles+pomcp(preferred)"


def test_describe_a_python_problem_run():
    d = aippms.describe("pomcp", problem=Tiger())
    values = {p["name"]: (p["effective"], p["origin"]) for p in d["parameters"]}
    assert values["exploration"] == (50.0, "suggested by python_tiger")
    problem = aippms.describe("python_tiger", problem=Tiger())
    assert problem["capabilities"] == ["observation_likelihood", "observation_equality", "preferred_actions"]


def test_describe_an_unknown_name_is_the_cli_message(cli):
    with pytest.raises(aippms.UsageError) as e:
        aippms.describe("pomcq")
    assert "aippms: " + str(e.value) == cli("describe", "pomcq", check=False).stderr.strip()


def test_plugin_folders_are_the_clis(cli, monkeypatch):
    """load_plugins is --plugin-path; AIPPMS_PLUGIN_PATH is read as the CLI reads it."""
    fixtures = os.path.join(os.path.dirname(cli("--version").args[0]), "..", "tests", "fixtures", "good")
    if not os.path.isdir(fixtures):
        pytest.skip("no fixture plugins in this build")
    try:
        aippms.load_plugins([fixtures])
        extra = {p["name"] for p in aippms.list()}
        cli_names = {line.split()[1] for line in cli("list", "--plugin-path", fixtures).stdout.splitlines()}
        assert extra == cli_names and len(extra) > 20
        monkeypatch.setenv("AIPPMS_PLUGIN_PATH", fixtures)
        aippms.load_plugins([])
        assert {p["name"] for p in aippms.list()} == extra
        aippms.load_plugins(["/no/such/folder"])
        assert aippms.diagnostics() == ["/no/such/folder: not a folder; no plugins loaded from it"]
    finally:
        monkeypatch.delenv("AIPPMS_PLUGIN_PATH", raising=False)
        aippms.load_plugins([])
