"""Shared by the module's tests: the CLI they compare against (QUADTRACK_BIN,
set by CTest) and a few inputs. Run from the repository root, so paths are
repository paths as in the docs."""

import json
import os
import subprocess

import pytest

QUADTRACK = os.environ.get("QUADTRACK_BIN", "build/quadtrack")


class Run:
    def __init__(self, p):
        self.code, self.out, self.err = p.returncode, p.stdout, p.stderr

    def json(self):
        assert self.code == 0, self.err
        return json.loads(self.out)


def cli(*args):
    """Runs `quadtrack ARGS...`; its exit code, stdout and stderr."""
    return Run(subprocess.run([QUADTRACK, *map(str, args)], capture_output=True, text=True,
                              timeout=120, check=False))


@pytest.fixture(scope="session")
def worlds(tmp_path_factory):
    """Six generated worlds (seed 4), as `tune planner` takes them."""
    d = tmp_path_factory.mktemp("worlds") / "w"
    r = cli("scenarios", "generate", "--count", 6, "--seed", 4, "--out", d)
    assert r.code == 0, r.err
    return d


def bad_input_line(run):
    """The one line a bad-input run printed, without the CLI's 'quadtrack: ' prefix."""
    assert run.code == 2, (run.code, run.err)
    lines = run.err.strip().splitlines()
    assert len(lines) == 1, run.err
    line = lines[0]
    return line[len("quadtrack: "):] if line.startswith("quadtrack: ") else line
