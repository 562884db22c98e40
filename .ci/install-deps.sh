#!/usr/bin/env bash
# Installs what the library, tests, benchmarks and examples need on Debian 12, when missing.
# Each need is checked as a capability (a command, a header, a Python module that imports), not
# as a package name: a machine that has `import vtk` from ParaView's python3-paraview keeps it and
# gets no python3-vtk9. apt-get runs with --no-remove: an install that would remove any package
# (a conflict) stops before changing anything, with a message saying which package to install by
# hand. The script never removes or replaces a package.
#   --dry-run    print what is missing and the apt-get command, install nothing
# Environment: GRANULE_PYTHON (default /usr/bin/python3) is the interpreter whose modules count.
set -euo pipefail
dry=0
[ "${1:-}" = --dry-run ] && dry=1
py=${GRANULE_PYTHON:-/usr/bin/python3}

has_cmd() { command -v "$1" >/dev/null 2>&1; }
has_file() { compgen -G "$1" >/dev/null; }
has_module() { [ -x "$py" ] && "$py" -c "import $1" >/dev/null 2>&1; }

missing=()
need() {  # need <package> <check> <argument>
  "$2" "$3" || missing+=("$1")
}
need cmake               has_cmd  cmake
need g++                 has_cmd  g++
need make                has_cmd  make
need libeigen3-dev       has_file "/usr/include/eigen3/Eigen/Core"
need libxsimd-dev        has_file "/usr/include/xsimd/xsimd.hpp"
need doctest-dev         has_file "/usr/include/doctest/doctest.h"
need libbenchmark-dev    has_file "/usr/include/benchmark/benchmark.h"
need nlohmann-json3-dev  has_file "/usr/include/nlohmann/json.hpp"
need libcli11-dev        has_file "/usr/include/CLI/CLI.hpp"
need python3             has_cmd  "$py"
need python3-numpy       has_module numpy
need python3-matplotlib  has_module matplotlib
need python3-vtk9        has_module vtk
need clang               has_cmd  clang
need libclang-rt-14-dev  has_file "/usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a"

if ((${#missing[@]} == 0)); then
  echo "install-deps: everything needed is present"
  exit 0
fi
cmd=(apt-get install -y -qq --no-remove "${missing[@]}")
echo "install-deps: missing: ${missing[*]}"
if ((dry)); then
  echo "install-deps: would run: ${cmd[*]}"
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
if ! "${cmd[@]}"; then
  echo "install-deps: apt-get refused (an install that would remove a package is not made):" >&2
  echo "  install these by hand, or provide what they provide: ${missing[*]}" >&2
  exit 1
fi
