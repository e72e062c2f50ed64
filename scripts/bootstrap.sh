#!/usr/bin/env bash
# Installs the Debian 12 packages aippms needs to build (only those missing), then configures it in build/
# (Release, Ninja) and builds what the main job needs: the CLI and the plugins, with the Python package
# (target aippms_runtime), not the test binary or the benchmarks (scripts/test.sh builds those). Safe to run again: it does only what is
# left to do.
set -euo pipefail
cd "$(dirname "$0")/.."

# shellcheck source=lib/packages.sh
source scripts/lib/packages.sh
# The test and benchmark libraries too: CMake's configure looks for them, though nothing here builds them.
ensure_packages bootstrap build-essential "${aippms_library_packages[@]}" "${aippms_python_build_packages[@]}" \
  libbenchmark-dev

# ccache (when installed) then hits across clones and worktrees of the tree, not only in this folder.
export CCACHE_BASEDIR=$PWD
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build --target aippms_runtime
