#!/usr/bin/env python3
"""Runs the Python examples of docs/python.md (or the pages given) against the
built module, as check_docs_examples.py runs the console blocks.

Two kinds of fenced block:

  ```pycon                       doctest: each `>>> ` line (and its `... `
  >>> p = qt.plan(s)             continuation lines) runs, and the lines after
  >>> p.status                   it, up to the next prompt, are the expected
  'reached'                      output (doctest's ELLIPSIS and
  ```                            NORMALIZE_WHITESPACE: `...` matches anything)

  ```python                      a script: it must run without an exception
  ...
  ```

The blocks of one page run in order in one namespace (a tour goes on from
block to block), from a scratch folder that links every top-level entry of the
repository (paths are repository paths; files the examples write stay in the
scratch folder). Exit 0 when every block passed, 1 otherwise, naming the page,
the block's line and what differed. With --expect-failure the status is
inverted (every block must fail): the checker's own test runs it on a page whose
examples all went stale.
"""

import argparse
import doctest
import os
import re
import shutil
import sys
import tempfile
import traceback

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FENCE = re.compile(r"^```(pycon|python)\s*$")


def blocks(path):
    """(kind, first line number, text) of each pycon/python block of a page."""
    out, kind, start, body = [], None, 0, []
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            if kind is None:
                m = FENCE.match(line.rstrip("\n"))
                if m:
                    kind, start, body = m.group(1), n + 1, []
            elif line.rstrip() == "```":
                out.append((kind, start, "".join(body)))
                kind = None
            else:
                body.append(line)
    if kind is not None:
        out.append(("unclosed", start, ""))
    return out


def run_page(page, scratch):
    """The failures of one page's blocks (empty when all passed)."""
    failures = []
    namespace = {"__name__": "__docs__"}
    parser = doctest.DocTestParser()
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    rel = os.path.relpath(page, ROOT)
    for kind, line, text in blocks(page):
        where = f"{rel}:{line}"
        if kind == "unclosed":
            failures.append(f"{where}: the block is not closed")
            continue
        if kind == "python":
            try:
                exec(compile(text, where, "exec"), namespace)  # noqa: S102 - the docs' own code
            except Exception:  # noqa: BLE001 - every failure is reported
                failures.append(f"{where}: the block raised\n{traceback.format_exc()}")
            continue
        test = parser.get_doctest(text, namespace, where, rel, line - 1)
        if not test.examples:
            failures.append(f"{where}: a pycon block without a `>>> ` example")
            continue
        report = []
        runner = doctest.DocTestRunner(optionflags=flags)
        runner.run(test, out=report.append, clear_globs=False)
        namespace.update(test.globs)
        if runner.failures:
            failures.append(f"{where}:\n" + "".join(report))
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pages", nargs="*", help="pages to check (default: docs/python.md)")
    ap.add_argument("--pythonpath", help="folder holding the built quadtrack package")
    ap.add_argument("--expect-failure", action="store_true",
                    help="succeed only if some example fails (the checker's own test)")
    args = ap.parse_args()
    if args.pythonpath:
        sys.path.insert(0, os.path.abspath(args.pythonpath))
    pages = [os.path.abspath(p) for p in args.pages] or [os.path.join(ROOT, "docs", "python.md")]
    scratch = tempfile.mkdtemp(prefix="quadtrack-pydocs-")
    failures, count = [], 0
    try:
        for entry in os.listdir(ROOT):
            if not entry.startswith(".") and entry != "build":
                os.symlink(os.path.join(ROOT, entry), os.path.join(scratch, entry))
        here = os.getcwd()
        os.chdir(scratch)
        try:
            for page in pages:
                count += len(blocks(page))
                failures += run_page(page, scratch)
        finally:
            os.chdir(here)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    for f in failures:
        print(f, file=sys.stderr)
    if args.expect_failure:
        if len(failures) != count:
            print(f"expected all {count} stale blocks to fail, {len(failures)} did",
                  file=sys.stderr)
            return 1
        print(f"{count} stale blocks caught, as expected")
        return 0
    if count == 0:
        print("no python blocks found", file=sys.stderr)
        return 1
    print(f"{count} python blocks in {len(pages)} pages: {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
