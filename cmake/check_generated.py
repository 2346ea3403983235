#!/usr/bin/python3
"""Checks the files generated from the field descriptions against the generator.

Every input format that `quadtrack schema` knows has its JSON Schema in
docs/schemas/NAME.schema.json, which must be exactly `quadtrack schema NAME`;
and every docs page's block between `<!-- keys:NAME:begin -->` and
`<!-- keys:NAME:end -->` must be exactly `quadtrack schema NAME --keys`.

Usage: check_generated.py --bin DIR [--root ROOT] [--write]
Exit 0 when everything matches, 1 with one line per stale file (--write
rewrites them instead).
"""

import argparse
import glob
import os
import re
import subprocess
import sys


def run(binary, *args):
    done = subprocess.run([binary, "schema", *args], capture_output=True, text=True, timeout=60)
    if done.returncode != 0:
        sys.exit(f"'quadtrack schema {' '.join(args)}' exited {done.returncode}: {done.stderr.strip()}")
    return done.stdout


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bin", required=True)
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    parser.add_argument("--write", action="store_true", help="rewrite the stale files")
    args = parser.parse_args()
    binary = os.path.join(os.path.abspath(args.bin), "quadtrack")
    root = os.path.abspath(args.root)
    names = run(binary).split()
    problems = []
    for name in names:
        path = os.path.join(root, "docs", "schemas", f"{name}.schema.json")
        generated = run(binary, name)
        current = open(path, encoding="utf-8").read() if os.path.exists(path) else None
        if current != generated:
            if args.write:
                with open(path, "w", encoding="utf-8") as f:
                    f.write(generated)
            else:
                problems.append(f"docs/schemas/{name}.schema.json differs from 'quadtrack schema "
                                f"{name}': run cmake/check_generated.py --bin BUILD --write")
    marker = re.compile(r"(<!-- keys:([a-z-]+):begin -->\n)(.*?)(<!-- keys:\2:end -->)", re.S)
    pages = sorted(glob.glob(os.path.join(root, "docs", "**", "*.md"), recursive=True))
    blocks = 0
    for page in pages:
        text = open(page, encoding="utf-8").read()
        stale = []

        def replace(m):
            nonlocal blocks
            blocks += 1
            name = m.group(2)
            if name not in names:
                problems.append(f"{os.path.relpath(page, root)}: keys block of unknown format '{name}'")
                return m.group(0)
            table = "\n" + run(binary, name, "--keys") + "\n"
            if m.group(3) != table:
                stale.append(name)
            return m.group(1) + table + m.group(4)

        new = marker.sub(replace, text)
        for name in stale:
            if not args.write:
                problems.append(f"{os.path.relpath(page, root)}: the keys of '{name}' differ from "
                                f"'quadtrack schema {name} --keys'")
        if args.write and new != text:
            with open(page, "w", encoding="utf-8") as f:
                f.write(new)
    if problems:
        print("\n".join(problems), file=sys.stderr)
        return 1
    print(f"{len(names)} schemas and {blocks} key tables match their field descriptions")
    return 0


if __name__ == "__main__":
    sys.exit(main())
