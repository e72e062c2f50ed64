#!/usr/bin/env bash
# `aippms view` in a real browser: the reports of small rover, ISRS, survey, Tiger and tree runs load in headless
# Chromium with no console error, and what the episode player shows at every step (the page's self-test,
# report.html#selftest, writes it into the DOM) equals the trial's line in trials.jsonl. Screenshots are
# kept in BUILD/view-screenshots/ (rover, tiger, tree). Exit 77 (ctest: skipped) when chromium is not installed.
#   browser_test.sh AIPPMS_CLI SOURCE_DIR BUILD_DIR
set -euo pipefail
cli=$1 source_dir=$2 build_dir=$3
browser=$(command -v chromium || command -v chromium-browser || true)
if [[ -z $browser ]]; then
  echo "SKIPPED: chromium is not installed (apt-get install chromium; scripts/test.sh installs it)"
  exit 77
fi
work=$(mktemp -d "${TMPDIR:-/tmp}/aippms_view_browser.XXXXXX")
trap 'rm -rf "$work"' EXIT
shots=$build_dir/view-screenshots
mkdir -p "$shots"

run_case() {
  local name=$1 trees=()
  shift
  "$cli" run "$@" --jobs 2 --out "$work/$name" >"$work/$name.out" 2>&1 || { cat "$work/$name.out"; exit 1; }
  [[ -d $work/$name/trees ]] && trees=("$work/$name/trees")
  "$cli" view "$work/$name" ${trees[@]:+--trees "${trees[0]}"} >/dev/null
  # --no-sandbox: Chromium refuses to start as root with its sandbox; the page is our own file.
  local flags=(--headless --no-sandbox --disable-gpu --enable-logging=stderr --v=0 --virtual-time-budget=10000)
  timeout 120 "$browser" "${flags[@]}" --dump-dom "file://$work/$name/report.html#selftest" \
    >"$work/$name.dom" 2>"$work/$name.log"
  # A screenshot of each kind of page (a field problem's, Tiger's, a tree's); each browser start costs seconds.
  if [[ $name == rover || $name == tiger || $name == tree ]]; then
    timeout 120 "$browser" "${flags[@]}" --window-size=1200,1100 --screenshot="$shots/$name.png" \
      "file://$work/$name/report.html#trial=0&step=5" >/dev/null 2>&1 || echo "note: no screenshot of $name"
  fi
  python3 "$source_dir/tests/cli/view/check_report.py" "$name" "$work/$name.dom" "$work/$name.log" \
    "$work/$name/trials.jsonl" "${trees[@]}"
}

run_case rover --problem rover --set size=5 --set budget=14 --set iterations=20 --trials 2 \
  --set run.record_belief=true --set run.record_world=true
run_case isrs --problem isrs --solver pomcp --set tree_queries=200 --trials 1 --max-steps 30 --set run.record_belief=true
run_case survey --problem survey --trials 1 --max-steps 30 --set run.record_belief=true
run_case tiger --problem tiger --trials 2 --set run.record_world=true --set run.record_belief=true
# A trial's search trees (--tree-out, written into the results folder here): the player shows each step's.
run_case tree --problem rover --set size=5 --set budget=14 --set iterations=20 --trials 1 \
  --set run.record_belief=true --tree-out "$work/tree/trees" --tree-depth 2
echo "screenshots: $shots"
