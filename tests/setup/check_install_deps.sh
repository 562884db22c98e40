#!/usr/bin/env bash
# .ci/install-deps.sh checks capabilities, not package names, and never removes a package:
#  1. with an interpreter on which `import vtk` works (as with ParaView's python3-paraview) it
#     does not ask for python3-vtk9; with one on which nothing imports it asks for the three
#     Python packages;
#  2. its apt-get command carries --no-remove (apt aborts instead of removing anything).
# Runs the script with --dry-run and a stand-in interpreter: nothing is installed.
set -euo pipefail
script="$1/.ci/install-deps.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '#!/bin/sh\nexit 0\n' > "$tmp/py_ok"      # every module imports
printf '#!/bin/sh\nexit 1\n' > "$tmp/py_none"    # none does
chmod +x "$tmp/py_ok" "$tmp/py_none"
fail() { echo "check_install_deps: $*"; exit 1; }

out=$(GRANULE_PYTHON="$tmp/py_ok" bash "$script" --dry-run)
echo "$out"
! grep -q "python3-vtk9\|python3-numpy\|python3-matplotlib" <<<"$out" ||
  fail "asked for a Python package although its module imports"

out=$(GRANULE_PYTHON="$tmp/py_none" bash "$script" --dry-run)
echo "$out"
for p in python3-vtk9 python3-numpy python3-matplotlib; do
  grep -q "missing:.*$p" <<<"$out" || fail "did not ask for $p although its module does not import"
done
grep -q "would run: apt-get install .*--no-remove" <<<"$out" || fail "apt-get without --no-remove"
echo "check_install_deps: ok"
