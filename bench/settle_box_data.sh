#!/usr/bin/env bash
# Unpacks the settle-box reference case (bench/data/settle-box.tar.xz: LIGGGHTS 3.8 reference
# run, see bench/data/README.md) into DIR (default: <repo>/build-data/settle-box) unless it is
# there already, and prints DIR. The benchmark scripts call it for their default data.
# usage: bench/settle_box_data.sh [DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
dir="${1:-$(dirname "$here")/build-data/settle-box}"
if [[ ! -f "$dir/box50000_settled.txt" ]]; then
  mkdir -p "$dir"
  tar xJf "$here/data/settle-box.tar.xz" -C "$dir"
fi
echo "$dir"
