"""uampc from Python: experiments, kinematics, the ua-DARE and controllers written in Python.

The same library as the ``uampc`` command line, called directly:

    import uampc
    e = uampc.load("configs/table1.yaml")          # as `uampc validate` checks it
    r = uampc.run(e, trials=100, threads=2, trial_rows=True)  # as `uampc run` computes it
    r.table["bhu"], r.table["ratio"]               # table.csv's columns, as numpy arrays
    r.trials["diff"]                               # trials.csv's columns

A controller of your own is a Python object registered as a kind and then named in an
experiment's ``controllers:`` like any other kind (see ``register_controller``).
docs/python.md is a short tour.
"""

from __future__ import annotations

import atexit
import json
import os
import re
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike

from . import _uampc
from ._uampc import (ConfigError, ControllerContext, ControllerError, Error, Observation, RunError, Solution,
                     UaDareSolver)
from ._results import Results, label_value, paired_columns

__version__ = _uampc.__version__

__all__ = [
    "load", "run", "Experiment", "Results", "Robot", "ua_dare", "UaDareSolver", "Solution", "register_controller",
    "controller_kinds", "Observation", "ControllerContext", "Error", "ConfigError", "RunError",
    "ControllerError", "label_value", "paired_columns",
]


def _data_candidates() -> list[str]:
    # share/uampc beside the package: BUILD/python/uampc -> BUILD/share/uampc (a build tree),
    # PREFIX/lib/python3.X/dist-packages/uampc -> PREFIX/share/uampc (an installed prefix).
    here = Path(__file__).resolve().parent
    return [str(p / "share" / "uampc") for p in here.parents]


_uampc._set_data_dirs(_data_candidates())
# A run in progress on a daemon thread when the interpreter exits is stopped and waited for
# before Python is finalised (Python ends a thread that takes the GIL after that).
atexit.register(_uampc._stop_runs_at_exit)


# A string YAML reads back as the same string without quotes: a name such as A or
# random_walk. Anything else (a number's text, true, null, spaces, YAML's punctuation) is
# written quoted.
_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_./-]*")
_YAML_WORDS = {"true", "false", "yes", "no", "on", "off", "y", "n", "null", "nan", "inf"}


def _flow(value) -> str:
    """A Python value as YAML flow text: plain names bare, so that a sweep's labels are the
    names themselves (A, not 'A'), as when the file lists them."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        if _PLAIN.fullmatch(value) and value.lower() not in _YAML_WORDS:
            return value
        return json.dumps(value)
    if value is None:
        return "null"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_flow(str(k))}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    raise ConfigError(f"an override's value must be a string, number, bool, list or dict, got "
                      f"{type(value).__name__}: {value!r}")


def _yaml_text(value) -> str:
    """An override's value as the YAML text `uampc run --set key=TEXT` would take."""
    if isinstance(value, str):
        return value
    return _flow(value)


class Experiment:
    """An experiment file, read and checked exactly as ``uampc validate`` does (``load``).

    Attributes: ``config_file``, ``seed``, ``trials``, ``controllers`` (names in file
    order), ``kinds``, ``baseline``, ``grid`` (one dict of sweep coordinates per point, each value
    typed as the table's labels are: ``{"trajectory": "A", "controller.Q": 10000, ...}``),
    ``per_step`` and ``trial_rows`` (``output.per_step``, ``output.trials``: what ``run``
    keeps by default), ``output_directory`` and ``resolved`` (the resolved YAML, defaults
    marked). ``str(e)`` is what ``uampc validate`` prints.
    """

    def __init__(self, handle, path, overrides):
        self._handle = handle
        self.path = path
        self.overrides = overrides
        for key, value in handle.describe().items():
            setattr(self, key, value)
        # The declarations of the Python kinds it names, as registered when it was read.
        declared = _uampc._kind_declarations()
        self._declarations = {k: declared[k] for k in self.kinds if k in declared}
        # The sweep's values typed as the table's labels are (label_value): 10000, not '10000'.
        self.grid = [{k: label_value(v) for k, v in point.items()} for point in self.grid]

    def __str__(self):
        return self._handle.validate_text()

    def __repr__(self):
        return (f"<uampc.Experiment {self.config_file}: {len(self.grid)} grid points x {self.trials} trials, "
                f"controllers {', '.join(self.controllers)} (baseline {self.baseline})>")


def load(path: Union[str, os.PathLike], overrides: Union[Mapping[str, Any], Sequence[str], None] = None) -> Experiment:
    """Read an experiment file as ``uampc validate`` does and return it.

    ``overrides`` are ``--set`` overrides: a dict ``{"controller.Q": 5000, ...}`` (values
    as YAML text or Python values: lists, dicts, numbers, bools) or a list of
    ``"key=value"`` strings. A bad file or override raises ``ConfigError`` with the CLI's
    message (file:line:col, the key, what is accepted, the nearest valid key).
    """
    items = []
    if overrides is None:
        pass
    elif isinstance(overrides, dict):
        items = [(str(k), _yaml_text(v)) for k, v in overrides.items()]
    else:
        for o in overrides:
            if not isinstance(o, str) or "=" not in o:
                raise ConfigError(f"an override must be 'key.path=value', got {o!r}")
            key, _, value = o.partition("=")
            items.append((key.strip(), value))
    return Experiment(_uampc._load(os.fspath(path), items), os.fspath(path), items)


def run(experiment: Experiment, trials: Optional[int] = None, threads: Optional[int] = None,
        per_step: Optional[bool] = None, trial_rows: Optional[bool] = None, force: bool = False) -> Results:
    """Run an experiment as ``uampc run`` does and return its results (nothing is written).

    ``trials`` overrides the experiment's ``trials`` (as ``--trials``), ``threads`` the
    worker threads (default: all cores); the numbers do not depend on it. The experiment is
    run as it was loaded: the file is not read again.

    ``per_step`` keeps every step of every trial in ``Results.steps`` and ``trial_rows``
    every trial's row in ``Results.trials``; each defaults to the experiment's
    ``output.per_step`` and ``output.trials``. What would be kept and computed is checked
    against the CLI's limits first (docs/outputs.md: 10 GB counted as the files it would
    be, 100,000 per-step files, 1e9 closed-loop steps); a run past one raises
    ``ConfigError`` unless ``force=True``.

    The GIL is released while the C++ workers run. Ctrl-C (KeyboardInterrupt) stops the run
    within a step: the Python steps in progress are interrupted, the jobs are dropped and
    KeyboardInterrupt is raised. A failed run raises ``RunError``; a Python controller's
    failure ``ControllerError`` naming the grid point, trial and step, with the
    controller's exception as its cause.
    """
    if not isinstance(experiment, Experiment):
        raise TypeError(f"run needs an Experiment from uampc.load, got {type(experiment).__name__}")
    for name, value in (("trials", trials), ("threads", threads)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, np.integer))):
            raise ConfigError(f"{name} must be an integer, got {value!r}")
    declared = _uampc._kind_declarations()
    for kind, declaration in experiment._declarations.items():
        if declared.get(kind) != declaration:
            raise ConfigError(f"controller kind '{kind}' was registered again with other parameters or diagnostics "
                              f"after {experiment.path} was loaded: load the experiment again")
    keep_steps = experiment.per_step if per_step is None else bool(per_step)
    keep_rows = experiment.trial_rows if trial_rows is None else bool(trial_rows)
    return Results(_uampc._run(experiment._handle, None if trials is None else int(trials),
                               None if threads is None else int(threads), keep_steps, keep_rows, bool(force)))


class Robot:
    """The robot's kinematics, as ``uampc kinematics`` computes them.

    ``urdf``: a URDF file (default: fetch.urdf of the data directory); ``base_model``:
    differential_drive | unicycle | heading_only; ``root``/``tip``: the arm chain's links;
    ``locked``: ``{joint: value}`` of joints held fixed (default ``{"torso_lift_joint": 0}``;
    ``{}`` locks none); ``track_width``: the wheel track W in metres.
    """

    def __init__(self, urdf: Union[str, os.PathLike, None] = None, base_model: str = "differential_drive",
                 root: str = "base_link", tip: str = "gripper_link", locked: Optional[Mapping[str, float]] = None,
                 track_width: float = 0.37476) -> None:
        locks = None if locked is None else [(str(k), float(v)) for k, v in dict(locked).items()]
        self._robot = _uampc._Robot(None if urdf is None else os.fspath(urdf), base_model, root, tip, locks,
                                    float(track_width))
        self.urdf = str(self._robot.urdf())
        self.base_model = self._robot.base_model()
        self.joint_names = self._robot.joint_names()

    def pose_and_jacobian(self, joints: ArrayLike, base: ArrayLike = (0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """``(s, J)``: the tip pose s = [x, y, z, roll, pitch, yaw] (6,; m, rad) and J = ds/du
        (6, 9) at ``joints`` = theta = [psi, q1..q7] (8,; rad) and ``base`` = [x, y] (2,; m)."""
        return self._robot.pose_and_jacobian(joints, base)

    def pose(self, joints: ArrayLike, base: ArrayLike = (0.0, 0.0)) -> np.ndarray:
        """The tip pose s = [x, y, z, roll, pitch, yaw] (6,; m, rad)."""
        return self.pose_and_jacobian(joints, base)[0]

    def jacobian(self, joints: ArrayLike, base: ArrayLike = (0.0, 0.0)) -> np.ndarray:
        """J = ds/du (6, 9): rows x, y, z (m) and roll, pitch, yaw rates (rad) per unit input;
        columns the two base inputs (per the base model) and the seven arm joint rates."""
        return self.pose_and_jacobian(joints, base)[1]

    def __repr__(self):
        return f"<uampc.Robot {self.urdf} ({self.base_model})>"


def ua_dare(B: ArrayLike, ref: ArrayLike, e0: ArrayLike, Q: ArrayLike = 1.0, R: ArrayLike = 1.0,
            mu: Optional[ArrayLike] = None, sigma: Optional[ArrayLike] = None) -> Solution:
    """One solve of the horizon problem (paper Theorem 1 as corrected in docs): the
    library's ua-DARE, the solver of the ``ua_dare`` controller kind.

    ``B`` (6, 9) = tau J(theta); ``ref`` = the reference window r(0..H) (H + 1, 6; m and
    rad); ``e0`` = e(0) (6,); ``Q``, ``R``: a scalar (times I), a diagonal or a full matrix;
    ``mu`` (3,) and ``sigma`` (3, 3): the belief about the human's step (default zero:
    N-BHU). Returns a ``Solution`` (u0, plan, cost, P0, p0, c0). A controller that solves
    every step should make a ``UaDareSolver`` once instead (the weights are checked and
    factored once).
    """
    window = np.asarray(ref, dtype=float)
    if window.ndim != 2 or window.shape[1] != 6 or not 2 <= window.shape[0] <= _uampc._max_horizon + 1:
        raise ConfigError(f"ref must be the window r(0..H) as an array of shape (H + 1, 6) with 1 <= H <= "
                          f"{_uampc._max_horizon}, got shape {window.shape}")
    return UaDareSolver(Q, R, window.shape[0] - 1).solve(B, window, e0, mu, sigma)


def _diagnostic(d):
    if isinstance(d, str):
        return (d, "", "declared by a Python controller")
    name, unit, doc = (tuple(d) + ("", ""))[:3]
    return (str(name), str(unit), str(doc))


def register_controller(kind: str, factory: Callable[[ControllerContext], Any],
                        params: Optional[Mapping[str, Union[bool, int, float]]] = None,
                        diagnostics: Optional[Sequence[Union[str, Sequence[str]]]] = None, summary: str = "") -> None:
    """Add a controller kind whose decision is Python code; experiments loaded afterwards may
    name it in ``controllers:`` (``{mine: {kind: mine, gain: 2.0}}``) like any kind.

    ``factory(context)`` is called before every trial (so each trial starts afresh) with a
    ``ControllerContext`` (name, params, Q, R, horizon, tau, mu, sigma, limits) and returns
    either an object with ``plan(observation)`` or a plain callable. Each step it receives an
    ``Observation`` (t, tau, theta, base, pose, jacobian, h, history, error, nominal,
    window(H)) and returns its decision in one of three forms:

    - ``u``: 9 real numbers as a list or numpy array (m/s or rad/s for the two base inputs,
      per the base model, then rad/s for the arm joints);
    - ``(u, cost)``: with the predicted cost (a real number, or None);
    - ``(u, cost, diagnostics)``: with the declared diagnostics, as a list in declaration
      order or a dict by name.

    A tuple is always read as one of the last two forms, so u itself must not be a tuple.

    ``params``: ``{name: default}`` with a bool, int or float default, read, checked and
    swept from the experiment file like a C++ kind's. ``diagnostics``: names (or (name,
    unit, doc)) of per-step values ``plan`` returns, recorded with ``per_step``.

    Threads: every step of a Python controller holds the GIL, so Python steps run one at a
    time; the C++ controllers of the same run keep running on the other threads.
    Registering a kind again (a notebook cell run again, edited or not) replaces it: the
    experiments loaded and the runs started afterwards use the new factory, parameters and
    diagnostics. A run in progress keeps the registration it started with. An experiment
    loaded before parameters or diagnostics changed must be loaded again (``run`` raises
    ``ConfigError`` saying so); one loaded before a change of the factory alone runs the new
    factory. The library's own kinds (``ua_dare``, ...) cannot be replaced.
    """
    if not isinstance(kind, str) or not kind.isidentifier():
        raise ConfigError(f"a controller kind is a name of letters, digits and _, got {kind!r}")
    plist = [(str(k), v) for k, v in (params or {}).items()]
    dlist = [_diagnostic(d) for d in (diagnostics or [])]
    _uampc._register_controller(kind, factory, plist, dlist, summary)


def controller_kinds() -> list[str]:
    """Every controller kind an experiment may name: the library's, then those registered."""
    return _uampc._controller_kinds()
