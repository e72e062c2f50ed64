#!/usr/bin/env bash
# The test suite: the bootstrap (packages, the CLI and the plugins), then what only the tests need (the
# Python package's packages, gnuplot, chromium), the whole build (test binary, benchmarks, tools, the Python
# package) and ctest. `.ci/run` runs this, then the sanitizer and fuzz scripts.
set -euo pipefail
cd "$(dirname "$0")/.."

./scripts/bootstrap.sh
# shellcheck source=lib/packages.sh
source scripts/lib/packages.sh
ensure_packages test "${aippms_python_packages[@]}" "${aippms_test_packages[@]}"

export CCACHE_BASEDIR=$PWD
# The Python package's packages may have been installed just now, after bootstrap's configure chose it off.
cmake -S . -B build -DAIPPMS_PYTHON=ON >/dev/null
cmake --build build
ctest --test-dir build --output-on-failure -j2
