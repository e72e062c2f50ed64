#!/usr/bin/env bash
# The external loop (examples/external_loop/loop.py: `aippms serve` against `aippms world`, over loopback
# sockets) writes the trials `aippms run` writes, trial for trial: every field but the timings equal
# (scripts/compare_trials.py, exact).
# Usage: external_loop_test.sh AIPPMS SOURCE_DIR TRIALS SEED COMPONENT-AND-SETTING-FLAGS...
set -euo pipefail
aippms=$1 source_dir=$2 trials=$3 seed=$4
shift 4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$aippms" run "$@" --trials "$trials" --seed "$seed" --jobs 2 --out "$work/run" >/dev/null
python3 "$source_dir/examples/external_loop/loop.py" --aippms "$aippms" "$@" --trials "$trials" --seed "$seed" \
  --out "$work/loop.jsonl"
python3 "$source_dir/scripts/compare_trials.py" "$work/run/trials.jsonl" "$work/loop.jsonl"
# compare_trials.py matches the trials it finds: both files must hold all of them.
for file in "$work/run/trials.jsonl" "$work/loop.jsonl"; do
  [[ $(wc -l <"$file") -eq $trials ]] || { echo "external loop: $file has $(wc -l <"$file") trials, not $trials" >&2; exit 1; }
done
