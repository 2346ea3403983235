#!/usr/bin/python3
"""Counts the quoted literals of every YAML input key in the C++ sources.

The keys are those of the input formats `quadtrack schema` knows (every
property name of their generated JSON Schemas). For each key it counts the
occurrences of `"key"` in the code (not the comments) of src/, include/, tune/
and verify/ (*.cpp, *.hpp) and the files they are in: a field declared once has its literal in one place, its
description (docs/CONTRIBUTING.md, "Adding a configuration field"). Other
literals of the same spelling (a JSON output field, a CLI flag's help) count
too: the figure is an upper bound on the key's repetitions.

Usage: count_key_literals.py --bin DIR [--root ROOT] [KEY ...]
Prints one line per key, most literals first: count, files, key.
"""

import argparse
import glob
import json
import os
import re
import subprocess
import sys


def keys_of(schema, out):
    if isinstance(schema, dict):
        for name, sub in schema.get("properties", {}).items():
            out.add(name)
            keys_of(sub, out)
        for word in ("items", "oneOf", "anyOf"):
            sub = schema.get(word)
            if isinstance(sub, list):
                for s in sub:
                    keys_of(s, out)
            elif sub is not None:
                keys_of(sub, out)


# A whole-line comment, or a trailing one after code (no quote after the //).
COMMENT = re.compile(r'^\s*//.*$|\s//[^"]*$')


def DECLARATION(key):
    """The literal of a field description: field("key", ...), pair("key", ...), group<S>("key", ...)."""
    return re.compile(r'\b(?:field|pair|limits|group(?:<[^>]*>)?|external)\(\s*"' + re.escape(key) + '"')


def code_of(text):
    """The text without its // comments (a key named in a comment is not a literal)."""
    return "\n".join(COMMENT.sub("", line) for line in text.split("\n"))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bin", required=True)
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    parser.add_argument("keys", nargs="*")
    args = parser.parse_args()
    binary = os.path.join(os.path.abspath(args.bin), "quadtrack")
    names = subprocess.run([binary, "schema"], capture_output=True, text=True, check=True).stdout.split()
    keys = set(args.keys)
    if not keys:
        for name in names:
            text = subprocess.run([binary, "schema", name], capture_output=True, text=True, check=True).stdout
            keys_of(json.loads(text), keys)
    sources = []
    for folder in ("src", "include", "tune", "verify"):
        for ext in ("cpp", "hpp"):
            sources += glob.glob(os.path.join(args.root, folder, "**", f"*.{ext}"), recursive=True)
    texts = {os.path.relpath(p, args.root): code_of(open(p, encoding="utf-8").read())
             for p in sorted(sources)}
    rows = []
    for key in keys:
        needle = f'"{key}"'
        counts = {p: t.count(needle) for p, t in texts.items() if needle in t}
        # A description's own literal: field("key", ...), pair("key", ...), group<S>("key", ...).
        declared = sum(len(DECLARATION(key).findall(t)) for t in texts.values())
        rows.append((sum(counts.values()), len(counts), key, declared))
    rows.sort(key=lambda r: (-r[0], r[2]))
    print(f"{len(rows)} keys of {len(names)} input formats; literals per key "
          f"(count, files, key, in field descriptions):")
    for count, files, key, declared in rows:
        print(f"{count:4d} {files:3d}  {key}  ({declared} declared)")
    once = sum(1 for c, _, _, _ in rows if c <= 1)
    total = sum(c for c, _, _, _ in rows)
    outside = sum(c - d for c, _, _, d in rows)
    print(f"{once} of {len(rows)} keys appear at most once; {total} literals, "
          f"{outside} outside a field description")
    return 0


if __name__ == "__main__":
    sys.exit(main())
