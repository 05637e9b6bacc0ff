#!/usr/bin/env python3
"""Summarises a risk-sensitive experiment (configs/risk.yaml): does a risk-sensitive
controller trade mean cost for a thinner tail, and does its gap to N-BHU grow with q?

    scripts/risk_summary.py OUT_DIR [--nbhu NAME] [--bhu NAME] [--figure PNG]

Reads OUT_DIR/manifest.yaml (controller names), OUT_DIR/table.csv (the grid points and
their labels) and OUT_DIR/trials.csv (one row per trial). Prints Markdown on stdout:

1. per controller, over every trial of the grid: mean, median, 95% and 99% quantiles of
   the total cost, and the paired win fractions against N-BHU and against BHU (per
   trial, on the same human realisation; a tie counts one half);
2. per Q and q: the gap to N-BHU (N-BHU's cost minus the controller's, paired), mean and
   median over the trials of those grid points (all trajectories);
3. per q, both Q and every trajectory pooled: the median paired gap to N-BHU and the win
   fraction against N-BHU with 95% intervals, and the fraction of trials flagged
   unreachable;
4. per controller and q: the same quantiles, so that a tail can be compared row by row.

Every trial index replays the same human draw at every grid point (common random
numbers), so pooled trials are not independent: the intervals treat the trial indices
as clusters (a t interval over the per-index averages for a win fraction, a cluster
bootstrap with a fixed seed for a median).

With --figure, draws the tail quantiles relative to N-BHU and the median gap against q
(needs matplotlib). Exit status 2 on a missing or malformed input.
"""
import argparse
import os
import sys

import numpy as np

import uampc_outputs as uo

QUANTILES = (0.5, 0.95, 0.99)


def fail(message):
    print(f"risk_summary: error: {message}", file=sys.stderr)
    sys.exit(2)


def read_csv(path):
    if not os.path.isfile(path):
        fail(f"{path} not found (run the experiment with output.trials: true)")
    try:
        return uo.read_rows(path)
    except uo.OutputError as e:
        fail(str(e))


def controllers(out):
    path = os.path.join(out, "manifest.yaml")
    if not os.path.isfile(path):
        fail(f"{path} not found: {out} is not a uampc output directory")
    try:
        names, _ = uo.manifest_controllers(open(path).read(), path)
    except uo.OutputError as e:
        fail(str(e))
    if names is None:
        fail(f"{path} has no controllers: line")
    return names


def load(out):
    names = controllers(out)
    table = read_csv(os.path.join(out, "table.csv"))
    trials = read_csv(os.path.join(out, "trials.csv"))
    for col in ("Q", "q"):
        if table and col not in table[0]:
            fail(f"table.csv has no column {col}: the grid must sweep controller.Q and human.scale")
    for n in names:
        if trials and n not in trials[0]:
            fail(f"trials.csv has no column {n}")
    labels = {i: (float(t["Q"]), float(t["q"])) for i, t in enumerate(table)}
    point = np.array([int(r["point"]) for r in trials])
    cost = {n: np.array([float(r[n]) for r in trials]) for n in names}
    Q = np.array([labels[p][0] for p in point])
    q = np.array([labels[p][1] for p in point])
    trial = np.array([int(r["trial"]) for r in trials])
    unreachable = {n: np.array([r.get(f"{n}_unreachable", "0") == "1" for r in trials]) for n in names}
    return names, cost, Q, q, trial, unreachable


def cluster_mean_ci(values, trial):
    """Mean of `values` with a 95% t interval over the trial indices as clusters (the
    two-term t quantile these summaries have always printed with)."""
    return uo.cluster_mean_ci(values, trial, uo.t975_two_terms)


def by_q(names, cost, q, trial, unreachable, nbhu):
    others = [n for n in names if n != nbhu]
    lines = ["| q | controller | median gap to " + nbhu + " [95% CI] | win vs " + nbhu + " [95% CI] | unreachable |",
             "|---|---|---|---|---|"]
    for qv in sorted(set(q)):
        rows = q == qv
        lines.append(f"| {qv:g} | {nbhu} | | | {unreachable[nbhu][rows].mean():.3f} |")
        for n in others:
            d = cost[nbhu][rows] - cost[n][rows]
            m, mlo, mhi = uo.cluster_bootstrap_median_ci(d, trial[rows])
            w = uo.win_indicator(cost[n][rows], cost[nbhu][rows], tie=0.5)
            p, plo, phi = cluster_mean_ci(w, trial[rows])
            lines.append(f"| {qv:g} | {n} | {fmt(m)} [{fmt(mlo)}, {fmt(mhi)}] | {p:.3f} [{plo:.3f}, {phi:.3f}] | "
                         f"{unreachable[n][rows].mean():.3f} |")
    return lines


def win(a, b):
    """Fraction of trials where a costs less than b, ties one half."""
    return uo.win_fraction(a, b, tie=0.5)


def fmt(x):
    return f"{x:.4g}" if abs(x) < 1e5 else f"{x:.3e}"


def summary(names, cost, nbhu, bhu, rows=None):
    sel = slice(None) if rows is None else rows
    lines = ["| controller | mean | median | q95 | q99 | win vs " + nbhu + " | win vs " + bhu + " |",
             "|---|---|---|---|---|---|---|"]
    for n in names:
        c = cost[n][sel]
        qs = np.quantile(c, QUANTILES)
        wn = "-" if n == nbhu else f"{win(c, cost[nbhu][sel]):.3f}"
        wb = "-" if n == bhu else f"{win(c, cost[bhu][sel]):.3f}"
        lines.append(f"| {n} | {fmt(c.mean())} | {fmt(qs[0])} | {fmt(qs[1])} | {fmt(qs[2])} | {wn} | {wb} |")
    return lines


def gaps(names, cost, Q, q, nbhu):
    others = [n for n in names if n != nbhu]
    head = "| Q | q | " + " | ".join(f"{n} mean / median gap" for n in others) + " |"
    lines = [head, "|---|---|" + "---|" * len(others)]
    for Qv in sorted(set(Q), reverse=True):
        for qv in sorted(set(q)):
            rows = (Q == Qv) & (q == qv)
            cells = []
            for n in others:
                d = cost[nbhu][rows] - cost[n][rows]
                cells.append(f"{fmt(d.mean())} / {fmt(np.median(d))}")
            lines.append(f"| {Qv:g} | {qv:g} | " + " | ".join(cells) + " |")
    return lines


def figure(path, names, cost, q, nbhu):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        fail("--figure needs matplotlib (Debian's python3-matplotlib; scripts/setup.sh installs it)")
    levels = np.array([0.5, 0.75, 0.9, 0.95, 0.99, 0.999])
    colour = {n: f"C{i}" for i, n in enumerate(names)}  # the same colour in both panels
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    base = np.quantile(cost[nbhu], levels)
    for n in names:
        left.plot(range(len(levels)), np.quantile(cost[n], levels) / base, marker="o", label=n, color=colour[n])
    left.set_xticks(range(len(levels)))
    left.set_xticklabels([f"{100 * p:g}%" for p in levels])
    left.set_xlabel("quantile of the total cost (all grid points)")
    left.set_ylabel(f"quantile / {nbhu}'s quantile")
    left.set_yscale("log")
    left.axhline(1.0, color="grey", lw=0.8)
    left.legend(fontsize=8)
    left.set_title("Tail of the total cost, relative to " + nbhu)
    qs = sorted(set(q))
    for n in names:
        if n == nbhu:
            continue
        med = [np.median((cost[nbhu] - cost[n])[q == v]) for v in qs]
        right.plot(qs, med, marker="o", label=n, color=colour[n])
    right.set_xlabel("q (covariance scale)")
    right.set_ylabel(f"median paired gap {nbhu} - controller")
    right.set_xticks(qs)
    right.axhline(0.0, color="grey", lw=0.8)
    right.legend(fontsize=8)
    right.set_title("Gap to " + nbhu + " against q")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="the output directory of a run of configs/risk.yaml")
    ap.add_argument("--nbhu", default="nbhu", help="the risk-neutral controller without a belief")
    ap.add_argument("--bhu", default="bhu", help="the risk-neutral controller with the belief")
    ap.add_argument("--figure", help="write the figure to this PNG file")
    a = ap.parse_args()
    names, cost, Q, q, trial, unreachable = load(a.out)
    for n in (a.nbhu, a.bhu):
        if n not in names:
            fail(f"no controller {n} in {a.out} (controllers: {', '.join(names)})")
    n_trials = len(cost[names[0]])
    print(f"## Total cost over all {n_trials} trials of the grid\n")
    print("\n".join(summary(names, cost, a.nbhu, a.bhu)))
    print(f"\n## Gap to {a.nbhu} ({a.nbhu} - controller, paired) by Q and q\n")
    print("\n".join(gaps(names, cost, Q, q, a.nbhu)))
    print(f"\n## By q, both Q pooled: median gap and win fraction against {a.nbhu}\n")
    print("\n".join(by_q(names, cost, q, trial, unreachable, a.nbhu)))
    for qv in sorted(set(q)):
        print(f"\n## Total cost at q = {qv:g} ({int(np.sum(q == qv))} trials)\n")
        print("\n".join(summary(names, cost, a.nbhu, a.bhu, q == qv)))
    if a.figure:
        figure(a.figure, names, cost, q, a.nbhu)
        print(f"\nfigure: {a.figure}")


if __name__ == "__main__":
    main()
