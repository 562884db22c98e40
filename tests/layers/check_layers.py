#!/usr/bin/env python3
"""The library's headers form layers; no header includes a header of a higher layer.

    0  numbers      simd/batch, simd/fast_math, simd/pack, parallel/
    1  vocabulary   core/ (types, fields, particles, materials, contact geometry and results,
                    the laws' number vocabulary, concepts), simd/records, simd/kernel_policy
    2  laws         contact/ (and io/stl, which reads triangles into core types)
    3  policies     geometry/ (walls), neighbour/, integrate/, and the batched kernels'
                    machinery: simd/pair_kernel, simd/narrow_phase
    4  host         sim/ (Simulation and its engines)
    5  tools        io/ (checkpoint, VTK, CSV, LIGGGHTS files), analysis/, insert/ (size
                    distributions, placement in regions, rate insertion into a Simulation)
    6  umbrella     granule.hpp, version.hpp

Headers within one layer may include each other. The one exception is named below: the
forwarding header core/simulation.hpp, kept so that programs written against earlier versions
keep compiling. Also checked: the umbrella header granule.hpp includes every header except the
forwarders (headers whose only include is another granule header and that declare nothing).
Run: check_layers.py <include dir>; exits 1 listing every upward include and missing header.
"""
import pathlib
import re
import sys

RANKS = [  # (path prefix relative to include/granule, layer); the longest matching prefix wins
    ("simd/batch.hpp", 0), ("simd/fast_math.hpp", 0), ("simd/pack.hpp", 0), ("parallel/", 0),
    ("core/", 1), ("simd/records.hpp", 1), ("simd/kernel_policy.hpp", 1),
    ("contact/", 2), ("io/stl.hpp", 2),
    ("geometry/", 3), ("neighbour/", 3), ("integrate/", 3), ("simd/", 3),
    ("sim/", 4),
    ("io/", 5), ("analysis/", 5), ("insert/", 5),
    ("granule.hpp", 6), ("version.hpp", 0),
]
ALLOWED = {("core/simulation.hpp", "sim/simulation.hpp")}  # the compatibility forwarder


def rank(rel):
    best = None
    for prefix, r in RANKS:
        if rel.startswith(prefix) and (best is None or len(prefix) > len(best[0])):
            best = (prefix, r)
    if best is None:
        raise SystemExit(f"check_layers: {rel} is in no layer: add it to RANKS")
    return best[1]


def main():
    root = pathlib.Path(sys.argv[1]) / "granule"
    include = re.compile(r'^\s*#\s*include\s*<granule/([^>]+)>', re.M)
    bad = []
    headers = sorted(root.rglob("*.hpp")) + sorted(root.rglob("*.hpp.in"))
    for h in headers:
        rel = h.relative_to(root).as_posix().removesuffix(".in")
        for target in include.findall(h.read_text()):
            if (rel, target) in ALLOWED:
                continue
            if rank(target) > rank(rel):
                bad.append(f"{rel} (layer {rank(rel)}) includes {target} (layer {rank(target)})")
    if not headers:
        raise SystemExit(f"check_layers: no headers under {root}")
    for b in bad:
        print("upward include:", b)
    missing = umbrella_missing(root, headers, include)
    for m in missing:
        print("not in granule.hpp:", m)
    print(f"check_layers: {len(headers)} headers, {len(bad)} upward includes, "
          f"{len(missing)} missing from the umbrella header")
    return 1 if bad or missing else 0


def is_forwarder(text, include):
    """Only comments, #pragma once and one granule include: an earlier path kept working."""
    code = [l for l in text.splitlines() if l.strip() and not l.strip().startswith("//")]
    return len(code) == 2 and code[0].strip() == "#pragma once" and len(include.findall(code[1])) == 1


def umbrella_missing(root, headers, include):
    umbrella = root / "granule.hpp"
    listed = set(include.findall(umbrella.read_text()))
    missing = []
    for h in headers:
        rel = h.relative_to(root).as_posix()
        if rel == "granule.hpp" or rel.endswith(".in") or rel in listed:
            continue
        if rel == "version.hpp" and "version.hpp" in listed:
            continue
        if is_forwarder(h.read_text(), include):
            continue
        missing.append(rel)
    return missing


if __name__ == "__main__":
    sys.exit(main())
