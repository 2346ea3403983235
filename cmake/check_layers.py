#!/usr/bin/env python3
"""Checks that every include line of the libraries respects the layers.

The allowed dependencies are written once, in cmake/layers.json (CMake links
the targets from it, docs/architecture.md shows it as a diagram). A file belongs to the layer of the folder it sits in;
an include line names a quadtrack header by its path ("quadtrack/plan/x.hpp"
for a public header, "verify/ipopt_problems.hpp" for a private one, both paths
that exist in the tree) or a third-party header (<ceres/ceres.h>). The check
fails when a file includes

  * a header of a layer its layer may not use,
  * a third-party header its layer does not depend on (or that must stay out
    of its public headers, e.g. Ceres in include/quadtrack/vision/),
  * a private header from a public one,
  * a quoted path that names no file of the tree;

and when a layer may use another that none of its files includes (an edge
CMake would link and the package would declare for nothing).

Usage: check_layers.py [ROOT] [--expect-violation TEXT]...
ROOT defaults to the repository this file is in. Exit 0 when clean, 1 with one
line per violation. With --expect-violation (the test of the check itself, on
a tree with planted violations), exit 0 exactly when every TEXT is found in a
violation line.
"""

import fnmatch
import json
import os
import re
import sys

# The layers, written once in cmake/layers.json (CMake links the targets and
# writes the package's components from the same file).
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "layers.json"),
          encoding="utf-8") as _f:
    GRAPH = json.load(_f)["layers"]

# layer -> (layers it may use, third-party libraries it may use,
#           third-party libraries its public headers may use)
LAYERS = {l["name"]: (l["uses"], l["external"], l["public_external"]) for l in GRAPH}
FOLDERS = {l["name"]: l["folders"] for l in GRAPH}
# The core's concepts (src/<concept>/, include/quadtrack/<concept>/).
CORE = [f.split("/")[-1] for f in FOLDERS["core"]]

# Third-party headers by the first component of their include path.
EXTERNAL = {
    "Eigen": "eigen", "unsupported": "eigen",
    "yaml-cpp": "yaml", "nlohmann": "json", "CLI": "cli11",
    "opencv2": "opencv", "ceres": "ceres", "glog": "ceres",
    "nlopt.hpp": "nlopt", "nlopt.h": "nlopt",
    "coin-or": "ipopt", "coin": "ipopt", "IpTNLP.hpp": "ipopt", "IpIpoptApplication.hpp": "ipopt",
    "mujoco": "mujoco", "EGL": "opengl", "GL": "opengl", "mpi.h": "mpi", "boost": "boost",
    "pybind11": "pybind11", "Python.h": "pybind11",
    "sys": "posix", "unistd.h": "posix", "fcntl.h": "posix", "signal.h": "posix",
    "zmq.hpp": "zmq", "zmq_addon.hpp": "zmq", "google": "protobuf", "net_wire": "protobuf",
    "dirent.h": "posix", "errno.h": "posix", "poll.h": "posix", "spawn.h": "posix",
}


def _folder_key(folder):
    """(concept, file pattern) of a folders entry: "src/vision" -> ("vision", "*"),
    "tune" -> ("tune", "*"), "src/common/parallel.*" -> ("common", "parallel.*")."""
    parts = folder.split("/")
    if parts[0] == "src":
        parts = parts[1:]
    return parts[0], (parts[1] if len(parts) > 1 else "*")


# Most specific first: a file pattern inside a folder wins over the folder.
_KEYS = sorted(((_folder_key(f), name) for name, folders in FOLDERS.items() for f in folders),
               key=lambda k: k[0][1] == "*")


def layer_of(rel):
    """The layer of a file by its repository path, or None (tests, bench...)."""
    parts = rel.split("/")
    if parts[0] == "include" and len(parts) >= 4 and parts[1] == "quadtrack":
        concept = parts[2]
    elif parts[0] == "src" and len(parts) >= 3:
        concept = parts[1]
    elif len(parts) >= 2 and any(k[0] == parts[0] for (k, _) in _KEYS):
        concept = parts[0]
    else:
        return None
    for (folder, pattern), name in _KEYS:
        if folder == concept and fnmatch.fnmatch(parts[-1], pattern):
            return name
    return None


def is_public(rel):
    return rel.startswith("include/")


def resolve(root, including_rel, target):
    """The repository path of a quoted include, or None."""
    for base in ("include", ""):
        candidate = os.path.normpath(os.path.join(base, target))
        if os.path.isfile(os.path.join(root, candidate)):
            return candidate
    here = os.path.normpath(os.path.join(os.path.dirname(including_rel), target))
    if os.path.isfile(os.path.join(root, here)):
        return here
    return None


INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def check(root):
    violations = []
    used = {}  # layer -> the layers its files include
    tops = ["include", "src"] + sorted({f.split("/")[0] for fs in FOLDERS.values() for f in fs
                                        if not f.startswith("src/")})
    for top in tops:
        for dirpath, _, files in os.walk(os.path.join(root, top)):
            for name in sorted(files):
                if not name.endswith((".hpp", ".cpp", ".h", ".cc")):
                    continue
                rel = os.path.relpath(os.path.join(dirpath, name), root)
                layer = layer_of(rel)
                if layer is None:
                    continue
                uses, external, public_external = LAYERS[layer]
                used.setdefault(layer, set())
                with open(os.path.join(root, rel), encoding="utf-8") as f:
                    for number, line in enumerate(f, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        kind, target = m.groups()
                        where = f"{rel}:{number}: layer violation: "
                        if kind == '"':
                            found = resolve(root, rel, target)
                            if found is None:
                                violations.append(where + f'"{target}" names no file of the tree')
                                continue
                            other = layer_of(found)
                            used[layer].add(other)
                            if other is None:
                                violations.append(where + f"{layer} includes {found}, "
                                                  "which belongs to no library layer")
                            elif other != layer and other not in uses:
                                violations.append(where + f"{layer} may not use {other} "
                                                  f"(includes {found}; {layer} may use: "
                                                  f"{', '.join(uses) or 'no other layer'})")
                            elif is_public(rel) and not is_public(found):
                                violations.append(where + f"public header includes the private "
                                                  f"header {found}")
                            continue
                        first = target.split("/")[0]
                        lib = EXTERNAL.get(first)
                        if lib is None:
                            if first.startswith(("ceres", "opencv")):
                                lib = first[:5]
                            elif first.endswith(".h") and first not in ("assert.h",):
                                lib = "posix"
                            else:
                                continue  # the C++ standard library
                        allowed = public_external if is_public(rel) else external
                        if lib not in allowed:
                            what = "its public headers" if lib in external else layer
                            violations.append(where + f"{what} may not include <{target}> "
                                              f"({lib}; allowed: {', '.join(allowed) or 'none'})")
    # An edge no file needs is a link CMake makes and a dependency the package
    # declares for nothing: drop it (only for layers that have files in the tree).
    for layer, seen in used.items():
        for other in LAYERS[layer][0]:
            if other not in seen:
                violations.append(f"cmake/layers.json: layer {layer}: unused edge: {layer} may use "
                                  f"{other}, but no file of {layer} includes a header of {other}")
    return violations


def main():
    args = sys.argv[1:]
    expected = []
    while "--expect-violation" in args:
        i = args.index("--expect-violation")
        expected.append(args[i + 1])
        del args[i:i + 2]
    root = args[0] if args else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    violations = check(root)
    for v in violations:
        print(v)
    if expected:
        missed = [e for e in expected if not any(e in v for v in violations)]
        for e in missed:
            print(f"planted violation not caught: {e}")
        return 1 if missed else 0
    if violations:
        print(f"{len(violations)} layer violation(s); the layers are in cmake/layers.json "
              "(docs/architecture.md#layers)")
        return 1
    print("layers: every include line respects the layers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
