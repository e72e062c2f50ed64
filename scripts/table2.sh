#!/usr/bin/env bash
# Table II of the paper (rover): POMCP, POMCP-GCB, MCTS-DPW (honest and oracle planner) and raster,
# every budget x noise cell, 50 trials each, seeds derived from root seed 1. Writes results/table2/<cell>/ and prints a
# Markdown table of mean ± standard error (planning ms per step in brackets).
set -euo pipefail
cd "$(dirname "$0")/.."
aippms=./build/bin/aippms
out=${OUT:-results/table2}
trials=${TRIALS:-50}
declare -A configs=(
  [mcts_belief]="--belief gp --solver mcts_dpw --set planner_model=belief"
  [mcts_oracle]="--belief gp --solver mcts_dpw --set planner_model=oracle"
  [raster]="--belief gp --solver raster"
  [pomcp]="--belief discrete --solver pomcp --set rollout=random"
  [pomcp_gcb]="--belief discrete --solver pomcp --set rollout=gcb --set lambda=0.5"
)
cell() {  # name budget sigma
  local dir=$out/$1-b$2-s$3
  # shellcheck disable=SC2086
  $aippms run --problem rover --jobs "${JOBS:-2}" ${configs[$1]} --set budget=$2 --set sigma_s=$3 \
    --trials "$trials" --seed 1 --out "$dir" >/dev/null 2>&1 || true
  python3 scripts/summary_cell.py "$dir/summary.json"
}
echo "| budget | sigma_s | POMCP | POMCP-GCB | MCTS-DPW, belief (ours) | MCTS-DPW, oracle | Raster |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for sigma in 0.1 0.5 1.0; do
  for budget in 30 60 100; do
    echo "| $budget | $sigma | $(cell pomcp $budget $sigma) | $(cell pomcp_gcb $budget $sigma) | $(cell mcts_belief $budget $sigma) | $(cell mcts_oracle $budget $sigma) | $(cell raster $budget $sigma) |"
  done
done
