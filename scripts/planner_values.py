#!/usr/bin/env python3
"""Per configuration (label) and cell of a trials.jsonl: trials, mean reward +- standard error, and the
mean per step of every planner value (trials.jsonl `planner_values`, e.g. hindsight's cpu_ms).

    scripts/planner_values.py results/hindsight_compute/trials.jsonl
"""
import collections
import json
import math
import sys

rows = collections.OrderedDict()
for line in open(sys.argv[1]):
    try:
        j = json.loads(line)
    except json.JSONDecodeError:
        continue
    if j.get("status") != "ok":
        continue
    row = rows.setdefault((j.get("cell", ""), j["label"]), {"rewards": [], "values": collections.defaultdict(list)})
    row["rewards"].append(j["total_reward"])
    for step in j.get("planner_values", []):
        for key, value in step.items():
            if value is not None:
                row["values"][key].append(value)

for (cell, label), row in rows.items():
    r = row["rewards"]
    n = len(r)
    mean = sum(r) / n
    se = math.sqrt(sum((x - mean) ** 2 for x in r) / (n - 1) / n) if n > 1 else 0.0
    values = " ".join(f"{k} {sum(v) / len(v):.3g}" for k, v in sorted(row["values"].items()))
    print(f"{cell} | {label} | n {n} | {mean:.2f} +- {se:.2f} | {values}")
