#!/usr/bin/python3
"""Uses every installed component of quadtrack alone, from another project.

For each component of an installed prefix (lib/cmake/quadtrack/quadtrack_<c>Targets.cmake),
this writes a small project that asks for that component only,
find_package(quadtrack REQUIRED COMPONENTS <c>), compiles a file including every
installed public header of the component (so a public header cannot need a
package the component does not declare), links the component's whole archive
(so every symbol it references must come from the packages and components that
find_package loaded) and runs the program. It fails when a step fails, and when
the project looked for a package (a `<Package>_DIR` in its cache) that neither
the component nor a component it uses declares in cmake/layers.json. Last, it
checks that asking for an unknown component fails with a message naming it.

Usage: check_consumers.py --prefix PREFIX --work DIR [--jobs N]
"""

import argparse
import concurrent.futures
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def load_layers():
    spec = importlib.util.spec_from_file_location("check_layers", os.path.join(HERE, "check_layers.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def package_name(package):
    """The name find_package knows a package by ("OpenCV 4 COMPONENTS core" -> OpenCV)."""
    return package["find"].split()[0] if "find" in package else "PkgConfig"


def closure(graph, name):
    uses = {l["name"]: l["uses"] for l in graph}
    seen, todo = set(), [name]
    while todo:
        c = todo.pop()
        if c not in seen:
            seen.add(c)
            todo.extend(uses[c])
    return seen


def run(cmd, cwd=None):
    p = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return p.returncode, p.stdout


def consumer(layers, prefix, work, component):
    start = time.monotonic()
    graph = layers.GRAPH
    include = os.path.join(prefix, "include")
    headers = []
    for dirpath, _, files in os.walk(os.path.join(include, "quadtrack")):
        for f in sorted(files):
            rel = os.path.relpath(os.path.join(dirpath, f), include)
            if layers.layer_of("include/" + rel) == component:
                headers.append(rel)
    src = os.path.join(work, component)
    shutil.rmtree(src, ignore_errors=True)
    os.makedirs(src)
    with open(os.path.join(src, "main.cpp"), "w", encoding="utf-8") as f:
        f.write("// Every installed public header of quadtrack::%s.\n" % component)
        f.writelines(f'#include "{h}"\n' for h in sorted(headers))
        f.write("int main() { return 0; }\n")
    with open(os.path.join(src, "CMakeLists.txt"), "w", encoding="utf-8") as f:
        f.write(f"""cmake_minimum_required(VERSION 3.24)
project(quadtrack_consumer_{component} LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(quadtrack 0.1 REQUIRED COMPONENTS {component})
add_executable(consumer main.cpp)
# The whole archive: every object of the component links, not only those main uses.
target_link_libraries(consumer PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,quadtrack::{component}>")
""")
    build = os.path.join(src, "build")
    steps = [
        ("configure", ["cmake", "-S", src, "-B", build, "-DCMAKE_BUILD_TYPE=Debug",
                       "-DCMAKE_CXX_FLAGS=-O0 -g0", f"-DCMAKE_PREFIX_PATH={prefix}"]),
        ("build", ["cmake", "--build", build, "-j1"]),
        ("run", [os.path.join(build, "consumer")]),
    ]
    for what, cmd in steps:
        rc, out = run(cmd)
        if rc:
            return False, f"consumer of quadtrack::{component}: {what} failed (exit {rc}):\n{out[-4000:]}"
    allowed = {package_name(p) for l in graph if l["name"] in closure(graph, component)
               for p in l["packages"]}
    declared = {package_name(p) for l in graph for p in l["packages"]}
    with open(os.path.join(build, "CMakeCache.txt"), encoding="utf-8") as f:
        found = {m.group(1) for m in re.finditer(r"^([A-Za-z0-9_-]+)_DIR:PATH=(?!.*NOTFOUND)",
                                                 f.read(), re.M)}
    extra = sorted((found & declared) - allowed)
    if extra:
        return False, (f"consumer of quadtrack::{component}: looked for {', '.join(extra)}, which "
                       f"neither {component} nor a component it uses declares (cmake/layers.json)")
    looked = sorted(found & declared)
    return True, (f"consumer of quadtrack::{component}: {len(headers)} public headers, whole archive "
                  f"linked, ran; config packages looked for: {', '.join(looked) or 'none'} "
                  f"({time.monotonic() - start:.0f} s)")


def unknown_component(prefix, work):
    src = os.path.join(work, "unknown")
    shutil.rmtree(src, ignore_errors=True)
    os.makedirs(src)
    with open(os.path.join(src, "CMakeLists.txt"), "w", encoding="utf-8") as f:
        f.write("cmake_minimum_required(VERSION 3.16)\nproject(unknown LANGUAGES NONE)\n"
                "find_package(quadtrack REQUIRED COMPONENTS core no_such_component)\n")
    rc, out = run(["cmake", "-S", src, "-B", os.path.join(src, "build"),
                   f"-DCMAKE_PREFIX_PATH={prefix}"])
    expected = "unknown quadtrack component 'no_such_component'"
    if rc == 0 or expected not in out:
        return False, f"find_package(quadtrack COMPONENTS no_such_component): expected a failure " \
                      f"saying \"{expected}\", got exit {rc}:\n{out[-2000:]}"
    return True, "find_package(quadtrack COMPONENTS no_such_component) fails naming it"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--prefix", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    prefix, work = os.path.abspath(args.prefix), os.path.abspath(args.work)
    layers = load_layers()
    cmake_dir = os.path.join(prefix, "lib", "cmake", "quadtrack")
    if not os.path.isdir(cmake_dir):
        cmake_dir = os.path.join(prefix, "lib64", "cmake", "quadtrack")
    installed = {m.group(1) for f in os.listdir(cmake_dir)
                 for m in [re.fullmatch(r"quadtrack_(\w+)Targets\.cmake", f)] if m}
    components = [l["name"] for l in layers.GRAPH if l["name"] in installed]
    unknown = sorted(installed - set(components))
    if unknown:
        print(f"{cmake_dir}: components {', '.join(unknown)} are not layers of cmake/layers.json")
        return 1
    os.makedirs(work, exist_ok=True)
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        results = list(pool.map(lambda c: consumer(layers, prefix, work, c), components))
    results.append(unknown_component(prefix, work))
    for _, line in results:
        print(line)
    failed = sum(1 for ok, _ in results if not ok)
    if failed:
        print(f"{failed} consumer check(s) failed")
        return 1
    print(f"every installed component ({', '.join(components)}) is usable alone from outside")
    return 0


if __name__ == "__main__":
    sys.exit(main())
