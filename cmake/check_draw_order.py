#!/usr/bin/env python3
"""Random draws must not be arguments of one call.

C++ does not sequence a call's arguments: in `Vector3d(u(rng), u(rng), u(rng))`
or `f(x(rng), g(rng))` gcc draws right to left and clang left to right, so one
seed gives each compiler other samples (the Release suite is built with gcc,
the sanitizer build with clang). The draws are written one statement each, or
through quadtrack::drawVector (include/quadtrack/common/random.hpp). A braced
list `{x(rng), y(rng)}` is sequenced left to right and is allowed on its own.

This check reads C++ sources with comments and string literals removed and
reports every parenthesised argument list in which two or more arguments use a
random engine (a call taking one of the file's engines, e.g. `u(rng)`,
`drawVector<2>(e, rng)`, `randomLeg(rng)`). Engines are the names `rng`, `gen`,
`generator` and `engine`, and every name the file declares with a standard
engine type or a `Generator` template parameter.

Usage: check_draw_order.py [--expect N] PATH...
  Exits 1 when the number of findings is not N (default 0); folders named
  data below a PATH are not read.
"""
import pathlib
import re
import sys

ENGINE_TYPE = re.compile(
    r"\b(?:std::)?(?:mt19937(?:_64)?|default_random_engine|minstd_rand0?|ranlux\w+|knuth_b|Generator)"
    r"\s*&{0,2}\s*([A-Za-z_]\w*)")
DEFAULT_ENGINES = {"rng", "rng_", "gen", "generator", "engine"}
SOURCE_SUFFIXES = {".cpp", ".hpp", ".h", ".cc"}


def strip(text: str) -> str:
    """Comments and string/char literals become spaces (newlines kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = text.find(")" + m.group(1) + '"', i)
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(" " * (min(j + 1, n) - i))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def findings(path: pathlib.Path):
    raw = path.read_text(encoding="utf-8", errors="replace")
    text = strip(raw)
    engines = DEFAULT_ENGINES | set(ENGINE_TYPE.findall(text))
    # A call whose parentheses mention an engine: the argument draws.
    draw = re.compile(r"\(\s*[^()]*\b(?:" + "|".join(sorted(map(re.escape, engines))) + r")\b[^()]*\)")
    # For every '(' : its top-level arguments (split at commas of its own depth).
    stack = []  # (kind, start, [argument start offsets])
    for i, c in enumerate(text):
        if c in "([{":
            stack.append((c, i, [i + 1]))
        elif c in ")]}":
            if not stack:
                continue
            kind, start, args = stack.pop()
            if kind != "(" or c != ")":
                continue
            bounds = args + [i + 1]
            pieces = [text[bounds[k]:bounds[k + 1] - 1] for k in range(len(args))]
            drawing = [p for p in pieces if draw.search(p)]
            if len(drawing) >= 2:
                line = text.count("\n", 0, start) + 1
                snippet = " ".join(raw.splitlines()[line - 1].split())
                yield f"{path}:{line}: {len(drawing)} arguments of one call draw from a random engine: {snippet}"
        elif c == "," and stack and stack[-1][0] == "(":
            stack[-1][2].append(i + 1)


def main(argv) -> int:
    expect = 0
    if len(argv) >= 2 and argv[0] == "--expect":
        expect = int(argv[1])
        argv = argv[2:]
    if not argv:
        print("usage: check_draw_order.py [--expect N] PATH...", file=sys.stderr)
        return 2
    found = []
    files = 0
    for root in map(pathlib.Path, argv):
        # Test data below a scanned folder (planted files among them) is not code.
        paths = [root] if root.is_file() else [
            p for p in sorted(root.rglob("*")) if "data" not in p.relative_to(root).parts]
        for path in paths:
            if path.suffix in SOURCE_SUFFIXES and path.is_file():
                files += 1
                found.extend(findings(path))
    for f in found:
        print(f, file=sys.stderr if expect == 0 else sys.stdout)
    print(f"{files} files, {len(found)} calls with more than one drawing argument (expected {expect})")
    return 0 if len(found) == expect else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
