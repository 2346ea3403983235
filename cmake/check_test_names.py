#!/usr/bin/env python3
"""Every doctest TEST_CASE name must survive doctest_discover_tests whole.

CMake lists are ';'-separated, so a test case whose name holds a ';' is
registered as two ctest tests, each a prefix of the name that matches no test
case: both "pass" having run nothing. This check reads every test source and
fails naming each such test case (file:line and the name).

Usage: check_test_names.py TESTS_DIR
"""
import pathlib
import re
import sys

CASE = re.compile(r'TEST_CASE\(\s*((?:"(?:[^"\\]|\\.)*"\s*)+)')
LITERAL = re.compile(r'"((?:[^"\\]|\\.)*)"')


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    root = pathlib.Path(sys.argv[1])
    bad = []
    cases = 0
    for path in sorted(root.rglob("*.cpp")):
        text = path.read_text(encoding="utf-8")
        for m in CASE.finditer(text):
            cases += 1
            name = "".join(LITERAL.findall(m.group(1)))
            if ";" in name:
                line = text.count("\n", 0, m.start()) + 1
                bad.append(f"{path}:{line}: test case name holds ';' (ctest would split it): {name}")
    for b in bad:
        print(b, file=sys.stderr)
    if cases == 0:
        print(f"{root}: no TEST_CASE found", file=sys.stderr)
        return 1
    print(f"{cases} test case names, {len(bad)} with ';'")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
