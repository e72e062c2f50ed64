#!/usr/bin/env bash
# Installs this build into a temporary prefix, builds examples/cheapest_rollout against the installed
# package (find_package(aippms CONFIG), aippms_add_plugin) and checks that the installed CLI lists it.
set -euo pipefail
build_dir=$1 source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
cmake -S "$source_dir/examples/cheapest_rollout" -B "$work/plugin" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/plugin" >/dev/null
listing=$("$work/prefix/bin/aippms" list --plugin-path "$work/plugin/plugins" 2>&1)
echo "$listing"
grep -q '^rollout  cheapest ' <<<"$listing"
# The installed plugins are found next to the installed library, without any path given.
grep -q '^rollout  random ' <<<"$listing"
"$work/prefix/bin/aippms" describe cheapest --plugin-path "$work/plugin/plugins" | grep -q 'tolerance'
echo "out-of-tree plugin: ok"
