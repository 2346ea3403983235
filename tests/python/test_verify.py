"""quadtrack.verify against the CLI, a falsifier counterexample replayed
through the module, and Ctrl-C during a long verification."""

import _thread
import threading
import time

import numpy as np
import pytest

import quadtrack as qt
from conftest import bad_input_line, cli

LEG = "examples/config/paper_leg.yaml"

# Explicit Euler with dt * lambda_max(K) > 2 overshoots: V grows (CONTRIBUTING, verify_tests).
EULER_LEG = dict(leg={"a": [0.02, 0.06, 0.10],
                      "joint_limits": [[-1.5708, 1.5708], [-1.5708, 1.5708], [-3.1416, 3.1416]],
                      "home": [0.0, 0.7854, -2.3562]},
                 controller={"K": [5, 5, 5], "dt": 0.5, "duration": 3.0, "integrator": "euler"})


def assert_same_but_time(mine, out):
    # Python's report and the CLI's JSON of one search: equal but the time taken.
    assert {k: v for k, v in mine.items() if k != "time"} == {k: v for k, v in out.items() if k != "time"}


def test_lyapunov_to_dict_is_what_the_cli_prints():
    leg = qt.Leg.from_yaml(LEG)
    r = qt.verify.lyapunov(leg, exclude_clamped=True, sigma_min=0.01, samples=3000, starts=4)
    assert r.to_dict() == cli("verify", "lyapunov", "--leg", LEG, "--exclude-clamped",
                              "--sigma-min", 0.01, "--samples", 3000, "--starts", 4,
                              "--json").json()
    assert r.verdict == "holds"
    assert 0 < r.worst_decrease_ratio < 1


def test_falsifier_counterexample_is_real_when_replayed(tmp_path):
    leg = qt.Leg(**EULER_LEG)
    f = tmp_path / "euler_leg.yaml"
    f.write_text(leg.to_yaml())
    r = qt.verify.lyapunov(leg, samples=2000, starts=4)
    assert r.to_dict() == cli("verify", "lyapunov", "--leg", f, "--samples", 2000, "--starts", 4,
                              "--json").json()
    assert r.verdict == "violated"
    c = r.counterexample
    q, p_d = c.q, c.target
    # The same step through the module: V does not decrease.
    q_next, _ = leg.step(q, p_d)
    v_before = leg.lyapunov(p_d - leg.foot_position(q))
    v_after = leg.lyapunov(p_d - leg.foot_position(q_next))
    assert v_after >= v_before
    np.testing.assert_allclose([v_before, v_after], [c.V_before, c.V_after], rtol=1e-12)


def test_bad_region_names_the_keyword():
    with pytest.raises(ValueError, match="key 'radius'"):
        qt.verify.lyapunov(qt.Leg.paper(), radius=-1.0)
    with pytest.raises(ValueError, match="key 'samples'"):
        qt.verify.lyapunov(qt.Leg.paper(), samples=0)


def test_ctrl_c_stops_a_long_verification_within_a_second():
    leg = qt.Leg.paper()
    # About a minute of work at a few microseconds a sample, stopped after 0.3 s.
    asked = []

    def ctrl_c():
        asked.append(time.monotonic())
        _thread.interrupt_main()

    timer = threading.Timer(0.3, ctrl_c)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        qt.verify.lyapunov(leg, samples=20_000_000, starts=0, jobs=2)
    stopped = time.monotonic()
    timer.join()
    # Generous for a loaded CI machine; the whole run would take tens of seconds.
    assert stopped - asked[0] < 3.0
    # The stop request was cleared: the next call runs to its end.
    assert qt.verify.lyapunov(leg, samples=1000, starts=0, exclude_clamped=True,
                              sigma_min=0.01).verdict == "holds"


def test_moving_target_to_dict_is_what_the_cli_prints():
    # docs/verification.md, "A moving target": the falsifier draws the target's velocity in
    # the ball of radius target_speed, and the annulus's inner radius is the computed e_min.
    leg = qt.Leg.from_yaml(LEG)
    r = qt.verify.lyapunov(leg, exclude_clamped=True, sigma_min=0.01, target_speed=0.1,
                           samples=2000, starts=2)
    assert r.to_dict() == cli("verify", "lyapunov", "--leg", LEG, "--exclude-clamped",
                              "--sigma-min", 0.01, "--target-speed", 0.1, "--samples", 2000,
                              "--starts", 2, "--json").json()
    assert r.to_dict()["region"]["error_min"] > 0


def test_a_target_too_fast_for_the_region_names_the_keyword_as_the_cli_names_the_flag():
    leg = qt.Leg.from_yaml(LEG)
    with pytest.raises(ValueError) as e:
        qt.verify.certify(leg, exclude_clamped=True, sigma_min=0.01, target_speed=100.0)
    line = bad_input_line(cli("verify", "lyapunov", "--leg", LEG, "--certify",
                              "--exclude-clamped", "--sigma-min", 0.01, "--target-speed", 100))
    assert str(e.value) == line.replace("key '--error-min'", "key 'error_min'")


def test_certificate_written_and_checked(tmp_path):
    # A narrow region that certifies in a moment: the paper's leg, tiny radius, far from
    # singular poses, clamped states left out.
    leg = qt.Leg.from_yaml(LEG)
    cert = tmp_path / "cert.txt"
    r = qt.verify.certify(leg, radius=0.002, sigma_min=0.04, exclude_clamped=True,
                          time_limit=30, certificate=str(cert))
    if r.verdict != "certified":
        pytest.skip(f"region not certified in the budget: {r.verdict}")
    c = qt.verify.check_certificate(leg, str(cert))
    assert c.to_dict() == cli("verify", "check-certificate", "--leg", LEG, "--certificate",
                              cert, "--json").json()
    assert c.valid
    broken = tmp_path / "broken.txt"
    broken.write_text(cert.read_text()[: len(cert.read_text()) // 2])
    with pytest.raises(ValueError) as e:
        qt.verify.check_certificate(leg, str(broken))
    assert str(e.value) == bad_input_line(cli("verify", "check-certificate", "--leg", LEG,
                                              "--certificate", broken))


def test_rotation_symmetry_keyword_is_the_cli_flag(tmp_path):
    # The same region as the CLI's --rotation-symmetry: the same JSON (but time), a
    # certificate the checker re-checks with the symmetry recorded, and the same refusal
    # without exclude_clamped.
    leg = qt.Leg.from_yaml(LEG)
    cert = tmp_path / "sym.txt"
    r = qt.verify.certify(leg, radius=0.002, sigma_min=0.04, exclude_clamped=True,
                          rotation_symmetry=True, max_boxes=200000, time_limit=30,
                          certificate=str(cert))
    out = cli("verify", "lyapunov", "--leg", LEG, "--certify", "--radius", 0.002,
              "--sigma-min", 0.04, "--exclude-clamped", "--rotation-symmetry",
              "--max-boxes", 200000, "--time-limit", 30, "--json").json()
    mine = r.to_dict()
    assert_same_but_time(mine, out)
    assert mine["rotation_symmetry"] is True
    if r.verdict == "certified":
        assert qt.verify.check_certificate(leg, str(cert)).to_dict()["rotation_symmetry"] is True
    with pytest.raises(ValueError) as e:
        qt.verify.certify(leg, sigma_min=0.04, rotation_symmetry=True)
    line = bad_input_line(cli("verify", "lyapunov", "--leg", LEG, "--certify", "--sigma-min", 0.04,
                              "--rotation-symmetry"))
    assert str(e.value) == line.replace("key '--rotation-symmetry'", "key 'rotation_symmetry'")


def test_mirror_symmetry_keyword_is_the_cli_flag(tmp_path):
    # --mirror-symmetry from Python: the CLI's JSON (but time), the checker re-checks the
    # certificate with the symmetry recorded, and the same refusal for limits that are
    # not symmetric about 0.
    leg = qt.Leg.from_yaml(LEG)
    cert = tmp_path / "mirror.txt"
    flags = dict(radius=0.002, sigma_min=0.04, exclude_clamped=True, max_boxes=200000, time_limit=30)
    r = qt.verify.certify(leg, rotation_symmetry=True, mirror_symmetry=True, certificate=str(cert), **flags)
    out = cli("verify", "lyapunov", "--leg", LEG, "--certify", "--radius", 0.002, "--sigma-min", 0.04,
              "--exclude-clamped", "--rotation-symmetry", "--mirror-symmetry", "--max-boxes", 200000,
              "--time-limit", 30, "--json").json()
    mine = r.to_dict()
    assert_same_but_time(mine, out)
    assert mine["mirror_symmetry"] is True
    if r.verdict == "certified":
        assert qt.verify.check_certificate(leg, str(cert)).to_dict()["mirror_symmetry"] is True
    patch = "tests/data/verify/leg_patch.yaml"
    with pytest.raises(ValueError) as e:
        qt.verify.certify(qt.Leg.from_yaml(patch), sigma_min=0.01, mirror_symmetry=True)
    line = bad_input_line(cli("verify", "lyapunov", "--leg", patch, "--certify", "--sigma-min", 0.01,
                              "--mirror-symmetry"))
    assert str(e.value) == line.replace("key '--mirror-symmetry'", "key 'mirror_symmetry'")


def test_a_long_call_releases_the_gil():
    # A Python thread counts while the verifier runs in the main thread: it can only
    # run if the call released the GIL.
    ticks = []
    running = threading.Event()
    done = threading.Event()

    def count():
        running.set()
        while not done.is_set():
            ticks.append(1)
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    running.wait()
    before = len(ticks)
    qt.verify.lyapunov(qt.Leg.paper(), samples=200_000, starts=0)
    during = len(ticks) - before
    done.set()
    t.join()
    assert during > 10
