#!/usr/bin/env python3
"""Per configuration (label) and cell of a trials.jsonl: trials, mean reward +- standard error, and the
mean per step of every planner value (trials.jsonl `planner_values`, e.g. hindsight's cpu_ms).

    scripts/planner_values.py results/hindsight_compute/trials.jsonl
    scripts/planner_values.py --paired "Lookahead 0" results/lookahead_compute/trials.jsonl

With --paired LABEL every row also shows its paired gain over configuration LABEL: the mean +- standard
error of the difference of total rewards over the trials both ran in the same cell (the same worlds).
"""
import argparse
import collections
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib"))
from trials import finished_trials  # noqa: E402


def mean_se(xs):
    n = len(xs)
    mean = sum(xs) / n
    se = math.sqrt(sum((x - mean) ** 2 for x in xs) / (n - 1) / n) if n > 1 else 0.0
    return mean, se


parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("trials", help="a trials.jsonl")
parser.add_argument("--paired", metavar="LABEL", help="show each row's paired gain over this configuration")
args = parser.parse_args()

rows = collections.OrderedDict()
for j in finished_trials(args.trials, "planner_values.py"):
    row = rows.setdefault((j.get("cell", ""), j["label"]),
                          {"rewards": {}, "values": collections.defaultdict(list)})
    row["rewards"][j["trial"]] = j["total_reward"]
    for step in j.get("planner_values", []):
        for key, value in step.items():
            if value is not None:
                row["values"][key].append(value)

if args.paired and not any(label == args.paired for _, label in rows):
    sys.exit(f"planner_values.py: no configuration '{args.paired}' in {args.trials}")

for (cell, label), row in rows.items():
    mean, se = mean_se(list(row["rewards"].values()))
    line = f"{cell} | {label} | n {len(row['rewards'])} | {mean:.2f} +- {se:.2f}"
    if args.paired:
        base = rows.get((cell, args.paired))
        common = sorted(set(row["rewards"]) & set(base["rewards"])) if base else []
        if common:
            gain, gain_se = mean_se([row["rewards"][t] - base["rewards"][t] for t in common])
            line += f" | paired {gain:+.3f} +- {gain_se:.3f} over {len(common)}"
    values = " ".join(f"{k} {sum(v) / len(v):.3g}" for k, v in sorted(row["values"].items()))
    print(f"{line} | {values}")
