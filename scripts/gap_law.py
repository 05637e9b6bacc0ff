#!/usr/bin/env python3
"""The gap N-BHU - BHU predicted by the linear analysis of docs/gap_law.md, beside the
gap a `uampc run` measured.

    python3 scripts/gap_law.py OUT_DIR [--uampc BIN] [--csv FILE] [--figure FILE]
                                       [--check-tolerance X]
    python3 scripts/gap_law.py --self-test

OUT_DIR is the output of a run of the bhu/nbhu pair (configs/gap_law.yaml). From its
manifest.yaml the script takes the robot, tau, T, R, the trajectory files and, for axes
that are not swept, H and mu (only trajectory, controller.Q, controller.horizon, human.mu
and human.scale may be swept); from table.csv one row per grid point (the measured paired
gap `diff` with its 95% CI, over all trials). With OUT_DIR/trials.csv (output.trials) it
also measures over the trials in which neither controller lost the board (the
`unreachable` flags): their mean with a Student-t 95% CI and their median with an
order-statistic 95% CI; those are what the summary, the figure and --check-tolerance use,
and a point where fewer than half the trials kept tracking is outside the law's domain.
B = tau J at the initial configuration comes from `uampc kinematics`. For every point it
predicts the expected gap of the two linear (B fixed) closed loops and the standard
deviation of one trial's noise term (beside the measured spread of the tracking trials'
gaps and the rank correlation of a trial's gaps across q), writes
OUT_DIR/gap_law.csv (or --csv) and the figure docs/figures/gap_law.png (or --figure), and
prints a summary.

--check-tolerance X: exit 1 unless every point is in the law's domain and its prediction
lies within the measured 95% CI widened by X times the prediction on each side (the e2e
test's check).
--check-spread X: exit 1 unless every point is in the law's domain and the measured
spread of one trial's gap (IQR / 1.349 of the tracking trials) lies within X times the
predicted standard deviation of the noise term of it.
--self-test: checks the predictor against the closed forms for H = 1 with B B' = b^2 I
(to 1e-10) and against the deadbeat limit; exits 1 on failure.

Exit status: 0 on success; 2 on a missing input or a wrong command line; 1 on a malformed
input or a failed check. Uses only Debian's python3-numpy and python3-matplotlib.
"""

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys

import uampc_outputs as uo

PAPER_MU = (0.0052, 0.0047, 0.0021)


uo.rerun_under_system_python("gap_law", install="python3-numpy and python3-matplotlib")

import numpy as np  # noqa: E402

D = np.vstack([np.eye(3), np.zeros((3, 3))])  # a position offset as a pose (model.md)


class InputError(Exception):
    """A malformed input: exit 1."""


def read_rows(path):
    try:
        return uo.read_rows(path)
    except uo.OutputError as e:
        raise InputError(str(e))


# ---------------------------------------------------------------- the predictor

def first_stage(B, Q, R, H):
    """The ua-DARE of model.md with B fixed, written as the first control of the horizon:
    u*(0) = -K e0 - sum_k F[k] d_k, with d_k = r(k) - r(k+1) - D mu. Since P_k does not
    depend on the reference or mu, K and F do not either; p_k is linear in the d's."""
    n = B.shape[0]
    P = [None] * (H + 1)
    M = [None] * H
    P[H] = Q
    for k in range(H - 1, -1, -1):
        Pn = P[k + 1]
        M[k] = np.linalg.solve(R + B.T @ Pn @ B, B.T)
        P[k] = Q + Pn - Pn @ B @ M[k] @ Pn
    K = M[0] @ P[1]
    # p_1 = sum_{k>=1} T_1 ... T_k P_{k+1} d_k with T_j = I - P_{j+1} B M_j (the p recursion)
    F = [M[0] @ P[1]]
    chain = np.eye(n)
    for k in range(1, H):
        chain = chain @ (np.eye(n) - P[k + 1] @ B @ M[k])
        F.append(M[0] @ chain @ P[k + 1])
    return K, F


def mean_run_costs(B, Q, R, K, F, mu_true, mu_belief, r, e0):
    """Total cost of the mean closed loop (every human step equal to mu) of the controller
    believing mu_belief, on the nominal r(0..T), B fixed. The noise enters both controllers'
    errors identically, so differences of these costs are the expected paired gap."""
    T = len(r) - 1
    H = len(F)
    dr = np.zeros((T + H, r.shape[1]))
    dr[:T] = r[:-1] - r[1:]  # beyond the end the reference holds its last sample
    ff = np.zeros((T, B.shape[1]))
    for k in range(H):
        ff -= dr[k:k + T] @ F[k].T
    ff += sum(F[k] @ D @ mu_belief for k in range(H))  # -F_k d_k carries + F_k D mu_belief
    e = e0.copy()
    track = effort = 0.0
    drift = D @ mu_true
    for t in range(T):
        u = -K @ e + ff[t]
        e = e + B @ u + dr[t] - drift
        track += e @ Q @ e
        effort += u @ R @ u
    return track, effort


def mean_run_path(B, K, F, mu_true, mu_belief, r, e0):
    """The mean closed loop of mean_run_costs as paths: e(1..T) and u(0..T-1)."""
    T = len(r) - 1
    H = len(F)
    dr = np.zeros((T + H, r.shape[1]))
    dr[:T] = r[:-1] - r[1:]
    ff = np.zeros((T, B.shape[1]))
    for k in range(H):
        ff -= dr[k:k + T] @ F[k].T
    ff += sum(F[k] @ D @ mu_belief for k in range(H))
    e = e0.copy()
    es, us = [], []
    drift = D @ mu_true
    for t in range(T):
        u = -K @ e + ff[t]
        e = e + B @ u + dr[t] - drift
        us.append(u)
        es.append(e)
    return np.array(es), np.array(us)


def noise_spread(B, Q, R, H, mu, sigma, r, e0):
    """The standard deviation of the one-trial gap's noise term (docs/gap_law.md, "One
    trial"), exact for the linear loops, and its steady-state closed form. In one trial both
    errors carry the same noise response n(t) = -sum_{s<=t} A^(t-s) D w(s) (w the human's
    steps less mu, covariance sigma = q Sigma), so the gap is the expected gap plus
    X = 2 sum_t n(t)' Q Delta(t) - 2 sum_t n(t)' K' R Gamma(t) = sum_s g_s' w(s), with
    g_s = -2 D' y_s, y_s = lambda(s) + A' y_(s+1), lambda(t) = Q Delta(t) - K' R Gamma(t);
    Var X = sum_s g_s' sigma g_s. Steady state: g = -2 D' (B K)^-T Q Delta_inf, so
    Var X -> 4 T (D' (B K)^-T Q Delta_inf)' sigma (...)."""
    K, F = first_stage(B, Q, R, H)
    mu = np.asarray(mu, dtype=float)
    zero = np.zeros(3)
    eN, uN = mean_run_path(B, K, F, mu, zero, r, e0)
    eB, uB = mean_run_path(B, K, F, mu, mu, r, e0)
    Delta, Gamma = eN - eB, uN - uB          # Delta(t) at t = 1..T, Gamma(t) at t = 0..T-1
    T = len(Delta)
    A = np.eye(B.shape[0]) - B @ K
    lam = Delta @ Q                           # row t-1: Q Delta(t), t = 1..T
    lam[:-1] -= Gamma[1:] @ R @ K             # n(t) enters u(t) = ... - K n(t), t = 1..T-1
    var = 0.0
    y = np.zeros(B.shape[0])
    for t in range(T - 1, -1, -1):            # s = T..1
        y = lam[t] + A.T @ y
        g = -2 * D.T @ y
        var += g @ sigma @ g
    BK = B @ K
    delta = sum(Fk for Fk in F) @ D @ mu
    Dl = -np.linalg.solve(BK, B @ delta)
    g_inf = -2 * D.T @ np.linalg.solve(BK.T, Q @ Dl)
    return {"sd": math.sqrt(var), "sd_steady": math.sqrt(T * g_inf @ sigma @ g_inf)}


def predict(B, Q, R, H, mu, r, e0):
    """Predicted expected gap N-BHU - BHU over the run, and its parts (docs/gap_law.md)."""
    K, F = first_stage(B, Q, R, H)
    mu = np.asarray(mu, dtype=float)
    zero = np.zeros(3)
    nb = sum(mean_run_costs(B, Q, R, K, F, mu, zero, r, e0))
    bh = sum(mean_run_costs(B, Q, R, K, F, mu, mu, r, e0))
    # the same without the nominal trajectory (r constant, e0 = 0): the part quadratic in mu
    flat = np.repeat(r[:1], len(r), axis=0)
    z6 = np.zeros(6)
    mu_only = (sum(mean_run_costs(B, Q, R, K, F, mu, zero, flat, z6))
               - sum(mean_run_costs(B, Q, R, K, F, mu, mu, flat, z6)))
    law = steady_state(B, Q, K, F, mu)
    T = len(r) - 1
    return {"predicted": nb - bh, "mu_only": mu_only, "cross": nb - bh - mu_only,
            "steady": T * law["per_step"], "kappa": law["kappa"], "lead": law["lead"]}


def steady_state(B, Q, K, F, mu):
    """The steady state of the linear loops: Delta_inf = e_N - e_B = -(B K)^-1 B delta,
    N-BHU's lag e_N = -(B K)^-1 D mu, equal mean inputs, gap per step
    2 e_N' Q Delta - Delta' Q Delta."""
    mu = np.asarray(mu, dtype=float)
    BK = B @ K
    delta = sum(Fk for Fk in F) @ D @ mu
    Dl = -np.linalg.solve(BK, B @ delta)
    eN = -np.linalg.solve(BK, D @ mu)
    per_step = 2 * eN @ Q @ Dl - Dl @ Q @ Dl
    eig = np.linalg.eigvals(BK)
    m = D @ mu
    lead = float(-(Dl @ m) / (m @ m)) if m @ m > 0 else float("nan")
    return {"per_step": per_step, "kappa": float(np.min(eig.real)), "lead": lead}


# ---------------------------------------------------------------- self-test

def closed_form_h1(Qs, r, b, mu, T):
    """H = 1, B B' = b^2 I, Q = Qs I, R = r I: a = 1 - kappa, s_t = 1 - a^t;
    Delta(t) = -s_t D mu, e_N(t) = -s_t D mu / kappa, Gamma(t) = -a^t K D mu,
    |K D mu|_R^2 = Qs kappa a |mu|^2. Gap = sum_{t=1..T} Qs m s_t^2 (2 - kappa) / kappa
    - sum_{t=0..T-1} Qs a m (2 s_t a^t + kappa a^2t), summed in closed form."""
    kappa = Qs * b * b / (r + Qs * b * b)
    a = 1.0 - kappa
    m = float(np.dot(mu, mu))

    def geo(x, lo, hi):  # sum_{t=lo..hi} x^t
        return sum(x ** t for t in range(lo, hi + 1)) if x == 1 else (x ** lo - x ** (hi + 1)) / (1 - x)

    s2 = T - 2 * geo(a, 1, T) + geo(a * a, 1, T)          # sum_{t=1..T} s_t^2
    sa = geo(a, 0, T - 1) - geo(a * a, 0, T - 1)            # sum_{t=0..T-1} s_t a^t
    a2 = geo(a * a, 0, T - 1)                               # sum_{t=0..T-1} a^2t
    total = Qs * m * s2 * (2 - kappa) / kappa - Qs * a * m * (2 * sa + kappa * a2)
    return total, Qs * m * (2 - kappa) / kappa, kappa


def self_test():
    rng = np.random.default_rng(20261216)
    fails = []

    def check(name, got, want, rel):
        err = abs(got - want) / max(abs(want), 1e-300)
        ok = err <= rel
        print(f"{'ok  ' if ok else 'FAIL'} {name}: predictor {got:.15g}, closed form {want:.15g}, "
              f"relative error {err:.2e} (tolerance {rel:g})")
        if not ok:
            fails.append(name)

    T = 400
    mu = np.array(PAPER_MU)
    for Qs, r, b in ((10000.0, 1.0, 0.1), (1000.0, 1.0, 0.05), (50.0, 2.0, 0.2)):
        U, _ = np.linalg.qr(rng.standard_normal((9, 9)))
        V, _ = np.linalg.qr(rng.standard_normal((6, 6)))
        B = b * V @ U[:6, :]  # B B' = b^2 I6, B otherwise random
        Q, R = Qs * np.eye(6), r * np.eye(9)
        flat = np.zeros((T + 1, 6))
        p = predict(B, Q, R, 1, mu, flat, np.zeros(6))
        total, per_step, kappa = closed_form_h1(Qs, r, b, mu, T)
        check(f"H=1 total, Q={Qs:g} r={r:g} b={b:g} (kappa {kappa:.6f})", p["predicted"], total, 1e-10)
        check(f"H=1 steady state per step, Q={Qs:g} r={r:g} b={b:g}", p["steady"] / T, per_step, 1e-10)
        check(f"H=1 kappa, Q={Qs:g} r={r:g} b={b:g}", p["kappa"], kappa, 1e-10)
        # The one-trial noise term in steady state: 2 Q / kappa sqrt(T mu' Sigma mu).
        sigma = np.diag(np.square([0.014, 0.025, 0.010]))
        sp = noise_spread(B, Q, R, 1, mu, sigma, flat, np.zeros(6))
        check(f"H=1 steady one-trial sd, Q={Qs:g} r={r:g} b={b:g}", sp["sd_steady"],
              2 * Qs / kappa * math.sqrt(T * mu @ sigma @ mu), 1e-10)
    # The noise term of one trial, X = gap - expected gap, is sum_s g_s' w(s): two linear
    # loops run on the same drawn steps, their gap less the mean runs' gap, and the variance
    # of X from many draws against the predicted sd (H = 5, a random B, the trajectory's
    # own reference: 2000 draws, 5%).
    T2, H = 60, 5
    B = 0.1 * rng.standard_normal((6, 9))
    Q, R = 300.0 * np.eye(6), np.eye(9)
    r = np.cumsum(0.01 * rng.standard_normal((T2 + 1, 6)), axis=0)
    e0 = 0.01 * rng.standard_normal(6)
    sigma = np.diag(np.square([0.014, 0.025, 0.010]))
    K, F = first_stage(B, Q, R, H)
    eN, uN = mean_run_path(B, K, F, mu, np.zeros(3), r, e0)
    eB, uB = mean_run_path(B, K, F, mu, mu, r, e0)
    gap0 = (np.einsum("ti,ij,tj->", eN, Q, eN) + np.einsum("ti,ij,tj->", uN, R, uN)
            - np.einsum("ti,ij,tj->", eB, Q, eB) - np.einsum("ti,ij,tj->", uB, R, uB))
    A = np.eye(6) - B @ K
    L = np.linalg.cholesky(sigma)
    xs = []
    for _ in range(2000):
        w = rng.standard_normal((T2, 3)) @ L.T
        n = np.zeros(6)
        ns = []
        for t in range(T2):
            n = A @ n - D @ w[t]
            ns.append(n)
        ns = np.array(ns)                       # n(1..T)
        nu = -np.vstack([np.zeros(6), ns[:-1]]) @ K.T  # the inputs' noise, u(0..T-1)
        e1, e2, u1, u2 = eN + ns, eB + ns, uN + nu, uB + nu
        g = (np.einsum("ti,ij,tj->", e1, Q, e1) + np.einsum("ti,ij,tj->", u1, R, u1)
             - np.einsum("ti,ij,tj->", e2, Q, e2) - np.einsum("ti,ij,tj->", u2, R, u2))
        xs.append(g - gap0)
    sp = noise_spread(B, Q, R, H, mu, sigma, r, e0)
    check("one-trial sd, linear loops on drawn steps (2000 draws)", float(np.std(xs)), sp["sd"], 0.05)
    # Deadbeat limit (R -> 0): any full-rank B, any H, any Q: gap -> T mu' D' Q D mu.
    for H in (1, 5, 10):
        B = 0.1 * rng.standard_normal((6, 9))
        A = rng.standard_normal((6, 6))
        Q = 1000.0 * (A @ A.T / 6 + np.eye(6))
        R = 1e-9 * np.eye(9)
        flat = np.zeros((T + 1, 6))
        p = predict(B, Q, R, H, mu, flat, np.zeros(6))
        check(f"deadbeat limit, random B and Q, H={H}", p["predicted"], T * (D @ mu) @ Q @ (D @ mu), 1e-6)
    # The first-stage form equals the ua-DARE recursion of model.md applied directly.
    H = 6
    B = 0.1 * rng.standard_normal((6, 9))
    Q, R = 500.0 * np.eye(6), np.diag(rng.uniform(0.5, 2.0, 9))
    e0, d = rng.standard_normal(6), rng.standard_normal((H, 6))
    P, p = Q, np.zeros(6)
    for k in range(H - 1, -1, -1):
        M = np.linalg.solve(R + B.T @ P @ B, B.T)
        u0 = -M @ (P @ (e0 + d[k]) + p)  # the control at stage k if it were the first
        g = P @ d[k] + p
        P, p = Q + P - P @ B @ M @ P, g - P @ B @ M @ g
    K, F = first_stage(B, Q, R, H)
    u = -K @ e0 - sum(F[k] @ d[k] for k in range(H))
    scale = float(np.max(np.abs(u0)))
    check("first-stage form vs the recursion of model.md (max |u0|)", float(np.max(np.abs(u))), scale, 1e-12)
    check("first-stage form vs the recursion of model.md (max |difference| / max |u0|)",
          1.0 + float(np.max(np.abs(u - u0))) / scale, 1.0, 1e-12)
    if fails:
        print(f"{len(fails)} check(s) failed", file=sys.stderr)
        return 1
    print("all checks passed")
    return 0


# ---------------------------------------------------------------- inputs

def parse_scalar(text):
    text = text.strip()
    if text in ("null", "~", ""):
        return None
    if text.startswith("{") and text.endswith("}"):
        body = text[1:-1].strip()
        out = {}
        for item in filter(None, (s.strip() for s in body.split(","))):
            k, _, v = item.partition(":")
            out[k.strip()] = parse_scalar(v)
        return out
    try:
        return json.loads(text)
    except ValueError:
        return text.strip("\"'")


def read_resolved(manifest_path):
    """The resolved experiment of a manifest (block maps, flow values) as nested dicts."""
    try:
        with open(manifest_path) as f:
            lines = f.read().splitlines()
    except FileNotFoundError:
        raise FileNotFoundError(f"{manifest_path}: no such file (is this a `uampc run` output?)")
    try:
        start = lines.index("resolved_config: |") + 1
    except ValueError:
        raise InputError(f"{manifest_path}: no 'resolved_config: |' block")
    root = {}
    stack = [(-1, root)]
    for n, line in enumerate(lines[start:], start + 1):
        if not line.startswith("  ") or not line.strip():
            break
        body = re.sub(r"\s+#.*$", "", line[2:])
        indent = len(body) - len(body.lstrip())
        key, sep, value = body.strip().partition(":")
        if not sep:
            raise InputError(f"{manifest_path}:{n}: cannot read '{line.strip()}'")
        while stack[-1][0] >= indent:
            stack.pop()
        parent = stack[-1][1]
        if value.strip():
            parent[key] = parse_scalar(value)
        else:
            parent[key] = {}
            stack.append((indent, parent[key]))
    return root


def weight_matrix(value, n, what):
    if isinstance(value, (int, float)):
        return float(value) * np.eye(n)
    a = np.array(value, dtype=float)
    if a.shape == (n,):
        return np.diag(a)
    if a.shape == (n, n):
        return a
    raise InputError(f"{what}: cannot read {value!r} as a {n}x{n} weight")


def weight_label(text):
    """Q as table.csv labels it: a number (times I6), diag(a b ...) or [36 numbers]."""
    t = text.strip()
    if t.startswith("diag(") and t.endswith(")"):
        return np.diag([float(v) for v in t[5:-1].split()])
    if t.startswith("[") and t.endswith("]"):
        return np.array([float(v) for v in t[1:-1].split()]).reshape(6, 6)
    return float(t) * np.eye(6)


SWEEP_READ = {"trajectory", "controller.Q", "controller.horizon", "human.mu", "human.scale"}


def read_trajectory(path, T):
    with open(path) as f:
        rows = list(csv.reader(f))
    if rows[0][:7] != ["t", "x", "y", "z", "roll", "pitch", "yaw"]:
        raise InputError(f"{path}:1: header {rows[0]} is not t,x,y,z,roll,pitch,yaw")
    r = np.array([[float(c) for c in row[1:7]] for row in rows[1:]])
    if len(r) < T + 1:
        raise InputError(f"{path}: {len(r)} rows, the run needs T + 1 = {T + 1}")
    return r[:T + 1]


def kinematics(uampc, robot):
    init = robot.get("initial", {})
    joints = [init.get("heading", 0)] + list(init.get("joints", [0, 0.3, 0, 0.7, 0, -1.0, 0]))
    cmd = [uampc, "kinematics", "--joints", ",".join(repr(float(j)) for j in joints),
           "--base", ",".join(repr(float(b)) for b in init.get("base", [0, 0]))]
    if "urdf" in robot:
        cmd += ["--robot", str(robot["urdf"])]
    for key, opt in (("base_model", "--base-model"), ("track_width", "--track-width"),
                     ("root", "--root"), ("tip", "--tip")):
        if key in robot:
            cmd += [opt, str(robot[key])]
    locked = robot.get("locked", {"torso_lift_joint": 0})
    cmd += [f"--lock={k}={v}" for k, v in locked.items()] if locked else ["--lock=none"]
    try:
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    except FileNotFoundError:
        raise FileNotFoundError(f"{uampc}: no such program (build uampc, or give --uampc)")
    except subprocess.CalledProcessError as e:
        raise InputError(f"{' '.join(cmd)} failed: {e.stderr.strip()}")
    k = json.loads(out)
    return np.array(k["pose"]), np.array(k["jacobian"])


def read_table(path):
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such file (is this a `uampc run` output?)")
    rows = read_rows(path)
    need = ["trajectory", "Q", "q", "trials", "diff", "diff_ci95_lo", "diff_ci95_hi"]
    missing = [c for c in need if rows and c not in rows[0]]
    if not rows or missing:
        raise InputError(f"{path}: no rows, or no column(s) {', '.join(missing)}; gap_law.py needs the "
                         "default bhu/nbhu pair (one compared controller, columns diff, diff_ci95_lo, ...)")
    return rows


def tracked_trials(path):
    """Per grid point, from trials.csv: the paired gaps of the trials in which neither
    controller lost the board (the `unreachable` flag), and how many trials there were."""
    if not os.path.exists(path):
        return None
    rows = read_rows(path)
    need = ["point", "diff", "bhu_unreachable", "nbhu_unreachable"]
    missing = [c for c in need if rows and c not in rows[0]]
    if missing:
        raise InputError(f"{path}:1: no column(s) {', '.join(missing)}")
    out = {}
    for n, row in enumerate(rows, 2):
        try:
            p, d = int(row["point"]), float(row["diff"])
            lost = row["bhu_unreachable"] == "1" or row["nbhu_unreachable"] == "1"
        except ValueError as e:
            raise InputError(f"{path}:{n}: cannot read the row ({e})")
        kept, total, by_trial = out.setdefault(p, ([], [0], {}))
        total[0] += 1
        if not lost:
            kept.append(d)
            by_trial[int(row["trial"])] = d
    return {p: (np.array(k), t[0], b) for p, (k, t, b) in out.items()}


# ---------------------------------------------------------------- the comparison

def compare(out_dir, uampc):
    cfg = read_resolved(os.path.join(out_dir, "manifest.yaml"))
    rows = read_table(os.path.join(out_dir, "table.csv"))
    tracked = tracked_trials(os.path.join(out_dir, "trials.csv"))
    robot, sim, ctl, human = cfg["robot"], cfg["simulation"], cfg["controller"], cfg["human"]
    if robot.get("limits", "enforce") != "ignore":
        print("gap_law: note: robot.limits is not 'ignore'; the prediction assumes no limits", file=sys.stderr)
    other = sorted(set(cfg.get("sweep") or {}) - SWEEP_READ)
    if other:
        raise InputError(f"{out_dir}/manifest.yaml: sweep axis(es) {', '.join(other)}: the prediction takes "
                         f"only {', '.join(sorted(SWEEP_READ))} per grid point, everything else from the "
                         "resolved experiment")
    T, tau = int(sim["steps"]), float(sim["tau"])
    pose0, J = kinematics(uampc, robot)
    B = tau * J
    R = weight_matrix(ctl["R"], 9, "controller.R")
    trajs = {}
    cache = {}
    spreads = {}
    trial_gaps = {}
    results = []
    if human.get("covariance") is not None:
        sigma = np.array(human["covariance"], dtype=float)
    else:
        sigma = np.diag(np.square(np.array(human.get("stddev") or [0, 0, 0], dtype=float)))
    paper = np.array(PAPER_MU)
    for n, row in enumerate(rows, 2):
        try:
            Qv = weight_label(row["Q"])
            H = int(row.get("controller.horizon") or ctl["horizon"])
            mu = np.array(json.loads(row["human.mu"]) if "human.mu" in row else human["mu"], dtype=float)
            meas, lo, hi = float(row["diff"]), float(row["diff_ci95_lo"] or "nan"), float(row["diff_ci95_hi"] or "nan")
        except (ValueError, KeyError) as e:
            raise InputError(f"{out_dir}/table.csv:{n}: cannot read the row ({e})")
        name = row["trajectory"]
        if name not in trajs:
            trajs[name] = read_trajectory(cfg["trajectories"][name], T)
        r = trajs[name]
        e0 = pose0 - r[0]
        key = (name, row["Q"], H, tuple(mu))
        if key not in cache:
            cache[key] = predict(B, Qv, R, H, mu, r, e0)
        p = cache[key]
        q = float(row["q"])
        skey = key + (q,)
        if skey not in spreads:
            spreads[skey] = noise_spread(B, Qv, R, H, mu, q * sigma, r, e0)
        scale = float(np.linalg.norm(mu) / np.linalg.norm(paper))
        res = {"trajectory": name, "Q": row["Q"], "q": row["q"], "H": H,
               "mu_scale": round(scale, 6), "mu_x": mu[0], "mu_y": mu[1], "mu_z": mu[2],
               "trials": int(row["trials"]), "measured_all": meas, "all_ci95_lo": lo, "all_ci95_hi": hi}
        if tracked is not None:
            kept, total, by_trial = tracked.get(n - 2, (np.array([]), 0, {}))
            if total != res["trials"]:
                raise InputError(f"{out_dir}/trials.csv: {total} trials of point {n - 2}, table.csv says "
                                 f"{res['trials']}")
            meas, lo, hi = uo.mean_ci(kept)
            res["tracked_trials"] = len(kept)
            med = uo.median_ci(kept, uo.ranks_floor_ceil)
            res["measured_sd"] = float(np.std(kept, ddof=1)) if len(kept) > 1 else float("nan")
            q75, q25 = (np.percentile(kept, [75, 25]) if len(kept) else (float("nan"), float("nan")))
            res["measured_iqr_sd"] = float((q75 - q25) / 1.3489795)
            trial_gaps[n - 2] = by_trial
        else:
            res["tracked_trials"] = ""
            med = (float(row.get("diff_median") or "nan"), float("nan"), float("nan"))
        res.update({"measured": meas, "ci95_lo": lo, "ci95_hi": hi,
                    "median": med[0], "median_ci95_lo": med[1], "median_ci95_hi": med[2],
                    "predicted": p["predicted"], "predicted_mu_only": p["mu_only"],
                    "cross_term": p["cross"], "steady_state_law": p["steady"],
                    "lead_over_mu": p["lead"], "min_eig_BK": p["kappa"],
                    "predicted_sd": spreads[skey]["sd"], "predicted_sd_steady": spreads[skey]["sd_steady"]})
        res.setdefault("measured_sd", float("nan"))
        res.setdefault("measured_iqr_sd", float("nan"))
        res["in_domain"] = int(tracked is None or 2 * res["tracked_trials"] >= res["trials"])
        pr = p["predicted"]
        res["relative_error"] = (meas - pr) / pr if pr != 0 else float("nan")
        res["median_relative_error"] = (med[0] - pr) / pr if pr != 0 else float("nan")
        res["ci_contains_prediction"] = int((lo <= pr <= hi) if lo == lo else math.isclose(meas, pr, abs_tol=1e-9))
        res["median_ci_contains_prediction"] = int((med[1] <= pr <= med[2]) if med[1] == med[1]
                                                   else math.isclose(med[0], pr, abs_tol=1e-9))
        results.append(res)
    # The same trial index at the smallest and largest q of a (trajectory, Q, H, mu) series:
    # the correlation of the two one-trial gaps (1 for the noise term under common draws).
    series = {}
    for i, res in enumerate(results):
        series.setdefault((res["trajectory"], res["Q"], res["H"], res["mu_x"], res["mu_y"], res["mu_z"]), []).append(i)
    for idx in series.values():
        idx.sort(key=lambda i: float(results[i]["q"]))
        lo, hi = idx[0], idx[-1]
        a, b = trial_gaps.get(lo, {}), trial_gaps.get(hi, {})
        common = sorted(set(a) & set(b))
        rho = float("nan")
        if len(common) > 2 and lo != hi:
            # Spearman's rank correlation: a few trials with huge transients would swamp Pearson's.
            x, y = (np.argsort(np.argsort(np.array([g[k] for k in common]))) for g in (a, b))
            if x.std() > 0 and y.std() > 0:
                rho = float(np.corrcoef(x, y)[0, 1])
        for i in idx:
            results[i]["q_correlation"] = rho
    return results


def write_csv(results, path):
    tmp = f"{path}.tmp.{os.getpid()}"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(results[0].keys()), lineterminator="\n")
        w.writeheader()
        for r in results:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    os.replace(tmp, path)


def summary(results):
    zero = [r for r in results if r["predicted"] == 0]
    live = [r for r in results if r["predicted"] != 0 and r["in_domain"]]
    out = [r for r in results if r["predicted"] != 0 and not r["in_domain"]]
    basis = "the trials that kept tracking" if results[0]["tracked_trials"] != "" else "all trials"
    print(f"{len(results)} grid points, measured over {basis}; mu = 0 at {len(zero)} (gap 0 exactly: "
          f"{sum(r['ci_contains_prediction'] for r in zero)} agree)")
    if out:
        print(f"outside the law's domain (fewer than half the trials kept tracking): {len(out)} points, "
              f"mu scale(s) {', '.join(f'{v:g}' for v in sorted({r['mu_scale'] for r in out}))}")
    if not live:
        return
    print("relative error = measured / predicted - 1 (median over the points of a group); "
          "'in CI' = points whose 95% CI contains the prediction")
    print(f"  {'group':<16}{'points':>7}{'mean: rel.err':>15}{'in CI':>8}{'median: rel.err':>17}{'in CI':>8}")

    def line(label, sel):
        rel = np.median([r["relative_error"] for r in sel])
        mrel = np.median([r["median_relative_error"] for r in sel])
        inside = sum(r["ci_contains_prediction"] for r in sel)
        minside = sum(r["median_ci_contains_prediction"] for r in sel)
        print(f"  {label:<16}{len(sel):>7}{rel:>+15.3f}{inside:>8}{mrel:>+17.3f}{minside:>8}")

    line("all, mu > 0", live)
    def order(v):
        try:
            return (0, float(v), "")
        except ValueError:
            return (1, 0.0, v)

    for key, label in (("trajectory", "trajectory"), ("H", "H"), ("mu_scale", "mu scale"), ("Q", "Q"), ("q", "q")):
        for v in sorted({r[key] for r in live}, key=order):
            line(f"{label} = {v:g}" if isinstance(v, float) else f"{label} = {v}",
                 [r for r in live if r[key] == v])


def spread_summary(results):
    """The one-trial gap's spread: measured (standard deviation and IQR / 1.349 of the
    tracking trials' gaps) against the linear loops' noise term (docs/gap_law.md)."""
    live = [r for r in results if r["predicted_sd"] > 0 and r["in_domain"] and r["measured_sd"] == r["measured_sd"]]
    if not live:
        return
    print("one-trial spread: measured / predicted sd - 1 (median over the points; sd and IQR / 1.349 of the "
          "tracking trials' gaps), and the median rank correlation of a trial's gaps at the smallest and largest q")
    print(f"  {'group':<16}{'points':>7}{'sd':>9}{'IQR sd':>9}{'rank r':>8}")

    def line(label, sel):
        sd = np.median([r["measured_sd"] / r["predicted_sd"] - 1 for r in sel])
        iq = np.median([r["measured_iqr_sd"] / r["predicted_sd"] - 1 for r in sel])
        rho = [r["q_correlation"] for r in sel if r["q_correlation"] == r["q_correlation"]]
        print(f"  {label:<16}{len(sel):>7}{sd:>+9.3f}{iq:>+9.3f}{(np.median(rho) if rho else float('nan')):>8.3f}")

    line("all, mu > 0", live)
    for key in ("q", "Q", "H", "mu_scale", "trajectory"):
        for v in sorted({r[key] for r in live}, key=lambda v: (isinstance(v, str) and not v.replace('.', '').isdigit(), float(v) if not isinstance(v, str) or v.replace('.', '').isdigit() else 0, str(v))):
            line(f"{key} = {v}", [r for r in live if r[key] == v])


def figure(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    live = [r for r in results if r["predicted"] > 0 and r["in_domain"]]
    if not live:
        raise InputError("no grid point with mu > 0 in the law's domain: nothing to draw")
    qs = sorted({r["Q"] for r in live}, key=float)
    cmap = plt.get_cmap("plasma")
    colours = {v: cmap(0.85 * i / max(len(qs) - 1, 1)) for i, v in enumerate(qs)}
    markers = dict(zip(sorted({r["H"] for r in live}), "osD^vP*X"))
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 5.6), sharey=True)
    panels = (("measured", "ci95_lo", "ci95_hi", "mean gap of the trials that kept tracking, 95% CI (t)"),
              ("median", "median_ci95_lo", "median_ci95_hi", "median gap, 95% CI (order statistics)"))
    pred = [r["predicted"] for r in live]
    lo_all, hi_all = min(pred) / 2, max(pred) * 2
    for ax, (m, l, h, title) in zip(axes, panels):
        dropped = 0
        for r in live:
            y, lo, hi = r[m], r[l], r[h]
            if not y > 0:
                dropped += 1
                continue
            err = [[max(y - lo, 0)], [max(hi - y, 0)]] if lo == lo else None
            c = colours[r["Q"]]
            ax.errorbar(r["predicted"], y, yerr=err, fmt=markers[r["H"]], color=c, ms=5,
                        mfc=c if float(r["q"]) <= 1 else "none", elinewidth=0.8, capsize=2)
        ax.plot([lo_all, hi_all], [lo_all, hi_all], color="grey", lw=1, ls="--", label="measured = predicted")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(lo_all, hi_all)
        ax.set_ylim(lo_all, hi_all)
        ax.set_title(title + (f"\n({dropped} point(s) <= 0 not shown)" if dropped else ""), fontsize=10)
        ax.set_xlabel("predicted gap N-BHU - BHU (linear analysis, B fixed)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("measured gap N-BHU - BHU")
    for hv, mk in markers.items():
        axes[0].plot([], [], mk, color="black", mfc="none", label=f"H = {hv}")
    for v in qs:
        axes[0].plot([], [], "s", color=colours[v], label=f"Q = {v}")
    axes[0].plot([], [], "o", color="grey", label="filled: q = 1; open: q > 1")
    axes[0].legend(fontsize=8, loc="upper left")
    fig.suptitle("The gap law: predicted vs measured (points where most trials kept tracking: mu x 0.5 and x 1)",
                 fontsize=11)
    fig.tight_layout()
    tmp = f"{path}.tmp.{os.getpid()}.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def main(argv):
    root = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out_dir", nargs="?", help="output directory of `uampc run`")
    ap.add_argument("--self-test", action="store_true", help="check the predictor against closed forms")
    ap.add_argument("--uampc", default=os.path.join(root, "build", "uampc"), help="the uampc binary")
    ap.add_argument("--csv", help="where to write the comparison (default OUT_DIR/gap_law.csv)")
    ap.add_argument("--figure", help="where to draw it (default docs/figures/gap_law.png; 'none': no figure)")
    ap.add_argument("--check-tolerance", type=float, metavar="X",
                    help="fail unless every prediction lies within the CI widened by X x prediction")
    ap.add_argument("--check-spread", type=float, metavar="X",
                    help="fail unless every point's measured IQR / 1.349 is within X x the predicted one-trial sd")
    a = ap.parse_args(argv)
    if a.self_test:
        return self_test()
    if not a.out_dir:
        ap.error("OUT_DIR is required (or --self-test)")
    if not os.path.isdir(a.out_dir):
        print(f"gap_law: error: {a.out_dir}: no such directory", file=sys.stderr)
        return 2
    try:
        results = compare(a.out_dir, a.uampc)
        write_csv(results, a.csv or os.path.join(a.out_dir, "gap_law.csv"))
        fig = a.figure or os.path.join(root, "docs", "figures", "gap_law.png")
        if fig != "none":
            figure(results, fig)
    except FileNotFoundError as e:
        print(f"gap_law: error: {e}", file=sys.stderr)
        return 2
    except (InputError, KeyError) as e:
        print(f"gap_law: error: {e}", file=sys.stderr)
        return 1
    summary(results)
    spread_summary(results)
    if a.check_tolerance is not None:
        bad = [r for r in results
               if not r["in_domain"] or not (r["ci95_lo"] - a.check_tolerance * abs(r["predicted"]) <= r["predicted"]
                       <= r["ci95_hi"] + a.check_tolerance * abs(r["predicted"]))]
        for r in bad:
            print(f"FAIL: Q={r['Q']} q={r['q']} H={r['H']} mu x {r['mu_scale']:g}: predicted "
                  f"{r['predicted']:.2f}, measured {r['measured']:.2f} [{r['ci95_lo']:.2f}, "
                  f"{r['ci95_hi']:.2f}], tolerance {a.check_tolerance:g} x prediction", file=sys.stderr)
        if bad:
            return 1
    if a.check_spread is not None:
        bad = [r for r in results if not r["in_domain"] or r["predicted_sd"] > 0 and
               not abs(r["measured_iqr_sd"] - r["predicted_sd"]) <= a.check_spread * r["predicted_sd"]]
        for r in bad:
            print(f"FAIL: Q={r['Q']} q={r['q']} H={r['H']} mu x {r['mu_scale']:g}: predicted one-trial sd "
                  f"{r['predicted_sd']:.2f}, measured IQR / 1.349 {r['measured_iqr_sd']:.2f}, tolerance "
                  f"{a.check_spread:g} x prediction", file=sys.stderr)
        if bad:
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
