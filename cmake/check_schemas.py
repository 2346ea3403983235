#!/usr/bin/python3
"""Validates real outputs and the example inputs against docs/schemas/.

Runs quadtrack commands with --json (small budgets), validates each stdout
object, and the JSON and YAML files the commands write, against the schema of
docs/schemas/ named in COMMANDS; validates every YAML file of examples/config/
and tests/data/ (the schema chosen by its top-level keys); checks that every
schema is a valid draft 2020-12 schema and is used at least once, and that every
command with --json has its output validated here; and, so that
a schema cannot be looser than the format, that every validated output fails
once an unknown key is added to it.

Commands of a component the binary was built without are skipped, and said so.
Needs Debian's python3-jsonschema and python3-yaml (run it with /usr/bin/python3).

Usage: check_schemas.py --bin DIR [--root ROOT]
       check_schemas.py --bin DIR --only NAME --schema NAME=FILE --expect-problem TEXT...
Exit 0 when everything validates, 1 with one line per problem. The second form
is the test of this check itself: it validates only what uses schema NAME,
with FILE in place of docs/schemas/NAME.schema.json (a schema gone stale), and
exits 0 exactly when there are problems and every TEXT is found among them.
"""

import argparse
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import jsonschema
import yaml

# The command discovery and scratch-folder rules are the docs checker's: one copy.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_docs_examples import missing_command, registered_commands, top_level_entries  # noqa: E402

# (command, schema of its stdout, {file it writes: schema}); run in order in
# one scratch folder, so later commands use the files of earlier ones.
COMMANDS = [
    ("quadtrack plan --scenario examples/config/paper_scenario.yaml --out p --json", "plan", {}),
    ("quadtrack plan --scenario tests/data/scenario_saddle.yaml --json", "plan", {}),
    ("quadtrack track --leg examples/config/paper_leg.yaml --json", "track", {}),
    ("quadtrack track --leg tests/data/verify/leg_euler.yaml --r 0.2 --json", "track", {}),
    # The short walk: a run with a walk has the keys of the paper's (12 s of CPU); the
    # obstacles' keys come from the run on the image below, without a walk.
    ("quadtrack run --scenario examples/config/short_walk.yaml --no-figures --out r --json", "run",
     {"r/summary.json": "run"}),
    ("quadtrack run --scenario examples/config/short_walk.yaml --no-walk --no-figures --out rn --json",
     "run", {"rn/summary.json": "run"}),
    ("quadtrack render --scenario examples/config/paper_scenario.yaml"
     " --camera examples/config/ceiling_camera.yaml --out arena.png --noise 2 --seed 1", None, {}),
    ("quadtrack render --engine mujoco --scenario examples/config/paper_scenario.yaml"
     " --camera examples/config/ceiling_camera.yaml --out lit.png --truth lit.json", None,
     {"lit.json": "render-truth"}),
    ("quadtrack detect --image arena.png --camera examples/config/ceiling_camera.yaml --json",
     "detect", {}),
    ("quadtrack detect --image arena.png --palette examples/config/palette.yaml --json", "detect", {}),
    ("quadtrack run --image arena.png --camera examples/config/ceiling_camera.yaml --no-walk"
     " --no-figures --out ri --json", "run",
     {"ri/summary.json": "run", "ri/detections.json": "detect",
      "ri/detected_scenario.yaml": "scenario"}),
    ("quadtrack calibrate camera --image tests/data/vision/left01.jpg --square 0.025 --json",
     "calibrate-camera", {}),
    ("quadtrack calibrate camera --image tests/data/vision/left01.jpg --square 0.025 --distortion"
     " --out camera.yaml --json", "calibrate-camera", {"camera.yaml": "camera"}),
    ("quadtrack calibrate camera --images tests/data/vision/left01.jpg tests/data/vision/left02.jpg"
     " tests/data/vision/left03.jpg --square 0.025 --out camera3.yaml --json", "calibrate-camera",
     {"camera3.yaml": "camera"}),
    ("quadtrack reach --leg examples/config/paper_leg.yaml --directions 8 --out reach --no-figures"
     " --json", "reach", {"reach/reach.json": "reach"}),
    ("quadtrack reach --robot examples/config/robot.yaml --directions 4 --json", "reach", {}),
    ("quadtrack walk --scenario examples/config/short_walk.yaml --no-figures --out wk --json",
     "walk", {}),
    ("quadtrack walk --scenario examples/config/short_walk.yaml --robot examples/config/robot_physics.yaml"
     " --camera examples/config/ceiling_camera.yaml --closed-loop --noise 2 --seed 1 --no-figures"
     " --out wl --json", "walk", {}),
    # Two processes: "A > FILE & B" runs A in the background (its stdout to FILE,
    # validated as a file) while B runs; both must exit 0.
    ("quadtrack sim --scenario examples/config/short_walk.yaml --camera examples/config/ceiling_camera.yaml"
     " --robot examples/config/robot_physics.yaml --bind ipc://sim.ipc --lockstep --noise 0 --frame-rate 10"
     " --renderer synthetic"
     " --json > sim.json & quadtrack serve --connect ipc://sim.ipc --camera examples/config/ceiling_camera.yaml"
     " --robot examples/config/robot_physics.yaml --log lg --json", "serve", {"sim.json": "sim"}),
    ("quadtrack replay lg --camera examples/config/ceiling_camera.yaml --robot examples/config/robot_physics.yaml"
     " --commands replayed.csv --json", "serve", {}),
    ("quadtrack bench planners --scenarios tests/data/scenario_saddle.yaml --json",
     "bench-planners", {}),
    ("quadtrack export mjcf --robot examples/config/robot_physics.yaml --out robot.xml --json",
     "export-mjcf", {}),
    ("quadtrack reach --leg examples/config/paper_leg.yaml --point 0.1,0,0 --json", "reach-point",
     {}),
    ("quadtrack reach --leg examples/config/paper_leg.yaml --point 0.06,0.01,0.05 --json",
     "reach-point", {}),
    ("quadtrack reach --leg examples/config/paper_leg.yaml --check steps20.csv --json",
     "reach-check", {}),
    ("quadtrack verify lyapunov --leg examples/config/paper_leg.yaml --samples 2000 --starts 4"
     " --json", "verify-lyapunov", {}),
    ("quadtrack verify lyapunov --leg examples/config/paper_leg.yaml --samples 2000 --starts 4"
     " --exclude-clamped --sigma-min 0.01 --find-max-dt --json", "verify-lyapunov", {}),
    ("quadtrack verify lyapunov --leg tests/data/verify/leg_patch.yaml --certify --sigma-min 0.01"
     " --exclude-clamped --margin 0.009 --certificate patch.cert --json", "verify-certify", {}),
    ("quadtrack verify lyapunov --leg tests/data/verify/leg_patch_euler.yaml --certify --dt 0.5 --sigma-min 0.01 --exclude-clamped"
     " --json", "verify-certify", {}),
    ("quadtrack verify lyapunov --leg tests/data/verify/leg_patch.yaml --certify --margin 0.0099"
     " --max-boxes 50 --json", "verify-certify", {}),
    ("quadtrack verify lyapunov --leg tests/data/verify/leg_patch.yaml --certify --sigma-min 0.01"
     " --exclude-clamped --find-max-dt --max-boxes 4000 --samples 2000 --starts 4 --json",
     "verify-certify", {}),
    ("quadtrack verify check-certificate --leg tests/data/verify/leg_patch.yaml"
     " --certificate patch.cert --json", "verify-check-certificate", {}),
    ("quadtrack verify descent --scenario examples/config/paper_scenario.yaml --json",
     "verify-descent", {}),
    ("quadtrack simulate measurements --leg examples/config/leg_as_built.yaml --outliers 0.05"
     " --seed 4 --out t.csv --json", "simulate-measurements", {}),
    ("quadtrack calibrate leg --measurements t.csv --init tests/data/leg_ok.yaml --out cal.yaml"
     " --json", "calibrate-leg", {"cal.yaml": "leg"}),
    ("quadtrack scenarios generate --count 6 --seed 1 --out w --json", "scenarios-generate",
     {"w/world_0000.yaml": "scenario", "w/world_0005.yaml": "scenario"}),
    ("quadtrack tune planner --scenarios w --min-clearance 0.1 --max-evals 20 --out tuned.yaml"
     " --json", "tune-planner", {"tuned.yaml": "planner"}),
    ("quadtrack tune gait --scenarios w/world_0000.yaml w/world_0001.yaml --walk-steps 2 --max-evals 3 --robot examples/config/robot.yaml"
     " --out tuned_robot.yaml --json", "tune-gait", {"tuned_robot.yaml": "robot"}),
    ("quadtrack tune controller --leg tests/data/leg_ok.yaml --max-joint-speed 3 --max-evals 10"
     " --directions 2 --out tuned_leg.yaml --json", "tune-controller", {"tuned_leg.yaml": "leg"}),
]

# Example inputs: schema by the file's top-level keys.
INPUT_FOLDERS = ["examples/config", "tests/data"]
EXCLUDED = ["tests/data/layers"]


def input_schema(document):
    keys = set(document) if isinstance(document, dict) else set()
    if "start" in keys:
        return "scenario"
    if "hips" in keys:
        return "robot"
    if "leg" in keys:
        return "leg"
    if "camera" in keys:
        return "camera"
    if "palette" in keys:
        return "palette"
    if keys == {"planner"}:
        return "planner"
    return None


class Loader(yaml.SafeLoader):
    """YAML 1.2 numbers: yaml-cpp reads 1e-3 as a number, YAML 1.1 as a string."""


Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$|^[-+]?\.(inf|Inf|INF)$|"
               r"^\.(nan|NaN|NAN)$"),
    list("-+0123456789."))


def load_yaml(path):
    with open(path, encoding="utf-8") as f:
        return yaml.load(f, Loader=Loader)


class Schemas:
    def __init__(self, folder):
        self.folder = folder
        self.schemas = {}
        self.used = set()
        for path in sorted(glob.glob(os.path.join(folder, "*.schema.json"))):
            name = os.path.basename(path)[:-len(".schema.json")]
            with open(path, encoding="utf-8") as f:
                self.schemas[name] = json.load(f)
        self.store = {f"file://{os.path.join(folder, n)}.schema.json": s
                      for n, s in self.schemas.items()}

    def check_all(self):
        problems = []
        for name, schema in self.schemas.items():
            try:
                jsonschema.Draft202012Validator.check_schema(schema)
            except jsonschema.SchemaError as e:
                problems.append(f"docs/schemas/{name}.schema.json: not a valid schema: {e.message}")
        return problems

    def errors(self, name, document):
        if name not in self.schemas:
            return [f"no schema docs/schemas/{name}.schema.json"]
        self.used.add(name)
        base = f"file://{os.path.join(self.folder, name)}.schema.json"
        resolver = jsonschema.RefResolver(base, self.schemas[name], store=self.store)
        validator = jsonschema.Draft202012Validator(self.schemas[name], resolver=resolver)
        return [f"{'/'.join(str(p) for p in e.absolute_path) or '(top)'}: {e.message}"
                for e in sorted(validator.iter_errors(document), key=lambda e: list(e.path))]


# Values an output must not use for "none": a field that is -1 (an index, a
# count, a margin of -1.0), and magnitudes of 1e9 or more anywhere (1e9, 1e308,
# DBL_MAX); a value that does not exist is null. An element of an array that
# is -1 is a coordinate (a box corner, a direction), not a sentinel.
SENTINEL_MAGNITUDE = 1e9


def sentinels(document, where="$", in_array=False):
    """(path, value) of every number in `document` that reads as a sentinel."""
    if isinstance(document, dict):
        for key, value in document.items():
            yield from sentinels(value, f"{where}.{key}")
    elif isinstance(document, list):
        for i, value in enumerate(document):
            yield from sentinels(value, f"{where}[{i}]", in_array=True)
    elif isinstance(document, (int, float)) and not isinstance(document, bool):
        if (document == -1 and not in_array) or abs(document) >= SENTINEL_MAGNITUDE:
            yield where, document


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bin", required=True)
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    parser.add_argument("--only", help="validate only what uses this schema")
    parser.add_argument("--schema", action="append", default=[], help="NAME=FILE replacing a schema")
    parser.add_argument("--expect-problem", action="append", default=[])
    args = parser.parse_args()
    root = os.path.abspath(args.root)
    binary_dir = os.path.abspath(args.bin)
    schemas = Schemas(os.path.join(root, "docs", "schemas"))
    for override in args.schema:
        name, _, path = override.partition("=")
        with open(path, encoding="utf-8") as f:
            schemas.schemas[name] = json.load(f)
        schemas.store[f"file://{os.path.join(schemas.folder, name)}.schema.json"] = \
            schemas.schemas[name]
    problems = schemas.check_all()
    checked = 0

    def validate(what, name, document, strict=True, output=True):
        nonlocal checked
        checked += 1
        if output:
            for where, value in sentinels(document):
                problems.append(f"{what}: {where} = {value!r} looks like a sentinel (write null and "
                                f"say why beside it)")
        for error in schemas.errors(name, document):
            problems.append(f"{what}: against {name}.schema.json: {error}")
        if strict and isinstance(document, dict):
            widened = dict(document, unknown_key_of_the_check=0)
            if not schemas.errors(name, widened):
                problems.append(f"{what}: {name}.schema.json accepts an unknown key")

    # The example inputs.
    for folder in INPUT_FOLDERS if not args.only else []:
        for path in sorted(glob.glob(os.path.join(root, folder, "**", "*.yaml"), recursive=True)):
            rel = os.path.relpath(path, root)
            if any(rel.startswith(e + "/") for e in EXCLUDED):
                continue
            document = load_yaml(path)
            name = input_schema(document)
            if name is None:
                problems.append(f"{rel}: no schema for a YAML file with keys {sorted(document)}")
                continue
            validate(rel, name, document, output=False)

    # Real outputs.
    available = registered_commands(binary_dir)
    env = dict(os.environ)
    env["PATH"] = binary_dir + os.pathsep + env.get("PATH", "")
    scratch = tempfile.mkdtemp(prefix="quadtrack-schemas-")
    try:
        for entry in top_level_entries(root):
            os.symlink(os.path.join(root, entry), os.path.join(scratch, entry))
        skipped = set()
        for command, name, files in COMMANDS:
            if args.only and args.only != name and args.only not in files.values():
                continue
            missing = missing_command(command, available)
            if missing:
                skipped.add(missing)
                continue
            if "steps20.csv" in command:
                with open(os.path.join(scratch, "p", "steps.csv"), encoding="utf-8") as f:
                    head = f.readlines()[:21]
                with open(os.path.join(scratch, "steps20.csv"), "w", encoding="utf-8") as f:
                    f.writelines(head)
            background = None
            if " & " in command:
                first, command = command.split(" & ", 1)
                first_command, first_out = first.split(" > ")
                with open(os.path.join(scratch, first_out.strip()), "w", encoding="utf-8") as out:
                    background = subprocess.Popen(first_command.split(), cwd=scratch, env=env, stdout=out,
                                                  stderr=subprocess.PIPE, text=True)
            done = subprocess.run(command.split(), cwd=scratch, env=env, capture_output=True,
                                  text=True, timeout=300)
            if background is not None:
                _, first_err = background.communicate(timeout=300)
                if background.returncode != 0:
                    problems.append(f"'{first_command}' exited {background.returncode}: {first_err.strip()}")
                    continue
            if done.returncode != 0:
                problems.append(f"'{command}' exited {done.returncode}: {done.stderr.strip()}")
                continue
            if name is not None:
                try:
                    document = json.loads(done.stdout)
                except json.JSONDecodeError as e:
                    problems.append(f"'{command}': stdout is not one JSON object: {e}")
                    continue
                validate(f"'{command}'", name, document)
            for file, file_schema in files.items():
                path = os.path.join(scratch, file)
                if not os.path.isfile(path):
                    problems.append(f"'{command}' did not write {file}")
                    continue
                if file.endswith(".json"):
                    with open(path, encoding="utf-8") as f:
                        document = json.load(f)
                else:
                    document = load_yaml(path)
                validate(f"{file} of '{command}'", file_schema, document)
            print(f"ok {command}", flush=True)
        for missing in sorted(skipped):
            print(f"skipped the '{missing}' commands: this build has no '{missing}' command")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

    # Every command that prints --json has its output validated here.
    for path in sorted(available) if not args.only else []:
        if any(len(p) > len(path) and p[:len(path)] == path for p in available):
            continue  # a group
        usage = subprocess.run([os.path.join(binary_dir, "quadtrack"), *path, "--help"],
                               capture_output=True, text=True).stdout
        if "--json" not in usage:
            continue
        if not any(part.split()[1:1 + len(path)] == list(path) and "--json" in part.split()
                   for c, _, _ in COMMANDS for part in c.split(" & ")):
            problems.append(f"'quadtrack {' '.join(path)}' has --json but no schema: add one to "
                            f"docs/schemas/ and its command to COMMANDS in cmake/check_schemas.py")
    if args.expect_problem:
        sys.stdout.write("".join(p + "\n" for p in problems))
        missing = [t for t in args.expect_problem if not any(t in p for p in problems)]
        for t in missing:
            print(f"expected a problem containing '{t}'", file=sys.stderr)
        if not problems:
            print("expected the stale schema to fail, but everything validated", file=sys.stderr)
        return 1 if missing or not problems else 0
    if not skipped and not args.only:
        for name in sorted(set(schemas.schemas) - schemas.used):
            problems.append(f"docs/schemas/{name}.schema.json validates nothing: add its command "
                            f"or file to cmake/check_schemas.py")
    if problems:
        print("\n".join(problems), file=sys.stderr)
        return 1
    print(f"{checked} documents validate against {len(schemas.used)} schemas of docs/schemas/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
