"""quadtrack.physics: the walk under MuJoCo from Python is the CLI's (docs/python.md)."""

import pytest

import quadtrack as qt
from conftest import cli

pytestmark = pytest.mark.skipif(not qt.with_physics, reason="built without MuJoCo")

# Times of this process, not of the walk: they differ from run to run.
RUN_TIMES = ("wall_time", "cpu_time", "real_time_factor")


def without_run_times(walk):
    walk = dict(walk)
    walk["physics"] = {k: v for k, v in walk["physics"].items() if k not in RUN_TIMES}
    return walk


def test_walk_under_physics_to_dict_is_what_the_cli_prints(tmp_path):
    robot_file = "examples/config/robot_physics.yaml"
    w = qt.physics.walk(qt.Scenario.from_yaml("examples/config/short_walk.yaml"),
                        qt.Robot.from_yaml(robot_file), qt.physics.Params.from_yaml(robot_file))
    r = cli("walk", "--scenario", "examples/config/short_walk.yaml", "--robot", robot_file,
            "--physics", "mujoco", "--no-figures", "--out", tmp_path / "walk", "--json")
    assert without_run_times(w.to_dict()) == without_run_times(r.json())
    assert w.physics.fell is False
    assert w.physics.max_foot_slip >= 0


def test_physics_params_from_a_file_and_defaults():
    p = qt.physics.Params.from_yaml("examples/config/robot_physics.yaml")
    d = qt.physics.Params()
    assert p.kp > 0 and d.kp > 0 and d.timestep > 0


def test_bad_physics_section_raises_value_error_naming_the_key(tmp_path):
    bad = tmp_path / "robot.yaml"
    text = open("examples/config/robot_physics.yaml").read()
    assert "kp:" in text
    bad.write_text(text.replace("kp:", "kp: -1 #", 1))
    with pytest.raises(ValueError, match="kp"):
        qt.physics.Params.from_yaml(str(bad))
