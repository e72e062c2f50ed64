#!/usr/bin/env bash
# Table I of the paper (ISRS, 10 x 10, budget 100): POMCP, POMCP-GCB, POMCPOW-GCB (discrete belief) and
# MCTS-DPW (GP belief; honest and oracle planner) for every rocks x beacons x good-probability cell, 50
# trials each, seeds derived from root seed 1. Writes results/table1/<cell>/ and prints a Markdown table
# of mean ± standard error (planning ms per step in brackets).
set -euo pipefail
cd "$(dirname "$0")/.."
aippms=./build/bin/aippms
out=${OUT:-results/table1}
trials=${TRIALS:-50}
declare -A configs=(
  [pomcp]="--belief discrete --solver pomcp --set rollout=random"
  [pomcp_gcb]="--belief discrete --solver pomcp --set rollout=gcb --set lambda=1.0"
  [pomcpow_gcb]="--belief discrete --solver pomcpow --set rollout=gcb --set lambda=1.0"
  [mcts_belief]="--belief gp --solver mcts_dpw --set planner_model=belief"
  [mcts_oracle]="--belief gp --solver mcts_dpw --set planner_model=oracle"
)
cell() {  # name rocks beacons p
  local dir=$out/$1-k$2-b$3-p$4
  # shellcheck disable=SC2086
  $aippms run --problem isrs --jobs "${JOBS:-2}" ${configs[$1]} --set rocks=$2 --set beacons=$3 \
    --set good_probability=$4 --trials "$trials" --seed 1 --out "$dir" >/dev/null 2>&1 || true
  python3 scripts/summary_cell.py "$dir/summary.json"
}
echo "| k | b | p | POMCP | POMCP-GCB | POMCPOW-GCB | MCTS-DPW, belief (ours) | MCTS-DPW, oracle |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
for p in 0.5 0.75 1.0; do
  for k in 10 25; do
    for b in 10 25; do
      echo "| $k | $b | $p | $(cell pomcp $k $b $p) | $(cell pomcp_gcb $k $b $p) | $(cell pomcpow_gcb $k $b $p) | $(cell mcts_belief $k $b $p) | $(cell mcts_oracle $k $b $p) |"
    done
  done
done
