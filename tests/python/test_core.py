"""The core through the module against the CLI on the same inputs: plan,
track, the scenario and leg files, bad input."""

import numpy as np
import pytest

import quadtrack as qt
from conftest import bad_input_line, cli

SCENARIO = "examples/config/paper_scenario.yaml"
LEG = "examples/config/paper_leg.yaml"


def test_plan_to_dict_is_what_the_cli_prints():
    p = qt.plan(qt.Scenario.from_yaml(SCENARIO))
    assert p.to_dict() == cli("plan", "--scenario", SCENARIO, "--json").json()
    assert p.status == "reached"
    assert p.steps == p.crab_steps.shape[0]
    assert p.min_clearance == p.to_dict()["min_clearance"]


def test_plan_path_is_an_n_by_2_view_of_the_planner_buffer():
    p = qt.plan(qt.Scenario.from_yaml(SCENARIO))
    path = p.path
    assert path.dtype == np.float64 and path.shape == (p.iterations + 1, 2)
    assert not path.flags.owndata and not path.flags.writeable
    # Two reads see the same memory: a view of the result, not a copy.
    assert np.shares_memory(path, p.path)
    np.testing.assert_array_equal(path[0], [0.0, 0.0])
    np.testing.assert_allclose(path[-1], p.final_position, rtol=0, atol=0)
    # The steps add up to the path's end (IV.A), as steps.csv.
    np.testing.assert_allclose(p.crab_steps[-1, 2:], path[-1], atol=p.crab_steps[0, 0])


def test_path_outlives_its_result():
    path = qt.plan(qt.Scenario.paper()).path
    assert path.shape[1] == 2 and np.isfinite(path).all()


def test_scenario_from_keywords_equals_the_file():
    s = qt.Scenario(start=[0, 0], goal=[8, 8],
                    obstacles=[{"center": [1, 3], "radius": 0.25}, {"center": [5, 7], "radius": 0.25},
                               {"center": np.array([4, 3.8]), "radius": 0.25}],
                    planner={"eta": 0.1, "zeta": 1.0, "q_star": 1.5, "d_goal_star": 10.0,
                             "alpha": 0.01, "epsilon": 1.0e-3, "max_iterations": 200000,
                             "goal_tolerance": 0.01, "max_step": 0.05},
                    steps={"r": 0.02})
    f = qt.Scenario.from_yaml(SCENARIO)
    assert qt.plan(s).to_dict() == qt.plan(f).to_dict()
    assert qt.Scenario.from_text(f.to_yaml()).to_yaml() == f.to_yaml()
    np.testing.assert_array_equal(f.obstacles[2], [4, 3.8, 0.25])


def test_bad_scenario_file_raises_value_error_with_the_cli_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("start: [0, 0]\ngoal: [8, 8]\nobstacles:\n  - {center: [1, 3], radius: -1}\n")
    with pytest.raises(ValueError) as e:
        qt.Scenario.from_yaml(str(bad))
    assert str(e.value) == bad_input_line(cli("plan", "--scenario", bad))
    assert "radius" in str(e.value) and "\n" not in str(e.value)


def test_bad_keyword_names_the_key_as_the_file_reader_does():
    with pytest.raises(ValueError, match=r"key 'obstacles\[0\]\.radius'.*found '-1'"):
        qt.Scenario(start=[0, 0], goal=[8, 8], obstacles=[{"center": [1, 3], "radius": -1}])
    with pytest.raises(ValueError, match="unknown|goall"):
        qt.Scenario(start=[0, 0], goall=[8, 8])


def test_planner_file_replaces_the_scenarios_as_plan_planner(tmp_path):
    cfg = qt.PlannerParams(eta=0.2, zeta=1.5, q_star=1.0, d_goal_star=10.0, alpha=0.01,
                           epsilon=1e-3, max_iterations=200000, goal_tolerance=0.01, max_step=0.05)
    f = tmp_path / "planner.yaml"
    f.write_text(cfg.to_yaml())
    s = qt.Scenario.from_yaml(SCENARIO).with_planner(qt.PlannerParams.from_yaml(str(f)))
    assert qt.plan(s).to_dict() == cli("plan", "--scenario", SCENARIO, "--planner", f,
                                       "--json").json()
    assert cfg.eta == 0.2 and cfg.method == "gradient"


def finite_difference_jacobian(leg, q, h=1e-6):
    return np.column_stack([(leg.foot_position(q + h * d) - leg.foot_position(q - h * d)) / (2 * h)
                            for d in np.eye(3)])


def test_leg_kinematics_from_arrays():
    leg = qt.Leg.from_yaml(LEG)
    q = np.array([0.3, 0.6, -1.9])
    p = leg.foot_position(q)
    J = leg.jacobian(q)
    assert p.shape == (3,) and J.shape == (3, 3)
    np.testing.assert_allclose(J, finite_difference_jacobian(leg, q), atol=1e-8)
    # IK(FK(q)) = q on some branch within the limits.
    assert any(np.allclose(s["q"], q, atol=1e-9) for s in leg.ik(p) if s["within_limits"])
    np.testing.assert_allclose(leg.singular_values(q), np.linalg.svd(J, compute_uv=False),
                               atol=1e-12)


def test_track_to_dict_is_what_the_cli_prints():
    leg = qt.Leg.from_yaml(LEG)
    t = leg.track(r=0.02, beta=0.7)
    assert t.to_dict() == cli("track", "--leg", LEG, "--r", 0.02, "--beta", 0.7, "--json").json()
    assert t.q.shape == (len(t.t), 3) and t.converged
    assert (np.diff(t.V) <= 1e-15).all()


def test_controller_step_matches_the_law():
    leg = qt.Leg.paper()
    q = leg.home
    p_d = leg.foot_position(q) + [0.005, -0.003, 0.002]
    u = leg.control(q, p_d)
    J = leg.jacobian(q)
    # Undamped at home: J qdot = K e exactly (eq. 18 with pdot_d = 0).
    np.testing.assert_allclose(J @ u["qdot"], leg.K @ (p_d - leg.foot_position(q)), atol=1e-12)
    q1, clamped = leg.step(q, p_d)
    assert not clamped
    assert leg.lyapunov(p_d - leg.foot_position(q1)) < leg.lyapunov(p_d - leg.foot_position(q))


def test_bad_leg_file_and_bad_gain(tmp_path):
    bad = tmp_path / "leg.yaml"
    bad.write_text("leg: {a: [0.02, 0.06, 0.10]}\ncontroller: {K: [5, -5, 5]}\n")
    with pytest.raises(ValueError) as e:
        qt.Leg.from_yaml(str(bad))
    assert str(e.value) == bad_input_line(cli("track", "--leg", bad))
    with pytest.raises(ValueError, match="key 'K'"):
        qt.Leg.paper().with_controller(K=-np.eye(3))


def test_walk_to_dict_is_what_the_cli_prints(tmp_path):
    w = qt.walk(qt.Scenario.from_yaml("examples/config/short_walk.yaml"))
    r = cli("walk", "--scenario", "examples/config/short_walk.yaml", "--no-figures",
            "--out", tmp_path / "walk", "--json")
    assert w.to_dict() == r.json()
    assert w.body.shape == (len(w.t), 3) and w.feet.shape == (len(w.t), 4, 3)
    assert w.joints.shape == w.feet.shape


def test_plans_of_different_worlds_in_turn_are_each_their_own():
    # plan() keeps the last world's field: a world that differs in one obstacle, then
    # the first again, must each plan as the CLI does.
    a = qt.Scenario.from_yaml(SCENARIO)
    text = a.to_yaml()
    b = qt.Scenario.from_text(text.replace("radius: 0.25", "radius: 0.35", 1))
    assert b.obstacles[0, 2] == 0.35
    first, other, again = qt.plan(a).to_dict(), qt.plan(b).to_dict(), qt.plan(a).to_dict()
    assert first == again == cli("plan", "--scenario", SCENARIO, "--json").json()
    assert other != first


def test_robot_from_keywords_and_back_to_yaml_is_the_same_robot(tmp_path):
    import yaml  # Debian's python3-yaml
    f = qt.Robot.from_yaml("examples/config/robot.yaml")
    text = f.to_yaml()
    assert qt.Robot.from_text(text).to_yaml() == text
    k = qt.Robot(**yaml.safe_load(text))
    assert k.to_yaml() == text and k.leg_names == f.leg_names
    s = qt.Scenario.from_yaml("examples/config/short_walk.yaml")
    assert qt.walk(s, k).to_dict() == qt.walk(s, f).to_dict()
    bad = yaml.safe_load(text)
    bad["body"]["mass"] = -1
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(bad))
    with pytest.raises(ValueError) as file_error:
        qt.Robot.from_yaml(str(tmp_path / "bad.yaml"))
    assert str(file_error.value) == bad_input_line(
        cli("walk", "--scenario", "examples/config/short_walk.yaml", "--robot", tmp_path / "bad.yaml"))
    with pytest.raises(ValueError, match=r"Robot\(keyword arguments\).*key 'body\.mass'"):
        qt.Robot(**bad)
