#!/usr/bin/env python3
"""uampc.run against `uampc run` on the same experiment, the steps per second of
controllers written in Python, and one ua-DARE solve from Python against the C++ solve
(docs/python.md, "Performance").

    PYTHONPATH=build/python /usr/bin/python3 scripts/bench_python.py [--trials 1000] [--runs 3]
        [--only run,steps,solve]

run: the CLI and uampc.run alternately, `--runs` times each, on configs/table1.yaml with
`--trials` trials (per-step files off): the medians of wall and CPU time and their ratios.
steps: Table I's 18 points on one thread with the C++ ua_dare kind, a Python controller
returning zeros (the cost of a step's call into Python), and Python BHU written three ways:
on uampc.ua_dare (one solve per call), on a prepared uampc.UaDareSolver's solve(B, ref, e0,
mu, sigma) and on its plan(obs) (the last two when the module has them).
solve: the per-call time of those Python solves on paper-like horizons (H = 5) beside the
C++ solve of bench_ua_dare (BM_UaDare/5, when --bench-ua-dare finds it).
"""

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import uampc

ROOT = Path(__file__).resolve().parents[1]


def cpu_self():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def cpu_children():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=1000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--uampc", default=str(ROOT / "build" / "uampc"))
    ap.add_argument("--bench-ua-dare", default=str(ROOT / "build" / "bench_ua_dare"))
    ap.add_argument("--only", default="run,steps,solve")
    a = ap.parse_args()
    only = set(a.only.split(","))
    config = ROOT / "configs" / "table1.yaml"
    print(f"module: {uampc.__file__}")
    if "run" in only:
        bench_run(a, config)
    if "steps" in only:
        bench_steps(a, config)
    if "solve" in only:
        bench_solve(a)


def bench_run(a, config):
    e = uampc.load(config, {"output.per_step": False})
    cli, py = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.runs):
            t0, c0 = time.perf_counter(), cpu_children()
            subprocess.run([a.uampc, "run", str(config), "--trials", str(a.trials), "--threads", str(a.threads),
                            "--set", "output.per_step=false", "--out", os.path.join(tmp, f"o{i}"), "--quiet"],
                           check=True, stdout=subprocess.DEVNULL)
            cli.append((time.perf_counter() - t0, cpu_children() - c0))
            t0, c0 = time.perf_counter(), cpu_self()
            uampc.run(e, trials=a.trials, threads=a.threads or None)
            py.append((time.perf_counter() - t0, cpu_self() - c0))
            print(f"run {i + 1}: cli {cli[-1][0]:.2f} s wall, {cli[-1][1]:.2f} s cpu; "
                  f"uampc.run {py[-1][0]:.2f} s wall, {py[-1][1]:.2f} s cpu", flush=True)
    for k, what in ((0, "wall"), (1, "cpu")):
        mc, mp = statistics.median(r[k] for r in cli), statistics.median(r[k] for r in py)
        print(f"median {what}: cli {mc:.2f} s, uampc.run {mp:.2f} s, ratio uampc.run / cli {mp / mc:.4f}")


def bench_steps(a, config):
    class Zero:
        def __init__(self, ctx):
            pass

        def plan(self, obs):
            return np.zeros(9)

    class PyUaDare:
        def __init__(self, ctx):
            self.ctx = ctx

        def plan(self, obs):
            c = self.ctx
            s = uampc.ua_dare(obs.tau * obs.jacobian, obs.window(c.horizon), obs.error, c.Q, c.R, c.mu, c.sigma)
            return s.u0, s.cost

    class PreparedSolve:
        def __init__(self, ctx):
            self.solver = uampc.UaDareSolver(ctx.Q, ctx.R, ctx.horizon)
            self.H, self.mu, self.sigma = ctx.horizon, ctx.mu, ctx.sigma

        def plan(self, obs):
            s = self.solver.solve(obs.tau * obs.jacobian, obs.window(self.H), obs.error, self.mu, self.sigma)
            return s.u0, s.cost

    class PreparedPlan:
        def __init__(self, ctx):
            self.solver = uampc.UaDareSolver(ctx.Q, ctx.R, ctx.horizon)
            self.mu, self.sigma = ctx.mu, ctx.sigma

        def plan(self, obs):
            s = self.solver.plan(obs, self.mu, self.sigma)
            return s.u0, s.cost

    uampc.register_controller("bench_zero", Zero)
    uampc.register_controller("bench_ua_dare", PyUaDare)
    kinds = ["ua_dare", "bench_zero", "bench_ua_dare"]
    if hasattr(uampc, "UaDareSolver"):
        uampc.register_controller("bench_prepared_solve", PreparedSolve)
        uampc.register_controller("bench_prepared_plan", PreparedPlan)
        kinds += ["bench_prepared_solve", "bench_prepared_plan"]
    # Ten trials of the 18 points, minus one trial's time: what a step costs, without what
    # preparing the points (reading the robot and the trajectories) costs once per run.
    steps = 18 * 400 * 9
    per_step = {}
    for kind in kinds:
        ex = uampc.load(config, {"controllers": {"c": {"kind": kind}}, "baseline": "c", "output.per_step": False})
        times = []
        for _ in range(a.runs):
            t = []
            for trials in (1, 10):
                t0 = time.process_time()  # CPU time: the machine may be shared
                uampc.run(ex, trials=trials, threads=1)
                t.append(time.process_time() - t0)
            times.append(t[1] - t[0])
        t = statistics.median(times)
        per_step[kind] = 1e6 * t / steps
        print(f"kind {kind}: {steps / t:.0f} steps/s ({per_step[kind]:.2f} us CPU per step, one thread, median of "
              f"{a.runs}; {per_step[kind] / per_step['ua_dare']:.2f} x the C++ kind)", flush=True)


def bench_solve(a):
    # Paper-like horizons as bench_ua_dare makes them: B = tau J with tau = 0.1, a reference
    # moving a few millimetres per step, the paper's mu and Sigma.
    rng = np.random.default_rng(20240611)
    H = 5
    cases = []
    for _ in range(8):
        B = 0.1 * rng.normal(size=(6, 9))
        ref = np.vstack([np.zeros(6), np.cumsum(0.005 * rng.normal(size=(H, 6)), axis=0)])
        cases.append((B, ref, 0.01 * rng.normal(size=6)))
    Q, R = 1e4 * np.eye(6), np.eye(9)
    mu, sigma = np.array([0.0052, 0.0047, 0.0021]), np.diag([0.014, 0.025, 0.010]) ** 2
    calls = 20000

    def timed(f):
        best = []
        for _ in range(max(a.runs, 3)):
            t0 = time.process_time()
            for i in range(calls):
                B, ref, e0 = cases[i & 7]
                f(B, ref, e0)
            best.append((time.process_time() - t0) / calls * 1e6)
        return statistics.median(best)

    # The loop and the lambda's call, subtracted from each figure: the call's own cost.
    harness = timed(lambda B, ref, e0: None)
    figures = {"uampc.ua_dare": timed(lambda B, ref, e0: uampc.ua_dare(B, ref, e0, Q, R, mu, sigma)) - harness}
    if hasattr(uampc, "UaDareSolver"):
        solver = uampc.UaDareSolver(Q, R, H)
        figures["UaDareSolver.solve"] = timed(lambda B, ref, e0: solver.solve(B, ref, e0, mu, sigma)) - harness
    cpp = None
    if os.path.exists(a.bench_ua_dare):
        out = subprocess.run([a.bench_ua_dare, "--benchmark_filter=BM_UaDare/5$", "--benchmark_repetitions=3",
                              "--benchmark_report_aggregates_only=true", "--benchmark_color=false"],
                             capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            # BM_UaDare/5_median   <time> ns   <cpu> ns   <iterations> ...
            m = re.match(r"BM_UaDare/5_median\s+([0-9.]+) ns\s+([0-9.]+) ns", re.sub(r"\x1b\[[0-9;]*m", "", line))
            if m:
                cpp = float(m.group(2)) / 1000.0
    if cpp:
        print(f"C++ solve (bench_ua_dare BM_UaDare/5, CPU time, median of 3): {cpp:.2f} us")
    for name, us in figures.items():
        print(f"{name}: {us:.2f} us CPU per call (H = 5, median of {max(a.runs, 3)} x {calls}, less the loop's "
              f"{harness:.2f} us)"
              + (f", {us / cpp:.2f} x the C++ solve" if cpp else ""))


if __name__ == "__main__":
    sys.exit(main())
