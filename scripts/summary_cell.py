#!/usr/bin/env python3
"""Prints one table cell from an `aippms run` summary.json: mean ± standard error (ms per step)."""
import json
import sys

s = json.load(open(sys.argv[1]))[0]
if s["trials"] == 0:
    print("error", end="")
elif s["success_rate"] < 1.0:
    print(f"fails ({100 * (1 - s['success_rate']):.0f}% of trials)", end="")
else:
    print(f"{s['total_reward_mean']:.2f} ± {s['total_reward_standard_error']:.2f} ({s['planning_ms_mean']:.2f} ms)", end="")
