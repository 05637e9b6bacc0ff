"""uampc.run as researchers use it: each run keeps its own failures, runs the experiment it
was given, hands each factory call its own parameters, keeps to the CLI's limits, stops
promptly on Ctrl-C and never takes the process down at exit; the values handed in and out
are checked (fixes #32.1-#32.11)."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import uampc
from conftest import bits, failing_at

TABLE1 = "configs/table1.yaml"
ONE_POINT = {"sweep": {"trajectory": ["A"]}, "output.per_step": False}


zeros_after = failing_at


# --- #32.1: a run's failures are its own -------------------------------------------------


def test_a_controllers_failure_keeps_its_cause_while_other_runs_run(source):
    uampc.register_controller("fails_at_3", zeros_after(3, ValueError("boom")))
    bad = uampc.load(source / TABLE1, dict(ONE_POINT, controllers={"bad": {"kind": "fails_at_3"}}, baseline="bad"))
    other = uampc.load(source / TABLE1, ONE_POINT)
    stop = threading.Event()

    def keep_running():
        while not stop.is_set():
            uampc.run(other, trials=2, threads=1)

    runners = [threading.Thread(target=keep_running) for _ in range(2)]
    for t in runners:
        t.start()
    try:
        lost = 0
        for _ in range(20):
            with pytest.raises(uampc.ControllerError) as err:
                uampc.run(bad, threads=1)
            lost += not isinstance(err.value.__cause__, ValueError)
    finally:
        stop.set()
        for t in runners:
            t.join()
    assert lost == 0


# --- #32.2: run uses the experiment it is given ------------------------------------------


def test_run_with_trials_uses_the_loaded_experiment_not_the_file(source, tmp_path, monkeypatch):
    text = (source / TABLE1).read_text().replace("../data", str(source / "data"))
    text = "\n".join(line for line in text.splitlines() if "reference:" not in line and "directory:" not in line)
    (tmp_path / "exp.yaml").write_text(text)
    monkeypatch.chdir(tmp_path)
    e = uampc.load("exp.yaml", ONE_POINT)
    expected = uampc.run(e, trials=3, threads=1)
    (tmp_path / "exp.yaml").write_text(text.replace("seed: 1", "seed: 7"))
    again = uampc.run(e, trials=3, threads=1)
    assert e.seed == 1
    assert [bits(v) for v in again.table["bhu"]] == [bits(v) for v in expected.table["bhu"]]
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    os.chdir(elsewhere)
    moved = uampc.run(e, trials=3, threads=1)
    assert [bits(v) for v in moved.table["bhu"]] == [bits(v) for v in expected.table["bhu"]]
    assert set(moved.table["trials"]) == {3}


# --- #32.3: each factory call gets its own parameters ------------------------------------


def test_each_factory_call_gets_its_own_params(source):
    seen = []

    def adapting(ctx):
        seen.append(ctx.params["gain"])
        ctx.params["gain"] *= 2  # adapts in place: must not reach the next trial
        return lambda obs: np.zeros(9)

    uampc.register_controller("adapting", adapting, params={"gain": 0.5})
    e = uampc.load(source / TABLE1, dict(ONE_POINT, controllers={"a": {"kind": "adapting"}}, baseline="a"))
    uampc.run(e, trials=5, threads=1)
    assert seen == [0.5] * len(seen)
    # Once per trial, and once per grid point for the check before the run.
    assert len(seen) == 5 + 1


# --- #32.4 and the file's output keys: the CLI's limits, and what is kept ----------------


def test_the_cli_limits_apply_unless_forced(source):
    e = uampc.load(source / TABLE1)
    start = time.monotonic()
    with pytest.raises(uampc.ConfigError, match=r"more than 10 GB.*pass force=True"):
        uampc.run(e, trials=100000, per_step=True)
    with pytest.raises(uampc.ConfigError, match="closed-loop steps"):
        uampc.run(e, trials=100000, per_step=False)
    assert time.monotonic() - start < 5


def test_trial_rows_and_steps_are_kept_as_the_file_or_the_call_says(source):
    e = uampc.load(source / TABLE1, {"sweep": {"trajectory": ["A"], "controller.Q": [5000], "human.scale": [1]}})
    assert e.per_step and not e.trial_rows
    r = uampc.run(e, trials=2)
    assert r.trials is None and sorted(r.steps) == [(0, 0), (0, 1)]
    with pytest.raises(ValueError, match="trial_rows=True"):
        r.to_pandas("trials")
    r = uampc.run(e, trials=2, per_step=False, trial_rows=True)
    assert r.steps == {} and len(r.trials["bhu"]) == 2
    kept = uampc.run(uampc.load(source / TABLE1, dict(ONE_POINT, **{"output.trials": True})), trials=2)
    assert len(kept.trials["bhu"]) == 2 and kept.steps == {}


# --- #32.5 and #32.6: Ctrl-C and the interpreter's exit ----------------------------------


def python_script(source, body):
    """Runs `body` in a new interpreter after it has loaded `e`: Table I with BHU and a
    Python controller returning zeros."""
    head = f"""
import os, signal, sys, threading, time
import numpy as np
import uampc
uampc.register_controller("zeros", lambda ctx: (lambda obs: np.zeros(9)))
e = uampc.load({str(source / TABLE1)!r}, {{"output.per_step": False, "baseline": "bhu",
               "controllers": {{"bhu": {{"kind": "ua_dare"}}, "py": {{"kind": "zeros"}}}}}})
"""
    return subprocess.run([sys.executable, "-c", head + textwrap.dedent(body)], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize("ending", ["exit", "interrupt"])
def test_the_interpreter_exits_cleanly_while_a_thread_runs(source, ending):
    body = textwrap.dedent("""
        t = threading.Thread(target=lambda: uampc.run(e, trials=100000, threads=2, force=True), daemon=True)
        t.start()
        time.sleep(1.5)
    """) + ("sys.exit(0)\n" if ending == "exit" else
            "threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()\nt.join()\n")
    p = python_script(source, body)
    assert p.returncode in ((0,) if ending == "exit" else (-signal.SIGINT, 128 + signal.SIGINT)), p.stderr
    assert "terminate" not in p.stderr and "Fatal" not in p.stderr


def test_ctrl_c_interrupts_a_step_that_never_returns(source):
    p = python_script(source, """
        def hang(ctx):
            def plan(obs):
                if obs.t == 10:
                    while True:
                        pass
                return np.zeros(9)
            return plan
        uampc.register_controller("hang", hang)
        h = uampc.load(e.config_file, {"output.per_step": False, "controllers": {"h": {"kind": "hang"}},
                                       "baseline": "h"})
        threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        start = time.monotonic()
        try:
            uampc.run(h, threads=2)
        except KeyboardInterrupt:
            print("interrupted after", time.monotonic() - start)
    """)
    assert p.returncode == 0 and "interrupted after" in p.stdout, p.stderr
    assert float(p.stdout.split()[-1]) < 10


def test_keyboard_interrupt_stops_within_a_trial(source):
    # Steps each worker thread takes after Ctrl-C: fewer than one trial's (400) per
    # thread, where waiting for the job in progress would be most of a 64-trial job.
    seen = {"steps": 0, "after": {}}
    lock = threading.Lock()

    def factory(ctx):
        def plan(obs):
            with lock:
                seen["steps"] += 1
                if seen["steps"] == 200:
                    os.kill(os.getpid(), signal.SIGINT)
                elif seen["steps"] > 200:
                    me = threading.get_ident()
                    seen["after"][me] = seen["after"].get(me, 0) + 1
            if seen["steps"] <= 200:
                end = time.perf_counter() + 0.0005  # a 0.5 ms step that holds the GIL
                while time.perf_counter() < end:
                    pass
            else:
                # After Ctrl-C the steps let the main thread take the GIL and see the
                # signal, so the count measures the stop, not how a loaded machine
                # schedules the GIL among spinning threads.
                time.sleep(0.002)
            return np.zeros(9)
        return plan

    uampc.register_controller("half_ms", factory)
    e = uampc.load(source / TABLE1, {"controllers": {"slow": {"kind": "half_ms"}}, "baseline": "slow",
                                     "output.per_step": False})
    with pytest.raises(KeyboardInterrupt):
        uampc.run(e, trials=64, threads=2)
    assert max(seen["after"].values(), default=0) < 400


# --- #32.7 and #32.8: overrides from Python values ---------------------------------------


def test_grid_labels_from_python_lists_are_the_names(source):
    e = uampc.load(source / TABLE1, {"sweep": {"trajectory": ["A", "B"], "controller.Q": [5000], "human.scale": [1]}})
    assert [g["trajectory"] for g in e.grid] == ["A", "B"]
    # Strings that YAML would read as something else stay strings.
    assert uampc._yaml_text(["1e4", "true", "a b"]) == '["1e4", "true", "a b"]'


def test_numpy_scalars_are_accepted_in_overrides(source):
    e = uampc.load(source / TABLE1, {"sweep": {"trajectory": ["A"], "controller.Q": [np.int64(5000), np.float32(2500)],
                                               "human.scale": np.array([1.0])},
                                     "output.per_step": np.bool_(False), "human.scale": np.float64(2)})
    assert [g["controller.Q"] for g in e.grid] == [5000, 2500.0] and not e.per_step


# --- #32.9 and #32.10: what a Python kind declares and returns ---------------------------


@pytest.mark.parametrize("params,diagnostics,message", [
    ({}, ["cost", "cost"], "declares the diagnostic 'cost' twice"),
    ({}, [""], "the diagnostic name '' is not a name"),
    ({"": 1.0}, [], "the parameter name '' is not a name"),
    ({"kind": 1.0}, [], "a parameter cannot be named 'kind'"),
])
def test_registration_refuses_names_that_cannot_work(params, diagnostics, message):
    with pytest.raises(uampc.ConfigError, match=message):
        uampc.register_controller("badly_named", lambda ctx: None, params=params, diagnostics=diagnostics)
    assert "badly_named" not in uampc.controller_kinds()


@pytest.mark.parametrize("name,result,message", [
    ("strings", ["1.5"] * 9, "plan returned <class 'list'> for the input; it must be 9 numbers"),
    ("complex", np.zeros(9, dtype=complex), "plan returned <class 'numpy.ndarray'> of dtype complex128 for the input"),
    ("strcost", (np.zeros(9), "1.5"), "plan returned a predicted cost that is not a number: <class 'str'>"),
    ("complexcost", (np.zeros(9), 1 + 0j), "predicted cost that is not a number: <class 'complex'>"),
])
def test_plan_returns_that_are_not_real_numbers_are_refused(source, name, result, message):
    uampc.register_controller(f"returns_{name}", zeros_after(2, result))
    e = uampc.load(source / TABLE1, dict(ONE_POINT, controllers={"c": {"kind": f"returns_{name}"}}, baseline="c"))
    with pytest.raises(uampc.ControllerError, match=message):
        uampc.run(e, threads=1)


# --- #32.11: the ua-DARE's overflow -------------------------------------------------------


def test_ua_dare_refuses_a_solve_that_overflows():
    with pytest.raises(uampc.RunError, match="overflowed"):
        uampc.ua_dare(np.full((6, 9), 1e200), np.ones((6, 6)), np.ones(6), Q=1, R=1)
