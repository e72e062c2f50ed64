#!/usr/bin/env python3
"""Where a rover run's reward goes, per configuration (label) and cell of a trials.jsonl recorded with
`--set run.record_world=true`: per rock type, in how many fields it is, how often it was drilled, missed
(and of those, how often a cell holding it was visited), and drilled again (a repeat, -1); per trial,
the drills, waits, distinct cells visited, and the missed types split into visited and never visited.

    aippms run --problem rover ... --set run.record_world=true --out results/r
    scripts/rover_breakdown.py results/r/trials.jsonl

The rover's reward is +1 for each rock type drilled first and -1 for each repeat, so
reward = collected - repeats; a missed type is one in the field that was never drilled.
"""
import argparse
import collections
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib"))
from trials import finished_trials  # noqa: E402


def type_of(value):
    return round(value, 1)  # rover values are multiples of 0.1


parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("trials", help="a trials.jsonl written with run.record_world = true")
args = parser.parse_args()

groups = collections.OrderedDict()
for j in finished_trials(args.trials, "rover_breakdown.py"):
    if j.get("problem") != "rover":
        sys.exit(f"rover_breakdown.py: {args.trials} holds a '{j.get('problem')}' trial; this reads rover runs only")
    if "world" not in j:
        sys.exit(f"rover_breakdown.py: {args.trials} has no world; run with --set run.record_world=true")
    groups.setdefault((j["label"], j.get("cell", "")), []).append(j)
if not groups:
    sys.exit(f"rover_breakdown.py: no finished trial in {args.trials}")

for (label, cell), trials in groups.items():
    present, drilled, missed, missed_visited, repeats = (collections.Counter() for _ in range(5))
    totals = collections.Counter({key: 0 for key in ("reward", "types in the field", "collected", "repeats",
                                                     "missed, visited", "missed, never visited", "drills", "waits",
                                                     "cells visited")})
    for t in trials:
        world = [type_of(v) for v in t["world"]]
        visited = {0} | set(t["locations"])  # the start, then every cell stepped into
        got = collections.Counter(type_of(r[0]) for a, r in zip(t["actions"], t["readings"]) if a == "drill")
        for value, count in got.items():
            repeats[value] += count - 1
        for value in set(world):
            present[value] += 1
            if value in got:
                drilled[value] += 1
                continue
            missed[value] += 1
            seen = any(w == value and i in visited for i, w in enumerate(world))
            missed_visited[value] += seen
            totals["missed, visited"] += seen
            totals["missed, never visited"] += not seen
        totals["reward"] += t["total_reward"]
        totals["types in the field"] += len(set(world))
        totals["collected"] += len(got)
        totals["repeats"] += sum(got.values()) - len(got)
        totals["drills"] += sum(got.values())
        totals["waits"] += t["actions"].count("wait")
        totals["cells visited"] += len(visited)
    n = len(trials)
    print(f"{label}" + (f" [{cell}]" if cell else "") + f": {n} trials")
    print("  per trial: " + ", ".join(f"{k} {v / n:.2f}" for k, v in totals.items()))
    print("  | type | in fields | drilled | missed | missed, a cell of it visited | repeats |")
    print("  | --- | --- | --- | --- | --- | --- |")
    for value in sorted(present):
        print(f"  | {value:.1f} | {present[value]} | {drilled[value]} | {missed[value]} | {missed_visited[value]} "
              f"| {repeats[value]} |")
