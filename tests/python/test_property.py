"""A property test as a user writes one with hypothesis: a leg near the paper's,
a gain, a state and an error; where the verifier says V decreases over a
region, the implemented step from a state of that region decreases V."""

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import quadtrack as qt

SIGMA_MIN = 0.01   # [m/rad] the region keeps away from singular poses
RADIUS = 0.02      # [m] |e| <= this

legs = st.tuples(*(st.floats(0.8, 1.25) for _ in range(3)))
gains = st.tuples(*(st.floats(1.0, 20.0) for _ in range(3)))
unit = st.floats(0.0, 1.0)
# Joint readings inside their limits: a reading at a limit clamps at once and lies outside the
# region the verifier speaks for (exclude_clamped).
inside = st.floats(0.05, 0.95)


@st.composite
def leg_and_gain(draw):
    scale = np.array(draw(legs))
    K = np.diag(draw(gains))
    paper = qt.Leg.paper()
    return qt.Leg(leg={"a": (paper.a * scale).tolist(),
                       "joint_limits": np.column_stack([paper.q_min, paper.q_max]).tolist(),
                       "home": paper.home.tolist()},
                  controller={"K": np.diag(K).tolist(), "dt": 0.001, "duration": 3.0})


_verdicts = {}


def verifier_says_decrease(leg):
    key = leg.to_yaml()
    if key not in _verdicts:
        r = qt.verify.lyapunov(leg, radius=RADIUS, sigma_min=SIGMA_MIN, exclude_clamped=True,
                               samples=2000, starts=2)
        _verdicts[key] = r.verdict == "holds"
    return _verdicts[key]


@settings(max_examples=40, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(leg_and_gain(), st.tuples(inside, inside, inside), st.tuples(unit, unit, unit), unit)
def test_step_decreases_v_where_the_verifier_says_it_must(leg, u_q, u_dir, u_len):
    q = leg.q_min + np.array(u_q) * (leg.q_max - leg.q_min)
    assume(leg.singular_values(q)[-1] >= SIGMA_MIN)
    d = 2.0 * np.array(u_dir) - 1.0
    assume(np.linalg.norm(d) > 1e-3)
    e = d / np.linalg.norm(d) * RADIUS * max(u_len, 1e-3)
    p_d = leg.foot_position(q) + e
    q_next, clamped = leg.step(q, p_d)
    assume(not clamped)
    assume(verifier_says_decrease(leg))
    v0 = leg.lyapunov(p_d - leg.foot_position(q))
    v1 = leg.lyapunov(p_d - leg.foot_position(q_next))
    assert v1 < v0
