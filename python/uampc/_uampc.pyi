# Types of the extension _uampc (python/module.cpp, controllers.cpp, solver.cpp): what the
# package uampc re-exports from it. Units and shapes are in the docstrings (help()).
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

__version__: str
_max_horizon: int

class Error(Exception): ...
class ConfigError(Error, ValueError): ...
class RunError(Error, RuntimeError): ...
class ControllerError(RunError): ...

class ControllerContext:
    """What a Python controller's factory receives."""
    def __init__(self, *, name: str = "controller", kind: str = "", params: Optional[Mapping[str, Any]] = None,
                 Q: ArrayLike = 1.0, R: ArrayLike = 1.0, horizon: int = 5, tau: float = 0.1,
                 mu: Optional[ArrayLike] = None, sigma: Optional[ArrayLike] = None, process: str = "random_walk",
                 max_input: Optional[ArrayLike] = None, lower: Optional[ArrayLike] = None,
                 upper: Optional[ArrayLike] = None) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> str: ...
    @property
    def params(self) -> dict[str, Any]: ...
    @property
    def Q(self) -> Array: ...          # (6, 6)
    @property
    def R(self) -> Array: ...          # (m, m)
    @property
    def horizon(self) -> int: ...      # steps
    @property
    def tau(self) -> float: ...        # s
    @property
    def mu(self) -> Array: ...         # (3,) m per step
    @property
    def sigma(self) -> Array: ...      # (3, 3) m^2
    @property
    def process(self) -> str: ...
    @property
    def max_input(self) -> Array: ...  # (m,)
    @property
    def lower(self) -> Array: ...      # (7,) rad
    @property
    def upper(self) -> Array: ...      # (7,) rad

class Observation:
    """The world at step t, as a controller sees it."""
    def __init__(self, *, t: int = 0, tau: float = 0.1, theta: Optional[ArrayLike] = None,
                 base: Optional[ArrayLike] = None, pose: Optional[ArrayLike] = None,
                 jacobian: Optional[ArrayLike] = None, h: Optional[ArrayLike] = None,
                 history: Optional[ArrayLike] = None, error: Optional[ArrayLike] = None,
                 nominal: Optional[ArrayLike] = None) -> None: ...
    @property
    def t(self) -> int: ...            # 0..T-1
    @property
    def tau(self) -> float: ...        # s
    @property
    def theta(self) -> Array: ...      # (1 + n,) rad
    @property
    def base(self) -> Array: ...       # (2,) m
    @property
    def pose(self) -> Array: ...       # (6,) m, rad
    @property
    def jacobian(self) -> Array: ...   # (6, m)
    @property
    def h(self) -> Array: ...          # (3,) m
    @property
    def history(self) -> Array: ...    # (t + 1, 3) m
    @property
    def error(self) -> Array: ...      # (6,) m, rad
    @property
    def nominal(self) -> Array: ...    # (T + 1, 6) m, rad
    def window(self, H: int) -> Array: ...  # (H + 1, 6)

class Solution:
    """One ua-DARE solve."""
    @property
    def u0(self) -> Array: ...         # (m,)
    @property
    def plan(self) -> Array: ...       # (H, 9)
    @property
    def cost(self) -> float: ...
    @property
    def P0(self) -> Array: ...         # (6, 6)
    @property
    def p0(self) -> Array: ...         # (6,)
    @property
    def c0(self) -> float: ...
    @property
    def H(self) -> int: ...

class UaDareSolver:
    """The ua-DARE solver prepared for Q, R and H."""
    def __init__(self, Q: ArrayLike, R: ArrayLike, H: int, m: Optional[int] = None) -> None: ...
    def solve(self, B: ArrayLike, ref: ArrayLike, e0: ArrayLike, mu: Optional[ArrayLike] = None,
              sigma: Optional[ArrayLike] = None) -> Solution: ...
    def plan(self, obs: Observation, mu: Optional[ArrayLike] = None, sigma: Optional[ArrayLike] = None) -> Solution: ...
    @property
    def H(self) -> int: ...
    @property
    def m(self) -> int: ...
    @property
    def Q(self) -> Array: ...
    @property
    def R(self) -> Array: ...

class _Experiment:
    def describe(self) -> dict[str, Any]: ...
    def validate_text(self) -> str: ...

class _Robot:
    def __init__(self, urdf: Optional[str], base_model: str, root: str, tip: str,
                 locked: Optional[Sequence[tuple[str, float]]], track_width: float) -> None: ...
    def pose_and_jacobian(self, joints: ArrayLike, base: ArrayLike) -> tuple[Array, Array]: ...
    def joint_names(self) -> list[str]: ...
    def urdf(self) -> str: ...
    def base_model(self) -> str: ...

def _set_data_dirs(dirs: Sequence[str]) -> None: ...
def _data_dir() -> str: ...
def _load(path: str, overrides: Sequence[tuple[str, str]]) -> _Experiment: ...
def _run(experiment: _Experiment, trials: Optional[int], threads: Optional[int], per_step: bool, trial_rows: bool,
         force: bool) -> dict[str, Any]: ...
def _stop_runs_at_exit() -> None: ...
def _register_controller(kind: str, factory: Callable[[ControllerContext], Any], params: Sequence[tuple[str, Any]],
                         diagnostics: Sequence[tuple[str, str, str]], summary: str) -> None: ...
def _kind_declarations() -> dict[str, int]: ...
def _controller_kinds() -> list[str]: ...
