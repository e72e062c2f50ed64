#!/usr/bin/env python3
"""Checks what an `aippms view` page showed in headless Chromium (its self-test, written into the DOM by
report.html#selftest) against the trial's line in trials.jsonl; exit 1 with the differences.

    check_report.py NAME DUMPED_DOM CHROMIUM_LOG TRIALS_JSONL [TREE_DIR]
"""
import html
import json
import re
import sys

name, dom_file, log_file, trials_file = sys.argv[1:5]
problems = []
dom = open(dom_file, encoding="utf-8").read()
found = re.search(r'<pre id="aippms-selftest"[^>]*>(.*?)</pre>', dom, re.S)
if not found or not found.group(1).strip():
    sys.exit(f"{name}: the page wrote no self-test into the DOM")
report = json.loads(html.unescape(found.group(1)))
problems += [f"page error: {e}" for e in report.get("errors", [])]
# Chromium logs every console message as ...:CONSOLE(line)] "text"; the page itself logs nothing.
problems += [f"console: {line.strip()}" for line in open(log_file, encoding="utf-8", errors="replace") if ":CONSOLE" in line]

lines = [json.loads(l) for l in open(trials_file, encoding="utf-8") if l.strip()]
trials = [l for l in lines if "label" in l]
if "shown" not in report:
    sys.exit(f"{name}: " + "; ".join(problems or ["the self-test did not run"]))
line = next(l for l in trials if l["label"] == report["label"] and l.get("cell", "") == report["cell"]
            and l["trial"] == report["trial"])
steps = line["steps"]


def expect(what, shown, recorded):
    if shown != recorded:
        problems.append(f"{what}: the page shows {shown!r}, trials.jsonl has {recorded!r}")


expect("trials listed", report["trials_listed"], len(trials))
expect("player steps", report["player_steps"], steps)
expect("steps shown", len(report["shown"]), steps + 1)
field = "locations" in line
for k, shown in enumerate(report["shown"]):
    expect(f"step {k}", shown["step"], k)
    expect(f"step {k} action", shown["action"], line["actions"][k - 1] if k else None)
    expect(f"step {k} reward", shown["reward"], line["rewards"][k - 1] if k else None)
    if field:
        if k:
            expect(f"step {k} location", shown["location"], line["locations"][k - 1])
        expect(f"step {k} path points", shown["path_points"], k + 1)
        if "trace_sigma" in line:
            expect(f"step {k} TrSigma", shown["trace_sigma"], line["trace_sigma"][k])
            expect(f"step {k} RMSE", shown["rmse"], line["rmse"][k])
        record = line.get("belief_record")
        if record and k < len(record["mean"]):
            expect(f"step {k} belief mean", shown["mean_here"], record["mean"][k][shown["location"]])
            expect(f"step {k} belief variance", shown["variance_here"], record["variance"][k][shown["location"]])
    else:
        if "observations" in line:
            expect(f"step {k} observation", shown["observation"], line["observations"][k - 1] if k else None)
        if "belief_record" in line:
            states = line["belief_record"]["states"]
            expect(f"step {k} belief", shown["belief"], states[k] if k < len(states) else None)
if field and line.get("belief_record"):
    expect("locations drawn", report["locations_drawn"], len(line["belief_record"]["mean"][0]))
if not field:
    expect("rows of the step list", report["step_rows"], steps)
if len(sys.argv) > 5:
    # The tree of the first step (step-0001.json), every node rendered, the root's visits on its bar.
    tree = json.load(open(f"{sys.argv[5]}/step-0001.json", encoding="utf-8"))
    shown_tree = report.get("tree") or {}
    expect("tree nodes rendered", shown_tree.get("nodes"), len(tree["nodes"]))
    root = next(n for n in tree["nodes"] if n["parent"] == -1)
    expect("tree root visits", shown_tree.get("root_visits"), root["N"])
if problems:
    print(f"{name}: {len(problems)} problems", *problems[:20], sep="\n  ")
    sys.exit(1)
print(f"{name}: the page loaded with no console error; {steps} steps of trial {line['trial']} shown as recorded")
