"""quadtrack from Python: the planner, the leg and its controller, the ceiling
camera, the verifiers and the tuners of the C++ libraries (docs/python.md).

    import quadtrack as qt
    s = qt.Scenario.from_yaml("examples/config/paper_scenario.yaml")
    p = qt.plan(s)            # p.status, p.path (N x 2), p.min_clearance, p.steps
    p.to_dict()               # what `quadtrack plan --json` prints

Bad input raises ValueError with the CLI's one-line message; long calls
release the GIL and stop on Ctrl-C (KeyboardInterrupt).
"""

from . import _quadtrack
from ._quadtrack import (  # noqa: F401
    Leg,
    PlannerParams,
    PlanResult,
    Robot,
    Scenario,
    TrackResult,
    WalkResult,
    crab_steps,
    plan,
    walk,
    with_physics,
    with_tune,
    with_verify,
    with_vision,
)

__version__ = "0.1.0"

if with_vision:
    from ._quadtrack import vision  # noqa: F401
if with_verify:
    from ._quadtrack import verify  # noqa: F401
if with_tune:
    from ._quadtrack import tune  # noqa: F401
    # The tuners and the leg calibration at the top as well (docs/python.md lists them so).
    from ._quadtrack.tune import calibrate_leg, tune_controller, tune_planner  # noqa: F401
if with_vision:
    from ._quadtrack.vision import calibrate_camera, detect, render  # noqa: F401
if with_verify:
    from ._quadtrack.verify import certify, check_certificate, reach  # noqa: F401
    verify_lyapunov = verify.lyapunov
if with_physics:
    from ._quadtrack import physics  # noqa: F401
