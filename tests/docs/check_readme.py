#!/usr/bin/env python3
"""The documents a newcomer reads hold together:

1. the README's quick-start block is examples/quickstart.cpp verbatim, and each block marked as an
   excerpt of a file appears in that file (the files are built by the project's build, so the
   README's code compiles);
2. every relative link in README.md, docs/*.md, bench/README.md and examples/*/README.md names a
   file or folder of the repository;
3. none of them refers to documents outside the repository.

Run: check_readme.py <repository root>; exits 1 listing every problem.
"""
import pathlib
import re
import sys

MARK = "<!-- the file examples/quickstart.cpp, verbatim"
OUTSIDE = [r"\.\./shared", r"\banchors/", r"ARCHITECTURE\.md", r"STYLE\.md"]


def main():
    root = pathlib.Path(sys.argv[1])
    problems = []
    readme = (root / "README.md").read_text()
    if MARK not in readme:
        problems.append("README.md: the quick-start marker is missing")
    else:
        after = readme[readme.index(MARK):]
        m = re.search(r"```cpp\n(.*?)```", after, re.S)
        want = (root / "examples" / "quickstart.cpp").read_text()
        if not m or m.group(1) != want:
            problems.append("README.md: the quick-start block differs from examples/quickstart.cpp")
    # excerpts: a block after "<!-- an excerpt of FILE, verbatim" appears in FILE as it stands
    # (dedented by the file's indentation of its first line)
    for m in re.finditer(r"<!-- an excerpt of (\S+), verbatim[^\n]*\n```cpp\n(.*?)```", readme, re.S):
        src = (root / m.group(1)).read_text()
        lines = m.group(2).splitlines()
        first = next((l for l in src.splitlines() if l.strip() == lines[0].strip()), None)
        indent = first[: len(first) - len(first.lstrip())] if first is not None else ""
        if "\n".join(indent + l if l else l for l in lines) not in src:
            problems.append(f"README.md: the excerpt of {m.group(1)} differs from the file")
    docs = [root / "README.md", root / "bench" / "README.md"]
    docs += sorted((root / "docs").glob("*.md")) + sorted((root / "examples").glob("*/README.md"))
    for d in docs:
        text = d.read_text()
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
            if re.match(r"[a-z]+://", target):
                continue
            if not (d.parent / target).exists():
                problems.append(f"{d.relative_to(root)}: link to missing {target}")
        for pat in OUTSIDE:
            for m in re.finditer(pat, text):
                line = text.count("\n", 0, m.start()) + 1
                problems.append(f"{d.relative_to(root)}:{line}: refers to a document outside the repository")
    for p in problems:
        print(p)
    print(f"check_readme: {len(docs)} documents, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
