#!/usr/bin/env python3
"""Functions longer than N lines (default 80) in the Rust files under the given folders
(default src/), longest first: `scripts/long-functions.py [--max N] [DIR ...]`.

A function runs from its `fn` line to the closing brace at the `fn` line's indentation (as
rustfmt writes it); signatures that end in `;` (trait items) are skipped."""
import os
import re
import sys

args = sys.argv[1:]
limit = 80
if args[:1] == ["--max"]:
    limit, args = int(args[1]), args[2:]
found = []
for top in args or ["src"]:
    for root, _, files in os.walk(top):
        for name in files:
            if not name.endswith(".rs"):
                continue
            path = os.path.join(root, name)
            lines = open(path).read().split("\n")
            for i, line in enumerate(lines):
                m = re.match(r"^(\s*)(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?fn\s+(\w+)", line)
                if not m:
                    continue
                j = i
                while j < len(lines) and not lines[j].rstrip().endswith(("{", ";")):
                    j += 1
                if j >= len(lines) or lines[j].rstrip().endswith(";"):
                    continue
                k = j + 1
                while k < len(lines) and lines[k] != m.group(1) + "}":
                    k += 1
                if k - i + 1 > limit:
                    found.append((k - i + 1, path, i + 1, m.group(7)))
for n, path, at, name in sorted(found, reverse=True):
    print(f"{n:5} {path}:{at} {name}")
print(f"{len(found)} functions over {limit} lines")
