#!/usr/bin/python3
"""Counts the quoted literals of every YAML input key in the C++ sources, by what they are.

The keys are those of the input formats `quadtrack schema` knows (every
property name of their generated JSON Schemas; the outputs it also knows are
not input formats). Every occurrence of `"key"` in
the code (not the comments) of src/, include/, tune/, verify/ and python/src/
(*.cpp, *.hpp) is put in one of these kinds by the code around it:

  declaration  a field description's own literal: field("key", ...), pair(...),
               limits(...), group<S>(...), external(...), variant(...), or a
               named key constant (constexpr char kStartKey[] = "start") that
               a description uses
  yaml-read    a YAML node read by hand: child("key"), optionalChild, has,
               requireMap({...}), node["key"] on a YAML::Node
  error-key    a key named by hand in an error: ParamError("key", ...),
               require*("key", ...), InputError(file, "key", ...)
  json         a JSON output field: an output description's field("key", value)
               (a value, not a member pointer), object/list/maybe/embedded("key", ...),
               {"key", value}, j["key"], .at("key"),
               .value("key", ...), .contains("key") on a json value
  api          another contract's name of the same spelling: a CSV column
               (CsvWriter({...})), a Python keyword or attribute (py::arg,
               def_property_readonly, withKeys, and the keyword a python/src
               error names: requirePositive("r", r) of crab_steps(path, r)), a
               CLI subcommand, an enum's or a result's name (return "goal",
               x = "duration", a ? "b" : "c")
  other        none of these (--show KIND lists a kind's literals with file and line)

The YAML side is declaration + yaml-read + error-key: a field declared once
(docs/CONTRIBUTING.md, "Adding a configuration field") has its literal in its
description and nowhere else on that side. JSON output names are another
contract (the JSON Schemas of docs/schemas/) and are counted apart. A key
spelled as two fields' keys (a hip's `name` and a colour class's) has two
declarations, one per field: the check is that nothing on the YAML side is
written outside a description.

Usage: count_key_literals.py --bin DIR [--root ROOT] [--show KIND]... [KEY ...]
Prints one line per key (most YAML-side literals outside descriptions first),
then the totals. Exit 0.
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


def code_line(line):
    """The line without its // comment: a // outside string and character literals."""
    quote = None
    i = 0
    while i < len(line):
        c = line[i]
        if quote:
            if c == "\\":
                i += 1
            elif c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif line.startswith("//", i):
            return line[:i]
        i += 1
    return line


def code_of(text):
    """The text without its // comments (a key named in a comment is not a literal)."""
    return "\n".join(code_line(line) for line in text.split("\n"))


DECLARATION = re.compile(
    r'\b(?:field|pair|limits|group(?:<[^>]*>)?|external|variant)\(\s*$'
    r'|\bconstexpr\s+(?:const\s+)?char\s*(?:const\s*)?\*?\s*k\w*(?:\[\])?\s*=\s*$')
YAML_READ = re.compile(r'\.(?:child|optionalChild|has)\(\s*$|requireMap\(\s*\{[^}]*$')
ERROR_KEY = re.compile(r'\b(?:ParamError|require[A-Z]\w*)\(\s*$|\bInputError\([^,()]*,\s*$')
API = re.compile(r'CsvWriter\s*\w*\s*\(\s*\{[^}]*$|py::arg\(\s*$|def(?:_property)?_readonly\(\s*$'
                 r'|\.def\(\s*$|withKeys\(\{[^;]*$|rangeOf\(\s*$|add_subcommand\(\s*$'
                 r'|commandGroup\([^,]*,\s*$|\{\s*\w+::k\w+\s*,\s*$|\breturn\s*$|[^=!<>]=\s*$|[?:]\s*$'
                 r'|<<\s*$|"\s*$|\.unit\(\s*$')
JSON_PAIR = re.compile(r'\{\s*$')
CALL_AT = re.compile(r'\.(?:at|value|contains|find|count|erase)\(\s*$')
SUBSCRIPT = re.compile(r'(\w+)(?:\s*\[[^\]]*\])*\s*\[\s*$')


def variable_kind(name, text):
    """'yaml' or 'json' for a variable declared in the file as a YAML or JSON value."""
    if re.search(r'(?:YAML::Node|YamlNode)\s*&?\s*' + re.escape(name) + r'\b', text):
        return "yaml"
    if re.search(r'\bjson\s*&?\s*' + re.escape(name) + r'\b', text) or name in ("j", "json", "out",
                                                                                "summary", "s"):
        return "json"
    return None


# An output description's key (output_fields.hpp: field("key", value) with a
# value, not a member pointer; object, list, maybe, embedded): a JSON name.
OUTPUT_FIELD = re.compile(r'\b(?:outputs::)?field\(\s*$')
OUTPUT_GROUP = re.compile(r'\b(?:outputs::)?(?:object|list|maybe|embedded)\(\s*$')


def kind_of(before, after, text):
    """The kind of a literal from the code just before and after it."""
    if OUTPUT_FIELD.search(before) and not re.match(r'\s*,\s*&', after):
        return "json"
    if OUTPUT_GROUP.search(before):
        return "json"
    if DECLARATION.search(before):
        return "declaration"
    if YAML_READ.search(before):
        return "yaml-read"
    if ERROR_KEY.search(before):
        return "error-key"
    m = SUBSCRIPT.search(before)
    if m and re.match(r'\s*\]', after):
        return "yaml-read" if variable_kind(m.group(1), text) == "yaml" else "json"
    if JSON_PAIR.search(before) and re.match(r'\s*,', after):
        return "json"
    if CALL_AT.search(before):
        return "json"
    if API.search(before):
        return "api"
    return "other"


KINDS = ("declaration", "yaml-read", "error-key", "json", "api", "other")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bin", required=True)
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    parser.add_argument("--show", action="append", default=[], choices=KINDS,
                        help="list the literals of this kind with file and line (repeatable)")
    parser.add_argument("keys", nargs="*")
    args = parser.parse_args()
    binary = os.path.join(os.path.abspath(args.bin), "quadtrack")
    # `quadtrack schema` lists the JSON outputs too, and both have a table of
    # keys (`schema NAME --keys`): an input format's has a default column.
    names = [n for n in subprocess.run([binary, "schema"], capture_output=True, text=True, check=True).stdout.split()
             if subprocess.run([binary, "schema", n, "--keys"], capture_output=True, text=True,
                               check=True).stdout.startswith("| key | type | unit | default |")]
    keys = set(args.keys)
    if not keys:
        for name in names:
            text = subprocess.run([binary, "schema", name], capture_output=True, text=True, check=True).stdout
            keys_of(json.loads(text), keys)
    sources = []
    for folder in ("src", "include", "tune", "verify", os.path.join("python", "src")):
        for ext in ("cpp", "hpp"):
            sources += glob.glob(os.path.join(args.root, folder, "**", f"*.{ext}"), recursive=True)
    texts = {os.path.relpath(p, args.root): code_of(open(p, encoding="utf-8").read())
             for p in sorted(sources)}
    needle = re.compile(r'"(' + "|".join(re.escape(k) for k in sorted(keys, key=len, reverse=True)) + r')"')
    counts = {k: dict.fromkeys(KINDS, 0) for k in keys}
    shown = []
    for path, text in texts.items():
        for m in needle.finditer(text):
            kind = kind_of(text[max(0, m.start() - 300):m.start()], text[m.end():m.end() + 40], text)
            if kind == "error-key" and path.startswith(os.path.join("python", "src")):
                kind = "api"  # the module's messages name its functions' keywords
            counts[m.group(1)][kind] += 1
            if kind in args.show:
                number = text.count("\n", 0, m.start()) + 1
                shown.append(f"{kind} {path}:{number}: {text.split(chr(10))[number - 1].strip()}")
    yaml_side = ("declaration", "yaml-read", "error-key")
    rows = sorted(keys, key=lambda k: (-(counts[k]["yaml-read"] + counts[k]["error-key"]),
                                       -counts[k]["declaration"], k))
    print(f"{len(keys)} keys of {len(names)} input formats; quoted literals per key by kind "
          f"(YAML side: declaration, yaml-read, error-key; then json, api, other):")
    print("decl  read   err |  json   api other  key")
    for k in rows:
        c = counts[k]
        print(f"{c['declaration']:4d} {c['yaml-read']:5d} {c['error-key']:5d} | {c['json']:5d} "
              f"{c['api']:5d} {c['other']:5d}  {k}")
    total = {kind: sum(counts[k][kind] for k in keys) for kind in KINDS}
    outside = total["yaml-read"] + total["error-key"]
    only_declared = sum(1 for k in keys if counts[k]["yaml-read"] + counts[k]["error-key"] == 0
                        and counts[k]["declaration"] >= 1)
    once = sum(1 for k in keys if sum(counts[k][kind] for kind in yaml_side) == 1)
    print(f"YAML side: {sum(total[k] for k in yaml_side)} literals, {total['declaration']} in field "
          f"descriptions, {outside} outside them (YAML reads {total['yaml-read']}, error keys "
          f"{total['error-key']}); {only_declared} of {len(keys)} keys only in descriptions, "
          f"{once} of them in exactly one")
    print(f"Other contracts' names of the same spelling: JSON {total['json']}, CSV/Python/CLI/"
          f"enum names {total['api']}; other {total['other']}")
    if shown:
        print("\n".join(shown))
    return 0


if __name__ == "__main__":
    sys.exit(main())
