"""Ctrl-C inside the long calls that are not built on parallelFor (docs/python.md,
"Long calls and Ctrl-C"): a real SIGINT sent to a Python process in the middle of
walk, physics.walk, verify.reach and verify.check_certificate raises
KeyboardInterrupt at the library's next stop point, long before the call would
have ended, and the stop request is cleared for the next call."""

import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time

import pytest

import quadtrack as qt

# Each call below takes well over ten times this long uninterrupted on this
# machine; a stop point is a control tick, one direction's solve or a
# certificate line (milliseconds), the module polls for signals every 50 ms.
# Generous for a loaded CI machine.
STOPPED_WITHIN_S = 3.0
# The signal comes this long after the call began (so it is inside the call).
SIGNAL_AFTER_S = 0.5

CHILD = textwrap.dedent("""
    import sys, time
    import quadtrack as qt
    exec(sys.argv[1])                        # defines setup() -> the long call, and short()
    call = setup()
    print("calling", flush=True)
    t0 = time.monotonic()
    try:
        call()
        print("finished", time.monotonic() - t0, flush=True)
    except KeyboardInterrupt:
        print("interrupted", time.monotonic() - t0, flush=True)
    short()                                  # the stop request was cleared
    print("after ok", flush=True)
""")

# A walk of about 28 m of 2 cm crab steps (the paper's 11 m take seconds).
WALK = """
far = qt.Scenario(start=[0, 0], goal=[20, 20], obstacles=[],
                  planner={"eta": 0.1, "zeta": 1.0, "q_star": 1.5, "d_goal_star": 10.0,
                           "alpha": 0.01, "epsilon": 1.0e-3, "max_iterations": 200000,
                           "goal_tolerance": 0.01, "max_step": 0.05},
                  steps={"r": 0.02})
short_walk = qt.Scenario.from_yaml("examples/config/short_walk.yaml")
def setup():
    return lambda: qt.walk(far)
def short():
    assert qt.walk(short_walk).reached
"""

# physics.walk walks kinematically first (about 5x faster than under MuJoCo):
# 7 m, so that the signal, PHYSICS_SIGNAL_AFTER_S into the call, comes while
# MuJoCo replays it, and long before the call would end: uninterrupted it took
# 3.5 s kinematically and 18.4 s in all on an idle machine here (4 m took 9.6 s,
# and then the signal came after the call, in short()).
PHYSICS_WALK = WALK.replace("qt.walk(", "qt.physics.walk(").replace("goal=[20, 20]", "goal=[5.0, 5.0]")
PHYSICS_SIGNAL_AFTER_S = 10.0

# 20000 directions of Ipopt solves (72 take a fraction of a second).
REACH = """
leg = qt.Leg.paper()
def setup():
    return lambda: qt.verify.reach(leg, directions=20000)
def short():
    assert len(qt.verify.reach(leg, directions=8).envelope) == 8
"""

# A certificate of many leaves: the patch of tests/data/verify/leg_patch.yaml
# certifies in 77 leaves (a fraction of a second); each proved leaf split 12
# times more in the joint and face coordinates (0-4, in turn; their sub-boxes
# are proved with the leaf's bound, while halving rho twice can leave a
# sub-box the enclosure does not prove) gives 315 392 leaves, which check in
# 24 s at load 12. Made in setup, before the timed call.
CERTIFICATE = """
import json, os, tempfile
leg = qt.Leg.from_yaml("tests/data/verify/leg_patch.yaml")
path = os.path.join(tempfile.mkdtemp(), "patch.cert")
def setup():
    r = qt.verify.certify(leg, radius=0.02, sigma_min=0.01, exclude_clamped=True, margin=0.009,
                          time_limit=60, certificate=path)
    assert r.verdict == "certified", r.verdict
    lines = open(path).read().splitlines()
    out, leaves = lines[:2], 0
    def full(leaf, depth, dim):
        nonlocal leaves
        if depth == 0:
            out.append(leaf)
            leaves += 1
            return
        out.append(f"s {dim}")
        full(leaf, depth - 1, (dim + 1) % 5)
        full(leaf, depth - 1, (dim + 1) % 5)
    for line in lines[2:]:
        if line.startswith("p "):
            full(line, 16, 0)  # the patch's 6 leaves at G = 0.009, each 2^16 leaves
        else:
            out.append(line)
            leaves += not line.startswith("s ")
    claim = json.loads(out[1])
    claim["leaves"] = leaves
    out[1] = json.dumps(claim)
    deep = path + ".deep"
    open(deep, "w").write("\\n".join(out) + "\\n")
    return lambda: qt.verify.check_certificate(leg, deep)
def short():
    assert qt.verify.check_certificate(leg, path).valid
"""


def interrupt(code, after_s):
    """Runs the child on `code`, sends SIGINT after_s into the call; the
    child's lines and the seconds from the signal to its answer."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    # stderr to a file: the child's stdout is read line by line below, and all
    # of it through the same buffered reader (communicate() reads the raw pipe,
    # and misses the lines readline() has already taken into its buffer when
    # the child wrote them together).
    with tempfile.TemporaryFile(mode="w+") as errors:
        child = subprocess.Popen([sys.executable, "-c", CHILD, code], stdout=subprocess.PIPE,
                                 stderr=errors, text=True, env=env)
        try:
            started = child.stdout.readline().strip()
            if started != "calling":
                child.wait(timeout=120)
                errors.seek(0)
                pytest.fail(f"the child did not start the call: {started!r}; {errors.read()}")
            time.sleep(after_s)
            sent = time.monotonic()
            child.send_signal(signal.SIGINT)
            answer = child.stdout.readline().split()
            answered = time.monotonic() - sent
            rest = child.stdout.read()
            child.wait(timeout=120)
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
        errors.seek(0)
        assert child.returncode == 0, errors.read()
    return answer, answered, rest.split("\n")


@pytest.mark.parametrize("name,code,after_s", [
    pytest.param("walk", WALK, SIGNAL_AFTER_S, id="walk"),
    pytest.param("physics.walk", PHYSICS_WALK, PHYSICS_SIGNAL_AFTER_S, id="physics.walk",
                 marks=pytest.mark.skipif(not qt.with_physics, reason="built without MuJoCo")),
    pytest.param("reach", REACH, SIGNAL_AFTER_S, id="reach"),
    pytest.param("check_certificate", CERTIFICATE, SIGNAL_AFTER_S, id="check_certificate"),
])
def test_sigint_inside_the_call_raises_keyboard_interrupt_promptly(name, code, after_s):
    answer, answered, rest = interrupt(code, after_s)
    assert answer[0] == "interrupted", (name, answer)
    assert float(answer[1]) >= after_s  # the signal came inside the call
    assert answered < STOPPED_WITHIN_S, (name, answered)
    assert rest[0] == "after ok"
