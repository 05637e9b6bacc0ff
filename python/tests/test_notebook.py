"""uampc as a notebook uses it: comparison columns under names that do not depend on the
controller set, labels typed as their values, DataFrames of every result, what a
controller sees tied to the per-step arrays, kinds registered again, observations and
contexts made by hand, a prepared ua-DARE solver, and types and docs that tell the units
(#32, the frictions and what to build)."""

import ast
import os
import pydoc
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

import uampc
from conftest import bits

TABLE1 = "configs/table1.yaml"
ONE_POINT = {"sweep": {"trajectory": ["A"], "controller.Q": [5000], "human.scale": [1]}, "output.per_step": False}
THREE = {"controllers": {"bhu": {"kind": "ua_dare"}, "nbhu": {"kind": "ua_dare", "belief": "none"},
                         "wrong": {"kind": "ua_dare", "belief": {"mu": [0.01, 0, 0], "stddev": [0.01, 0.01, 0.01]}}},
         "baseline": "nbhu"}


def same_bits(a, b):
    return [bits(v) for v in np.ravel(a)] == [bits(v) for v in np.ravel(b)]


# --- stable names of the comparison columns ----------------------------------------------


def test_paired_columns_have_the_same_names_whatever_the_controllers(source):
    sweep = {"sweep": {"trajectory": ["A", "B"], "controller.Q": [5000], "human.scale": [1]},
             "output.per_step": False}
    two = uampc.run(uampc.load(source / TABLE1, sweep), trials=3, threads=1)
    three = uampc.run(uampc.load(source / TABLE1, dict(sweep, **THREE)), trials=3, threads=1)
    assert "ratio" in two.table and "ratio" not in three.table  # the CSV's suffix rule
    assert list(two.paired) == list(three.paired)
    stable = list(two.paired)
    assert stable[:7] == ["trajectory", "Q", "q", "trials", "controller", "baseline", "ratio"]
    assert stable[6:] == uampc.paired_columns() and "win_fraction" in stable and "diff_ci95_lo" in stable
    # Two controllers: one row per point, the CSV's unsuffixed columns.
    assert list(two.paired["controller"]) == ["bhu", "bhu"] and list(two.paired["baseline"]) == ["nbhu"] * 2
    assert same_bits(two.paired["ratio"], two.table["ratio"])
    assert same_bits(two.paired["win_fraction"], two.table["bhu_win_fraction"])
    assert same_bits(two.paired["diff_effort_ci95_hi"], two.table["diff_effort_ci95_hi"])
    # Three: per compared controller in file order, each point in table order.
    assert list(three.paired["controller"]) == ["bhu", "bhu", "wrong", "wrong"]
    assert list(three.paired["trajectory"]) == ["A", "B", "A", "B"]
    assert same_bits(three.paired["ratio"], np.concatenate([three.table["ratio_bhu"], three.table["ratio_wrong"]]))
    assert same_bits(three.paired["diff_median"],
                     np.concatenate([three.table["diff_bhu_median"], three.table["diff_wrong_median"]]))
    # bhu against nbhu is the same comparison with or without a third controller.
    assert same_bits(three.paired["ratio"][:2], two.paired["ratio"])
    # Every column of table.csv is a label, the count, a controller's own, or a paired one.
    for r in (two, three):
        paired = {csv for names in uampc._results.paired_names(r.controllers, r.baseline, r.measures).values()
                  for _, csv in names}
        own = {h for h in r.header if any(h == c or h.startswith(c + "_") for c in r.controllers)} - paired
        assert paired <= set(r.header)
        assert set(r.label_header) | {"trials"} | paired | own == set(r.header)
        assert len(paired) == len(r.controllers[1:]) * len(uampc.paired_columns())


def test_paired_trials_and_dataframes(source):
    pd = pytest.importorskip("pandas")
    r = uampc.run(uampc.load(source / TABLE1, dict(ONE_POINT, **THREE)), trials=2, threads=1, trial_rows=True)
    p = r.paired_trials
    assert list(p) == ["point", "trajectory", "Q", "q", "trial", "controller", "baseline", "diff"]
    assert list(p["controller"]) == ["bhu", "bhu", "wrong", "wrong"]
    assert same_bits(p["diff"], np.concatenate([r.trials["diff_bhu"], r.trials["diff_wrong"]]))
    df = r.to_pandas("paired")
    assert list(df.columns) == list(r.paired) and (df["baseline"] == "nbhu").all()
    assert df.loc[df["controller"] == "wrong", "ratio"].iloc[0] == r.table["ratio_wrong"][0]
    assert list(r.to_pandas("paired_trials").columns) == list(p)
    with pytest.raises(ValueError, match="which must be one of"):
        r.to_pandas("table.csv")


def test_paired_columns_of_plant_measures(source):
    # The mujoco plant with the spring coupling declares per-trial measures.
    e = uampc.load(source / "configs" / "physics.yaml", {
        "sweep": {"trajectory": ["A"]}, "output.per_step": False,
        "controllers": {"bhu": {"kind": "ua_dare"}, "nbhu": {"kind": "ua_dare", "belief": "none"}},
        "baseline": "nbhu"})
    r = uampc.run(e, trials=1, threads=1)
    assert r.measures
    k = r.measures[0]
    assert list(r.paired)[-len(uampc.paired_columns(r.measures)):] == uampc.paired_columns(r.measures)
    assert same_bits(r.paired[f"{k}_lower_fraction"], r.table[f"bhu_{k}_lower_fraction"])
    assert same_bits(r.paired[f"diff_{k}_mean"], r.table[f"diff_{k}_mean"])


# --- labels typed as their values --------------------------------------------------------


@pytest.mark.parametrize("text,value", [
    ("10000", 10000), ("-3", -3), ("0.5", 0.5), ("1e4", 10000.0), (".5", 0.5), ("A", "A"), ("random_walk", "random_walk"),
    ("'1'", "1"), ("'a b'", "a b"), ("true", True), ("False", False), ("null", None), (".inf", float("inf")),
    ("[0.1, 0.2]", "[0.1, 0.2]"), ("1.2.3", "1.2.3"),
])
def test_label_values(text, value):
    got = uampc.label_value(text)
    assert got == value and type(got) is type(value)


def test_labels_are_typed_in_every_array_and_dataframe(source):
    sweep = {"sweep": {"trajectory": ["A", "B"], "controller.Q": [5000, 10000], "human.scale": [0.5, 1]},
             "output.per_step": False}
    e = uampc.load(source / TABLE1, sweep)
    assert e.grid[0] == {"trajectory": "A", "controller.Q": 5000, "human.scale": 0.5}
    assert type(e.grid[0]["controller.Q"]) is int and type(e.grid[1]["human.scale"]) is int
    r = uampc.run(e, trials=2, threads=1, trial_rows=True, per_step=True)
    t = r.table
    assert t["Q"].dtype == np.int64 and t["q"].dtype == np.float64 and t["trajectory"].dtype.kind == "U"
    assert (t["Q"] == 10000).sum() == 4 and list(t["q"][:2]) == [0.5, 1.0]
    assert r.trials["Q"].dtype == np.int64 and r.trials["point"].dtype == np.int64
    assert r.paired["Q"].dtype == np.int64
    pd = pytest.importorskip("pandas")
    for which in ("table", "trials", "paired", "steps"):
        df = r.to_pandas(which)
        assert df["Q"].dtype == np.int64 and df["q"].dtype == np.float64, which
        assert df["trajectory"].map(type).eq(str).all(), which
    df = r.to_pandas()
    assert list(df.loc[df["Q"] == 10000, "trajectory"]) == ["A", "A", "B", "B"]


def test_per_step_arrays_as_a_long_dataframe(source):
    pd = pytest.importorskip("pandas")
    e = uampc.load(source / TABLE1, dict(ONE_POINT, **THREE))
    r = uampc.run(e, trials=2, threads=1, per_step=True)
    df = r.to_pandas("steps")
    assert len(df) == 2 * 3 * 400
    assert list(df.columns[:8]) == ["point", "trajectory", "Q", "q", "trial", "controller", "t", "x"]
    assert {"u9", "stage_effort", "hx", "hz", "nominal_yaw", "ref_x", "e_pitch"} <= set(df.columns)
    one = df[(df["trial"] == 1) & (df["controller"] == "wrong")]
    s = r.steps[0, 1]["wrong"]
    assert list(one["t"]) == list(range(1, 401))
    assert same_bits(one["u3"], s["u"][:, 2]) and same_bits(one["cumulative_cost"], s["cumulative_cost"])
    assert same_bits(one["hy"], r.steps[0, 1]["human"][1:, 1])
    assert df.groupby(["trial", "controller"]).size().eq(400).all()
    with pytest.raises(ValueError, match="per_step=True"):
        uampc.run(e, trials=1, per_step=False).to_pandas("steps")


# --- what a controller sees and what the per-step arrays hold -----------------------------


def test_the_observation_at_step_t_and_the_per_step_rows(source):
    seen = []

    class Recording:
        def __init__(self, ctx):
            self.solver = uampc.UaDareSolver(ctx.Q, ctx.R, ctx.horizon)
            self.ctx = ctx

        def plan(self, obs):
            s = self.solver.plan(obs, self.ctx.mu, self.ctx.sigma)
            seen.append({"obs": obs, "t": obs.t, "nominal": obs.nominal, "u": s.u0})
            return s.u0, s.cost

    uampc.register_controller("recording", Recording)
    e = uampc.load(source / TABLE1, dict(ONE_POINT, controllers={"bhu": {"kind": "ua_dare"},
                                                                 "rec": {"kind": "recording"}}, baseline="bhu"))
    r = uampc.run(e, trials=1, threads=1, per_step=True)
    seen = seen[-400:]  # the trial's steps (the check before the run builds, never steps)
    steps, human = r.steps[0, 0]["rec"], r.steps[0, 0]["human"]
    # The observations kept and read after their steps (their arrays are made when read).
    for o in seen:
        o.update(pose=o["obs"].pose, error=o["obs"].error, h=o["obs"].h, history=o["obs"].history)
    assert seen[9]["obs"].pose is seen[9]["pose"]  # made once, then the same array
    assert same_bits(seen[-1]["history"], human[:400]) and seen[3]["history"].shape == (4, 3)
    T = len(steps["t"])
    assert [o["t"] for o in seen] == list(range(T)) and list(steps["t"]) == list(range(1, T + 1))
    # Row i of the per-step arrays is step t = i + 1: u(t - 1), decided at obs.t == i ...
    assert same_bits(steps["u"], np.array([o["u"] for o in seen]))
    # ... and what the observation of step i + 1 sees.
    assert same_bits(steps["pose"][:-1], np.array([o["pose"] for o in seen[1:]]))
    assert same_bits(steps["error"][:-1], np.array([o["error"] for o in seen[1:]]))
    assert same_bits(human[:T], np.array([o["h"] for o in seen]))
    nominal = seen[0]["nominal"]
    assert nominal.shape == (T + 1, 6) and same_bits(steps["nominal"], nominal[1:])
    # The same decisions as the C++ kind: what the controller sees changes no number.
    assert same_bits(steps["u"], r.steps[0, 0]["bhu"]["u"])
    assert "t + 1" in uampc.Observation.t.__doc__ and "nominal[1:]" in uampc.Observation.nominal.__doc__


# --- registering a kind again -------------------------------------------------------------


def test_registering_again_with_other_parameters_replaces_the_kind(source):
    seen = []

    def version(tag):
        def factory(ctx):
            seen.append((tag, dict(ctx.params)))
            return lambda obs: np.zeros(9)
        return factory

    spec = dict(ONE_POINT, controllers={"n": {"kind": "notebook"}}, baseline="n")
    uampc.register_controller("notebook", version(1), params={"gain": 1.0})
    old = uampc.load(source / TABLE1, spec)
    uampc.run(old, trials=1, threads=1)
    assert seen[-1] == (1, {"gain": 1.0})
    # The cell edited and run again: a changed default and a new parameter.
    uampc.register_controller("notebook", version(2), params={"gain": 2.0, "extra": 1})
    new = uampc.load(source / TABLE1, dict(spec, controllers={"n": {"kind": "notebook", "extra": 3}}))
    uampc.run(new, trials=1, threads=1)
    assert seen[-1] == (2, {"gain": 2.0, "extra": 3})
    with pytest.raises(uampc.ConfigError, match="kind 'notebook' was registered again .* load the experiment again"):
        uampc.run(old, trials=1)
    # The same declarations with another factory: the experiments loaded before run it.
    uampc.register_controller("notebook", version(3), params={"gain": 2.0, "extra": 1})
    uampc.run(new, trials=1, threads=1)
    assert seen[-1] == (3, {"gain": 2.0, "extra": 3})
    with pytest.raises(uampc.ConfigError, match="exists already"):
        uampc.register_controller("ua_dare", version(4))


def test_a_run_keeps_the_registration_it_started_with(source):
    calls = []

    def first(ctx):
        calls.append(1)
        if len(calls) == 2:  # during the run, after its check: a new version arrives
            uampc.register_controller("changing", lambda ctx: calls.append(2) or (lambda obs: np.zeros(9)))
        return lambda obs: np.zeros(9)

    uampc.register_controller("changing", first)
    e = uampc.load(source / TABLE1, dict(ONE_POINT, controllers={"c": {"kind": "changing"}}, baseline="c"))
    uampc.run(e, trials=4, threads=1)
    assert calls == [1] * 5
    uampc.run(e, trials=1, threads=1)
    assert calls[5:] == [2, 2]


# --- observations and contexts made by hand -----------------------------------------------


class PyBhu:
    """BHU written in Python on the prepared solver."""

    def __init__(self, ctx):
        self.solver = uampc.UaDareSolver(ctx.Q, ctx.R, ctx.horizon)
        self.mu, self.sigma = ctx.mu, ctx.sigma

    def plan(self, obs):
        s = self.solver.plan(obs, self.mu, self.sigma)
        return s.u0, s.cost


def test_a_controller_tested_on_a_hand_made_observation():
    robot = uampc.Robot()
    theta = np.array([0, 0, 0.3, 0, 0.7, 0, -1, 0])
    pose, J = robot.pose_and_jacobian(theta, [0, 0])
    nominal = pose + np.outer(np.arange(11), [0.01, 0, 0, 0, 0, 0])
    obs = uampc.Observation(t=3, tau=0.1, theta=theta, pose=pose, jacobian=J, error=pose - nominal[3],
                            nominal=nominal)
    assert obs.t == 3 and obs.history.shape == (4, 3) and not obs.h.any() and obs.base.shape == (2,)
    assert np.array_equal(obs.window(4), nominal[3:8]) and np.array_equal(obs.window(9)[-1], nominal[10])
    assert not obs.nominal.flags.writeable
    ctx = uampc.ControllerContext(Q=10000, R=1, horizon=5, mu=[0.005, 0, 0], sigma=np.eye(3) * 1e-4)
    assert np.array_equal(ctx.Q, 10000 * np.eye(6)) and np.array_equal(ctx.R, np.eye(9)) and ctx.tau == 0.1
    assert ctx.params == {} and np.isinf(ctx.max_input).all() and ctx.name == "controller"
    u, cost = PyBhu(ctx).plan(obs)
    s = uampc.ua_dare(0.1 * J, nominal[3:9], pose - nominal[3], Q=10000, R=1, mu=[0.005, 0, 0],
                      sigma=np.eye(3) * 1e-4)
    assert same_bits(u, s.u0) and bits(cost) == bits(s.cost) and cost > 0
    with pytest.raises(uampc.ConfigError, match=r"Observation: jacobian must have shape \(6, m\), 1 <= m <= 15 the robot's inputs, got \(9, 6\)"):
        uampc.Observation(jacobian=J.T)
    with pytest.raises(uampc.ConfigError, match="history h\\(0..t\\) must have t \\+ 1 = 3 rows, got 2"):
        uampc.Observation(t=2, history=np.zeros((2, 3)))
    with pytest.raises(uampc.ConfigError, match="at least t \\+ 1 = 6 rows"):
        uampc.Observation(t=5, nominal=nominal[:5])
    with pytest.raises(uampc.ConfigError, match="finite"):
        uampc.Observation(pose=[np.nan] * 6)
    with pytest.raises(uampc.ConfigError, match="horizon must be >= 1"):
        uampc.ControllerContext(horizon=0)
    with pytest.raises(TypeError):
        uampc.Observation(3)  # keywords only: an observation has too many arrays to pass by position


def test_an_observation_from_a_run_made_again_by_hand_gives_the_same_decision(source):
    kept = []

    def factory(ctx):
        bhu = PyBhu(ctx)

        def plan(obs):
            if obs.t == 57:
                kept.append((ctx, {k: getattr(obs, k) for k in ("t", "tau", "theta", "base", "pose", "jacobian", "h",
                                                              "history", "error", "nominal")}))
            return bhu.plan(obs)
        return plan

    uampc.register_controller("keeping", factory)
    e = uampc.load(source / TABLE1, dict(ONE_POINT, controllers={"k": {"kind": "keeping"}}, baseline="k"))
    r = uampc.run(e, trials=1, threads=1, per_step=True)
    ctx, fields = kept[-1]
    u, _ = PyBhu(ctx).plan(uampc.Observation(**fields))
    assert same_bits(u, r.steps[0, 0]["k"]["u"][57])


# --- the prepared solver -------------------------------------------------------------------


def horizon(seed=3, H=5):
    rng = np.random.default_rng(seed)
    return 0.1 * rng.normal(size=(6, 9)), np.cumsum(0.01 * rng.normal(size=(H + 1, 6)), axis=0), 0.05 * rng.normal(size=6)


def test_the_prepared_solver_gives_the_one_solve_bits():
    B, ref, e0 = horizon()
    mu, sigma = np.array([0.0052, 0.0047, 0.0021]), np.diag([0.014, 0.025, 0.01]) ** 2
    solver = uampc.UaDareSolver(10000, np.ones(9), 5)
    assert solver.H == 5 and np.array_equal(solver.R, np.eye(9))
    for seed in range(5):
        B, ref, e0 = horizon(seed)
        s, one = solver.solve(B, ref, e0, mu, sigma), uampc.ua_dare(B, ref, e0, Q=10000, R=1, mu=mu, sigma=sigma)
        assert same_bits(s.plan, one.plan) and bits(s.cost) == bits(one.cost) and same_bits(s.P0, one.P0)
        assert s.plan.shape == (5, 9) and np.array_equal(s.u0, s.plan[0]) and s.H == 5
    n = solver.solve(B, ref, e0)
    assert same_bits(n.u0, uampc.ua_dare(B, ref, e0, Q=10000, R=1).u0)
    # Arrays numpy must convert (Fortran order, a strided view, other dtypes, lists) give the same bits.
    wide = np.zeros((6, 18))
    wide[:, ::2] = B
    for b, r in ((np.asfortranarray(B), np.asfortranarray(ref)), (wide[:, ::2], ref.tolist()),
                 (B.astype(np.longdouble), ref)):
        other = solver.solve(b, r, list(e0), mu.tolist(), np.asfortranarray(sigma))
        assert same_bits(other.plan, solver.solve(B, ref, e0, mu, sigma).plan)
    obs = uampc.Observation(t=2, tau=0.1, jacobian=B, error=e0, nominal=np.vstack([ref, ref[-1] + 0.01]))
    via_obs, direct = solver.plan(obs, mu, sigma), solver.solve(0.1 * B, obs.window(5), e0, mu, sigma)
    assert same_bits(via_obs.plan, direct.plan) and bits(via_obs.cost) == bits(direct.cost)


def test_the_prepared_solver_checks_what_it_is_given():
    B, ref, e0 = horizon()
    with pytest.raises(uampc.ConfigError, match="H must be an integer in 1..64, got 0"):
        uampc.UaDareSolver(1, 1, 0)
    with pytest.raises(uampc.ConfigError, match="R must be symmetric positive definite"):
        uampc.UaDareSolver(1, -1, 5)
    solver = uampc.UaDareSolver(1, 1, 5)
    with pytest.raises(uampc.ConfigError, match=r"ref \(the window r\(0..H\)\) must have shape \(6, 6\) for H = 5, "
                                                r"got \(4, 6\)"):
        solver.solve(B, ref[:4], e0)
    with pytest.raises(uampc.ConfigError, match=r"B must have shape \(6, 9\)"):
        solver.solve(B[:, :8], ref, e0)
    with pytest.raises(uampc.ConfigError, match="finite"):
        solver.solve(B, ref, np.full(6, np.inf))
    # The belief is checked whenever it changes, not only the first time.
    solver.solve(B, ref, e0, np.zeros(3), np.eye(3))
    with pytest.raises(uampc.ConfigError, match="Sigma"):
        solver.solve(B, ref, e0, np.zeros(3), -np.eye(3))
    with pytest.raises(uampc.ConfigError, match="Sigma"):
        solver.solve(B, ref, e0, np.zeros(3), -np.eye(3))
    with pytest.raises(uampc.RunError, match="overflowed"):
        solver.solve(np.full((6, 9), 1e200), np.ones((6, 6)), np.ones(6))


def test_python_bhu_on_the_prepared_solver_is_the_cpp_kind_bit_for_bit(source):
    uampc.register_controller("py_bhu", PyBhu)
    e = uampc.load(source / TABLE1, {"controllers": {"bhu": {"kind": "ua_dare"}, "py": {"kind": "py_bhu"}},
                                     "baseline": "bhu", "output.per_step": False})
    r = uampc.run(e, trials=2, threads=2, trial_rows=True)
    assert same_bits(r.trials["py"], r.trials["bhu"]) and same_bits(r.trials["py_effort"], r.trials["bhu_effort"])


# --- types, units and the tuple convention --------------------------------------------------


def stub():
    return ast.parse((Path(uampc.__file__).parent / "_uampc.pyi").read_text())


def test_the_stubs_cover_the_extension_and_its_signatures():
    tree = stub()
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    ext = uampc._uampc
    public = [n for n in dir(ext) if not n.startswith("__")]
    for name in public:
        obj = getattr(ext, name)
        assert name in classes or name in functions or isinstance(obj, (str, int)), name
        if isinstance(obj, type) and not issubclass(obj, BaseException):
            members = {m.name for m in classes[name].body if isinstance(m, ast.FunctionDef)}
            for m in dir(obj):
                constructible = m == "__init__" and "Initialize self" not in (obj.__init__.__doc__ or "")
                if not m.startswith("_") or constructible:
                    assert m in members, f"{name}.{m}"
    # Parameter names as pybind11 states them in the first line of each docstring.
    for cls, method in (("UaDareSolver", "solve"), ("UaDareSolver", "plan"), ("Observation", "__init__"),
                        ("ControllerContext", "__init__"), ("Observation", "window")):
        doc = getattr(getattr(ext, cls), method).__doc__
        runtime = re.findall(r"(\w+): ", doc.split("\n")[0])
        node = next(m for m in classes[cls].body if isinstance(m, ast.FunctionDef) and m.name == method)
        stubbed = [a.arg for a in node.args.args + node.args.kwonlyargs]
        assert stubbed == runtime, (cls, method)
    for name in ("_run", "_load", "_register_controller"):
        runtime = re.findall(r"(\w+): ", getattr(ext, name).__doc__.split("\n")[0])
        assert [a.arg for a in functions[name].args.args] == runtime, name


def test_the_stubs_are_installed_with_the_package(tmp_path):
    package = Path(uampc.__file__).parent
    assert (package / "py.typed").exists() and (package / "_uampc.pyi").exists()
    build = Path(os.environ["UAMPC_BINARY"]).parent
    subprocess.run(["cmake", "--install", str(build), "--prefix", str(tmp_path)], check=True, capture_output=True)
    installed = [p.relative_to(tmp_path) for p in tmp_path.rglob("uampc/*") if p.suffix in (".pyi", ".typed", ".py")]
    names = {p.name for p in installed}
    assert {"__init__.py", "_results.py", "_uampc.pyi", "py.typed"} <= names
    assert len({p.parent for p in installed}) == 1  # beside each other, as in the build tree


def test_help_tells_shapes_and_units():
    text = pydoc.render_doc(uampc.Observation, renderer=pydoc.plaintext)
    for attribute in ("t", "tau", "theta", "base", "pose", "jacobian", "h", "history", "error", "nominal", "window"):
        doc = getattr(uampc.Observation, attribute).__doc__
        assert doc and re.search(r"\(s\)|\(m\)|\(rad\)|m, rad|\(int\)|\(\d", doc), attribute
    assert "An observation made by hand" in text
    for cls in (uampc.ControllerContext, uampc.Solution, uampc.UaDareSolver):
        for name, member in vars(cls).items():
            if not name.startswith("_"):
                assert member.__doc__, f"{cls.__name__}.{name}"
    for name in uampc.__all__:
        assert getattr(uampc, name).__doc__, name
    assert "(m)" in uampc.ControllerContext.mu.__doc__ or "m per step" in uampc.ControllerContext.mu.__doc__
    assert "A tuple is always read as" in uampc.register_controller.__doc__


def test_a_tuple_as_the_input_is_explained(source):
    from conftest import failing_at
    uampc.register_controller("tuple_u", failing_at(4, tuple(np.zeros(9))))
    e = uampc.load(source / TABLE1, dict(ONE_POINT, controllers={"c": {"kind": "tuple_u"}}, baseline="c"))
    with pytest.raises(uampc.ControllerError, match="a tuple of 9 items; a tuple is read as \\(u, cost\\) or "
                                                    "\\(u, cost, diagnostics\\): return u itself as a list"):
        uampc.run(e, threads=1)


def test_the_prepared_solver_takes_the_robots_input_count():
    # A 7-input robot (a fixed-base 7-joint arm): R's size sets m, B must be 6 x 7, and the
    # plan has 7 entries per step; the solve is the one of the same problem through ua_dare.
    B, ref, e0 = horizon()
    B7 = np.ascontiguousarray(B[:, 2:])
    solver = uampc.UaDareSolver(10000, np.eye(7), 5)
    assert solver.m == 7
    s = solver.solve(B7, ref, e0)
    assert s.u0.shape == (7,) and s.plan.shape == (5, 7)
    with pytest.raises(uampc.ConfigError, match=r"B must have shape \(6, 7\), got \(6, 9\)"):
        solver.solve(B, ref, e0)
    assert uampc.UaDareSolver(10000, 1, 5, m=7).solve(B7, ref, e0).cost == s.cost
    with pytest.raises(uampc.ConfigError, match=r"m = 9 but R is 7 x 7"):
        uampc.UaDareSolver(10000, np.eye(7), 5, m=9)
    obs = uampc.Observation(t=0, tau=0.1, theta=np.zeros(8), jacobian=B7 / 0.1, error=e0, nominal=ref)
    assert obs.jacobian.shape == (6, 7) and solver.plan(obs).u0.shape == (7,)
