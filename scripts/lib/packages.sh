# Sourced by the scripts in scripts/: installs the Debian 12 packages a script needs, only those missing.
#
#   ensure_packages LABEL PACKAGE...
#
# As root it runs `apt-get update` (once per call that has something to install) and `apt-get install`,
# one installer at a time (a test may install while another runs) and waiting for another apt or dpkg
# instead of failing at once; otherwise it names the missing packages and the command that installs
# them, and returns 1.

# The project's build and test dependencies (scripts/bootstrap.sh installs them; the sanitizer and fuzz
# builds need the same libraries).
aippms_library_packages=(cmake ninja-build pkg-config libeigen3-dev libboost-dev libboost-graph-dev
                         libboost-program-options-dev libboost-filesystem-dev libfmt-dev nlohmann-json3-dev
                         libtomlplusplus-dev libgtest-dev libgmock-dev ccache)
# The Python package (python/, docs/python.md) for Debian's python3: what building and importing it needs
# (bootstrap), then what its data frames, plots and tests use (scripts/test.sh).
aippms_python_build_packages=(python3-dev pybind11-dev python3-numpy)
aippms_python_packages=("${aippms_python_build_packages[@]}" python3-pandas python3-pytest python3-matplotlib)
# What only the test suite (scripts/test.sh) needs beyond the build: the figures (gnuplot) and the browser
# that loads `aippms view` reports (tests/cli/view_browser_test.sh).
aippms_test_packages=(gnuplot-nox chromium)

ensure_packages() {
  local label=$1 p missing=()
  shift
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  ((${#missing[@]})) || return 0
  if [[ $(id -u) -ne 0 ]]; then
    echo "$label: missing packages: ${missing[*]}; run as root or: sudo apt-get install ${missing[*]}" >&2
    return 1
  fi
  echo "$label: installing ${missing[*]}" >&2
  (
    flock 9
    apt-get -o DPkg::Lock::Timeout=300 update -qq
    DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends \
      "${missing[@]}" >/dev/null
  ) 9>"${TMPDIR:-/tmp}/.aippms-apt.lock"
}
