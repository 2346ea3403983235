"""quadtrack.tune against the CLI on the same worlds and measurements, the
progress callback, and a checkpointed job stopped by Ctrl-C and resumed."""

import _thread

import pytest

import quadtrack as qt
from conftest import cli

LEG = "examples/config/paper_leg.yaml"
SMALL = dict(min_clearance=0.1, max_evals=12, perturbed_copies=1, jobs=1)


def test_tune_planner_to_dict_is_what_the_cli_prints(worlds):
    seen = []
    r = qt.tune_planner([str(worlds)], progress=seen.append, **SMALL)
    assert r.to_dict() == cli("tune", "planner", "--scenarios", worlds, "--min-clearance", 0.1,
                              "--max-evals", 12, "--perturbed-copies", 1, "--json").json()
    assert [p["evaluations"] for p in seen] == list(range(1, r.evaluations + 1))
    assert r.planner.eta == r.params.eta


def test_ctrl_c_leaves_a_checkpoint_that_resumes_to_the_same_result(worlds, tmp_path):
    reference = qt.tune_planner([str(worlds)], **SMALL).to_dict()
    ckpt = tmp_path / "tune.ckpt"

    def ctrl_c_at_5(p):
        if p["evaluations"] == 5:
            _thread.interrupt_main()

    with pytest.raises(KeyboardInterrupt):
        qt.tune_planner([str(worlds)], checkpoint=str(ckpt), progress=ctrl_c_at_5, **SMALL)
    text = ckpt.read_text()
    assert text.endswith("\n")  # whole records only
    resumed = qt.tune_planner([str(worlds)], checkpoint=str(ckpt), **SMALL)
    assert resumed.replayed >= 5
    assert resumed.to_dict() == reference


def test_a_progress_callback_that_raises_stops_the_job(worlds):
    def fail(p):
        raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        qt.tune_planner([str(worlds)], progress=fail, **SMALL)


def test_calibrate_leg_to_dict_is_what_the_cli_prints(tmp_path):
    m = tmp_path / "m.csv"
    r = cli("simulate", "measurements", "--leg", "examples/config/leg_as_built.yaml", "--count", 120,
            "--noise", 0.0003, "--seed", 2, "--out", m)
    assert r.code == 0, r.err
    c = qt.calibrate_leg(str(m), qt.Leg.from_yaml(LEG))
    assert c.to_dict() == cli("calibrate", "leg", "--measurements", m, "--init", LEG,
                              "--json").json()
    built = qt.Leg.from_yaml("examples/config/leg_as_built.yaml")
    assert abs(c.leg.a - built.a).max() < 1e-3


def test_tune_controller_to_dict_is_what_the_cli_prints():
    leg = qt.Leg.from_yaml(LEG)
    seen = []
    r = qt.tune_controller(leg, max_joint_speed=3.0, directions=4, max_evals=10, progress=seen.append)
    assert r.to_dict() == cli("tune", "controller", "--leg", LEG, "--max-joint-speed", 3.0,
                              "--directions", 4, "--max-evals", 10, "--json").json()
    # The progress callback: one call per evaluation, the last one at the end.
    assert len(seen) == r.to_dict()["evaluations"] and seen[-1]["evaluations"] == len(seen)
    assert seen[-1]["max_evaluations"] == 10


def test_generate_scenarios_to_dict_is_what_the_cli_prints(tmp_path):
    g = qt.tune.generate_scenarios(3, out=str(tmp_path / "py"), seed=5)
    c = cli("scenarios", "generate", "--count", 3, "--seed", 5, "--out", tmp_path / "cli",
            "--json").json()
    strip = lambda d: [{k: v for k, v in w.items() if k != "file"} for w in d["worlds"]]
    assert strip(g.to_dict()) == strip(c)
    assert [s.to_yaml() for s in g.scenarios] == [
        (tmp_path / "cli" / f"world_{i:04d}.yaml").read_text() for i in range(3)]
