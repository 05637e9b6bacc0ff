#!/usr/bin/env python3
"""One self-contained HTML report of one or more `uampc run` output directories.

    python3 scripts/report.py [LABEL=]OUT_DIR [[LABEL=]OUT_DIR ...] [--out FILE]
                              [--trace POINT:TRIAL]... [--title TEXT]

Per run it shows the experiment (every top-level key of manifest.yaml, whatever keys it
holds, and the resolved config), table.csv as a sortable table, every compared
controller against the baseline per grid point with 95% intervals, the comparison with
the published table when the run has one (comparison.md, and ours beside the paper's),
the one-draw figures of comparison_figures.csv, the cost distributions (trials.csv), the
per-step traces of a few chosen trials (position, tracking error, inputs, the human's
offsets, and every diagnostic the controller and the plant declare), and the plant's
per-trial measures. Given several runs, every section shows them side by side, and a
table lists the keys of the resolved configs that differ.

The file needs nothing when viewed: the figures are matplotlib SVGs written into it, the
style sheet and the few lines of JavaScript that sort the tables are inline, and nothing
is fetched. docs/report.md describes every section.

Only the per-step files of the chosen trials are read, by name, never a listing of
steps/: a run with 100 000 per-step files costs no more than one with ten. The trials
traced are, for each trajectory, trial 0 of the grid point with Q = 10000 and q = 1 (the
trajectory's first point when there is none; the point of Fig. 3), and when trials.csv
exists the costliest trial of the run (by the baseline's total cost); --trace POINT:TRIAL
(repeatable) chooses them instead.

--out FILE (default: OUT_DIR.html beside a single OUT_DIR; required for several runs,
so that no run's directory receives a file `uampc run` would not recognise). The file is
written under a temporary name and renamed into place.

Exit status: 0 on success; 2 for a wrong command line or a missing input (no such
directory, no table.csv, a --trace whose per-step files do not exist); 1 for a malformed
or inconsistent input. Uses Debian's python3-matplotlib, python3-numpy, python3-yaml and
python3-markdown (scripts/setup.sh installs them).
"""

import argparse
import html
import io
import math
import os
import re
import shlex
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import uampc_outputs as uo  # noqa: E402

uo.rerun_under_system_python("report", modules=("numpy", "matplotlib", "yaml", "markdown"),
                             install="python3-numpy, python3-matplotlib, python3-yaml and python3-markdown")

import numpy as np  # noqa: E402
import yaml  # noqa: E402
import markdown  # noqa: E402

import figures as fg  # noqa: E402

OutputError, missing, number = uo.OutputError, uo.missing, uo.number
PARTS = ("tracking", "effort", "rms_position_error", "max_position_error", "rms_orientation_error")
STEP_BASE_END = "stage_effort"  # the last column every per-step file has; diagnostics follow
MAX_DEFAULT_TRACES = 4


# ---------------------------------------------------------------------------- reading


class Run:
    """What the report shows of one output directory, read once."""

    def __init__(self, label, out_dir):
        self.label, self.dir = label, out_dir
        if not os.path.isdir(out_dir):
            raise missing(f"{out_dir}: no such directory (the output directory of `uampc run`)")
        self.manifest_path = os.path.join(out_dir, "manifest.yaml")
        self.manifest, self.resolved_text, self.resolved = read_manifest(self.manifest_path)
        self.ctl = fg.read_controllers(out_dir)
        self.table = fg.read_table(out_dir, self.ctl)
        self.header, self.rows = uo.read_csv(os.path.join(out_dir, "table.csv"))
        self.paper, self.paper_source = fg.read_paper(out_dir, None, self.table)
        self.comparison_md = read_text(os.path.join(out_dir, "comparison.md"))
        path = os.path.join(out_dir, "comparison_figures.csv")
        self.comparison_figures = uo.read_rows(path, required=("statistic", "figure", "ours", "paper")) \
            if os.path.isfile(path) else []
        self.trials = read_trials(os.path.join(out_dir, "trials.csv"), len(self.table), self.ctl)
        self.measures = plant_measures(self.header, self.ctl)
        self.tau = fg.manifest_tau(out_dir) or 0.1
        self.traced = []  # the per-step files read, in order

    def point_label(self, p, sep=", "):
        return fg.row_label(self.table[p], sep)


def read_text(path):
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except FileNotFoundError:
        return None


def read_manifest(path):
    """(the manifest as a dict, the resolved config's text, the resolved config as a dict);
    empty ones for a directory without manifest.yaml (outputs of old versions)."""
    text = read_text(path)
    if text is None:
        return {}, "", {}
    try:
        manifest = yaml.safe_load(text) or {}
    except yaml.YAMLError as e:
        raise OutputError(f"{path}: not YAML: {e}")
    if not isinstance(manifest, dict):
        raise OutputError(f"{path}: not a YAML map")
    resolved_text = manifest.get("resolved_config") or ""
    resolved = {}
    if isinstance(resolved_text, dict):  # a manifest that writes the config as a map
        resolved, resolved_text = resolved_text, yaml.safe_dump(resolved_text, sort_keys=False)
    elif resolved_text:
        try:
            resolved = yaml.safe_load(resolved_text) or {}
        except yaml.YAMLError as e:
            raise OutputError(f"{path}: resolved_config is not YAML: {e}")
    return manifest, str(resolved_text), resolved if isinstance(resolved, dict) else {}


def read_trials(path, n_points, ctl):
    """Per grid point: {"trial": trial indices, "cost": {controller: costs}, "diff": {c:
    baseline - c}} from trials.csv, or None without the file. One pass over the file."""
    if not os.path.isfile(path):
        return None
    header, rows = uo.read_csv(path, required=("point", "trial"))
    absent = [c for c in ctl.names if c not in header]
    if absent:
        raise OutputError(f"{path}:1: no cost column for controller(s) {', '.join(absent)} listed in "
                          f"{ctl.source}")
    per = [{"trial": [], "cost": {c: [] for c in ctl.names}} for _ in range(n_points)]
    for n, r in enumerate(rows, start=2):
        try:
            p, k = int(r["point"]), int(r["trial"])
        except ValueError:
            raise OutputError(f"{path}:{n}: point '{r['point']}' or trial '{r['trial']}' is not an integer")
        if not 0 <= p < n_points:
            raise OutputError(f"{path}:{n}: point {p} is outside the table's {n_points} grid points")
        per[p]["trial"].append(k)
        for c in ctl.names:
            per[p]["cost"][c].append(number(r[c]))
    for d in per:
        d["trial"] = np.array(d["trial"], dtype=int)
        d["cost"] = {c: np.array(v) for c, v in d["cost"].items()}
        d["diff"] = {c: d["cost"][ctl.baseline] - d["cost"][c] for c in ctl.compared}
    return per


def plant_measures(header, ctl):
    """The per-trial measures the plants declare, in table order: names m with a column
    `<c>_<m>_mean` for the baseline c that is none of the outcome's parts."""
    base = ctl.baseline + "_"
    out = []
    for h in header:
        if h.startswith(base) and h.endswith("_mean"):
            m = h[len(base):-len("_mean")]
            if m not in PARTS and m not in out:
                out.append(m)
    return out


def steps_path(run, point, trial, name):
    return os.path.join(run.dir, "steps", f"point{point:03d}_trial{trial:05d}_{name}.csv")


def read_step_file(path, required=()):
    """(header, {column: array}) of a per-step file (a controller's or the human's)."""
    header, rows = uo.read_csv(path, required)
    if not rows:
        raise OutputError(f"{path}: no steps")
    data = {}
    for c in header:
        values = np.array([number(r[c]) for r in rows])
        data[c] = values
    return header, data


def choose_traces(run, requested):
    """[(point, trial, why)] of the trials to trace, and a note on what was not traced."""
    if requested:
        chosen = []
        for p, k in requested:
            if not 0 <= p < len(run.table):
                raise missing(f"--trace {p}:{k}: {run.dir} has grid points 0..{len(run.table) - 1}")
            absent = [c for c in run.ctl.names if not os.path.isfile(steps_path(run, p, k, c))]
            if absent:
                raise missing(f"--trace {p}:{k}: {steps_path(run, p, k, absent[0])}: no such file "
                              f"(the run needs output.per_step: true, and trial {k} at point {p})")
            chosen.append((p, k, "chosen with --trace"))
        return chosen, None
    chosen = []
    for t in fg.fig3_rows(run.table):
        chosen.append((t["point"], 0, f"trial 0 of trajectory {t['trajectory']}'s point of Fig. 3"))
    if run.trials is not None:
        best = None
        for p, d in enumerate(run.trials):
            cost = d["cost"][run.ctl.baseline]
            if cost.size and np.isfinite(cost).any():
                i = int(np.nanargmax(cost))
                if best is None or cost[i] > best[2]:
                    best = (p, int(d["trial"][i]), float(cost[i]))
        if best and (best[0], best[1]) not in [(p, k) for p, k, _ in chosen]:
            chosen.append((best[0], best[1], f"the costliest trial of the run "
                                             f"({fg.Controllers.label(run.ctl.baseline)}: {best[2]:.4g})"))
    chosen = chosen[:MAX_DEFAULT_TRACES]
    have = [(p, k, why) for p, k, why in chosen
            if all(os.path.isfile(steps_path(run, p, k, c)) for c in run.ctl.names)]
    note = None
    if not have:
        per_step = run.resolved.get("output", {}).get("per_step") if run.resolved else None
        note = ("the run wrote no per-step files (output.per_step: false)" if per_step is False
                else "no per-step files of the chosen trials in " + os.path.join(run.dir, "steps"))
    elif len(have) < len(chosen):
        note = "per-step files absent for " + ", ".join(f"point {p} trial {k}" for p, k, _ in chosen
                                                        if (p, k, _) not in have)
    return have, note


# ---------------------------------------------------------------------------- figures


class Figures:
    """Renders matplotlib figures as inline SVG, each with ids of its own."""

    def __init__(self):
        fg.import_matplotlib()
        import matplotlib
        matplotlib.rcParams["svg.hashsalt"] = "uampc-report"  # the same bytes for the same inputs
        self.plt = fg.plt
        self.count = 0
        self.names = []

    def svg(self, fig, name, caption):
        self.count += 1
        buf = io.StringIO()
        try:
            fig.savefig(buf, format="svg", metadata={"Date": None})
        finally:
            self.plt.close(fig)
        text = buf.getvalue()
        text = text[text.index("<svg"):]  # no XML declaration or DOCTYPE inside HTML
        prefix = f"f{self.count}-"
        # Several SVGs in one document share one id space: give each its own.
        text = re.sub(r'\bid="([^"]+)"', lambda m: f'id="{prefix}{m.group(1)}"', text)
        text = re.sub(r'(xlink:href|href)="#([^"]+)"', lambda m: f'{m.group(1)}="#{prefix}{m.group(2)}"', text)
        text = re.sub(r"url\(#([^)]+)\)", lambda m: f"url(#{prefix}{m.group(1)})", text)
        # Scales with the column, up to 1.4 times its size as drawn (so no text grows huge).
        m = re.search(r'<svg ([^>]*?)width="([0-9.]+)pt" height="[^"]*"', text)
        if m:
            text = (text[:m.start()] + f'<svg {m.group(1)}style="max-width: {1.4 * float(m.group(2)):.0f}pt"'
                    + text[m.end():])
        self.names.append(name)
        return (f'<figure class="fig" data-figure="{esc(name)}">{text}'
                f"<figcaption>{caption}</figcaption></figure>")


def grid_x(ax, run, x):
    ax.set_xticks(x)
    ax.set_xticklabels([fg.row_label(t) for t in run.table], fontsize=7)
    fg.trajectory_separators([ax], run.table)


def symlog_if_tailed(ax, sizes):
    """Puts ax on a symlog scale, linear within the median of `sizes`, when its range is
    more than 30 times that: a heavy tail (a mean over trials that lost the reference)
    would otherwise flatten every other point. True when it did."""
    spread = float(np.median(sizes)) if len(sizes) else 0.0
    lo, hi = ax.get_ylim()
    if spread > 0 and max(abs(lo), abs(hi)) > 30.0 * spread:
        ax.set_yscale("symlog", linthresh=spread)
        return True
    return False


def compared_figure(F, run):
    """Each compared controller against the baseline per grid point: the paired mean
    difference with its 95% interval and the median, the win fraction with Wilson's
    interval, and the paired differences of the tracking and effort parts."""
    ctl, plt = run.ctl, F.plt
    n = len(run.table)
    x = np.arange(n)
    base = ctl.label(ctl.baseline)
    fig, axes = plt.subplots(3, 1, figsize=(max(8, 0.55 * n + 3), 9.5), sharex=True)
    offsets, width = fg.slots(len(ctl.compared), 0.6)
    medians, parts = [], []  # the typical sizes, against which a heavy tail is judged
    for j, c in enumerate(ctl.compared):
        col = ctl.diff_column(c)
        colour = ctl.colour[c]
        mean = np.array([number(r.get(col)) for r in run.rows])
        lo = np.array([number(r.get(col + "_ci95_lo")) for r in run.rows])
        hi = np.array([number(r.get(col + "_ci95_hi")) for r in run.rows])
        med = np.array([number(r.get(col + "_median")) for r in run.rows])
        err = fg.ci_errors(mean, list(zip(lo, hi)))
        medians += list(np.abs(med[np.isfinite(med)]))
        axes[0].errorbar(x + offsets[j], mean, yerr=err, fmt="o", color=colour, ms=4, capsize=3,
                         label=f"{base} − {ctl.label(c)}: mean, 95% CI")
        axes[0].plot(x + offsets[j], med, "_", color="black", ms=9, mew=1.5,
                     label="median" if j == len(ctl.compared) - 1 else None)
        win = np.array([t["win"][c] for t in run.table])
        trials = np.array([t["trials"] for t in run.table])
        w = [uo.wilson(f * k, k) if math.isfinite(f) and k > 0 else (math.nan,) * 3 for f, k in zip(win, trials)]
        wl, wh = np.array([v[1] for v in w]), np.array([v[2] for v in w])
        axes[1].errorbar(x + offsets[j], win, yerr=fg.ci_errors(win, list(zip(wl, wh))), fmt="s", color=colour,
                         ms=4, capsize=3, label=f"{ctl.label(c)} costs less (Wilson 95%)")
        for k, (part, marker) in enumerate((("tracking", "^"), ("effort", "v"))):
            pm = np.array([number(r.get(f"{col}_{part}_mean")) for r in run.rows])
            pl = np.array([number(r.get(f"{col}_{part}_ci95_lo")) for r in run.rows])
            ph = np.array([number(r.get(f"{col}_{part}_ci95_hi")) for r in run.rows])
            if np.isfinite(pm).any():
                parts += list(np.abs(pm[np.isfinite(pm)]))
                axes[2].errorbar(x + offsets[j] + (k - 0.5) * width * 0.45, pm,
                                 yerr=fg.ci_errors(pm, list(zip(pl, ph))), fmt=marker, color=colour,
                                 ms=4, capsize=2, alpha=1.0 if k == 0 else 0.6,
                                 label=f"{ctl.label(c)}: {part} (Σe'Qe)" if part == "tracking"
                                 else f"{ctl.label(c)}: {part} (Σu'Ru)")
    symlog = [ax for ax, sizes in ((axes[0], medians), (axes[2], parts)) if symlog_if_tailed(ax, sizes)]
    for ax in axes:
        ax.axhline(0.0, color="black", lw=0.7)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[1].axhline(0.5, color=fg.GREY, lw=0.7, ls="--")
    axes[1].set_ylim(-0.02, 1.02)
    note = {ax: " (symlog)" if ax in symlog else "" for ax in axes}
    axes[0].set_ylabel(f"paired cost difference{note[axes[0]]}\n{base} − c (above 0: c costs less)", fontsize=8)
    axes[1].set_ylabel("fraction of trials\nc costs less", fontsize=8)
    axes[2].set_ylabel(f"paired part difference{note[axes[2]]}\n{base} − c", fontsize=8)
    grid_x(axes[2], run, x)
    for ax in axes[:2]:
        fg.trajectory_separators([ax], run.table)
    one = all(t["trials"] <= 1 for t in run.table)
    fig.suptitle(f"Against the baseline {base}, per grid point"
                 + (" (one trial per point: no intervals)" if one else ""), fontsize=10)
    fig.tight_layout()
    caption = (f"Paired differences {esc(base)} − c per grid point (the same human draws for every "
               "controller): mean with its Student t 95% interval and the median (top), the share of "
               "trials c costs less with Wilson's 95% interval (middle), and the paired differences of "
               "the tracking and effort parts with their 95% intervals (bottom).")
    return F.svg(fig, "compared", caption)


def one_draw_figure(F, run):
    """The percentile of each of the paper's cells among the one-trial tables, with its
    interval; None when the run has no one-draw figures."""
    rows = [r for r in run.comparison_figures if r["statistic"] == "one_draw"
            and r["figure"] in ("cell_percentile", "ratio_percentile")]
    if not rows:
        return None
    plt = F.plt
    lohi = {}
    for r in run.comparison_figures:
        if r["figure"] in ("cell_percentile", "ratio_percentile") and r["statistic"] in (
                "one_draw_ci95_lo", "one_draw_ci95_hi"):
            key = (r["figure"], r.get("controller", ""), r.get("trajectory", ""), r.get("Q", ""), r.get("q", ""))
            lohi.setdefault(key, {})[r["statistic"]] = number(r["ours"])
    series = {}
    for r in rows:
        name = r.get("controller") or "ratio N-BHU / BHU"
        if r["figure"] == "ratio_percentile":
            name = "ratio N-BHU / BHU"
        key = (r["figure"], r.get("controller", ""), r.get("trajectory", ""), r.get("Q", ""), r.get("q", ""))
        label = f"{r.get('trajectory', '')}\nQ={r.get('Q', '')}\nq={r.get('q', '')}"
        b = lohi.get(key, {})
        series.setdefault(name, []).append((label, number(r["ours"]), b.get("one_draw_ci95_lo", math.nan),
                                            b.get("one_draw_ci95_hi", math.nan)))
    labels = list(dict.fromkeys(lab for s in series.values() for lab, *_ in s))
    x = {lab: i for i, lab in enumerate(labels)}
    fig, ax = plt.subplots(figsize=(max(8, 0.55 * len(labels) + 3), 4.2))
    ax.axhspan(0.5, 99.5, color="#eeeeee", label="central 99% of the one-trial values")
    colours = {"bhu": fg.RED, "nbhu": fg.GREEN}
    offsets, _ = fg.slots(len(series), 0.6)
    for j, (name, pts) in enumerate(series.items()):
        xs = np.array([x[p[0]] for p in pts]) + offsets[j]
        v = np.array([p[1] for p in pts])
        err = fg.ci_errors(v, [(p[2], p[3]) for p in pts])
        ax.errorbar(xs, v, yerr=err, fmt="o", ms=3.5, capsize=2, color=colours.get(name, "#555555"),
                    label=f"paper's {fg.Controllers.label(name)} cost" if name in colours else "paper's ratio")
    ax.set_xticks(range(len(labels)))
    ax.set_xticklabels(labels, fontsize=7)
    ax.set_ylim(-2, 102)
    ax.set_ylabel("percentile among one-trial tables")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title("Where the paper's one-draw table falls among this run's one-trial tables", fontsize=10)
    fig.tight_layout()
    caption = ("Percentile of each of the paper's cells among the run's one-trial tables (trial k of every "
               "grid point), with the Wilson 95% interval of the fraction behind it; the grey band is "
               "the central 99% of the one-trial values (comparison_figures.csv, one_draw).")
    return F.svg(fig, "one_draw", caption)


def measures_figure(F, run):
    """Each plant measure per grid point: every controller's mean with its 95% interval,
    and the paired difference with the baseline."""
    if not run.measures:
        return None
    ctl, plt = run.ctl, F.plt
    n = len(run.table)
    x = np.arange(n)
    k = len(run.measures)
    fig, axes = plt.subplots(k, 2, figsize=(max(12, 0.8 * n + 4), 2.6 * k + 0.8), squeeze=False)
    offsets, _ = fg.slots(len(ctl.names), 0.6)
    doffsets, _ = fg.slots(max(len(ctl.compared), 1), 0.5)
    for i, m in enumerate(run.measures):
        a, d = axes[i]
        for j, c in enumerate(ctl.names):
            v = np.array([number(r.get(f"{c}_{m}_mean")) for r in run.rows])
            lo = np.array([number(r.get(f"{c}_{m}_ci95_lo")) for r in run.rows])
            hi = np.array([number(r.get(f"{c}_{m}_ci95_hi")) for r in run.rows])
            a.errorbar(x + offsets[j], v, yerr=fg.ci_errors(v, list(zip(lo, hi))), fmt="o", ms=3.5,
                       capsize=2, color=ctl.colour[c], label=ctl.label(c))
        for j, c in enumerate(ctl.compared):
            col = f"{ctl.diff_column(c)}_{m}"
            v = np.array([number(r.get(col + "_mean")) for r in run.rows])
            lo = np.array([number(r.get(col + "_ci95_lo")) for r in run.rows])
            hi = np.array([number(r.get(col + "_ci95_hi")) for r in run.rows])
            d.errorbar(x + doffsets[j], v, yerr=fg.ci_errors(v, list(zip(lo, hi))), fmt="s", ms=3.5,
                       capsize=2, color=ctl.colour[c], label=f"{ctl.label(ctl.baseline)} − {ctl.label(c)}")
        d.axhline(0.0, color="black", lw=0.7)
        a.set_ylabel(m, fontsize=8)
        d.set_ylabel(f"paired difference\n{m}", fontsize=8)
        for ax in (a, d):
            ax.grid(True, axis="y", alpha=0.3)
            ax.legend(fontsize=7, loc="best")
            ax.set_xticks(x)
            ax.set_xticklabels([fg.row_label(t) for t in run.table] if i == k - 1 else [], fontsize=6)
            fg.trajectory_separators([ax], run.table)
    fig.suptitle("The plant's per-trial measures: mean and 95% interval per grid point (left), "
                 "paired with the baseline (right; above 0: lower than the baseline's)", fontsize=9)
    fig.tight_layout()
    return F.svg(fig, "measures", "The plant's per-trial measures (trials.csv, table.csv columns 13 and 14): "
                                  "units and meaning in docs/outputs.md, \"Per-trial measures\".")


def diagnostic_groups(columns):
    """Diagnostic columns grouped for plotting: `name_x/_y/_z` and `torque_*` share a panel."""
    groups = {}
    for c in columns:
        m = re.match(r"^(.*)_(x|y|z|roll|pitch|yaw)$", c)
        key = m.group(1) if m else ("torque" if c.startswith("torque_") else c)
        groups.setdefault(key, []).append(c)
    return groups


def read_trace(run, point, trial, why):
    """The per-step files of one trial, read and checked (before anything is drawn):
    (point, trial, why, {controller: (header, columns)}, the human's columns or None)."""
    ctl = run.ctl
    order = [ctl.baseline] + ctl.compared
    files = {}
    for c in order:
        files[c] = read_step_file(steps_path(run, point, trial, c), fg.STEP_COLUMNS)
        run.traced.append(steps_path(run, point, trial, c))
    ref = files[ctl.baseline][1]
    for c in ctl.compared:
        if not np.array_equal(files[c][1]["t"], ref["t"]):
            raise OutputError(f"{steps_path(run, point, trial, c)} and "
                              f"{steps_path(run, point, trial, ctl.baseline)} cover different steps")
    human_path = steps_path(run, point, trial, "human")
    human = None
    if os.path.isfile(human_path):
        human = read_step_file(human_path)[1]
        run.traced.append(human_path)
    return point, trial, why, files, human


def trace_figure(F, run, trace):
    """Per-step traces of one trial: position against the references, the tracking error,
    the stage cost, the human's offsets, each controller's inputs, and every diagnostic."""
    ctl, plt = run.ctl, F.plt
    point, trial, why, files, human = trace
    order = [ctl.baseline] + ctl.compared
    headers = {c: files[c][0] for c in order}
    steps = {c: files[c][1] for c in order}
    ref = steps[ctl.baseline]
    tau = run.table[point]["tau"] if math.isfinite(run.table[point]["tau"]) else run.tau
    time = ref["t"] * tau
    inputs = [h for h in headers[ctl.baseline] if re.fullmatch(r"u\d+", h)]
    diag = {c: headers[c][headers[c].index(STEP_BASE_END) + 1:] if STEP_BASE_END in headers[c] else []
            for c in order}
    diag_cols = list(dict.fromkeys(d for c in order for d in diag[c]))
    groups = diagnostic_groups(diag_cols)
    single = [g for g, cols in groups.items() if len(cols) == 1]
    multi = [g for g, cols in groups.items() if len(cols) > 1]

    # Four rows of the common panels, then two panels a row: each controller's inputs and
    # its multi-column diagnostics, then the one-column diagnostics (every controller in one).
    extra = [p for c in order for p in [("inputs", c, None)] + [("group", c, g) for g in multi]]
    extra += [("single", None, g) for g in single]
    rows = 4 + (len(extra) + 1) // 2
    fig = plt.figure(figsize=(13, 2.1 * rows + 0.6))
    gs = fig.add_gridspec(rows, 2)
    first = fig.add_subplot(gs[0, 0])
    axes = {"x": first}
    for i, k in enumerate(("y", "z", "human"), start=1):
        axes[k] = fig.add_subplot(gs[i, 0], sharex=first)
    for i, k in enumerate(("epos", "erot", "stage", "unorm")):
        axes[k] = fig.add_subplot(gs[i, 1], sharex=first)
    extra_axes = [fig.add_subplot(gs[4 + i // 2, i % 2], sharex=first) for i in range(len(extra))]
    for k in "xyz":
        ax = axes[k]
        ax.plot(time, ref[f"nominal_{k}"], color=fg.GREY, lw=0.9, ls="--", label="nominal r(t)")
        ax.plot(time, ref[f"ref_{k}"], color=fg.BLUE, lw=0, marker="o", ms=2, alpha=0.5,
                label="held reference r + D h")
        for c in order:
            ax.plot(time, steps[c][k], color=ctl.colour[c], lw=1.6 if c == ctl.baseline else 1.0,
                    label=ctl.label(c))
        ax.set_ylabel(f"{k} (m)", fontsize=8)
    axes["x"].legend(fontsize=7, ncol=2, loc="best")
    ax = axes["human"]
    if human is not None:
        hcols = [h for h in human if h not in ("t", "step")]
        ht = human["t"] * tau if "t" in human else np.arange(len(human[hcols[0]])) * tau
        for i, h in enumerate(hcols[:6]):
            ax.plot(ht, human[h], lw=1.0, label=h, color=fg.COMPARED_COLOURS[i % len(fg.COMPARED_COLOURS)])
        ax.legend(fontsize=7, ncol=3, loc="best")
        ax.set_ylabel("human offset h (m)", fontsize=8)
    else:
        ax.text(0.5, 0.5, "no human file", ha="center", va="center", transform=ax.transAxes)
    for c in order:
        s = steps[c]
        kw = dict(color=ctl.colour[c], lw=1.4 if c == ctl.baseline else 1.0, label=ctl.label(c))
        axes["epos"].plot(time, 1e3 * np.sqrt(s["e_x"] ** 2 + s["e_y"] ** 2 + s["e_z"] ** 2), **kw)
        if all(f"e_{a}" in s for a in ("roll", "pitch", "yaw")):
            axes["erot"].plot(time, np.sqrt(s["e_roll"] ** 2 + s["e_pitch"] ** 2 + s["e_yaw"] ** 2), **kw)
        axes["stage"].plot(time, s["stage_cost"], **dict(kw, label=f"{ctl.label(c)} (total "
                                                           f"{np.nansum(s['stage_cost']):.1f})"))
        if inputs:
            axes["unorm"].plot(time, np.sqrt(sum(s[u] ** 2 for u in inputs)), **kw)
    positive = np.concatenate([steps[c]["stage_cost"] for c in order])
    positive = positive[np.isfinite(positive) & (positive > 0)]
    if positive.size and positive.max() / max(positive.min(), 1e-300) > 1e3:
        axes["stage"].set_yscale("log")
    axes["epos"].set_ylabel("position error |e| (mm)", fontsize=8)
    axes["erot"].set_ylabel("orientation error (rad)", fontsize=8)
    axes["stage"].set_ylabel("stage cost e'Qe + u'Ru", fontsize=8)
    axes["unorm"].set_ylabel("input norm |u(t-1)|", fontsize=8)
    for k in ("epos", "stage"):
        axes[k].legend(fontsize=7, loc="best")
    cmap = fg.plt.get_cmap("tab10")
    for ax, (what, c, g) in zip(extra_axes, extra):
        if what == "single":
            for c2 in order:
                if g in steps[c2]:
                    ax.plot(time, steps[c2][g], color=ctl.colour[c2], lw=1.0, label=ctl.label(c2))
            ax.set_ylabel(g, fontsize=8)
            ax.legend(fontsize=7, loc="best")
            continue
        cols = inputs if what == "inputs" else [d for d in groups[g] if d in steps[c]]
        for i, d in enumerate(cols):
            ax.plot(time, steps[c][d], lw=0.8, color=cmap(i % 10), label=d)
        ax.set_ylabel(f"{ctl.label(c)}: {'inputs u(t-1)' if what == 'inputs' else g}", fontsize=8)
        if cols:
            ax.legend(fontsize=6, ncol=5 if what == "inputs" else 3, loc="best")
        else:
            ax.text(0.5, 0.5, "not declared", ha="center", va="center", transform=ax.transAxes)
    for a in fig.axes:
        a.grid(True, alpha=0.3)
        a.tick_params(labelsize=7)
    fig.suptitle(f"{run.point_label(point)}: grid point {point}, trial {trial} ({why})", fontsize=10)
    fig.supxlabel("time t·τ (s)", fontsize=8)
    # Fixed margins: tight_layout on this many panels would take most of the report's time.
    height = fig.get_figheight()
    fig.subplots_adjust(left=0.07, right=0.985, top=1 - 0.45 / height, bottom=0.4 / height,
                        hspace=0.3, wspace=0.2)
    diag_note = (f"; diagnostics: {esc(', '.join(diag_cols))}" if diag_cols
                 else "; the controllers and the plant declare no per-step diagnostics")
    caption = (f"Per-step traces of grid point {point} ({esc(run.point_label(point))}), trial {trial}: "
               f"{esc(why)}. Read from {esc(os.path.relpath(steps_path(run, point, trial, '*'), run.dir))}"
               + diag_note + ".")
    return F.svg(fig, f"trace-p{point:03d}-t{trial:05d}", caption)


def runs_figure(F, runs):
    """Several runs with the same grid: each one's paired difference for its first compared
    controller, per grid point, on one axis. None when the grids differ."""
    if len(runs) < 2 or any(not r.ctl.compared for r in runs):
        return None
    labels = [[fg.row_label(t, ", ") for t in r.table] for r in runs]
    if any(lab != labels[0] for lab in labels[1:]):
        return None
    plt = F.plt
    n = len(labels[0])
    x = np.arange(n)
    fig, ax = plt.subplots(figsize=(max(8, 0.55 * n + 3), 4.2))
    offsets, _ = fg.slots(len(runs), 0.6)
    medians = []
    for j, r in enumerate(runs):
        c = r.ctl.compared[0]
        col = r.ctl.diff_column(c)
        m = np.array([number(row.get(col)) for row in r.rows])
        lo = np.array([number(row.get(col + "_ci95_lo")) for row in r.rows])
        hi = np.array([number(row.get(col + "_ci95_hi")) for row in r.rows])
        med = np.array([number(row.get(col + "_median")) for row in r.rows])
        medians += list(np.abs(med[np.isfinite(med)]))
        colour = fg.COMPARED_COLOURS[j % len(fg.COMPARED_COLOURS)]
        ax.errorbar(x + offsets[j], m, yerr=fg.ci_errors(m, list(zip(lo, hi))), fmt="o", ms=4, capsize=3,
                    color=colour, label=f"{r.label}: {r.ctl.label(r.ctl.baseline)} − {r.ctl.label(c)}, mean")
        ax.plot(x + offsets[j], med, "_", color=colour, ms=10, mew=2, label=f"{r.label}: median")
    ax.axhline(0.0, color="black", lw=0.7)
    grid_x(ax, runs[0], x)
    log = symlog_if_tailed(ax, medians)
    ax.set_ylabel("paired cost difference" + (" (symlog)" if log else "")
                  + "\n(above 0: the compared controller costs less)", fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("The runs on one axis", fontsize=10)
    fig.tight_layout()
    return F.svg(fig, "runs", "Each run's paired difference baseline − its first compared controller, per "
                              "grid point: the mean with its 95% interval where the run has more than one "
                              "trial, and the median.")


# ---------------------------------------------------------------------------- HTML pieces


def esc(text):
    return html.escape(str(text), quote=True)


def fmt_num(v, digits=4):
    if not math.isfinite(v):
        return "" if math.isnan(v) else str(v)
    if 1e3 <= abs(v) < 1e7:
        return f"{v:.0f}"
    return f"{v:.{digits}g}"


def cell(text, value=None, cls=None):
    attrs = ""
    if value is not None and math.isfinite(value):
        attrs += f' data-value="{value!r}"'
    if cls:
        attrs += f' class="{cls}"'
    return f"<td{attrs}>{text}</td>"


def sortable(table_id, header, body_rows, caption=None):
    """A table whose columns sort on a click of their header (the inline script)."""
    head = "".join(f'<th scope="col" title="sort by {esc(h)}">{esc(h)}</th>' for h in header)
    body = "\n".join("<tr>" + "".join(r) + "</tr>" for r in body_rows)
    cap = f"<caption>{caption}</caption>" if caption else ""
    return (f'<div class="scroll"><table class="sortable" id="{esc(table_id)}">{cap}<thead><tr>{head}</tr>'
            f"</thead><tbody>\n{body}\n</tbody></table></div>")


def with_ci(v, lo, hi):
    text = fmt_num(v)
    if math.isfinite(lo) and math.isfinite(hi):
        text += f' <span class="ci">[{fmt_num(lo)}, {fmt_num(hi)}]</span>'
    return text


def key_table(run, rid):
    """The table's key columns: labels, trials, every controller's mean [CI] and median,
    each compared controller's ratio, paired difference [CI] and win fraction, and the
    unreachable fractions."""
    ctl = run.ctl
    labels = run.header[:run.header.index("trials")]
    header = labels + ["trials"]
    for c in ctl.names:
        header += [f"{ctl.label(c)} mean [95% CI]", f"{ctl.label(c)} median"]
    for c in ctl.compared:
        header += [f"ratio {ctl.label(ctl.baseline)} / {ctl.label(c)}",
                   f"{ctl.label(ctl.baseline)} − {ctl.label(c)} [95% CI]", f"{ctl.label(c)} wins"]
    for c in ctl.names:
        if f"{c}_unreachable_fraction" in run.header:
            header.append(f"{ctl.label(c)} unreachable")
    body = []
    for r in run.rows:
        cells = [cell(esc(r[h]), number(r[h])) for h in labels]
        cells.append(cell(esc(r["trials"]), number(r["trials"])))
        for c in ctl.names:
            v = number(r[c])
            cells.append(cell(with_ci(v, number(r.get(f"{c}_ci95_lo")), number(r.get(f"{c}_ci95_hi"))), v))
            m = number(r.get(f"{c}_median"))
            cells.append(cell(fmt_num(m), m))
        for c in ctl.compared:
            ratio = number(r.get("ratio" + ctl.suffix(c)))
            cells.append(cell(fmt_num(ratio), ratio))
            col = ctl.diff_column(c)
            d = number(r.get(col))
            cells.append(cell(with_ci(d, number(r.get(col + "_ci95_lo")), number(r.get(col + "_ci95_hi"))), d,
                              "pos" if d > 0 else "neg" if d < 0 else None))
            w = number(r.get(f"{c}_win_fraction"))
            cells.append(cell(fmt_num(w, 3), w))
        for c in ctl.names:
            if f"{c}_unreachable_fraction" in run.header:
                u = number(r[f"{c}_unreachable_fraction"])
                cells.append(cell(fmt_num(u, 3), u))
        body.append(cells)
    return sortable(f"{rid}-table", header, body,
                    "table.csv: key columns (click a column's header to sort; again to reverse)")


def full_table(run, rid):
    body = [[cell(esc(r[h]), number(r[h])) for h in run.header] for r in run.rows]
    return (f"<details><summary>all {len(run.header)} columns of table.csv</summary>"
            + sortable(f"{rid}-table-full", run.header, body) + "</details>")


FOLD_ENTRIES = 12  # a longer map or list (the digests of 10 000 output files) is folded


def render_value(v):
    """A manifest value as HTML: scalars as text, maps as nested tables, lists inline or
    as items; one of more than FOLD_ENTRIES entries folded under its count."""
    if isinstance(v, dict):
        rows = "".join(f"<tr><th>{esc(k)}</th><td>{render_value(x)}</td></tr>" for k, x in v.items())
        out = f'<table class="kv nested">{rows}</table>'
    elif isinstance(v, list):
        if all(not isinstance(x, (dict, list)) for x in v):
            out = "<code>" + esc(flow(v)) + "</code>"
            if len(v) <= 10 * FOLD_ENTRIES:
                return out
        else:
            out = "<ol start=\"0\">" + "".join(f"<li>{render_value(x)}</li>" for x in v) + "</ol>"
    else:
        return f"<code>{esc(v)}</code>"
    if len(v) > FOLD_ENTRIES:
        return f"<details><summary>{len(v)} entries</summary>{out}</details>"
    return out


def flow(v):
    """A YAML value in flow style on one line, as a config writes it: [A, B], {mu: [0, 1]}."""
    return yaml.safe_dump(v, default_flow_style=True, width=1 << 20).strip().removesuffix("...").strip()


def experiment_section(run):
    items = [(k, v) for k, v in run.manifest.items() if k != "resolved_config"]
    def value(k, v):  # the command line as a shell would take it
        if k == "argv" and isinstance(v, list):
            return f"<code>{esc(shlex.join(str(x) for x in v))}</code>"
        return render_value(v)
    rows = "".join(f"<tr><th>{esc(k)}</th><td>{value(k, v)}</td></tr>" for k, v in items)
    if not items:
        rows = f"<tr><td>no manifest.yaml in {esc(run.dir)}</td></tr>"
    controllers = run.resolved.get("controllers") if isinstance(run.resolved, dict) else None
    kinds = ""
    if isinstance(controllers, dict):
        kinds = "<p>controllers: " + ", ".join(
            f"<b>{esc(n)}</b> <code>{esc(flow(p))}</code>"
            + (" (baseline)" if n == run.ctl.baseline else "") for n, p in controllers.items()) + "</p>"
    sweep = run.resolved.get("sweep") if isinstance(run.resolved, dict) else None
    grid = ""
    if isinstance(sweep, dict) and sweep:
        grid = ("<p>grid: " + " × ".join(f"<code>{esc(k)}</code> {esc(flow(v))}" for k, v in sweep.items())
                + f" = {len(run.table)} points</p>")
    resolved = (f"<details><summary>resolved config ({run.resolved_text.count(chr(10))} lines, "
                f"defaults marked)</summary><pre>{esc(run.resolved_text)}</pre></details>"
                if run.resolved_text else "")
    return f'<table class="kv">{rows}</table>{kinds}{grid}{resolved}'


def one_draw_table(run, rid):
    """The figures of comparison_figures.csv without a group (E36, claims, one-draw
    fractions), with their intervals where they have one."""
    pooled = [r for r in run.comparison_figures
              if not any(r.get(k) for k in ("controller", "trajectory", "Q", "q"))]
    if not pooled:
        return ""
    bounds = {}
    for r in pooled:
        if r["statistic"].endswith("_ci95_lo") or r["statistic"].endswith("_ci95_hi"):
            bounds[(r["statistic"][:-9], r["figure"], r["statistic"][-2:])] = number(r["ours"])
    body = []
    for r in pooled:
        s = r["statistic"]
        if s.endswith("_ci95_lo") or s.endswith("_ci95_hi"):
            continue
        v = number(r["ours"])
        lo, hi = bounds.get((s, r["figure"], "lo"), math.nan), bounds.get((s, r["figure"], "hi"), math.nan)
        p = number(r["paper"])
        body.append([cell(esc(s)), cell(esc(r["figure"])), cell(with_ci(v, lo, hi), v),
                     cell(esc(r.get("n", "")), number(r.get("n"))), cell(fmt_num(p), p)])
    return sortable(f"{rid}-figures", ["statistic", "figure", "ours [95%]", "n", "paper"], body,
                    "comparison_figures.csv: the pooled figures (per-point ones in the file)")


# ---------------------------------------------------------------------------- the page

STYLE = """
:root { --fg: #1b1f24; --muted: #57606a; --line: #d0d7de; --bg2: #f6f8fa; --pos: #116329; --neg: #a40e26; }
* { box-sizing: border-box; }
body { font: 14px/1.45 system-ui, -apple-system, "DejaVu Sans", sans-serif; color: var(--fg); margin: 0;
       padding: 16px 24px 48px; }
h1 { font-size: 22px; margin: 0 0 4px; } h2 { font-size: 18px; margin: 28px 0 8px;
  border-bottom: 1px solid var(--line); padding-bottom: 4px; } h3 { font-size: 15px; margin: 10px 0 6px; }
nav a { margin-right: 12px; } .muted, figcaption, caption { color: var(--muted); font-size: 12px; }
caption { text-align: left; padding: 4px 0; caption-side: top; }
.runs { display: grid; gap: 18px; align-items: start; } .run { min-width: 0; }
.scroll { overflow: auto; max-height: 640px; border: 1px solid var(--line); }
table { border-collapse: collapse; font-size: 12px; } th, td { padding: 3px 7px; border-bottom: 1px solid var(--line);
  text-align: right; white-space: nowrap; vertical-align: top; }
table.sortable thead th { position: sticky; top: 0; background: var(--bg2); cursor: pointer; user-select: none; }
table.sortable thead th[aria-sort=ascending]::after { content: " \\25B2"; }
table.sortable thead th[aria-sort=descending]::after { content: " \\25BC"; }
table.sortable tbody tr:nth-child(even) { background: #fbfcfd; }
table.kv th { text-align: left; background: var(--bg2); font-weight: 600; } table.kv td { text-align: left;
  white-space: normal; word-break: break-all; } table.kv.nested { font-size: 11px; }
.ci { color: var(--muted); } td.pos { color: var(--pos); } td.neg { color: var(--neg); }
figure.fig { margin: 8px 0 16px; } figure.fig svg { width: 100%; height: auto; display: block; }
pre { background: var(--bg2); padding: 8px; overflow: auto; max-height: 480px; font-size: 11px; }
.md table { margin: 6px 0; } .md td, .md th { text-align: left; white-space: normal; }
.note { background: #fff8c5; border: 1px solid #d4a72c; padding: 4px 8px; font-size: 12px; }
"""

# Sorts a table.sortable by the column whose header is clicked: numbers by data-value (the
# full-precision value) or their text, others as text; empty cells last in either order.
SCRIPT = """
(function () {
  function key(td) {
    if (!td) return [2, ''];
    var v = td.getAttribute('data-value');
    var t = v !== null ? v : td.textContent.trim();
    if (t === '') return [2, ''];
    var x = Number(t);
    return isNaN(x) ? [1, t] : [0, x];
  }
  function sortBy(table, i, th) {
    var asc = th.getAttribute('aria-sort') !== 'ascending';
    var ths = table.tHead.rows[0].cells;
    for (var j = 0; j < ths.length; j++) ths[j].removeAttribute('aria-sort');
    th.setAttribute('aria-sort', asc ? 'ascending' : 'descending');
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows).map(function (r, n) { return [key(r.cells[i]), n, r]; });
    rows.sort(function (a, b) {
      var ka = a[0], kb = b[0];
      if (ka[0] !== kb[0]) return ka[0] - kb[0];
      if (ka[0] === 2) return a[1] - b[1];
      var c = ka[1] < kb[1] ? -1 : ka[1] > kb[1] ? 1 : 0;
      return (asc ? c : -c) || a[1] - b[1];
    });
    rows.forEach(function (r) { body.appendChild(r[2]); });
  }
  document.querySelectorAll('table.sortable').forEach(function (table) {
    var ths = table.tHead.rows[0].cells;
    Array.prototype.forEach.call(ths, function (th, i) {
      th.tabIndex = 0;
      th.addEventListener('click', function () { sortBy(table, i, th); });
      th.addEventListener('keydown', function (e) { if (e.key === 'Enter') sortBy(table, i, th); });
    });
  });
})();
"""


def side_by_side(runs, pieces):
    """One column per run; a run without the piece gets a note instead."""
    cols = "".join(f'<div class="run"><h3>{esc(r.label)}</h3>{p}</div>' for r, p in zip(runs, pieces))
    return f'<div class="runs" style="grid-template-columns: repeat({len(runs)}, minmax(0, 1fr))">{cols}</div>'


def flatten(d, prefix=""):
    out = {}
    if isinstance(d, dict):
        for k, v in d.items():
            out.update(flatten(v, f"{prefix}{k}."))
        if not d and prefix:
            out[prefix[:-1]] = "{}"
        return out
    out[prefix[:-1]] = flow(d) if isinstance(d, list) else str(d)
    return out


def config_diff(runs):
    flat = [flatten(r.resolved) for r in runs]
    keys = list(dict.fromkeys(k for f in flat for k in f))
    differ = [k for k in keys if len({f.get(k, None) for f in flat}) > 1]
    if not differ:
        return "<p>The resolved configs are the same.</p>"
    body = [[cell(esc(k), cls="key")] + [cell(esc(f[k]) if k in f else '<span class="muted">absent</span>')
                                         for f in flat] for k in differ]
    return sortable("config-diff", ["key"] + [r.label for r in runs], body,
                    f"the {len(differ)} keys of the resolved configs whose values differ "
                    f"(of {len(keys)})")


def build(runs, traces, title):
    F = Figures()
    sections = []  # (id, heading, html)

    def add(sid, heading, body):
        sections.append((sid, heading, body))

    if len(runs) > 1:
        add("differences", "What differs between the configs", config_diff(runs)
            + (runs_figure(F, runs) or '<p class="muted">The runs have different grids: no common axis.</p>'))
    add("experiment", "Experiment", side_by_side(runs, [experiment_section(r) for r in runs]))
    add("table", "Table", side_by_side(runs, [key_table(r, f"r{i}") + full_table(r, f"r{i}")
                                             for i, r in enumerate(runs)]))
    add("baseline", "Against the baseline", side_by_side(runs, [
        compared_figure(F, r) if r.ctl.compared else '<p class="muted">one controller: nothing compared</p>'
        for r in runs]))

    def paper(i, r):
        if not r.comparison_md and r.paper_source is None:
            return '<p class="muted">no published table (output.reference not set)</p>'
        out = F.svg(fg.table1_figure(r.table, r.paper, r.paper_source, r.ctl), "table1",
                    f"Ours beside the published table ({esc(r.paper_source)}), as scripts/figures.py draws "
                    "table1.png.")
        if r.comparison_md:
            out += ('<details open><summary>comparison.md</summary><div class="md">'
                    + markdown.markdown(r.comparison_md, extensions=["tables"]) + "</div></details>")
        return out
    add("paper", "The paper's table", side_by_side(runs, [paper(i, r) for i, r in enumerate(runs)]))

    def one_draw(i, r):
        fig = one_draw_figure(F, r)
        tab = one_draw_table(r, f"r{i}")
        if fig is None and not tab:
            return '<p class="muted">no one-draw figures (they need output.reference, output.trials: true ' \
                   'and at least 50 trials)</p>'
        return (fig or '<p class="muted">no one-draw figures (they need output.trials: true and at least 50 '
                        'trials)</p>') + tab
    add("one-draw", "One draw", side_by_side(runs, [one_draw(i, r) for i, r in enumerate(runs)]))

    def dist(r):
        if r.trials is None:
            return '<p class="muted">no trials.csv (output.trials: false)</p>'
        return F.svg(fg.distributions_figure(r.table, r.trials, r.ctl), "distributions",
                     "Total cost per grid point over the trials, and the paired differences with the "
                     "baseline (the share of trials each controller wins above the boxes), as "
                     "scripts/figures.py draws distributions.png.")
    add("distributions", "Distributions", side_by_side(runs, [dist(r) for r in runs]))

    def trace_html(r, read, note):
        out = "".join(trace_figure(F, r, t) for t in read)
        if note:
            out += f'<p class="muted">{esc(note)}</p>'
        return out
    add("traces", "Per-step traces", side_by_side(runs, [trace_html(r, *t) for r, t in zip(runs, traces)]))

    def measures(r):
        fig = measures_figure(F, r)
        if fig is None:
            return '<p class="muted">the plant declares no per-trial measures (the kinematic plant)</p>'
        header = ["grid point"] + [f"{r.ctl.label(c)} {m}" for m in r.measures for c in r.ctl.names]
        body = []
        for p, row in enumerate(r.rows):
            cells = [cell(esc(r.point_label(p)))]
            for m in r.measures:
                for c in r.ctl.names:
                    v = number(row.get(f"{c}_{m}_mean"))
                    cells.append(cell(with_ci(v, number(row.get(f"{c}_{m}_ci95_lo")),
                                              number(row.get(f"{c}_{m}_ci95_hi"))), v))
            body.append(cells)
        return fig + sortable(f"{r.label}-measures", header, body, "the plant's measures: mean [95% CI]")
    add("measures", "The plant's measures", side_by_side(runs, [measures(r) for r in runs]))

    nav = " ".join(f'<a href="#{sid}">{esc(h)}</a>' for sid, h, _ in sections)
    body = "\n".join(f'<section id="{sid}"><h2>{esc(h)}</h2>{b}</section>' for sid, h, b in sections)
    traced = " ".join((f"{r.label}:" if len(runs) > 1 else "") + os.path.relpath(f, r.dir)
                      for r in runs for f in r.traced)
    runs_line = "; ".join(f"<b>{esc(r.label)}</b>: <code>{esc(r.dir)}</code>" for r in runs)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="uampc scripts/report.py">
<meta name="uampc-report-figures" content="{esc(' '.join(F.names))}">
<meta name="uampc-report-traces" content="{esc(traced)}">
<title>{esc(title)}</title><style>{STYLE}</style></head>
<body><header><h1>{esc(title)}</h1><p class="muted">{runs_line}</p><nav>{nav}</nav></header>
{body}
<script>{SCRIPT}</script>
</body></html>
"""


# ---------------------------------------------------------------------------- main


def parse_args(argv):
    p = argparse.ArgumentParser(prog="report.py", description="A self-contained HTML report of uampc runs.")
    p.add_argument("runs", nargs="+", metavar="[LABEL=]OUT_DIR", help="output directories of `uampc run`")
    p.add_argument("--out", metavar="FILE",
                   help="the HTML file (default: OUT_DIR.html beside a single OUT_DIR)")
    p.add_argument("--trace", action="append", default=[], metavar="POINT:TRIAL",
                   help="trace this trial (repeatable; default: trial 0 of each trajectory's Fig. 3 point "
                        "and the costliest trial)")
    p.add_argument("--title", help="the page's title (default: the runs' labels)")
    a = p.parse_args(argv)
    a.pairs = []
    for arg in a.runs:
        if not os.path.isdir(arg) and "=" in arg:
            label, d = arg.split("=", 1)
        else:
            label, d = os.path.basename(os.path.normpath(arg)), arg
        if not label:
            p.error(f"'{arg}': empty label")
        a.pairs.append((label, d))
    labels = [lab for lab, _ in a.pairs]
    dup = sorted({lab for lab in labels if labels.count(lab) > 1})
    if dup:
        p.error(f"label(s) {', '.join(dup)} given twice; name the runs with LABEL=OUT_DIR")
    if a.out is None:
        if len(a.pairs) > 1:
            p.error("--out FILE is needed for several runs")
        a.out = os.path.normpath(a.pairs[0][1]) + ".html"
    a.traces = []
    for t in a.trace:
        m = re.fullmatch(r"(\d+):(\d+)", t)
        if not m:
            p.error(f"--trace {t}: expected POINT:TRIAL, two integers (e.g. 0:0)")
        a.traces.append((int(m.group(1)), int(m.group(2))))
    return a


def write_atomic(path, text):
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise missing(f"{path}: the directory {directory} does not exist")
    tmp = os.path.join(directory, f".{os.path.basename(path)}.tmp.{os.getpid()}")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def main(argv):
    a = parse_args(argv)
    runs = [Run(label, d) for label, d in a.pairs]
    for r in runs:  # the report would be refused by the next run into that directory
        if os.path.realpath(os.path.dirname(os.path.abspath(a.out))) == os.path.realpath(r.dir):
            raise missing(f"--out {a.out}: inside the output directory {r.dir}, which `uampc run` keeps for "
                          "its own files; write the report beside it")
    traces = []  # every input read and checked before anything is drawn
    for r in runs:
        chosen, note = choose_traces(r, a.traces)
        traces.append(([read_trace(r, p, k, why) for p, k, why in chosen], note))
    title = a.title or ("uampc report: " + " vs ".join(r.label for r in runs))
    write_atomic(a.out, build(runs, traces, title))
    print(a.out)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except OutputError as e:
        print(f"report: error: {e}", file=sys.stderr)
        sys.exit(e.status)
    except OSError as e:
        print(f"report: error: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        sys.exit(1)
