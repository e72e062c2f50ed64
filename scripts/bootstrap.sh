#!/usr/bin/env bash
# Installs the Debian 12 packages aippms needs (only those missing), then configures and builds it in
# build/ (Release, Ninja). Safe to run again: it does only what is left to do.
set -euo pipefail
cd "$(dirname "$0")/.."

# shellcheck source=lib/packages.sh
source scripts/lib/packages.sh
ensure_packages bootstrap build-essential "${aippms_library_packages[@]}" "${aippms_python_packages[@]}" \
  libbenchmark-dev gnuplot-nox

# ccache (when installed) then hits across clones and worktrees of the tree, not only in this folder.
export CCACHE_BASEDIR=$PWD
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build
