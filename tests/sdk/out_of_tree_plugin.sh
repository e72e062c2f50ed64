#!/usr/bin/env bash
# Installs this build into a temporary prefix and builds the out-of-tree examples against the installed
# package (find_package(aippms CONFIG), aippms_add_plugin): a rollout, a problem, a belief and a solver
# plugin, each linking only the SDK library (libaippms, never libaippms_host), and a program.
#   examples/cheapest_rollout  a rollout policy: the installed CLI lists and describes it (and the installed
#                              Python package, when the build has one, lists it);
#   examples/baby_problem      a problem (the crying baby POMDP): the installed CLI lists and describes it
#                              (capabilities, suggestions, where effective values come from) and runs it
#                              with pomcp and pomcpow on the installed `particles` belief, with no flag
#                              beyond --problem and --solver, checking every line of trials.jsonl;
#   examples/hotspots          the smallest field problem (eight functions): describe shows the capabilities
#                              field and observation_text only, it runs with gp + pomcp (3 trials that end at
#                              the goal), and mcts_dpw and the discrete belief refuse it, naming the capability;
#   examples/prior_belief      a belief model (`prior`, the belief that ignores observations) and
#   examples/random_solver     a solver (`uniform`, a uniformly random feasible action): the installed CLI
#                              lists both and runs tiger with them (3 finished trials of 10 steps, one
#                              iteration a step, recorded with belief prior and solver uniform), and prior
#                              refuses a field problem (the rover) with a usage error;
#   the four plugins           readelf -d: each lists libaippms.so as NEEDED and none libaippms_host;
#   examples/session_loop      a program (aippms::core, no plugin): it drives a Session against a
#                              SimulatedWorld, observations crossing as JSON; its per-trial returns for
#                              tiger equal `aippms run`'s, and it runs the rover and prints a TrSigma.
# Usage: out_of_tree_plugin.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build_dir=$1 source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

fail() {
  echo "out-of-tree plugin: FAILED: $*" >&2
  exit 1
}
# expect TEXT PATTERN WHAT: TEXT must contain a line matching the extended regular expression PATTERN.
expect() {
  grep -Eq -- "$2" <<<"$1" || fail "$3 (no line matches '$2')"
}

cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
aippms=$work/prefix/bin/aippms

# ---- the rollout example ----
cmake -S "$source_dir/examples/cheapest_rollout" -B "$work/plugin" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/plugin" >/dev/null
listing=$("$aippms" list --plugin-path "$work/plugin/plugins" 2>&1)
echo "$listing"
expect "$listing" '^rollout  cheapest ' "aippms list does not show the cheapest rollout"
# The installed plugins are found next to the installed library, without any path given.
expect "$listing" '^rollout  random ' "aippms list does not show the installed random rollout"
expect "$("$aippms" describe cheapest --plugin-path "$work/plugin/plugins")" 'tolerance' \
  "aippms describe cheapest does not show its parameter"

# ---- the Python package, when the build has one: imported from the prefix, it finds the installed
# plugins next to the installed library, and an out-of-tree one through load_plugins (--plugin-path) ----
package=$(find "$work/prefix" -path '*/aippms/_aippms*.so' | head -n 1)
if [[ -n $package ]]; then
  python=$(sed -n 's/^Python3_EXECUTABLE:[A-Z]*=//p' "$build_dir/CMakeCache.txt")
  names=$(cd "$work" && PYTHONPATH=$(dirname "$(dirname "$package")") "$python" -c "
import aippms, sys
aippms.load_plugins(sys.argv[1:])
print('\n'.join(p['kind'] + ' ' + p['name'] for p in aippms.list()))
print(len(aippms.run(problem='tiger', trials=2)))" "$work/plugin/plugins") || fail "the installed Python package does not import"
  expect "$names" '^rollout random$' "the installed Python package does not find the installed plugins"
  expect "$names" '^rollout cheapest$' "the installed Python package does not load an out-of-tree plugin"
  expect "$names" '^2$' "the installed Python package does not run"
fi

# ---- the problem example ----
cmake -S "$source_dir/examples/baby_problem" -B "$work/baby" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/baby" >/dev/null
path=(--plugin-path "$work/baby/plugins")
listing=$("$aippms" list --kind problem "${path[@]}" 2>&1)
echo "$listing"
expect "$listing" '^problem  baby ' "aippms list does not show the baby problem"
beliefs=$("$aippms" list --kind belief 2>&1)
expect "$beliefs" '^belief   particles ' "the installed package has no particles belief"

description=$("$aippms" describe baby "${path[@]}")
echo "$description"
expect "$description" '^capabilities: observation_likelihood, observation_equality$' "describe baby: capabilities"
expect "$description" '^suggests .*: max_depth=20, rollout=random, exploration=131\.76[0-9]*, max_steps=20$' \
  "describe baby: suggestions"
expect "$description" '^  horizon ' "describe baby: the horizon parameter"

# Where each effective value comes from: the problem's suggestion, a default, a role-qualified --set.
effective=$("$aippms" describe pomcp --problem baby --set problem.horizon=7 --set solver.tree_queries=50 "${path[@]}")
echo "$effective"
expect "$effective" '^in baby\+particles\+pomcp\(random\)$' "describe pomcp --problem baby: the configuration"
expect "$effective" 'effective: 7 \(suggested by baby\)' "describe pomcp --problem baby: max_depth from the suggestion"
expect "$effective" 'effective: 50 \(--set\)' "describe pomcp --problem baby: tree_queries from --set"
expect "$effective" 'effective: 0 \(default\)' "describe pomcp --problem baby: max_time_ms from the default"
# horizon 7: the exploration constant is 15 x (1 - 0.9^7) / (1 - 0.9).
expect "$effective" 'effective: 78\.255[0-9]* \(suggested by baby\)' "describe pomcp --problem baby: exploration from the suggestion"
run_settings=$("$aippms" describe run --problem baby --solver pomcpow "${path[@]}")
expect "$run_settings" 'max_steps 20 \(suggested by baby\)' "describe run --problem baby: max_steps from the suggestion"

# check_trials DIR SOLVER: trials.jsonl has 3 lines, each finished ("status":"ok") with the particles belief,
# the random rollout, 20 steps (the suggested cap, which is the horizon) and a discounted return.
check_trials() {
  local file=$1/trials.jsonl solver=$2
  [[ -f $file ]] || fail "$solver: no $file"
  local key
  [[ $(wc -l <"$file") -eq 3 ]] || fail "$solver: $file has $(wc -l <"$file") lines, not 3"
  for key in '"status":"ok"' '"discounted_reward":' '"belief":"particles"' '"problem":"baby"' "\"solver\":\"$solver\"" \
             '"rollout":"random"' '"steps":20,' '"max_steps":20,' '"discount":0.9,'; do
    [[ $(grep -c -- "$key" "$file") -eq 3 ]] || fail "$solver: not every line of $file has $key"
  done
  if command -v python3 >/dev/null; then
    # The discounted return is sum_t 0.9^t r_t with each r_t in [-15, 0] (hungry -10, feed -5), and the
    # plain sum of the rewards is recorded next to it.
    python3 - "$file" <<'EOF' || fail "$solver: the returns in $file are not what the rewards give"
import json, sys
for line in open(sys.argv[1]):
    t = json.loads(line)
    rewards = t["rewards"]
    assert len(rewards) == 20 and all(-15.0 <= r <= 0.0 for r in rewards), rewards
    assert abs(t["total_reward"] - sum(rewards)) < 1e-9
    assert abs(t["discounted_reward"] - sum(0.9 ** i * r for i, r in enumerate(rewards))) < 1e-9
    assert set(t["actions"]) <= {"feed", "ignore"}, t["actions"]
EOF
  fi
}

for solver in pomcp pomcpow; do
  out=$work/run-$solver
  "$aippms" run "${path[@]}" --problem baby --solver "$solver" --trials 3 --jobs 1 --out "$out" \
    || fail "aippms run --problem baby --solver $solver exited with $?"
  check_trials "$out" "$solver"
done

# --max-steps caps an episode below the horizon: the trial is recorded as truncated.
"$aippms" run "${path[@]}" --problem baby --solver pomcp --trials 1 --jobs 1 --max-steps 5 --out "$work/capped" >/dev/null \
  || fail "aippms run --problem baby --max-steps 5 failed"
grep -q '"steps":5,' "$work/capped/trials.jsonl" || fail "--max-steps 5: the trial did not stop after 5 steps"
grep -q '"truncated":true' "$work/capped/trials.jsonl" || fail "--max-steps 5: the trial is not marked truncated"

# ---- the smallest field problem ----
cmake -S "$source_dir/examples/hotspots" -B "$work/hotspots" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/hotspots" >/dev/null
path=(--plugin-path "$work/hotspots/plugins")
description=$("$aippms" describe hotspots "${path[@]}")
expect "$description" '^capabilities: field, observation_text$' "describe hotspots: capabilities"
out=$work/run-hotspots
"$aippms" run "${path[@]}" --problem hotspots --trials 3 --jobs 1 --out "$out" >/dev/null \
  || fail "aippms run --problem hotspots exited with $?"
file=$out/trials.jsonl
[[ $(wc -l <"$file") -eq 3 ]] || fail "hotspots: $file has $(wc -l <"$file") lines, not 3"
for key in '"status":"ok"' '"belief":"gp"' '"solver":"pomcp"' '"success":true' '"steps":12,'; do
  [[ $(grep -c -- "$key" "$file") -eq 3 ]] || fail "hotspots: not every line of $file has $key"
done
for refused in "--solver mcts_dpw:capability belief_mdp" "--belief discrete:capability discrete_field"; do
  status=0
  refusal=$("$aippms" run "${path[@]}" --problem hotspots ${refused%%:*} --trials 1 --out "$work/refused-hotspots" 2>&1) \
    || status=$?
  [[ $status -eq 2 ]] || fail "hotspots ${refused%%:*} exited with $status, not 2: $refusal"
  expect "$refusal" "${refused#*:}" "hotspots ${refused%%:*}: the refusal does not name the capability"
done

# ---- the belief and solver examples ----
for example in prior_belief random_solver; do
  cmake -S "$source_dir/examples/$example" -B "$work/$example" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
  cmake --build "$work/$example" >/dev/null
done
path=(--plugin-path "$work/prior_belief/plugins" --plugin-path "$work/random_solver/plugins")
listing=$("$aippms" list "${path[@]}" 2>&1)
grep -E '^(belief   prior|solver   uniform) ' <<<"$listing" || true
expect "$listing" '^belief   prior ' "aippms list does not show the prior belief"
expect "$listing" '^solver   uniform ' "aippms list does not show the uniform solver"

out=$work/run-prior-uniform
"$aippms" run "${path[@]}" --problem tiger --belief prior --solver uniform --trials 3 --seed 1 --jobs 1 --out "$out" \
  || fail "aippms run --problem tiger --belief prior --solver uniform exited with $?"
file=$out/trials.jsonl
[[ -f $file ]] || fail "prior+uniform: no $file"
[[ $(wc -l <"$file") -eq 3 ]] || fail "prior+uniform: $file has $(wc -l <"$file") lines, not 3"
for key in '"status":"ok"' '"problem":"tiger"' '"belief":"prior"' '"solver":"uniform"' '"steps":10,'; do
  [[ $(grep -c -- "$key" "$file") -eq 3 ]] || fail "prior+uniform: not every line of $file has $key"
done
if command -v python3 >/dev/null; then
  # Tiger's step count follows from the actions, so the prior belief keeps it and the episode ends at the
  # horizon (10); the uniform solver makes one choice (iteration) a step, among tiger's three actions.
  python3 - "$file" <<'EOF' || fail "prior+uniform: the trials in $file are not what the two plugins promise"
import json, sys
trials = [json.loads(line) for line in open(sys.argv[1])]
assert [t["trial"] for t in trials] == [1, 2, 3], [t["trial"] for t in trials]
for t in trials:
    assert t["status"] == "ok" and t["belief"] == "prior" and t["solver"] == "uniform", t
    assert len(t["actions"]) == 10 and set(t["actions"]) <= {"listen", "open_left", "open_right"}, t["actions"]
    assert t["iterations"] == [1] * 10, t["iterations"]
EOF
fi

# The prior belief refuses a field problem before any trial runs: a usage error, exit status 2.
status=0
refusal=$("$aippms" run "${path[@]}" --problem rover --belief prior --solver uniform --trials 1 --jobs 1 \
  --out "$work/refused" 2>&1) || status=$?
[[ $status -eq 2 ]] || fail "aippms run --problem rover --belief prior exited with $status, not 2: $refusal"
expect "$refusal" "prior: problem 'rover' is a field problem" "the prior belief does not refuse the rover"

# ---- what the example plugins link: the SDK, never the host ----
command -v readelf >/dev/null || fail "readelf (binutils) is needed to check what the example plugins link"
for plugin in "$work/baby/plugins/libaippms_baby.so" "$work/plugin/plugins/libaippms_cheapest.so" \
              "$work/hotspots/plugins/libaippms_hotspots.so" \
              "$work/prior_belief/plugins/libaippms_prior.so" "$work/random_solver/plugins/libaippms_uniform.so"; do
  [[ -f $plugin ]] || fail "no $plugin"
  needed=$(readelf -d "$plugin" | grep '(NEEDED)' || true)
  expect "$needed" '\[libaippms\.so(\.[0-9]+)*\]' "$(basename "$plugin") does not list libaippms.so as NEEDED"
  if grep -q 'libaippms_host' <<<"$needed"; then fail "$(basename "$plugin") lists libaippms_host as NEEDED"; fi
done
echo "example plugins baby, cheapest, hotspots, prior, uniform: each needs libaippms.so, none libaippms_host"

# ---- the session example ----
cmake -S "$source_dir/examples/session_loop" -B "$work/session" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/session" >/dev/null
session_loop=$work/session/session_loop
"$session_loop" --problem tiger --seed 3 --trials 3 >"$work/loop.txt" || fail "session_loop --problem tiger exited with $?"
cat "$work/loop.txt"
[[ $(grep -c '^trial=' "$work/loop.txt") -eq 3 ]] || fail "session_loop --problem tiger --trials 3 did not print 3 trials"
"$aippms" run --problem tiger --trials 3 --seed 3 --jobs 1 --out "$work/tiger" >/dev/null 2>&1 \
  || fail "aippms run --problem tiger exited with $?"
if command -v python3 >/dev/null; then
  # Trial for trial, the loop's returns are the run's: the same streams of (seed 3, trial t).
  python3 - "$work/loop.txt" "$work/tiger/trials.jsonl" <<'EOF' || fail "session_loop's returns differ from aippms run's"
import json, sys
loop = {}
for line in open(sys.argv[1]):
    fields = dict(field.split("=", 1) for field in line.split() if "=" in field)
    loop[int(fields["trial"])] = fields
run = [json.loads(line) for line in open(sys.argv[2])]
assert sorted(loop) == sorted(t["trial"] for t in run) == [1, 2, 3], (sorted(loop), [t["trial"] for t in run])
for t in run:
    mine = loop[t["trial"]]
    assert int(mine["steps"]) == len(t["rewards"]), (t["trial"], mine["steps"], len(t["rewards"]))
    for key in ("total_reward", "discounted_reward"):
        assert abs(float(mine[key]) - t[key]) < 1e-9, (t["trial"], key, mine[key], t[key])
EOF
fi
rover=$("$session_loop" --problem rover --set size=5 --set budget=14 --set iterations=20 --trials 1) \
  || fail "session_loop --problem rover exited with $?"
echo "$rover"
expect "$rover" '^trial=1 steps=[0-9]+ .* TrSigma=[0-9.eE+-]+' "session_loop --problem rover does not print a TrSigma"
echo "out-of-tree plugin: ok"
