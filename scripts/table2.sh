#!/usr/bin/env bash
# Table II of the paper (rover): MCTS-DPW (honest and oracle planner) and raster, every budget x noise
# cell, 50 trials each, seeds derived from root seed 1. Writes results/table2/<cell>/ and prints a
# Markdown table of mean ± standard error (planning ms per step in brackets).
set -euo pipefail
cd "$(dirname "$0")/.."
aippms=./build/bin/aippms
out=${OUT:-results/table2}
trials=${TRIALS:-50}
declare -A configs=(
  [mcts_belief]="--solver mcts_dpw --set planner_model=belief"
  [mcts_oracle]="--solver mcts_dpw --set planner_model=oracle"
  [raster]="--solver raster"
)
cell() {  # name budget sigma
  local dir=$out/$1-b$2-s$3
  # shellcheck disable=SC2086
  $aippms run --problem rover --belief gp ${configs[$1]} --set budget=$2 --set sigma_s=$3 \
    --trials "$trials" --seed 1 --out "$dir" >/dev/null 2>&1 || true
  python3 - "$dir/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))[0]
if s["success_rate"] < 1.0:
    print(f"fails ({100 * (1 - s['success_rate']):.0f}% of trials)", end="")
else:
    print(f"{s['total_reward_mean']:.2f} ± {s['total_reward_standard_error']:.2f} ({s['planning_ms_mean']:.2f} ms)", end="")
PY
}
echo "| budget | sigma_s | MCTS-DPW, belief (ours) | MCTS-DPW, oracle | Raster |"
echo "| --- | --- | --- | --- | --- |"
for sigma in 0.1 0.5 1.0; do
  for budget in 30 60 100; do
    echo "| $budget | $sigma | $(cell mcts_belief $budget $sigma) | $(cell mcts_oracle $budget $sigma) | $(cell raster $budget $sigma) |"
  done
done
