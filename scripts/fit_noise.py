#!/usr/bin/env python3
"""Fit the per-step noise of the paper's Table I from its own q-slopes.

Under any causal controller the human's newest step w cannot be anticipated, so each of
the T steps of a run carries the error D (w - E w) after the controller has done its best:
the BHU cost grows with the covariance scale q at about Q T tr(Sigma_step) per unit q, the
same for every trajectory. With one intercept per (trajectory, Q) series and a shared
tr(Sigma_step), least squares over the paper's BHU costs (6 series: trajectories A, B, C
x Q in {10000, 5000}, three q each) gives

    tr = sum_s Q_s T sum_i (q_i - qbar_s)(y_i - ybar_s) / sum_s (Q_s T)^2 sum_i (q_i - qbar_s)^2

and the factor that scales the stated standard deviations (0.014, 0.025, 0.010) m uniformly
to that trace is sqrt(tr / tr_stated). The script prints the fit, each series' own slope
and its residual from the law, the same fit over the N-BHU series as a check, and the
factor alone on its last line (configs/readings/fitted_noise.yaml must use it; a test
checks that).

usage: fit_noise.py [data/paper/table1.csv]
"""
import math
import os
import sys

import uampc_outputs as uo

T = 400                                  # steps of a run (section IV)
STATED = (0.014, 0.025, 0.010)           # m, section IV read as standard deviations


def series_of(rows, column):
    out = {}
    for r in rows:
        out.setdefault((r["trajectory"], float(r["Q"])), []).append((float(r["q"]), float(r[column])))
    return out


def fit(series):
    """Shared tr(Sigma_step) with one intercept per series; per-series slopes."""
    num = den = 0.0
    slopes = {}
    for (traj, Q), pts in series.items():
        qbar = sum(q for q, _ in pts) / len(pts)
        ybar = sum(y for _, y in pts) / len(pts)
        sxy = sum((q - qbar) * (y - ybar) for q, y in pts)
        sxx = sum((q - qbar) ** 2 for q, _ in pts)
        slopes[(traj, Q)] = sxy / sxx
        num += Q * T * sxy
        den += (Q * T) ** 2 * sxx
    return num / den, slopes


def report(name, series):
    tr, slopes = fit(series)
    print(f"{name}: least squares over {len(series)} series, shared tr(Sigma_step) = {tr:.6e} m^2")
    print(f"  {'series':<10} {'slope':>10} {'law Q T tr':>11} {'residual':>9} {'own tr':>12}")
    for (traj, Q), s in sorted(slopes.items()):
        law = Q * T * tr
        print(f"  {traj + ' ' + format(Q, 'g'):<10} {s:10.2f} {law:11.2f} {s / law - 1:+9.1%} {s / (Q * T):12.4e}")
    own = [s / (Q * T) for (_, Q), s in slopes.items()]
    mean = sum(own) / len(own)
    cv = math.sqrt(sum((x - mean) ** 2 for x in own) / (len(own) - 1)) / mean
    print(f"  per-series tr: mean {mean:.4e}, coefficient of variation {cv:.1%}")
    return tr


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "data", "paper", "table1.csv")
    rows = uo.read_rows(path)
    if not rows or any(k not in rows[0] for k in ("trajectory", "Q", "q", "bhu", "nbhu")):
        sys.exit(f"{path}: expected the header trajectory,Q,q,bhu,nbhu")
    tr = report("BHU", series_of(rows, "bhu"))
    report("N-BHU (check: the law holds for any causal controller)", series_of(rows, "nbhu"))
    tr_stated = sum(s * s for s in STATED)
    factor = math.sqrt(tr / tr_stated)
    print(f"stated tr(Sigma) = {tr_stated:.6e} m^2 (stddev {STATED} m)")
    print(f"factor on the standard deviations = sqrt({tr:.6e} / {tr_stated:.6e}); fitted stddev = "
          f"({', '.join(f'{s * factor:.6g}' for s in STATED)}) m")
    print(f"{factor:.6g}")


if __name__ == "__main__":
    main()
