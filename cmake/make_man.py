#!/usr/bin/python3
"""Writes a man page per quadtrack command from its --help, with help2man.

Walks the commands the built binary lists (`Subcommands:` of each --help), so
new commands and optional components get their page without a list to keep.

Usage: make_man.py QUADTRACK OUT_DIR [HELP2MAN]
"""

import os
import subprocess
import sys


def help_of(binary, words):
    return subprocess.run([binary, *words, "--help"], capture_output=True, text=True,
                          check=True).stdout


def commands(binary, words=()):
    """(words, description) of every command that has no subcommands."""
    text = help_of(binary, list(words))
    subs, in_list = [], False
    for line in text.splitlines():
        if line.startswith("Subcommands:"):
            in_list = True
        elif in_list and line.startswith("  ") and line.split():
            name, _, description = line.strip().partition(" ")
            subs.append((name, description.strip()))
        elif in_list and line.strip():
            in_list = False
    found = []
    for name, description in subs:
        inner = commands(binary, (*words, name))
        found.extend(inner if inner else [((*words, name), description)])
    return found


def main():
    binary, out_dir = os.path.abspath(sys.argv[1]), sys.argv[2]
    help2man = sys.argv[3] if len(sys.argv) > 3 else "help2man"
    os.makedirs(out_dir, exist_ok=True)
    version = subprocess.run([binary, "--version"], capture_output=True, text=True,
                             check=True).stdout.split()[-1]
    pages = [((), "ceiling camera to joint commands for a crab-gait quadruped")]
    pages += commands(binary)
    for words, description in pages:
        name = "-".join(("quadtrack", *words))
        program = " ".join([binary, *words])
        page = subprocess.run([help2man, "--no-info", f"--version-string={version}",
                               f"--name={description}", program],
                              capture_output=True, text=True, check=True).stdout
        page = page.replace(binary, "quadtrack")
        with open(os.path.join(out_dir, f"{name}.1"), "w", encoding="utf-8") as f:
            f.write(page)
    print(f"wrote {len(pages)} man pages to {out_dir}")


if __name__ == "__main__":
    main()
