#!/usr/bin/python3
"""Checks the files generated from the field and output descriptions against the generator.

Every input format and JSON output that `quadtrack schema` knows has its JSON
Schema in docs/schemas/NAME.schema.json, which must be exactly `quadtrack
schema NAME`; every other file of docs/schemas/ must be one of HAND_WRITTEN;
and every docs page's block between `<!-- keys:NAME:begin -->` and
`<!-- keys:NAME:end -->` must be exactly `quadtrack schema NAME --keys`.

Usage: check_generated.py --bin DIR [--root ROOT] [--write]
       check_generated.py --bin DIR --stale NAME=FILE
Exit 0 when everything matches, 1 with one line per stale file (--write
rewrites them instead). The second form is the test of this check itself: it
exits 0 exactly when FILE, in place of docs/schemas/NAME.schema.json, is
found stale.
"""

import argparse
import glob
import os
import re
import subprocess
import sys


# The schemas written by hand, each checked against real outputs only
# (cmake/check_schemas.py): none, every input and output is described (serve's
# and sim's summaries since src/net's describeServe and describeSim).
HAND_WRITTEN = set()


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
    parser.add_argument("--stale", help="NAME=FILE: expect FILE to be found stale as NAME's schema")
    args = parser.parse_args()
    binary = os.path.join(os.path.abspath(args.bin), "quadtrack")
    root = os.path.abspath(args.root)
    names = run(binary).split()
    if args.stale and args.write:
        parser.error("--stale checks the check: it writes nothing")
    stale_name, _, stale_path = (args.stale or "").partition("=")
    problems = []
    folder = os.path.join(root, "docs", "schemas")
    for path in sorted(glob.glob(os.path.join(folder, "*.schema.json"))):
        name = os.path.basename(path)[:-len(".schema.json")]
        if name not in names and name not in HAND_WRITTEN:
            problems.append(f"docs/schemas/{name}.schema.json is neither generated ('quadtrack schema' "
                            f"does not know '{name}') nor in HAND_WRITTEN of cmake/check_generated.py")
    for name in names:
        if name in HAND_WRITTEN:
            problems.append(f"'{name}' is generated now: remove it from HAND_WRITTEN of cmake/check_generated.py")
        path = os.path.join(folder, f"{name}.schema.json")
        generated = run(binary, name)
        if name == stale_name:
            path = stale_path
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
    if args.stale:
        expected = f"docs/schemas/{stale_name}.schema.json differs from 'quadtrack schema {stale_name}'"
        if [p for p in problems if not p.startswith(expected)] or not problems:
            print("expected exactly the stale schema's problem, found:\n" + "\n".join(problems), file=sys.stderr)
            return 1
        print(f"{stale_path} in place of docs/schemas/{stale_name}.schema.json is found stale, as expected")
        return 0
    if problems:
        print("\n".join(problems), file=sys.stderr)
        return 1
    by_hand = f"; written by hand: {', '.join(sorted(HAND_WRITTEN))}" if HAND_WRITTEN else ""
    print(f"{len(names)} schemas and {blocks} key tables match their descriptions{by_hand}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
