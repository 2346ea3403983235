#!/usr/bin/python3
"""Checks that docs/architecture.md shows the layers of cmake/layers.json.

The page holds, between the lines `<!-- layers:begin -->` and
`<!-- layers:end -->`, a diagram and a table generated from cmake/layers.json
(as cmake/check_layers.py reads it). This check fails when they differ, so the page cannot go
stale when a layer or an edge is added.

Usage: check_docs_layers.py [ROOT]           check the page
       check_docs_layers.py [ROOT] --print   print the blocks to paste

A second block, between `<!-- components:begin -->` and `<!-- components:end -->`,
is the table of the package's components (what find_package(quadtrack
COMPONENTS ...) offers), from the same file.
"""

import importlib.util
import os
import sys

BEGIN = "<!-- layers:begin -->"
END = "<!-- layers:end -->"
COMPONENTS_BEGIN = "<!-- components:begin -->"
COMPONENTS_END = "<!-- components:end -->"


def load_layers(root):
    spec = importlib.util.spec_from_file_location("check_layers",
                                                  os.path.join(root, "cmake", "check_layers.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.LAYERS, module.FOLDERS


def components_block(root):
    """The table of the package's components (the installed library layers)."""
    spec = importlib.util.spec_from_file_location("check_layers",
                                                  os.path.join(root, "cmake", "check_layers.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    lines = [COMPONENTS_BEGIN, "",
             "| target | uses | packages it looks for | what |", "|---|---|---|---|"]
    for layer in module.GRAPH:
        if not layer.get("installed", True):
            continue
        packages = []
        for p in layer["packages"]:
            text = p["find"].replace(" NO_MODULE", "") if "find" in p else \
                p["pkg_config"].split()[1] + " (pkg-config)"
            packages.append(text + (f" (when `{p['if']}`)" if "if" in p else ""))
        lines.append(f"| `quadtrack::{layer['name']}` | {', '.join(layer['uses']) or '—'} | "
                     f"{', '.join(packages) or '—'} | {layer['what']} |")
    lines += ["", COMPONENTS_END]
    return "\n".join(lines)


def block(root):
    layers, folders = load_layers(root)
    lines = [BEGIN, "", "```mermaid", "graph BT"]
    for layer, (uses, _, _) in layers.items():
        if not uses:
            lines.append(f"  {layer}")
        for used in uses:
            lines.append(f"  {layer} --> {used}")
    lines += ["```", "",
              "| layer | folders | may use (layers) | third-party libraries | in its public headers |",
              "|---|---|---|---|---|"]
    for layer, (uses, external, public) in layers.items():
        where = ", ".join(f"`{f}`" if "*" in f else f"`{f}/`" for f in folders[layer])
        lines.append(f"| {layer} | {where} | {', '.join(uses) or '—'} | "
                     f"{', '.join(external) or '—'} | {', '.join(public) or '—'} |")
    lines += ["", END]
    return "\n".join(lines)


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    root = os.path.abspath(args[0]) if args else os.path.dirname(
        os.path.dirname(os.path.abspath(__file__)))
    blocks = [(BEGIN, END, block(root)),
              (COMPONENTS_BEGIN, COMPONENTS_END, components_block(root))]
    if "--print" in sys.argv:
        print("\n\n".join(b[2] for b in blocks))
        return 0
    page = os.path.join(root, "docs", "architecture.md")
    with open(page, encoding="utf-8") as f:
        text = f.read()
    for begin, end, expected in blocks:
        if begin not in text or end not in text:
            print(f"{page}: no '{begin}' ... '{end}' block", file=sys.stderr)
            return 1
        found = text[text.index(begin):text.index(end) + len(end)]
        if found != expected:
            print(f"{page}: the '{begin}' block differs from cmake/layers.json; replace it "
                  f"with its part of 'python3 cmake/check_docs_layers.py --print'",
                  file=sys.stderr)
            return 1
    print("docs/architecture.md shows the layers of cmake/layers.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
