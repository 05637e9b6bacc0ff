#!/usr/bin/env python3
"""Figures of a `uampc run` output directory.

    python3 scripts/figures.py OUT_DIR [--reference data/paper/table1.csv] [--out DIR]

Reads OUT_DIR/table.csv (and comparison.csv, steps/, trials.csv, manifest.yaml when
present) and writes PNG files.

Controllers: a run has any number of named controllers, one of them the baseline the
others are compared with. They are read from the top-level lines `controllers: [a, b, ...]`
(file order) and `baseline: NAME` of OUT_DIR/manifest.yaml; without those lines (outputs
from before named controllers) they are bhu and nbhu with baseline nbhu. Every figure shows
every controller: the baseline in green, the others in red, orange, purple, ... in file
order; bhu and nbhu are labelled BHU and N-BHU, other controllers by their names. Each
non-baseline controller c is compared with the baseline as baseline / c (ratio) and
baseline - c (paired difference; above 0: c costs less).

  fig3_<trajectory>.png  the paper's Fig. 3 for each trajectory: x, y, z of the end
                         effector against time (nominal + human in blue, each controller
                         in its colour, nominal r(t) dashed grey) and the per-step cost of
                         every controller. Drawn for the grid row with Q = 10000 and q = 1
                         (the trajectory's first row when there is none), from
                         OUT_DIR/steps/pointNNN_trial00000_<controller>.csv, which
                         `uampc run` writes with `output.per_step: true`.
  table1.png             Table I, ours beside the paper's (its BHU and N-BHU columns, from
                         comparison.csv or --reference): every controller's total cost per
                         grid row, with 95% confidence intervals when a row has more than one
                         trial, and the ratio baseline / c for each compared controller c.
  distributions.png      when OUT_DIR/trials.csv exists (Monte Carlo runs with
                         `output.trials: true`): the distribution of every controller's
                         total cost per grid point, and of each paired difference
                         baseline - c, with the share of trials c wins.

Exit status: 0 on success; 2 when an input is missing (no table.csv, no per-step output at
all, no trials.csv for --figures distributions) or the command line is wrong; 1 when an
input is malformed or inconsistent, among others when a controller listed in manifest.yaml
has no column in table.csv or trials.csv, or no step file where the others have one. Only
Debian's python3-matplotlib and python3-numpy are used; no display is needed.
"""

import argparse
import csv
import math
import os
import re
import sys

import uampc_outputs as uo

uo.rerun_under_system_python("figures", install="python3-matplotlib and python3-numpy")

import numpy as np  # noqa: E402

plt = None  # matplotlib.pyplot, imported once the inputs are known to be there
Patch = None


def import_matplotlib():
    """Imports matplotlib with the Agg backend (no display needed); scripts/report.py calls it
    before drawing these figures as SVG."""
    global plt, Patch
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot
    from matplotlib.patches import Patch as _Patch

    plt, Patch = matplotlib.pyplot, _Patch


BLUE, RED, GREEN, GREY = "#1f5fbf", "#d62728", "#2ca02c", "#808080"
PAPER_RED, PAPER_GREEN = "#f4a6a6", "#a8dca8"
DIFF_PURPLE = "#8c6bb1"
# The compared controllers in file order take these in turn; the baseline is always GREEN.
# Blue and grey stay free for the human and nominal traces of Fig. 3.
COMPARED_COLOURS = (RED, "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#393b79")
FIG3_Q, FIG3_Q_SCALE = 10000.0, 1.0
# Outputs older than named controllers: these two, N-BHU the baseline.
LEGACY_CONTROLLERS, LEGACY_BASELINE = ("bhu", "nbhu"), "nbhu"
DISPLAY_NAMES = {"bhu": "BHU", "nbhu": "N-BHU"}


InputError, missing, number, read_csv = uo.OutputError, uo.missing, uo.number, uo.read_csv


# ---------------------------------------------------------------------------- reading


class Controllers:
    """The controllers of a run in file order, which one is the baseline, and how to show them.

    `compared` are the others, in file order; each is compared with the baseline as
    baseline / c (ratio) and baseline - c (paired difference)."""

    def __init__(self, names, baseline, source):
        self.names = list(names)
        self.baseline = baseline
        self.source = source  # where the list came from, for messages
        self.compared = [c for c in self.names if c != baseline]
        self.colour = {baseline: GREEN}
        for i, c in enumerate(self.compared):
            self.colour[c] = COMPARED_COLOURS[i % len(COMPARED_COLOURS)]

    def suffix(self, c):
        """The column suffix of a compared controller: none when it is the only one."""
        return "" if len(self.compared) == 1 else f"_{c}"

    def diff_column(self, c):
        return "diff" + self.suffix(c)

    @staticmethod
    def label(c):
        return DISPLAY_NAMES.get(c, c)


def read_controllers(out_dir):
    """The controllers and baseline from the top-level `controllers: [...]` and `baseline: NAME`
    lines of OUT/manifest.yaml; bhu, nbhu with baseline nbhu when the manifest (or the
    lines) are absent, as in outputs written before controllers had names."""
    path = os.path.join(out_dir, "manifest.yaml")
    try:
        with open(path) as f:
            text = f.read()
    except OSError:
        return Controllers(LEGACY_CONTROLLERS, LEGACY_BASELINE, "the default pair (no manifest.yaml)")
    names, baseline = uo.manifest_controllers(text, path)
    if names is None and baseline is None:
        return Controllers(LEGACY_CONTROLLERS, LEGACY_BASELINE, f"the default pair ({path} lists none)")
    if names is None or baseline is None:
        raise InputError(f"{path}: has '{'controllers' if names is not None else 'baseline'}:' but no "
                         f"'{'baseline' if names is not None else 'controllers'}:' line")
    if not names:
        raise InputError(f"{path}: 'controllers:' lists no controller")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"{path}: controller(s) {', '.join(dup)} listed twice")
    if baseline not in names:
        raise InputError(f"{path}: baseline '{baseline}' is not one of the controllers "
                         f"[{', '.join(names)}]")
    return Controllers(names, baseline, path)


def read_table(out_dir, ctl):
    """Grid rows of OUT/table.csv in grid order (row i = grid point i)."""
    path = os.path.join(out_dir, "table.csv")
    if not os.path.isfile(path):
        raise missing(f"{path}: no such file; is {out_dir} the output directory of `uampc run`?")
    header, rows = read_csv(path, required=("trajectory", "Q", "q", "trials"))
    absent = [c for c in ctl.names if c not in header]
    if absent:
        raise InputError(f"{path}:1: no mean-cost column for controller(s) {', '.join(absent)} "
                         f"listed in {ctl.source}; header '{','.join(header)}'")
    if not rows:
        raise InputError(f"{path}: no grid rows")
    extra = header[3:header.index("trials")]  # sweep axes other than trajectory, Q, q
    table = []
    for i, r in enumerate(rows):
        table.append({
            "point": i,
            "trajectory": r["trajectory"],
            "Q": r["Q"],
            "q": r["q"],
            "Qv": number(r["Q"]),
            "qv": number(r["q"]),
            "extra": [(k, r[k]) for k in extra],
            "trials": int(number(r["trials"])) if not math.isnan(number(r["trials"])) else 0,
            "cost": {c: number(r[c]) for c in ctl.names},
            "ci": {c: (number(r.get(f"{c}_ci95_lo")), number(r.get(f"{c}_ci95_hi")))
                   for c in ctl.names},
            "tau": number(r.get("simulation.tau")),
            # The share of trials c costs less than the baseline, as uampc counted it.
            "win": {c: number(r.get(f"{c}_win_fraction")) for c in ctl.compared},
        })
    return table


def read_paper(out_dir, reference, table):
    """Paper values (bhu, nbhu) per grid row, NaN where unknown, and where they came from."""
    if reference:
        _, rows = read_csv(reference, required=("trajectory", "Q", "q", "bhu", "nbhu"))
        ref = {}
        for r in rows:
            ref[(r["trajectory"], number(r["Q"]), number(r["q"]))] = (number(r["bhu"]), number(r["nbhu"]))
        values = [ref.get((t["trajectory"], t["Qv"], t["qv"]), (math.nan, math.nan)) for t in table]
        return values, reference
    path = os.path.join(out_dir, "comparison.csv")
    if not os.path.isfile(path):
        return [(math.nan, math.nan)] * len(table), None
    _, rows = read_csv(path, required=("trajectory", "Q", "q", "paper_bhu", "paper_nbhu"))
    if len(rows) != len(table):
        raise InputError(f"{path}: {len(rows)} rows, table.csv has {len(table)}")
    for n, (r, t) in enumerate(zip(rows, table), start=2):
        if (r["trajectory"], r["Q"], r["q"]) != (t["trajectory"], t["Q"], t["q"]):
            raise InputError(f"{path}:{n}: row {r['trajectory']},{r['Q']},{r['q']} does not match "
                             f"table.csv row {t['trajectory']},{t['Q']},{t['q']}")
    return [(number(r["paper_bhu"]), number(r["paper_nbhu"])) for r in rows], path


def manifest_tau(out_dir):
    """simulation.tau from OUT/manifest.yaml (its resolved config), or None."""
    path = os.path.join(out_dir, "manifest.yaml")
    try:
        with open(path) as f:
            text = f.read()
    except OSError:
        return None
    # The resolved config is a literal block: "simulation:" then an indented "tau: X".
    m = re.search(r"^(\s*)simulation:\s*\n(?:\1\s+.*\n)*?\1\s+tau:\s*([-+0-9.eE]+)", text, re.M)
    if not m:
        m = re.search(r"simulation\.tau:\s*([-+0-9.eE]+)", text)
        value = m.group(1) if m else None
    else:
        value = m.group(2)
    tau = number(value)
    return tau if math.isfinite(tau) and tau > 0 else None


STEP_COLUMNS = ("t", "x", "y", "z", "nominal_x", "nominal_y", "nominal_z", "ref_x", "ref_y", "ref_z",
                "stage_cost")


def read_steps(path):
    """Columns of a per-step CSV as numpy arrays."""
    header, rows = read_csv(path, required=STEP_COLUMNS)
    if not rows:
        raise InputError(f"{path}: no steps")
    data = {}
    for c in header:
        data[c] = np.array([number(r[c]) for r in rows])
    return data


def read_trials(path, n_points, ctl):
    """Per grid point: {"cost": {controller: array}, "diff": {compared c: baseline - c}} over
    its trials."""
    per = [{c: [] for c in ctl.names} for _ in range(n_points)]
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            raise InputError(f"{path}: empty file (expected a CSV header)")
        if "point" not in header:
            raise InputError(f"{path}:1: header '{','.join(header)}' lacks the column point")
        absent = [c for c in ctl.names if c not in header]
        if absent:
            raise InputError(f"{path}:1: no cost column for controller(s) {', '.join(absent)} "
                             f"listed in {ctl.source}; header '{','.join(header)}'")
        ip = header.index("point")
        index = {c: header.index(c) for c in ctl.names}
        for n, cells in enumerate(reader, start=2):
            if not cells:
                continue
            if len(cells) != len(header):
                raise InputError(f"{path}:{n}: {len(cells)} fields, the header has {len(header)}")
            try:
                p = int(cells[ip])
            except ValueError:
                raise InputError(f"{path}:{n}: point '{cells[ip]}' is not an integer")
            if not 0 <= p < n_points:
                raise InputError(f"{path}:{n}: point {p} is outside the table's {n_points} grid points")
            for c, i in index.items():
                per[p][c].append(number(cells[i]))
    out = []
    for lists in per:
        cost = {c: np.array(v) for c, v in lists.items()}
        out.append({"cost": cost,
                    "diff": {c: cost[ctl.baseline] - cost[c] for c in ctl.compared}})
    return out


# ---------------------------------------------------------------------------- writing


def save(fig, path, written):
    """Writes the figure under a temporary name and renames it into place."""
    tmp = os.path.join(os.path.dirname(path) or ".", f".{os.path.basename(path)}.tmp.{os.getpid()}")
    try:
        fig.savefig(tmp, format="png", dpi=120)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)
    written.append(path)


def safe_name(text):
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text) or "_"


def row_label(t, sep="\n"):
    parts = [t["trajectory"], f"Q={t['Q']}", f"q={t['q']}"] + [f"{k}={v}" for k, v in t["extra"]]
    return sep.join(parts)


def weight_text(t):
    return f"{t['Q']}·I6" if math.isfinite(t["Qv"]) else t["Q"]


# ---------------------------------------------------------------------------- Fig. 3


def fig3_rows(table):
    """Per trajectory (in grid order): the row with Q = 10000 and q = 1, else its first row."""
    chosen = {}
    for t in table:
        name = t["trajectory"]
        if name not in chosen:
            chosen[name] = t
        elif not (chosen[name]["Qv"] == FIG3_Q and chosen[name]["qv"] == FIG3_Q_SCALE) and \
                t["Qv"] == FIG3_Q and t["qv"] == FIG3_Q_SCALE:
            chosen[name] = t
    return list(chosen.values())


def steps_files(out_dir, point, ctl):
    """{controller: OUT/steps/pointNNN_trial00000_<controller>.csv} of a grid point."""
    stem = os.path.join(out_dir, "steps", f"point{point:03d}_trial00000")
    return {c: f"{stem}_{c}.csv" for c in ctl.names}


def check_steps(out_dir, rows, ctl):
    for t in rows:
        files = steps_files(out_dir, t["point"], ctl)
        absent = [c for c in ctl.names if not os.path.isfile(files[c])]
        if not absent:
            continue
        if len(absent) == len(ctl.names):  # no per-step output at all: a missing input
            raise missing(
                f"{files[absent[0]]}: no such file; Fig. 3 needs the per-step output of grid point "
                f"{t['point']} ({row_label(t, ', ')}): rerun `uampc run` with "
                f"`output.per_step: true` in the config (or --set output.per_step=true), "
                f"or pass --figures without fig3")
        # Some controllers have their trace, others not: the output is inconsistent.
        raise InputError(
            f"{files[absent[0]]}: no such file; controller(s) {', '.join(absent)} listed in "
            f"{ctl.source} lack the per-step output of grid point {t['point']} "
            f"({row_label(t, ', ')}) that {', '.join(c for c in ctl.names if c not in absent)} have")


def draw_fig3(out_dir, dest, t, tau, ctl, written):
    files = steps_files(out_dir, t["point"], ctl)
    # The baseline first (under the others, wider), then the compared controllers in file order.
    order = [ctl.baseline] + ctl.compared
    steps = {c: read_steps(files[c]) for c in order}
    ref = steps[ctl.baseline]
    for c in ctl.compared:
        if len(steps[c]["t"]) != len(ref["t"]) or not np.array_equal(steps[c]["t"], ref["t"]):
            raise InputError(f"{files[c]} and {files[ctl.baseline]} cover different steps")
    time = ref["t"] * tau

    def style(c):
        if c == ctl.baseline:
            return dict(lw=1.8, ms=3.5)
        return dict(lw=1.0, ms=2.5)

    fig, axes = plt.subplots(4, 1, figsize=(11, 12), sharex=True,
                             gridspec_kw={"height_ratios": [1, 1, 1, 1.1]})
    for ax, k in zip(axes, "xyz"):
        ax.plot(time, ref[f"nominal_{k}"], color=GREY, lw=0.9, ls="--", label="nominal r(t)")
        ax.plot(time, ref[f"ref_{k}"], color=BLUE, lw=0, marker="o", ms=3.2, alpha=0.55,
                label="nominal + human r(t) + D h(t)")
        for c in order:
            ax.plot(time, steps[c][k], color=ctl.colour[c], marker=".", label=ctl.label(c), **style(c))
        ax.set_ylabel(f"{k} (m)")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8, ncol=2, framealpha=0.85)

    ax = axes[3]
    for c in order:
        total = np.nansum(steps[c]["stage_cost"])
        ax.plot(time, steps[c]["stage_cost"], color=ctl.colour[c], lw=1.0,
                label=f"{ctl.label(c)} (total {total:.1f})")
    positive = np.concatenate([steps[c]["stage_cost"] for c in order])
    positive = positive[np.isfinite(positive) & (positive > 0)]
    if positive.size and positive.max() / max(positive.min(), 1e-300) > 1e3:
        ax.set_yscale("log")
    ax.set_ylabel("stage cost e'Qe + u'Ru")
    ax.set_xlabel("time t·τ (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)

    fig.suptitle(f"Tracking and cost, trajectory {t['trajectory']}: Q = {weight_text(t)}, "
                 f"q = {t['q']}" + "".join(f", {k} = {v}" for k, v in t["extra"])
                 + f", τ = {tau:g} s (grid point {t['point']}, trial 0)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    save(fig, os.path.join(dest, f"fig3_{safe_name(t['trajectory'])}.png"), written)


# ---------------------------------------------------------------------------- Table I


def ci_errors(means, cis):
    """Asymmetric error bars (2 x n) from 95% CIs; zero where the CI is undefined."""
    err = np.zeros((2, len(means)))
    for i, (m, (lo, hi)) in enumerate(zip(means, cis)):
        if math.isfinite(lo) and math.isfinite(hi) and math.isfinite(m):
            err[0, i], err[1, i] = max(m - lo, 0.0), max(hi - m, 0.0)
    return err


def slots(k, total):
    """(offsets, width) of k bars or boxes side by side, filling `total` of a unit slot."""
    width = total / k
    return [(i - (k - 1) / 2.0) * width for i in range(k)], width


def trajectory_separators(axes, table):
    for a in axes:
        for i in range(1, len(table)):
            if table[i]["trajectory"] != table[i - 1]["trajectory"]:
                a.axvline(i - 0.5, color="black", lw=0.6, alpha=0.5)


def draw_table1(dest, table, paper, paper_source, ctl, written):
    save(table1_figure(table, paper, paper_source, ctl), os.path.join(dest, "table1.png"), written)


def table1_figure(table, paper, paper_source, ctl):
    """The figure of table1.png (also drawn by scripts/report.py)."""
    n = len(table)
    x = np.arange(n)
    ours = {c: np.array([t["cost"][c] for t in table]) for c in ctl.names}
    pap_b = np.array([p[0] for p in paper])
    pap_n = np.array([p[1] for p in paper])
    have_paper = bool(np.isfinite(pap_b).any() or np.isfinite(pap_n).any())
    with_ci = any(t["trials"] > 1 for t in table)
    with_ratio = bool(ctl.compared)

    if with_ratio:
        fig, (ax, axr) = plt.subplots(2, 1, figsize=(max(10, 0.75 * n + 3), 9.5), sharex=True,
                                      gridspec_kw={"height_ratios": [2.2, 1]})
    else:
        fig, ax = plt.subplots(1, 1, figsize=(max(10, 0.75 * n + 3), 6.5))
        axr = None
    # Ours in file order, then the paper's two columns.
    offsets, width = slots(len(ctl.names) + (2 if have_paper else 0), 0.8 if have_paper else 0.72)
    kw = dict(capsize=2, error_kw={"lw": 0.8})
    trials_note = ""
    if with_ci:
        counts = sorted({t["trials"] for t in table})
        trials_note = f", mean of {counts[0]} trials" if len(counts) == 1 else ", mean over trials"
    for i, c in enumerate(ctl.names):
        if with_ci:
            ax.bar(x + offsets[i], ours[c], width, color=ctl.colour[c],
                   yerr=ci_errors(ours[c], [t["ci"][c] for t in table]),
                   label=f"ours {ctl.label(c)} (95% CI)", **kw)
        else:
            ax.bar(x + offsets[i], ours[c], width, color=ctl.colour[c], label=f"ours {ctl.label(c)}")
    if have_paper:
        k = len(ctl.names)
        ax.bar(x + offsets[k], pap_b, width, color=PAPER_RED, edgecolor=RED, hatch="//",
               label="paper BHU")
        ax.bar(x + offsets[k + 1], pap_n, width, color=PAPER_GREEN, edgecolor=GREEN, hatch="//",
               label="paper N-BHU")
    values = np.concatenate(list(ours.values()) + [pap_b, pap_n])
    values = values[np.isfinite(values) & (values > 0)]
    log = bool(values.size) and values.max() / values.min() > 50.0
    if log:  # ours and the paper's differ by orders of magnitude: keep both readable
        ax.set_yscale("log")
        ax.set_ylim(bottom=values.min() / 2.0, top=values.max() * 3.0)
    ax.set_ylabel("total cost $C_{total}$" + (" (log scale)" if log else ""))
    ax.set_title("Table I: total cost over T steps, ours" + trials_note
                 + (" beside the paper's" if have_paper else " (no paper values available)"))
    ax.legend(fontsize=9, ncol=2)
    ax.grid(True, axis="y", alpha=0.3)

    bottom = ax
    if with_ratio:
        base = ctl.label(ctl.baseline)
        single = len(ctl.compared) == 1
        m = len(ctl.compared) + (1 if have_paper else 0)
        offsets, rw = slots(m, 0.5 if m == 1 else 0.72)
        for j, c in enumerate(ctl.compared):
            # One compared controller keeps the grey of the two-controller figure.
            colour = "#555555" if single else ctl.colour[c]
            label = "ours" if single else f"ours {base} / {ctl.label(c)}"
            axr.bar(x + offsets[j], ours[ctl.baseline] / ours[c], rw, color=colour, label=label)
        if have_paper:
            axr.bar(x + offsets[-1], pap_n / pap_b, rw, color="#bbbbbb", edgecolor="#555555",
                    hatch="//", label="paper N-BHU / BHU" if not single else "paper")
        axr.axhline(1.0, color="black", lw=0.8)
        if single:
            other = ctl.label(ctl.compared[0])
            axr.set_ylabel(f"ratio {base} / {other}")
            axr.set_title(f"{base} / {other} (above 1: {other} costs less)", fontsize=10)
        else:
            axr.set_ylabel(f"ratio {base} / controller")
            axr.set_title(f"{base} (baseline) / each other controller (above 1: that controller "
                          "costs less)", fontsize=10)
        axr.legend(fontsize=9, ncol=1 if m <= 3 else 2)
        axr.grid(True, axis="y", alpha=0.3)
        bottom = axr
    bottom.set_xticks(x)
    bottom.set_xticklabels([row_label(t) for t in table], fontsize=8)
    bottom.set_xlabel("grid row (trajectory, Q, q)")
    trajectory_separators([a for a in (ax, axr) if a is not None], table)
    if paper_source:
        fig.text(0.01, 0.005, f"paper values: {paper_source}", fontsize=7, color="#555555")
    fig.tight_layout(rect=(0, 0.015, 1, 1))
    return fig


# ---------------------------------------------------------------------------- distributions


def draw_distributions(dest, table, trials, ctl, written):
    save(distributions_figure(table, trials, ctl), os.path.join(dest, "distributions.png"), written)


def distributions_figure(table, trials, ctl):
    """The figure of distributions.png (also drawn by scripts/report.py)."""
    n = len(table)
    x = np.arange(n)
    with_diff = bool(ctl.compared)
    if with_diff:
        fig, (ax, axd) = plt.subplots(2, 1, figsize=(max(10, 0.75 * n + 3), 10), sharex=True)
    else:
        fig, ax = plt.subplots(1, 1, figsize=(max(10, 0.75 * n + 3), 6))
        axd = None

    def boxes(a, data, positions, color, width):
        data = [d[np.isfinite(d)] if d.size else np.array([math.nan]) for d in data]
        bp = a.boxplot(data, positions=positions, widths=width, patch_artist=True, showfliers=True,
                       flierprops={"marker": ".", "markersize": 2, "alpha": 0.4,
                                   "markeredgecolor": color},
                       medianprops={"color": "black"}, manage_ticks=False)
        for b in bp["boxes"]:
            b.set_facecolor(color)
            b.set_alpha(0.75)
        return bp

    def means(data):
        return [np.mean(d) if d.size else math.nan for d in data]

    # One box per controller and grid point, in file order.
    offsets, spacing = slots(len(ctl.names), 0.8)
    for i, c in enumerate(ctl.names):
        data = [tr["cost"][c] for tr in trials]
        boxes(ax, data, x + offsets[i], ctl.colour[c], 0.875 * spacing)
        ax.plot(x + offsets[i], means(data), "wD", mec="black", ms=4, ls="none",
                label="mean" if i == len(ctl.names) - 1 else None)
    counts = [len(tr["cost"][ctl.baseline]) for tr in trials]
    costs = np.concatenate([tr["cost"][c] for tr in trials for c in ctl.names])
    costs = costs[np.isfinite(costs) & (costs > 0)]
    log = bool(costs.size) and costs.max() / costs.min() > 50.0
    if log:  # heavy tails or a wide grid: quartiles stay visible
        ax.set_yscale("log")
    ax.set_ylabel("total cost $C_{total}$" + (" (log scale)" if log else ""))
    lo, hi = min(counts), max(counts)
    ax.set_title(f"Total cost per grid point over {lo if lo == hi else f'{lo}-{hi}'} trials "
                 "(box: quartiles, whiskers: 1.5 IQR)")
    handles = [Patch(color=ctl.colour[c], alpha=0.75, label=ctl.label(c)) for c in ctl.names]
    handles += ax.get_legend_handles_labels()[0]
    ax.legend(handles=handles, fontsize=9)
    ax.grid(True, axis="y", alpha=0.3)

    bottom = ax
    if with_diff:
        base = ctl.label(ctl.baseline)
        single = len(ctl.compared) == 1
        offsets, spacing = slots(len(ctl.compared), 0.8)
        width = 0.5 if single else 0.875 * spacing
        # One compared controller keeps the purple of the two-controller figure.
        colour = {c: DIFF_PURPLE if single else ctl.colour[c] for c in ctl.compared}
        every = []
        spreads = []
        for j, c in enumerate(ctl.compared):
            diffs = [tr["diff"][c] for tr in trials]
            boxes(axd, diffs, x + offsets[j], colour[c], width)
            axd.plot(x + offsets[j], means(diffs), "wD", mec="black", ms=4, ls="none",
                     label="mean" if j == len(ctl.compared) - 1 else None)
            finite = [d[np.isfinite(d)] for d in diffs]
            spreads += [np.subtract(*np.percentile(d, [75, 25])) for d in finite if d.size > 1]
            every += finite
        axd.axhline(0.0, color="black", lw=0.9)
        spreads = [v for v in spreads if v > 0]
        every = np.concatenate(every) if every else np.array([])
        symlog = False
        if spreads and every.size:
            scale = float(np.median(spreads))
            if np.abs(every).max() > 30.0 * scale:  # outliers would flatten the boxes
                axd.set_yscale("symlog", linthresh=scale)
                symlog = True
        top = axd.get_ylim()[1]
        for j, c in enumerate(ctl.compared):
            for i, tr in enumerate(trials):
                d = tr["diff"][c]
                if d.size:
                    share = table[i]["win"][c]  # from table.csv; from the trials in older outputs
                    share = share if math.isfinite(share) else np.mean(d > 0)
                    axd.annotate(f"{100.0 * share:.0f}%", (i + offsets[j], 1.0),
                                 xycoords=("data", "axes fraction"), xytext=(0, -2),
                                 textcoords="offset points", ha="center", va="top",
                                 fontsize=7 if single else 6)
        axd.set_ylim(top=top)
        scale_note = " (symlog scale)" if symlog else ""
        if single:
            other = ctl.label(ctl.compared[0])
            axd.set_ylabel(f"paired difference {base} − {other}" + scale_note)
            axd.set_title(f"Paired difference per grid point (same human in both; above 0: {other} "
                          f"wins; % = share of trials {other} wins)", fontsize=10)
            axd.legend(fontsize=9, loc="lower right")
        else:
            axd.set_ylabel(f"paired difference {base} − controller" + scale_note)
            axd.set_title(f"Paired difference {base} − c per grid point (same human for all; above 0: "
                          f"c beats {base}; % = share of trials c wins)", fontsize=10)
            handles = [Patch(color=colour[c], alpha=0.75, label=f"{base} − {ctl.label(c)}")
                       for c in ctl.compared]
            handles += axd.get_legend_handles_labels()[0]
            axd.legend(handles=handles, fontsize=9, loc="best")
        axd.grid(True, axis="y", alpha=0.3)
        bottom = axd
    bottom.set_xticks(x)
    bottom.set_xticklabels([row_label(t) for t in table], fontsize=8)
    bottom.set_xlabel("grid point (trajectory, Q, q)")
    trajectory_separators([a for a in (ax, axd) if a is not None], table)
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------- main

FIGURES = ("fig3", "table1", "distributions")


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog="figures.py",
        description="Draw the figures of a `uampc run` output directory (PNG files).")
    p.add_argument("out_dir", metavar="OUT_DIR", help="the directory `uampc run` wrote")
    p.add_argument("--reference", metavar="CSV",
                   help="the paper's table (trajectory,Q,q,bhu,nbhu), e.g. data/paper/table1.csv; "
                        "default: the paper columns of OUT_DIR/comparison.csv")
    p.add_argument("--out", metavar="DIR", help="where to write the PNG files (default: OUT_DIR)")
    p.add_argument("--tau", type=float, metavar="SECONDS",
                   help="time step for the time axis (default: simulation.tau of "
                        "OUT_DIR/manifest.yaml, else 0.1)")
    p.add_argument("--figures", default=",".join(FIGURES), metavar="LIST",
                   help=f"comma-separated subset of {','.join(FIGURES)} (default: all; "
                        "distributions only when trials.csv exists)")
    a = p.parse_args(argv)
    a.figures = [f.strip() for f in a.figures.split(",") if f.strip()]
    unknown = [f for f in a.figures if f not in FIGURES]
    if unknown:
        p.error(f"unknown figure(s) {', '.join(unknown)}; choose from {', '.join(FIGURES)}")
    if a.tau is not None and not (math.isfinite(a.tau) and a.tau > 0):
        p.error("--tau must be a positive number of seconds")
    return a


def main(argv):
    a = parse_args(argv)
    if not os.path.isdir(a.out_dir):
        raise missing(f"{a.out_dir}: no such directory (the output directory of `uampc run`)")
    dest = a.out or a.out_dir
    ctl = read_controllers(a.out_dir)
    table = read_table(a.out_dir, ctl)

    # Check every input before drawing, so a missing file leaves no partial set behind.
    rows3 = fig3_rows(table) if "fig3" in a.figures else []
    check_steps(a.out_dir, rows3, ctl)
    paper, paper_source = ([], None)
    if "table1" in a.figures:
        paper, paper_source = read_paper(a.out_dir, a.reference, table)
    trials_path = os.path.join(a.out_dir, "trials.csv")
    trials = None
    if "distributions" in a.figures and os.path.isfile(trials_path):
        trials = read_trials(trials_path, len(table), ctl)
    elif "distributions" in a.figures and a.figures != list(FIGURES):
        raise missing(f"{trials_path}: no such file; the distributions need per-trial output: "
                      f"rerun `uampc run` with `output.trials: true` (and trials > 1)")

    os.makedirs(dest, exist_ok=True)
    import_matplotlib()
    written = []
    tau_default = a.tau or manifest_tau(a.out_dir) or 0.1
    for t in rows3:
        tau = a.tau or (t["tau"] if math.isfinite(t["tau"]) and t["tau"] > 0 else tau_default)
        draw_fig3(a.out_dir, dest, t, tau, ctl, written)
    if "table1" in a.figures:
        if paper_source is None:
            print(f"figures: note: no paper values ({os.path.join(a.out_dir, 'comparison.csv')} "
                  "is absent and no --reference given); table1.png shows ours only", file=sys.stderr)
        draw_table1(dest, table, paper, paper_source, ctl, written)
    if trials is not None:
        draw_distributions(dest, table, trials, ctl, written)
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except InputError as e:
        print(f"figures: error: {e}", file=sys.stderr)
        sys.exit(e.status)
    except OSError as e:
        print(f"figures: error: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        sys.exit(1)
