#!/usr/bin/env python3
"""A described field's flag is spelled once: in its field description.

A params struct's description gives each field a flag (`.flag("--frame-rate")`
in its `Describe`, include/quadtrack/common/fields.hpp); the CLI binds that
field with `flagName(&Params::frame_rate_hz)` and names it in errors the same
way, so a renamed flag cannot leave a second spelling behind that binds
another copy of the field (docs/CONTRIBUTING.md, "Adding a configuration
field"). This check collects every flag the descriptions give (C++ sources of
the PATHs) and reports each place in the CLI sources (files under a `cli`
folder) where one of them is written as a literal to register an option
(`add_option("--x"`, `add_flag("--x"`, `"--x,--alias"`), to name it in an
error (`ParamError("--x"`, `requireFlag("--x"`, a size parser's first
argument) or to ask whether it was given (`count("--x")`).

Literal flags in example command lines (`f.example = {...}`) are text, not
bindings, and are not read. Some flags of a description are also the names of
other commands' own options that bind no described field: ALLOWED lists them
with the file and the reason.

Usage: check_flag_literals.py [--expect N] PATH...
  Exits 1 when the number of findings is not N (default 0); folders named
  data below a PATH are not read, unless a PATH is one.
"""
import pathlib
import re
import sys

DESCRIBED = re.compile(r'\.flag\("(--[a-z0-9-]+)"\)')
USE = re.compile(
    r'(?:add_option|add_flag|ParamError|requireFlag|count|parseSize)\(\s*"(--[a-z0-9-]+)[",]')
SOURCE_SUFFIXES = {".cpp", ".hpp"}

# (file name, flag): why the literal is not a described field's flag.
ALLOWED = {
    ("cmd_core.cpp", "--r"): "run's and track's simulated step, an argument of theirs, not "
                             "ControllerTuningParams::step_r_m (tune controller's --r)",
}


def strip_comments(text: str) -> str:
    text = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    return re.sub(r"//[^\n]*", "", text)


def sources(paths):
    for root in paths:
        root = pathlib.Path(root)
        files = [root] if root.is_file() else sorted(root.rglob("*"))
        for f in files:
            if f.suffix not in SOURCE_SUFFIXES or not f.is_file():
                continue
            if root.name != "data" and "data" in f.relative_to(root).parts[:-1]:
                continue
            yield f


def main(argv) -> int:
    expect = 0
    if len(argv) >= 2 and argv[0] == "--expect":
        expect = int(argv[1])
        argv = argv[2:]
    files = list(sources(argv))
    texts = {f: strip_comments(f.read_text(encoding="utf-8", errors="replace")) for f in files}
    described = set()
    for text in texts.values():
        described.update(DESCRIBED.findall(text))
    findings = []
    for f, text in texts.items():
        if "cli" not in f.parts[:-1]:
            continue
        for m in USE.finditer(text):
            flag = m.group(1)
            if flag not in described or (f.name, flag) in ALLOWED:
                continue
            line = text.count("\n", 0, m.start()) + 1
            findings.append(f"{f}:{line}: {flag} is a field description's flag: "
                            f"write flagName(&Params::field), not the literal")
    for finding in findings:
        print(finding)
    print(f"{len(findings)} literal flag(s) of described fields in {len(files)} files "
          f"({len(described)} described flags); expected {expect}")
    return 0 if len(findings) == expect else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
