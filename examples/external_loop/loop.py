#!/usr/bin/env python3
"""A loop outside aippms: a planner (`aippms serve`) plays the framework's world (`aippms world`), both
over the JSON-lines protocol on loopback sockets, and the trials are written as `aippms run` writes them.

    examples/external_loop/loop.py --aippms build/bin/aippms --problem tiger --trials 3 --seed 1 \
        --out results/loop/trials.jsonl [--set key=value ...] [--belief B] [--solver S]

With the same components, settings and seed, every line equals the line of the same trial of
`aippms run` (actions, rewards, returns, the evaluation of field problems; timings aside): the session
and the world use the streams of trial t of root seed S (docs/in_the_loop.md). Standard library only.
A robot would take the place of the world: it executes the action and sends what its sensors read.
"""
import argparse
import json
import math
import socket
import subprocess
import sys


class Endpoint:
    """One server process (`aippms serve` or `aippms world`) listening on a free loopback port."""

    def __init__(self, aippms, command, plugin_paths):
        args = [aippms, command, "--listen", "127.0.0.1:0"]
        for path in plugin_paths:
            args += ["--plugin-path", path]
        self.process = subprocess.Popen(args, stdout=subprocess.PIPE, text=True)
        first = self.process.stdout.readline()
        if not first:
            raise SystemExit(f"loop.py: aippms {command} did not start (exit {self.process.wait()})")
        host, port = json.loads(first)["listening"].rsplit(":", 1)
        self.connection = socket.create_connection((host, int(port)))
        self.reader = self.connection.makefile("r", encoding="utf-8")

    def request(self, **fields):
        self.connection.sendall((json.dumps(fields) + "\n").encode())
        response = json.loads(self.reader.readline())
        if not response["ok"]:
            error = response["error"]
            raise SystemExit(f"loop.py: {fields['op']}: {error['code']}: {error['message']}")
        return response

    def close(self):
        self.connection.close()
        self.process.terminate()
        self.process.wait(timeout=10)


def planner_value(v):
    """A planner value as trials.jsonl holds it: integral values exact, others to 6 significant digits."""
    if v is None or not math.isfinite(v):
        return None
    if float(v).is_integer() and abs(v) < 1e15:
        return int(v)
    return float(f"{v:.6g}")


def play(planner, world, seed, trial):
    """One episode; returns the trial's line as a dict."""
    planner.request(op="reset", session=planner.id, seed=seed, trial=trial)
    w = world.start = world.request(op="reset", session=world.id, seed=seed, trial=trial)
    line = dict(planner.configuration)
    line.update(seed=seed, trial=trial, status="ok")
    steps = []
    mission_failure = False
    while not w["done"]:
        decision = planner.request(op="act", session=planner.id)
        if decision["status"] == "mission_failure":
            mission_failure = True
            break
        action = decision["action"]
        w = world.request(op="step", session=world.id, action=action["index"])
        planner.request(op="observe", session=planner.id, action=action["index"], observation=w["observation"])
        steps.append((action, decision, w))
    end = world.request(op="finish", session=world.id, mission_failure=mission_failure)

    discount = planner.discount
    rewards = [w["reward"] for _, _, w in steps]
    line["total_reward"] = sum(rewards) if rewards else 0.0
    discounted, weight = 0.0, 1.0
    for r in rewards:
        discounted += weight * r
        weight *= discount
    line["discounted_reward"] = discounted
    line["discount"] = discount
    line["success"] = end["success"]
    if end["truncated"]:
        line["truncated"] = True
    if "failure" in end:
        line["failure"] = end["failure"]
    line["steps"] = len(steps)
    planning = [d["planning_ms"] for _, d, _ in steps]
    line["planning_ms_mean"] = sum(planning) / len(planning) if planning else 0.0
    line["actions"] = [a["name"] for a, _, _ in steps]
    line["rewards"] = rewards
    line["planning_ms"] = planning
    for key in ("iterations", "nodes", "max_depth"):
        line[key] = [d["statistics"][key] for _, d, _ in steps]
    if any(d["statistics"]["values"] for _, d, _ in steps):
        line["planner_values"] = [{k: planner_value(v) for k, v in d["statistics"]["values"].items()}
                                  for _, d, _ in steps]
    if planner.field:
        evaluation = p0 = world.start["evaluation"]
        line["locations"] = [w["location"] for _, _, w in steps]
        line["spent"] = [w["spent"] for _, _, w in steps]
        if "world" in world.start:
            line["world"] = world.start["world"]
            line["readings"] = [w["readings"] for _, _, w in steps]
        if evaluation["grid"] != "fine" or evaluation["every"] != 1:
            line["evaluation"] = {k: evaluation[k] for k in ("grid", "points", "every")}
        if evaluation["grid"] != "none":
            trace = [p0["trace_sigma"]] + [w.get("trace_sigma") for _, _, w in steps]
            rmse = [p0["rmse"]] + [w.get("rmse") for _, _, w in steps]
            if "trace_sigma" in end and steps:  # the last step's evaluation, when evaluation_every skipped it
                trace[-1], rmse[-1] = end["trace_sigma"], end["rmse"]
            line["trace_sigma"] = trace
            line["rmse"] = rmse
    return line


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--aippms", default="aippms", help="the aippms program")
    parser.add_argument("--plugin-path", action="append", default=[])
    parser.add_argument("--problem")
    parser.add_argument("--belief")
    parser.add_argument("--solver")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", required=True, help="the trials.jsonl to write")
    args = parser.parse_args()

    components = {k: v for k, v in (("problem", args.problem), ("belief", args.belief), ("solver", args.solver)) if v}
    planner = Endpoint(args.aippms, "serve", args.plugin_path)
    world = Endpoint(args.aippms, "world", args.plugin_path)
    try:
        created = planner.request(op="create", settings=args.set, seed=args.seed, **components)
        planner.id, planner.configuration = created["session"], created["configuration"]
        planner.discount, planner.field = created["discount"], created["field"]
        world.start = world.request(op="create", settings=args.set, seed=args.seed, **components)
        world.id = world.start["session"]
        with open(args.out, "w") as out:
            for trial in range(1, args.trials + 1):
                line = play(planner, world, args.seed, trial)
                out.write(json.dumps(line) + "\n")
                print(f"trial {trial}: {line['steps']} steps, return {line['total_reward']:g}", file=sys.stderr)
    finally:
        planner.close()
        world.close()


if __name__ == "__main__":
    main()
