# Type stub of the quadtrack module for editors (docs/python.md "API reference").
from typing import Any, Callable, Iterable, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
Image = npt.NDArray[np.uint8]
ArrayLike = Union[Sequence[float], Array]

__version__: str
with_vision: bool
with_verify: bool
with_tune: bool
with_physics: bool

class _Result:
    def to_dict(self) -> dict: ...
    def __getattr__(self, key: str) -> Any: ...

class PlannerParams:
    def __init__(self, **keys: Any) -> None: ...
    @staticmethod
    def from_yaml(path: str) -> PlannerParams: ...
    def to_yaml(self) -> str: ...
    eta: float
    zeta: float
    q_star: float
    d_goal_star: float
    alpha: float
    epsilon: float
    max_iterations: int
    goal_tolerance: float
    max_step: float
    method: str

class Scenario:
    def __init__(self, **keys: Any) -> None: ...
    @staticmethod
    def from_yaml(path: str) -> Scenario: ...
    @staticmethod
    def from_text(text: str, source: str = ...) -> Scenario: ...
    @staticmethod
    def paper() -> Scenario: ...
    def to_yaml(self) -> str: ...
    def with_planner(self, planner: PlannerParams) -> Scenario: ...
    start: Array
    goal: Array
    obstacles: Array
    step_r: float
    planner: PlannerParams

class PlanResult(_Result):
    path: Array
    crab_steps: Array
    status: str
    iterations: int
    path_length: float
    min_clearance: Optional[float]
    final_position: Array
    steps: int

class TrackResult(_Result):
    t: Array
    q: Array
    qdot: Array
    p_e: Array
    p_d: Array
    e: Array
    V: Array

class Leg:
    def __init__(self, **sections: Any) -> None: ...
    @staticmethod
    def from_yaml(path: str) -> Leg: ...
    @staticmethod
    def from_text(text: str, source: str = ...) -> Leg: ...
    @staticmethod
    def paper() -> Leg: ...
    def to_yaml(self) -> str: ...
    a: Array
    q_min: Array
    q_max: Array
    home: Array
    theta_offset: Array
    K: Array
    dt: float
    integrator: str
    def with_controller(self, *, K: Optional[Array] = ..., dt: Optional[float] = ...) -> Leg: ...
    def foot_position(self, q: ArrayLike) -> Array: ...
    def jacobian(self, q: ArrayLike) -> Array: ...
    def singular_values(self, q: ArrayLike) -> Array: ...
    def ik(self, p: ArrayLike, hint: Optional[ArrayLike] = ...) -> list[dict]: ...
    def reachable(self, p: ArrayLike) -> bool: ...
    def control(self, q: ArrayLike, p_d: ArrayLike, pdot_d: ArrayLike = ...) -> dict: ...
    def step(self, q: ArrayLike, p_d: ArrayLike) -> Tuple[Array, bool]: ...
    def lyapunov(self, e: ArrayLike) -> float: ...
    def track(self, r: float = ..., beta: float = ...) -> TrackResult: ...

class Robot:
    def __init__(self, *, allow_unstable: bool = ..., **sections: Any) -> None: ...
    @staticmethod
    def from_yaml(path: str, allow_unstable: bool = ...) -> Robot: ...
    @staticmethod
    def from_text(text: str, source: str = ..., allow_unstable: bool = ...) -> Robot: ...
    def to_yaml(self) -> str: ...
    @staticmethod
    def default() -> Robot: ...
    leg_names: list[str]

class WalkResult(_Result):
    t: Array
    body: Array
    feet: Array
    joints: Array

def plan(scenario: Scenario) -> PlanResult: ...
def crab_steps(path: Array, r: float) -> Array: ...
def walk(scenario: Optional[Scenario] = ..., robot: Optional[Robot] = ..., *,
         feed_forward: bool = ..., allow_unstable: bool = ...) -> WalkResult: ...

Progress = Callable[[dict], None]

def tune_planner(scenarios: Sequence[str], *, min_clearance: float, max_evals: int = ...,
                 algorithm: Optional[str] = ..., seed: int = ..., jobs: int = ...,
                 holdout: float = ..., perturbation: float = ..., perturbed_copies: int = ...,
                 eta: Optional[Tuple[float, float]] = ..., zeta: Optional[Tuple[float, float]] = ...,
                 q_star: Optional[Tuple[float, float]] = ..., checkpoint: str = ...,
                 progress: Optional[Progress] = ...) -> _Result: ...
def tune_controller(leg: Leg, *, max_joint_speed: float, directions: int = ..., r: float = ...,
                    form: str = ..., gain_bounds: Tuple[float, float] = ..., max_evals: int = ...,
                    algorithm: Optional[str] = ..., seed: int = ..., jobs: int = ...,
                    checkpoint: str = ..., progress: Optional[Progress] = ...) -> _Result: ...
def calibrate_leg(measurements: str, init: Leg, *, loss: str = ..., loss_scale: float = ...,
                  outlier_threshold: float = ...) -> _Result: ...
def detect(image: Image, *, palette: Any = ..., camera: Any = ...) -> _Result: ...
def render(scenario: Scenario, camera: Any, **options: Any) -> Image: ...
def calibrate_camera(images: Union[str, Image, Iterable[Union[str, Image]]], square: float, *,
                     board: Tuple[int, int] = ..., distortion: bool = ...) -> _Result: ...
def certify(leg: Leg, **options: Any) -> _Result: ...
def check_certificate(leg: Leg, certificate: str) -> _Result: ...
def reach(leg: Leg, **options: Any) -> _Result: ...
def verify_lyapunov(leg: Leg, **options: Any) -> _Result: ...

# The submodules (no stubs of their own yet).
tune: Any
verify: Any
vision: Any
physics: Any
