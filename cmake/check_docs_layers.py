#!/usr/bin/python3
"""Checks that docs/architecture.md shows the layers that cmake/check_layers.py enforces.

The page holds, between the lines `<!-- layers:begin -->` and
`<!-- layers:end -->`, a diagram and a table generated from the LAYERS table
of check_layers.py. This check fails when they differ, so the page cannot go
stale when a layer or an edge is added.

Usage: check_docs_layers.py [ROOT]           check the page
       check_docs_layers.py [ROOT] --print   print the block to paste
"""

import importlib.util
import os
import sys

BEGIN = "<!-- layers:begin -->"
END = "<!-- layers:end -->"


def load_layers(root):
    spec = importlib.util.spec_from_file_location("check_layers",
                                                  os.path.join(root, "cmake", "check_layers.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.LAYERS, module.CORE


def block(root):
    layers, core = load_layers(root)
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
        if layer == "core":
            folders = ", ".join(f"`src/{c}/`" for c in core)
        elif layer == "parallel":
            folders = "`src/common/parallel.*`"
        elif layer in ("tune", "verify", "python"):
            folders = f"`{layer}/`"
        else:
            folders = f"`src/{layer}/`"
        lines.append(f"| {layer} | {folders} | {', '.join(uses) or '—'} | "
                     f"{', '.join(external) or '—'} | {', '.join(public) or '—'} |")
    lines += ["", END]
    return "\n".join(lines)


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    root = os.path.abspath(args[0]) if args else os.path.dirname(
        os.path.dirname(os.path.abspath(__file__)))
    expected = block(root)
    if "--print" in sys.argv:
        print(expected)
        return 0
    page = os.path.join(root, "docs", "architecture.md")
    with open(page, encoding="utf-8") as f:
        text = f.read()
    if BEGIN not in text or END not in text:
        print(f"{page}: no '{BEGIN}' ... '{END}' block", file=sys.stderr)
        return 1
    found = text[text.index(BEGIN):text.index(END) + len(END)]
    if found != expected:
        print(f"{page}: the layers block differs from cmake/check_layers.py's LAYERS; "
              f"replace it with the output of 'python3 cmake/check_docs_layers.py --print'",
              file=sys.stderr)
        return 1
    print("docs/architecture.md shows the layers of cmake/check_layers.py")
    return 0


if __name__ == "__main__":
    sys.exit(main())
