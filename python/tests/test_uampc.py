"""uampc from Python gives the CLI's numbers bit for bit, and its errors are clear exceptions."""

import json
import math
import os
import signal
import threading
import time

import numpy as np
import pytest

import uampc
from conftest import assert_columns_equal, bits, failing_at, read_csv

TABLE1 = "configs/table1.yaml"


@pytest.fixture(scope="module")
def table1_cli(cli, source, tmp_path_factory):
    out = tmp_path_factory.mktemp("table1")
    cli("run", source / TABLE1, "--out", out, "--quiet")
    return out


# --- experiments ---------------------------------------------------------------------------


def test_table1_equals_the_cli_bit_for_bit(table1_cli, source):
    e = uampc.load(source / TABLE1)
    r = uampc.run(e)
    header, rows = read_csv(table1_cli / "table.csv")
    assert len(rows) == 18
    assert_columns_equal(header, rows, r.table, r.header)
    assert r.controllers == ["bhu", "nbhu"] and r.baseline == "nbhu"


def test_per_step_arrays_equal_the_cli_per_step_files(table1_cli, source):
    r = uampc.run(uampc.load(source / TABLE1), per_step=True)
    assert sorted(r.steps) == [(p, 0) for p in range(18)]
    for point in (0, 17):
        stem = f"point{point:03}_trial00000"
        header, rows = read_csv(table1_cli / "steps" / f"{stem}_bhu.csv")
        s = r.steps[point, 0]["bhu"]
        flat = {"t": s["t"]}
        for group, names in (("pose", "x y z roll pitch yaw"), ("nominal", None), ("reference", None),
                             ("error", None), ("u", "u1 u2 u3 u4 u5 u6 u7 u8 u9")):
            cols = [c for c in header if c.startswith(f"{group}_")] if names is None else names.split()
            if group == "reference":
                cols = [c for c in header if c.startswith("ref_")]
            if group == "error":
                cols = [c for c in header if c.startswith("e_")]
            for k, c in enumerate(cols):
                flat[c] = s[group][:, k]
        for c in ("stage_cost", "cumulative_cost", "stage_tracking", "stage_effort"):
            flat[c] = s[c]
        assert_columns_equal(header, rows, flat, header)
        hheader, hrows = read_csv(table1_cli / "steps" / f"{stem}_human.csv")
        h = r.steps[point, 0]["human"]
        assert h.shape == (401, 3)
        for k, c in enumerate(("hx", "hy", "hz")):
            j = hheader.index(c)
            assert [bits(float(row[j])) for row in hrows] == [bits(v) for v in h[:, k]]


def test_100_trials_on_two_threads_and_trial_rows_equal_the_cli(cli, source, tmp_path):
    cli("run", source / TABLE1, "--trials", 100, "--threads", 2, "--set", "output.per_step=false",
        "--set", "output.trials=true", "--out", tmp_path, "--quiet")
    e = uampc.load(source / TABLE1, {"output.per_step": False, "output.trials": True})
    r = uampc.run(e, trials=100, threads=2)
    assert r.threads == 2
    header, rows = read_csv(tmp_path / "table.csv")
    assert_columns_equal(header, rows, r.table, r.header)
    assert set(r.table["trials"]) == {100}
    header, rows = read_csv(tmp_path / "trials.csv")
    assert len(rows) == 1800
    assert_columns_equal(header, rows, r.trials, r.trial_header)


def test_overrides_and_trials_act_as_on_the_command_line(cli, source, tmp_path):
    sets = {"sweep": {"trajectory": ["B"]}, "controller.Q": 5000, "human.scale": 2.0, "output.per_step": False}
    cli("run", source / TABLE1, *sum((["--set", f"{k}={json.dumps(v)}"] for k, v in sets.items()), []),
        "--trials", 3, "--out", tmp_path, "--quiet")
    e = uampc.load(source / TABLE1, sets)
    assert len(e.grid) == 1 and e.trials == 1
    r = uampc.run(e, trials=3, threads=1)
    header, rows = read_csv(tmp_path / "table.csv")
    assert_columns_equal(header, rows, r.table, r.header)
    # The same through "key=value" strings.
    e2 = uampc.load(source / TABLE1, ["sweep={trajectory: [B]}", "controller.Q=5000", "human.scale=2.0",
                                      "output.per_step=false"])
    assert e2.resolved == e.resolved


def test_experiment_describes_itself_as_validate_does(cli, source):
    e = uampc.load(source / TABLE1)
    assert str(e) == cli("validate", source / TABLE1).stdout
    assert e.controllers == ["bhu", "nbhu"] and e.baseline == "nbhu" and e.seed == 1
    assert len(e.grid) == 18 and e.grid[0] == {"trajectory": "A", "controller.Q": 10000, "human.scale": 1}


def test_run_releases_the_gil(source):
    e = uampc.load(source / TABLE1, {"sweep": {"trajectory": ["A"]}, "output.per_step": False})
    ticks = [0]
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks[0] += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    try:
        start = ticks[0]
        uampc.run(e, trials=64, threads=1)
        during = ticks[0] - start
    finally:
        done.set()
        t.join()
    # Holding the GIL for the whole run would leave the counter where it was.
    assert during > 20


def test_keyboard_interrupt_stops_the_run(source):
    seen = [0]

    def factory(ctx):
        def plan(obs):
            seen[0] += 1
            if seen[0] == 1000:  # Ctrl-C, once the run is well under way
                os.kill(os.getpid(), signal.SIGINT)
            return np.zeros(9)
        return plan

    uampc.register_controller("counting", factory)
    e = uampc.load(source / TABLE1, {"controllers": {"idle": {"kind": "counting"}}, "baseline": "idle",
                                     "output.per_step": False})
    total = 18 * 1000 * 400
    with pytest.raises(KeyboardInterrupt):
        uampc.run(e, trials=1000, threads=2)
    # The workers finish the jobs they hold (64 trials each) and take no more.
    assert 1000 <= seen[0] < total / 10


def test_bad_config_raises_the_cli_message(cli, tmp_path, source):
    bad = tmp_path / "bad.yaml"
    bad.write_text((source / "configs" / "table1.yaml").read_text().replace("  horizon: 5", "  horizn: 5"))
    msg = cli("validate", bad, check=False)
    assert msg.returncode == 2
    with pytest.raises(uampc.ConfigError) as err:
        uampc.load(bad)
    assert msg.stderr == f"uampc: error: {err.value}\n"
    text = str(err.value)
    assert text.startswith(f"{bad}:14:3: unknown key 'controller.horizn'; did you mean 'controller.horizon'?")
    with pytest.raises(uampc.ConfigError, match="controller.Q"):
        uampc.load(source / TABLE1, {"controller.Q": -1})
    with pytest.raises(uampc.ConfigError, match="trials must be an integer >= 1"):
        uampc.run(uampc.load(source / TABLE1), trials=0)
    assert issubclass(uampc.ConfigError, ValueError) and issubclass(uampc.ControllerError, uampc.RunError)


def test_to_pandas(source):
    r = uampc.run(uampc.load(source / TABLE1, {"sweep": {"trajectory": ["A"]}, "output.per_step": False}))
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            r.to_pandas()
        return
    df = r.to_pandas()
    assert list(df.columns) == r.header and (df["bhu"].to_numpy() == r.table["bhu"]).all()


# --- kinematics and the ua-DARE ------------------------------------------------------------

CONFIGURATIONS = [
    ("0,0,0.3,0,0.7,0,-1,0", "0,0", "differential_drive"),
    ("0.4,-0.2,0.6,0.1,-1.5,0.3,0.9,-0.7", "1.5,-0.25", "differential_drive"),
    ("-2.9,1.1,-0.4,2.0,-0.3,-1.2,1.7,3.0", "-3,7", "unicycle"),
    ("1e-9,0,0,0,0,0,0,0", "0,0", "heading_only"),
]


@pytest.mark.parametrize("joints,base,model", CONFIGURATIONS)
def test_kinematics_equal_the_cli_bit_for_bit(cli, joints, base, model):
    # "-0" read as a float keeps its sign (json would read it as the integer 0).
    out = json.loads(cli("kinematics", "--joints", joints, "--base", base, "--base-model", model).stdout,
                     parse_int=float)
    robot = uampc.Robot(base_model=model)
    pose, jac = robot.pose_and_jacobian([float(v) for v in joints.split(",")], [float(v) for v in base.split(",")])
    assert jac.shape == (6, 9)
    assert [bits(v) for v in out["pose"]] == [bits(v) for v in pose]
    assert [[bits(v) for v in row] for row in out["jacobian"]] == [[bits(v) for v in row] for row in jac]
    assert np.array_equal(robot.pose(joints.split(","), base.split(",")), pose)


def test_kinematics_with_other_locks_equal_the_cli(cli):
    joints = "0.2,0.1,0.5,0,-1,0,0.8,0"
    out = json.loads(cli("kinematics", "--joints", joints, "--lock", "torso_lift_joint=0.3").stdout, parse_int=float)
    pose = uampc.Robot(locked={"torso_lift_joint": 0.3}).pose(joints.split(","))
    assert [bits(v) for v in out["pose"]] == [bits(v) for v in pose]
    assert bits(pose[2]) != bits(uampc.Robot().pose(joints.split(","))[2])


def test_robot_errors():
    with pytest.raises(uampc.ConfigError, match="joints .* must have shape \\(8,\\), got \\(7,\\)"):
        uampc.Robot().pose(np.zeros(7))
    with pytest.raises(uampc.ConfigError, match="unicycl"):
        uampc.Robot(base_model="unicycl")
    with pytest.raises(uampc.ConfigError, match="no_such.urdf"):
        uampc.Robot(urdf="no_such.urdf")


def horizon(seed=3, H=5):
    rng = np.random.default_rng(seed)
    B = 0.1 * rng.normal(size=(6, 9))
    ref = np.cumsum(0.01 * rng.normal(size=(H + 1, 6)), axis=0)
    e0 = 0.05 * rng.normal(size=6)
    return B, ref, e0


def test_ua_dare_solution_is_consistent():
    B, ref, e0 = horizon()
    s = uampc.ua_dare(B, ref, e0, Q=10000, R=1, mu=[0.0052, 0.0047, 0.0021], sigma=np.diag([0.014, 0.025, 0.01]) ** 2)
    assert s.plan.shape == (5, 9) and np.array_equal(s.u0, s.plan[0])
    assert math.isclose(s.cost, e0 @ s.P0 @ e0 + 2 * e0 @ s.p0 + s.c0, rel_tol=1e-12)
    n = uampc.ua_dare(B, ref, e0, Q=10000, R=1)
    assert not np.array_equal(n.u0, s.u0)  # the belief acts
    # Nothing to track and nothing expected: no input, no cost.
    z = uampc.ua_dare(B, np.zeros((4, 6)), np.zeros(6), Q=10000, R=1)
    assert z.plan.shape == (3, 9) and not z.u0.any() and z.cost == 0.0
    # A scalar, a diagonal and a full weight are the same weight.
    d = uampc.ua_dare(B, ref, e0, Q=[10000] * 6, R=np.eye(9))
    assert np.array_equal(d.plan, n.plan) and bits(d.cost) == bits(n.cost)


def test_ua_dare_errors():
    B, ref, e0 = horizon()
    with pytest.raises(uampc.ConfigError, match="B must have shape \\(6, 9\\), got \\(6, 8\\)"):
        uampc.ua_dare(B[:, :8], ref, e0)
    with pytest.raises(uampc.ConfigError, match="ref must be the window"):
        uampc.ua_dare(B, ref[:1], e0)
    with pytest.raises(uampc.ConfigError, match="R must be symmetric positive definite"):
        uampc.ua_dare(B, ref, e0, R=-1)
    with pytest.raises(uampc.ConfigError, match="Sigma"):
        uampc.ua_dare(B, ref, e0, sigma=-np.eye(3))
    with pytest.raises(uampc.ConfigError, match="finite"):
        uampc.ua_dare(B, ref, np.full(6, np.nan))


# --- controllers in Python -----------------------------------------------------------------


class PyUaDare:
    """The ua_dare kind written in Python on uampc.ua_dare: the model belief (BHU) or none (N-BHU)."""

    def __init__(self, ctx):
        self.ctx = ctx
        model = ctx.params["model"]
        self.mu = ctx.mu if model else np.zeros(3)
        self.sigma = ctx.sigma if model else np.zeros((3, 3))

    def plan(self, obs):
        s = uampc.ua_dare(obs.tau * obs.jacobian, obs.window(self.ctx.horizon), obs.error, self.ctx.Q, self.ctx.R,
                          self.mu, self.sigma)
        return s.u0, s.cost, [s.cost]


uampc.register_controller("py_ua_dare", PyUaDare, params={"model": True}, diagnostics=[("predicted", "cost", "J*")])

FOUR = {"controllers": {"bhu": {"kind": "ua_dare"}, "nbhu": {"kind": "ua_dare", "belief": "none"},
                        "pybhu": {"kind": "py_ua_dare"}, "pynbhu": {"kind": "py_ua_dare", "model": False}},
        "baseline": "nbhu", "output.per_step": False, "output.trials": True}


def test_python_ua_dare_reproduces_bhu_and_nbhu_bit_for_bit(source):
    e = uampc.load(source / TABLE1, FOUR)
    assert e.kinds == ["ua_dare", "ua_dare", "py_ua_dare", "py_ua_dare"]
    r = uampc.run(e, trials=2, threads=2)
    t = r.trials
    assert len(t["bhu"]) == 36
    assert [bits(v) for v in t["pybhu"]] == [bits(v) for v in t["bhu"]]
    assert [bits(v) for v in t["pynbhu"]] == [bits(v) for v in t["nbhu"]]
    assert not np.array_equal(t["bhu"], t["nbhu"])
    for part in ("tracking", "effort", "max_position_error"):
        assert np.array_equal(t[f"pybhu_{part}"], t[f"bhu_{part}"])


def test_python_controller_diagnostics_and_steps(source):
    e = uampc.load(source / TABLE1, dict(FOUR, sweep={"trajectory": ["C"], "controller.Q": [5000]}))
    r = uampc.run(e, per_step=True)
    s = r.steps[0, 0]
    assert np.array_equal(s["pybhu"]["u"], s["bhu"]["u"])
    predicted = s["pybhu"]["diagnostics"]["predicted"]
    assert predicted.shape == (400,) and np.isfinite(predicted).all() and predicted[0] > 0


def test_python_controller_resets_per_trial(source):
    made = []

    def factory(ctx):
        made.append(ctx.name)
        state = {"t": -1}

        def plan(obs):
            assert obs.t == state["t"] + 1, "a trial must start from a fresh controller"
            state["t"] = obs.t
            assert obs.history.shape == (obs.t + 1, 3) and np.array_equal(obs.history[-1], obs.h)
            return np.zeros(9)
        return plan

    uampc.register_controller("fresh", factory)
    e = uampc.load(source / TABLE1, {"controllers": {"still": {"kind": "fresh"}}, "baseline": "still",
                                     "sweep": {"trajectory": ["A"]}, "output.per_step": False})
    r = uampc.run(e, trials=5, threads=1, trial_rows=True)
    assert len(r.trials["still"]) == 5 and (r.trials["still"] > 0).all()
    assert len(made) >= 5


failing = failing_at


@pytest.mark.parametrize("name,result,message", [
    ("raising", ValueError("boom"), "at step 7: ValueError: boom"),
    ("shape", np.zeros(8), "at step 7: plan returned an input of shape \\(8,\\); it must have shape \\(9,\\)"),
    ("matrix", np.zeros((9, 1)), "at step 7: plan returned an input of shape \\(9, 1\\)"),
    ("nan", np.array([0, 0, np.nan, 0, 0, 0, 0, 0, 0]), "at step 7: plan returned u\\[2\\] = nan"),
    ("text", "go", "at step 7: plan returned <class 'str'> for the input; it must be 9 numbers"),
    ("none", None, "at step 7: plan returned None for the input"),
    ("diagnostics", (np.zeros(9), 1.0, [1.0]), "at step 7: plan returned diagnostics, but kind 'fail_diagnostics' declares none"),
    ("badcost", (np.zeros(9), float("inf")), "at step 7: plan returned a predicted cost of inf"),
])
def test_controller_errors_are_clear_and_write_nothing(source, tmp_path, name, result, message):
    uampc.register_controller(f"fail_{name}", failing(7, result))
    out = tmp_path / "out"
    e = uampc.load(source / TABLE1, {"controllers": {"bad": {"kind": f"fail_{name}"}, "nbhu": {"kind": "ua_dare"}},
                                     "baseline": "nbhu", "output.directory": str(out), "output.per_step": True})
    with pytest.raises(uampc.ControllerError, match=message) as err:
        uampc.run(e, per_step=True, threads=1)  # one thread: the first failure is grid point 0's
    assert "grid point 0" in str(err.value) and "trial 0" in str(err.value) and "controller 'bad'" in str(err.value)
    if isinstance(result, Exception):
        assert err.value.__cause__ is result
    assert not out.exists()


def test_factory_errors(source):
    def broken(ctx):
        raise KeyError("missing")

    uampc.register_controller("broken", broken)
    uampc.register_controller("not_a_controller", lambda ctx: 42)
    for kind, message in (("broken", "the factory of kind 'broken' raised while building it: KeyError"),
                          ("not_a_controller", "returned <class 'int'>, which has no plan")):
        e = uampc.load(source / TABLE1, {"controllers": {"c": {"kind": kind}}, "baseline": "c"})
        with pytest.raises(uampc.ControllerError, match=message):
            uampc.run(e)


def test_a_mujoco_error_raises_run_error_and_the_interpreter_lives_on(source, tmp_path, monkeypatch):
    # A stack too small for the constraint of a joint at its range: MuJoCo's own handler
    # would print "Press Enter to exit", read stdin and end the interpreter (fixes #29.9).
    model = (source / "data/fetch_mujoco.xml").read_text()
    compiler = '<compiler angle="radian" inertiafromgeom="false"/>'
    assert compiler in model
    (tmp_path / "small_stack.xml").write_text(model.replace(compiler, compiler + '<size nstack="300"/>'))
    monkeypatch.chdir(tmp_path)
    settings = {"sweep": {"trajectory": ["A"]}, "output.per_step": False,
                "robot.plant": "mujoco", "robot.mujoco.model": str(tmp_path / "small_stack.xml")}
    e = uampc.load(source / TABLE1, {**settings, "robot.initial.joints": {"shoulder_lift_joint": 1.518}})
    with pytest.raises(uampc.RunError, match=r"grid point 0.*trial 0: controller 'bhu' at step 0: .*MuJoCo failed in "
                                             r"mj_forward: .*[Ss]tack"):
        uampc.run(e, trials=1, threads=1)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    # The same model away from the range runs.
    r = uampc.run(uampc.load(source / TABLE1, settings), trials=1, threads=1)
    assert r.table["bhu"][0] > 0


def test_registration_rules(source):
    with pytest.raises(uampc.ConfigError, match="controller kind 'ua_dare' exists already"):
        uampc.register_controller("ua_dare", PyUaDare)
    with pytest.raises(uampc.ConfigError, match="the default must be a bool, an int or a float"):
        uampc.register_controller("strparam", PyUaDare, params={"x": "a"})
    # Parameters are read and checked from the experiment file like a C++ kind's.
    with pytest.raises(uampc.ConfigError, match="controllers.p.model must be true or false"):
        uampc.load(source / TABLE1, {"controllers": {"p": {"kind": "py_ua_dare", "model": 3}}, "baseline": "p"})
    with pytest.raises(uampc.ConfigError, match="did you mean 'controllers.p.model'"):
        uampc.load(source / TABLE1, {"controllers": {"p": {"kind": "py_ua_dare", "modl": True}}, "baseline": "p"})
    assert "py_ua_dare" in uampc.controller_kinds() and uampc.controller_kinds()[0] == "ua_dare"


def test_the_example_compares_on_the_same_draws(source, capsys):
    import importlib.util
    spec = importlib.util.spec_from_file_location("python_controller", source / "examples" / "python_controller.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    r = example.main(2)
    assert "learned" in capsys.readouterr().out
    plain = uampc.run(uampc.load(source / TABLE1, {"output.per_step": False}), trials=2)
    for c in ("bhu", "nbhu"):
        assert [bits(v) for v in r.table[c]] == [bits(v) for v in plain.table[c]]
    assert np.isfinite(r.table["learned"]).all() and not np.array_equal(r.table["learned"], r.table["bhu"])
