#!/usr/bin/python3
"""Independent reference for tests/test_box_qp.cpp: builds each constrained ua-MPC horizon
from its raw data (B, Q, R, e0, d_k, Sigma, limits) and solves it with cvxopt's QP solver.

Input: a whitespace-separated file, first the instance count, then per instance
  H tau, B (6x9 row-major), Q (6x6), R (9x9), e0 (6), d_0..d_{H-1} (6 each), Sigma (3x3),
  velocity lower (9), upper (9) (inf allowed), limited (9 of 0/1), position (9), lo (9), hi (9).
Output (stdout): per instance one line "status U_raw U cost": U_raw = (u(0)_0 .. u(H-1)_8)
as cvxopt returns it, U the same polished on the active set cvxopt found (see polish), and
cost the expected cost sum_{k=0..H} E e(k)'Q e(k) + sum u'R u of U as an open-loop plan.
"""
import sys

import numpy as np
from cvxopt import matrix, solvers


def read_instances(path):
    tokens = open(path).read().split()
    pos = 0

    def take(n):
        nonlocal pos
        out = np.array([float(t) for t in tokens[pos:pos + n]])
        pos += n
        return out

    count = int(take(1)[0])
    for _ in range(count):
        H = int(take(1)[0])
        tau = take(1)[0]
        inst = dict(H=H, tau=tau, B=take(54).reshape(6, 9), Q=take(36).reshape(6, 6),
                    R=take(81).reshape(9, 9), e0=take(6), d=take(6 * H).reshape(H, 6),
                    Sigma=take(9).reshape(3, 3), lower=take(9), upper=take(9),
                    limited=take(9) != 0.0, position=take(9), lo=take(9), hi=take(9))
        yield inst


def solve(inst):
    H, B, Q, R = inst["H"], inst["B"], inst["Q"], inst["R"]
    n = 9 * H
    # e(k) = a(k) + Gamma_k U, a(k) = e0 + sum_{j<k} d_j, Gamma_k = [B .. B (k blocks) 0 ..]
    P = np.zeros((n, n))
    q = np.zeros(n)
    const = 0.0
    a = inst["e0"].copy()
    const += a @ Q @ a
    for k in range(1, H + 1):
        a = a + inst["d"][k - 1]
        G = np.zeros((6, n))
        for j in range(k):
            G[:, 9 * j:9 * j + 9] = B
        P += G.T @ Q @ G
        q += G.T @ Q @ a
        const += a @ Q @ a
    for k in range(H):
        P[9 * k:9 * k + 9, 9 * k:9 * k + 9] += R
    # E e(k)'Q e(k) adds Tr(Q Cov e(k)) with Cov e(k) = k D Sigma D'
    const += sum(k for k in range(H + 1)) * np.trace(Q[:3, :3] @ inst["Sigma"])

    rows, rhs = [], []
    for i in range(9):
        for k in range(H):
            e = np.zeros(n)
            e[9 * k + i] = 1.0
            if np.isfinite(inst["upper"][i]):
                rows.append(e)
                rhs.append(inst["upper"][i])
            if np.isfinite(inst["lower"][i]):
                rows.append(-e)
                rhs.append(-inst["lower"][i])
        if inst["limited"][i]:
            for k in range(1, H + 1):
                s = np.zeros(n)
                for m in range(k):
                    s[9 * m + i] = inst["tau"]
                rows.append(s)
                rhs.append(inst["hi"][i] - inst["position"][i])
                rows.append(-s)
                rhs.append(inst["position"][i] - inst["lo"][i])

    solvers.options.update(show_progress=False, abstol=1e-13, reltol=1e-13, feastol=1e-13,
                           maxiters=200, refinement=3)
    # cvxopt minimises 1/2 x'P x + q'x subject to G x <= h.
    Ps = 2.0 * 0.5 * (P + P.T)
    qs = 2.0 * q
    if not rows:
        sol = solvers.qp(matrix(Ps), matrix(qs))
        u = np.array(sol["x"]).ravel()
        return sol["status"], u, u, u @ P @ u + 2.0 * q @ u + const
    G = np.array(rows)
    h = np.array(rhs)
    sol = solvers.qp(matrix(Ps), matrix(qs), matrix(G), matrix(h))
    raw = np.array(sol["x"]).ravel()
    u = polish(Ps, qs, G, h, raw, np.array(sol["z"]).ravel())
    status = sol["status"] + ("+polished" if u is not None else "")
    if u is None:
        u = raw
    return status, raw, u, u @ P @ u + 2.0 * q @ u + const


def polish(P, q, G, h, x, z):
    """An interior point stops at a tolerance, and in a strictly convex QP the error in x is
    of the order of the square root of the error in the objective. Starting from the set
    cvxopt finds active (multiplier above slack), equality-constrained KKT solves give the
    exact optimum once the set is right; a constraint the solve violates is added, one with
    a negative multiplier dropped, for a few rounds. Returns None if no round is primal and
    dual feasible."""
    act = z > (h - G @ x)
    n = P.shape[0]
    zscale = max(np.abs(z).max(), 1e-300)
    for _ in range(20):
        A = G[act]
        m = A.shape[0]
        K = np.zeros((n + m, n + m))
        K[:n, :n] = P
        K[:n, n:] = A.T
        K[n:, :n] = A
        sol = np.linalg.lstsq(K, np.concatenate([-q, h[act]]), rcond=None)[0]
        xp, nu = sol[:n], sol[n:]
        scale = np.abs(h).max() + np.abs(G).sum(axis=1).max() * np.abs(xp).max()
        viol = G @ xp - h
        if viol.max() > 1e-9 * scale:
            act[np.argmax(viol)] = True
        elif m and nu.min() < -1e-9 * zscale:
            act[np.flatnonzero(act)[np.argmin(nu)]] = False
        else:
            return xp
    return None


def main():
    for inst in read_instances(sys.argv[1]):
        status, raw, u, cost = solve(inst)
        print(status.replace(" ", "_"), " ".join(repr(float(x)) for x in raw),
              " ".join(repr(float(x)) for x in u), repr(float(cost)))


if __name__ == "__main__":
    main()
