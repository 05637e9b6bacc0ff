#!/usr/bin/env python3
"""uampc.run against `uampc run` on the same experiment, and the steps per second of
controllers written in Python (docs/python.md, "Performance").

    PYTHONPATH=build/python /usr/bin/python3 scripts/bench_python.py [--trials 1000] [--runs 3]

Runs the CLI and uampc.run alternately, `--runs` times each, on configs/table1.yaml with
`--trials` trials (per-step files off), and prints the medians of wall and CPU time and
their ratios; then times Table I's 18 points with a Python controller that
returns zeros (the cost of a step's call into Python) and one that solves the ua-DARE
through uampc.ua_dare (the python_ua_dare of the tests), beside the C++ ua_dare kind.
"""

import argparse
import os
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
    a = ap.parse_args()
    config = ROOT / "configs" / "table1.yaml"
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

    uampc.register_controller("bench_zero", Zero)
    uampc.register_controller("bench_ua_dare", PyUaDare)
    # Ten trials of the 18 points, minus one trial's time: what a step costs, without what
    # preparing the points (reading the robot and the trajectories) costs once per run.
    steps = 18 * 400 * 9
    for kind in ("ua_dare", "bench_zero", "bench_ua_dare"):
        ex = uampc.load(config, {"controllers": {"c": {"kind": kind}}, "baseline": "c", "output.per_step": False})
        times = []
        for _ in range(a.runs):
            t = []
            for trials in (1, 10):
                t0 = time.perf_counter()
                uampc.run(ex, trials=trials, threads=1)
                t.append(time.perf_counter() - t0)
            times.append(t[1] - t[0])
        t = statistics.median(times)
        print(f"kind {kind}: {steps / t:.0f} steps/s ({1e6 * t / steps:.2f} us per step, one thread, median of {a.runs})")


if __name__ == "__main__":
    sys.exit(main())
