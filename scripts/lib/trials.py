"""Reading a trials.jsonl for the analysis scripts in scripts/."""
import json
import sys


def finished_trials(path, program):
    """The finished trials (status ok) of the trials.jsonl at `path`, as dicts, in file order; a line that
    is not JSON (a line cut short by a killed run) is skipped; an unreadable file ends `program` with one
    line."""
    try:
        lines = open(path).readlines()
    except OSError as e:
        sys.exit(f"{program}: {e}")
    for line in lines:
        try:
            j = json.loads(line)
        except json.JSONDecodeError:
            continue
        if j.get("status") == "ok":
            yield j
