#!/usr/bin/python3
"""Runs every command example of the docs and compares its output with the page.

An example is a fenced block whose info string is `console`:

    ```console
    $ quadtrack plan --scenario examples/config/paper_scenario.yaml
    plan: reached after 753 iterations; ...
    …
    ```

Each line starting with `$ ` is a command; the lines after it, up to the next
command or the end of the block, are its expected output. A command must start
with `quadtrack`; it is run by /bin/sh (so `2>&1` or `; echo "exit $?"` work
as a reader would expect) with the built binary first on PATH, from a scratch
folder that holds a link to every top-level entry of the repository: paths are
repository paths, and the files a command writes land in the scratch folder,
which the later commands of the same block share. The shell line must exit 0.

Only stdout is compared (add `2>&1` to show stderr). Lines are compared after
removing trailing blanks; an expected line that is just `…` matches any number
of output lines (none included), and an expected line that ends with `…`
matches one line that starts with the text before it.

A block with a command the binary does not have (an optional component
switched off) is skipped, and said so.

The pages' links are checked too: a relative link must name a file or folder
of the repository (and, with #anchor, a heading of that page), a file named
in backquotes by its repository path (`src/plan/planner.cpp`) must exist; and no file of
the repository may point at the material outside it that the project was made
from (the docs describe it in the project's own words).

Usage: check_docs_examples.py --bin DIR [--root ROOT] [--jobs N] [FILE.md ...]
       [--expect-mismatch TEXT]...
Without FILEs, README.md and every docs/**/*.md of ROOT (default: the
repository this file is in). Exit 0 when every example matches, 1 with a report
naming the page, line, command, expected and found lines. With
--expect-mismatch (the test of this checker itself), exit 0 exactly when some
example does not match and every TEXT is found in the report.
"""

import argparse
import concurrent.futures
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ELLIPSIS = "\u2026"
TIMEOUT_S = 120


class Command:
    def __init__(self, page, line, text):
        self.page = page
        self.line = line
        self.text = text
        self.expected = []


class Block:
    def __init__(self, page, line):
        self.page = page
        self.line = line
        self.commands = []


def extract_blocks(path, root):
    """The console blocks of one Markdown page."""
    rel = os.path.relpath(path, root)
    blocks = []
    block = None
    fence = None
    with open(path, encoding="utf-8") as f:
        for number, raw in enumerate(f, start=1):
            line = raw.rstrip("\n")
            stripped = line.strip()
            if block is None and fence is None:
                m = re.match(r"^(\s*)(```+|~~~+)\s*(\S*)", line)
                if m:
                    fence = (m.group(2), len(m.group(1)))
                    if m.group(3) == "console":
                        block = Block(rel, number)
                continue
            if stripped.startswith(fence[0]) and stripped.strip(fence[0][0]) == "":
                if block is not None and block.commands:
                    blocks.append(block)
                elif block is not None:
                    raise SystemExit(f"{rel}:{block.line}: a console block without a '$ ' line")
                block, fence = None, None
                continue
            if block is None:
                continue
            text = line[fence[1]:] if line[:fence[1]].strip() == "" else line
            if text.startswith("$ "):
                command = Command(rel, number, text[2:].strip())
                if not command.text.startswith("quadtrack ") and command.text != "quadtrack":
                    raise SystemExit(f"{rel}:{number}: a console example must run quadtrack, "
                                     f"found '$ {command.text}'")
                block.commands.append(command)
            elif not block.commands:
                raise SystemExit(f"{rel}:{number}: output before the first '$ ' line of the block")
            else:
                block.commands[-1].expected.append(text)
    if fence is not None:
        raise SystemExit(f"{path}: unterminated code block")
    return blocks


def matches(expected, found):
    """Whether the found lines match the expected ones (with … cuts)."""
    expected = [e.rstrip() for e in expected]
    found = [f.rstrip() for f in found]
    # Trailing empty expected lines are layout, not output.
    while expected and expected[-1] == "":
        expected.pop()
    while found and found[-1] == "":
        found.pop()
    memo = {}

    def match(i, j):
        key = (i, j)
        if key in memo:
            return memo[key]
        if i == len(expected):
            result = j == len(found)
        elif expected[i].strip() == ELLIPSIS:
            result = any(match(i + 1, k) for k in range(j, len(found) + 1))
        elif j == len(found):
            result = False
        elif expected[i].endswith(ELLIPSIS):
            result = found[j].startswith(expected[i][:-1].rstrip()) and match(i + 1, j + 1)
        else:
            result = expected[i] == found[j] and match(i + 1, j + 1)
        memo[key] = result
        return result

    return match(0, 0)


def registered_commands(binary_dir, words=()):
    """Every command path of the built binary (("calibrate", "camera"), ...), from --help."""
    out = subprocess.run([os.path.join(binary_dir, "quadtrack"), *words, "--help"],
                         capture_output=True, text=True, check=True).stdout
    found, in_list = set(), False
    for line in out.splitlines():
        if line.startswith("Subcommands:"):
            in_list = True
        elif in_list and line.startswith("  ") and line.split():
            path = (*words, line.split()[0])
            found.add(path)
            found |= registered_commands(binary_dir, path)
        elif in_list and line.strip():
            in_list = False
    return found


def missing_command(command_line, available):
    """The command a `quadtrack ...` line names that this build does not have, or None."""
    words = []
    for word in command_line.split()[1:]:
        if word.startswith("-") or not re.match(r"^[a-z]+$", word):
            break
        words.append(word)
    for n in range(1, len(words) + 1):
        path = tuple(words[:n])
        if path in available:
            continue
        # A word after a full command is an argument; after a group, an unknown command.
        if n > 1 and not any(p[:n - 1] == path[:-1] and len(p) == n for p in available):
            return None
        return " ".join(path)
    if "--image" in command_line.split() and ("detect",) not in available:
        return "run --image"
    # walk --physics comes with the physics component (export mjcf is its command),
    # walk --camera with physics and vision (detect).
    flags = set(command_line.split())
    if words[:1] == ["walk"] and {"--physics", "--camera"} & flags and ("export", "mjcf") not in available:
        return "walk --physics"
    if words[:1] == ["walk"] and "--camera" in flags and ("detect",) not in available:
        return "walk --camera"
    # render --engine mujoco draws through the physics component.
    if words[:1] == ["render"] and "mujoco" in flags and ("export", "mjcf") not in available:
        return "render --engine mujoco"
    return None


def top_level_entries(root):
    """The repository's own top-level entries (tracked by git when it is a clone),
    not the build folders or results a developer left in the tree."""
    try:
        tracked = subprocess.run(["git", "-C", root, "ls-files"], capture_output=True, text=True,
                                 check=True).stdout.split()
        names = sorted({t.split("/")[0] for t in tracked})
        if names:
            return names
    except (OSError, subprocess.CalledProcessError):
        pass
    return sorted(e for e in os.listdir(root) if not e.startswith(".") and not e.startswith("build"))


def scratch_folder(root):
    folder = tempfile.mkdtemp(prefix="quadtrack-docs-")
    for entry in top_level_entries(root):
        os.symlink(os.path.join(root, entry), os.path.join(folder, entry))
    return folder


def run_block(block, root, env):
    """Runs the block's commands in order; returns a list of failure reports."""
    folder = scratch_folder(root)
    failures = []
    try:
        for command in block.commands:
            start = time.monotonic()
            try:
                done = subprocess.run(["/bin/sh", "-c", command.text], cwd=folder, env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                      text=True, timeout=TIMEOUT_S)
            except subprocess.TimeoutExpired:
                failures.append(f"{command.page}:{command.line}: '$ {command.text}' did not "
                                f"finish within {TIMEOUT_S} s")
                break
            seconds = time.monotonic() - start
            found = done.stdout.splitlines()
            where = f"{command.page}:{command.line}: '$ {command.text}'"
            if done.returncode != 0:
                failures.append(f"{where} exited {done.returncode} (examples must exit 0; "
                                f"show a failure with '2>&1; echo \"exit $?\"')\n"
                                + indent("stdout", found) + indent("stderr", done.stderr.splitlines()))
                break
            if not matches(command.expected, found):
                failures.append(f"{where}: the output differs from the page\n"
                                + indent("expected (page)", command.expected)
                                + indent("found", found))
                break
            print(f"ok {command.page}:{command.line} ({seconds:.2f} s) $ {command.text}",
                  flush=True)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return failures


def indent(title, lines):
    return f"  {title}:\n" + "".join(f"    | {line}\n" for line in lines)


def pages(root):
    found = []
    readme = os.path.join(root, "README.md")
    if os.path.isfile(readme):
        found.append(readme)
    for folder, dirs, files in os.walk(os.path.join(root, "docs")):
        dirs.sort()
        found.extend(os.path.join(folder, f) for f in sorted(files) if f.endswith(".md"))
    return found


def slug(heading):
    """GitHub's anchor of a heading."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path):
    found = set()
    counts = {}
    in_code = False
    with open(path, encoding="utf-8") as f:
        for line in f:
            if re.match(r"^\s*(```|~~~)", line):
                in_code = not in_code
                continue
            m = None if in_code else re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
            if m:
                base = slug(m.group(1))
                n = counts.get(base, 0)
                counts[base] = n + 1
                found.add(base if n == 0 else f"{base}-{n}")
    return found


def check_links(path, root):
    """Problems with the page's links: missing targets, anchors, the outside."""
    rel = os.path.relpath(path, root)
    problems = []
    in_code = False
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    for number, line in enumerate(lines, start=1):
        if re.match(r"^\s*(```|~~~)", line):
            in_code = not in_code
            continue
        if in_code:
            continue
        for named in re.findall(r"`((?:src|include|tests|examples|cmake|bench|tune|verify|docs|"
                                r"\.ci)/[^`\s*<>{}…]*\.[A-Za-z0-9]+)(?::[0-9]+)?`", line):
            if not os.path.isfile(os.path.join(root, named)):
                problems.append(f"{rel}:{number}: names the file '{named}', which is not in the "
                                f"repository")
        prose = re.sub(r"`[^`]*`", "", line)
        for target in re.findall(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)", prose):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target):
                continue  # http:, https:, mailto:
            file_part, _, anchor = target.partition("#")
            target_path = os.path.normpath(os.path.join(os.path.dirname(path), file_part)) \
                if file_part else path
            if not (target_path == root or target_path.startswith(root + os.sep)):
                problems.append(f"{rel}:{number}: link '{target}' leaves the repository")
                continue
            if not os.path.exists(target_path):
                problems.append(f"{rel}:{number}: link '{target}' names no file of the repository")
                continue
            if anchor and target_path.endswith(".md") and anchor not in anchors(target_path):
                problems.append(f"{rel}:{number}: link '{target}': no heading with the anchor "
                                f"'#{anchor}' in {os.path.relpath(target_path, root)}")
    return problems


# The project's source material lives outside the repository; nothing in the
# repository may point there (split so that this file does not match itself).
OUTSIDE = ("../" + "shared", "/work/" + "shared")


def outside_references(root):
    """Lines of any text file of the repository that point at the outside material."""
    problems = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if not d.startswith(".") and not d.startswith("build"))
        for name in sorted(files):
            path = os.path.join(folder, name)
            try:
                with open(path, encoding="utf-8") as f:
                    lines = f.read().split("\n")
            except (UnicodeDecodeError, OSError):
                continue
            for number, line in enumerate(lines, start=1):
                if any(o in line for o in OUTSIDE):
                    problems.append(f"{os.path.relpath(path, root)}:{number}: points outside the "
                                    f"repository ('{line.strip()[:80]}')")
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bin", required=True, help="folder of the built quadtrack binary")
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--expect-mismatch", action="append", default=[])
    parser.add_argument("files", nargs="*")
    args = parser.parse_args()

    root = os.path.abspath(args.root)
    binary_dir = os.path.abspath(args.bin)
    files = [os.path.abspath(f) for f in args.files] or pages(root)
    blocks = [b for f in files for b in extract_blocks(f, root)]
    link_problems = [p for f in files for p in check_links(f, root)]
    if not args.files:
        link_problems += outside_references(root)
    available = registered_commands(binary_dir)
    env = dict(os.environ)
    env["PATH"] = binary_dir + os.pathsep + env.get("PATH", "")
    env.pop("RC_PARAMS", None)

    runnable = []
    for block in blocks:
        missing = [m for m in (missing_command(c.text, available) for c in block.commands) if m]
        if missing:
            print(f"skipped {block.page}:{block.line}: this build has no '{missing[0]}' command")
        else:
            runnable.append(block)

    failures = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for result in pool.map(lambda b: run_block(b, root, env), runnable):
            failures.extend(result)
    failures = link_problems + failures
    report = "".join(f + ("\n" if not f.endswith("\n") else "") for f in failures)
    commands = sum(len(b.commands) for b in runnable)

    if args.expect_mismatch:
        sys.stdout.write(report)
        missing = [t for t in args.expect_mismatch if t not in report]
        if not failures:
            print("expected a stale example to fail, but every example matched", file=sys.stderr)
            return 1
        if missing:
            for t in missing:
                print(f"expected the report to contain '{t}'", file=sys.stderr)
            return 1
        print(f"the stale examples were caught ({len(failures)} failures)")
        return 0
    if failures:
        sys.stderr.write(report)
        print(f"{len(link_problems)} broken links; {len(failures) - len(link_problems)} of "
              f"{len(runnable)} example blocks do not match their page", file=sys.stderr)
        return 1
    print(f"{commands} commands in {len(runnable)} example blocks of {len(files)} pages match; "
          f"their links resolve")
    return 0


if __name__ == "__main__":
    sys.exit(main())
