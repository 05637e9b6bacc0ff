#!/usr/bin/env python3
"""Summary of configs/adaptive.yaml: fixed and online beliefs on a stationary human and on
one whose mean changes.

    python3 scripts/adaptive_summary.py RUN_DIR [STEPS_DIR] [--figure FILE]

RUN_DIR is the output of `uampc run configs/adaptive.yaml` (table.csv, trials.csv,
manifest.yaml). For every grid point and controller the script prints the mean and median
total cost, the fraction of trials in which the controller beat the baseline on the same
human (table.csv's paired win fraction), the fraction of unreachable trials, and the mean
over the trials in which no controller lost the board (from trials.csv), as a Markdown
table.

STEPS_DIR is a run of the same file with output.per_step (a few trials suffice). The mean
each online controller planned with is read from its per-step file (belief_mu_x..z); the
script also recomputes it from the human traces (steps/pointPPP_trialTTTTT_human.csv;
docs/online_belief.md: mu_hat = xbar + k / (k + n) (mu0 - xbar), n and xbar with
forgetting lambda) and exits 1 if the two differ. It draws |mu_hat(t) - mu(t)| over t,
median and interquartile range over the trials, beside the error of the fixed beliefs,
into FILE (default docs/figures/adaptive.png; "none" for no figure).

Exit status: 0 on success; 2 on a missing input or a wrong command line; 1 on a malformed
input. Uses only Debian's python3-numpy and python3-matplotlib.
"""

import argparse
import glob
import math
import os
import re
import sys

import uampc_outputs as uo


def fail(status, message):
    print(f"adaptive_summary.py: {message}", file=sys.stderr)
    sys.exit(status)


def read_csv(path):
    if not os.path.isfile(path):
        fail(2, f"{path}: file not found")
    try:
        return uo.read_rows(path)
    except uo.OutputError as e:
        fail(1, str(e))


def numbers(text):
    return [float(x) for x in re.findall(r"[-+0-9.eE]+", text)]


def manifest_settings(run_dir):
    """Controllers with their beliefs, the baseline and the human's base mu from the
    resolved config in manifest.yaml."""
    path = os.path.join(run_dir, "manifest.yaml")
    if not os.path.isfile(path):
        fail(2, f"{path}: file not found")
    text = open(path).read()
    try:
        names, baseline = uo.manifest_controllers(text, path)
    except uo.OutputError as e:
        fail(1, str(e))
    mu = re.search(r"^    mu: \[(.*)\]", text, re.M)
    if not (names and baseline and mu):
        fail(1, f"{path}: no controllers, baseline or human.mu in the manifest")
    beliefs = dict(re.findall(r"^    (\w+):\n      kind: .*\n      belief: (.*?)(?:  #.*)?$", text, re.M))
    return names, baseline, numbers(mu.group(1)), beliefs


def online_parameters(belief):
    """(prior, strength, forgetting) of an online belief as the dump writes it, or None."""
    if belief == "online":
        return ("none", 1.0, 1.0)
    m = re.match(r"\{online: \{prior: (model|none), strength: (\S+), forgetting: (\S+)\}\}$", belief)
    if not m:
        return None
    return (m.group(1), float(m.group(2)), float(m.group(3)))


def segments_of(text):
    """[(from_step, mu or None)] of a human.segments value as table.csv writes it."""
    out = []
    for seg in re.findall(r"\{([^{}]*(?:\[[^\]]*\][^{}]*)*)\}", text):
        step = re.search(r"from_step: (\d+)", seg)
        mu = re.search(r"mu: \[([^\]]*)\]", seg)
        if step:
            out.append((int(step.group(1)), numbers(mu.group(1)) if mu else None))
    return out


def true_mu(base_mu, segments, steps):
    """mu(t) for the steps t = 1..steps of a random walk (w(t) = h(t) - h(t-1))."""
    import numpy as np

    mu = np.tile(np.array(base_mu), (steps + 1, 1))
    current = list(base_mu)
    for start, m in segments:
        if m is not None:
            current = m
        mu[start:] = current
    return mu


def streaming_mu(h, prior_mu, strength, forgetting):
    """mu_hat planned with at steps t = 0..T from h(0..t): docs/online_belief.md."""
    import numpy as np

    out = np.zeros_like(h)
    n, mean = 0.0, np.zeros(3)
    out[0] = prior_mu
    for t in range(1, len(h)):
        x = h[t] - h[t - 1]
        n = forgetting * n + 1.0
        mean = mean + (x - mean) / n
        out[t] = mean + strength / (strength + n) * (np.asarray(prior_mu) - mean)
    return out


def own_mu(path):
    """The mu a controller with an online belief planned with at steps 0..T-1, from its
    per-step file's belief_mu_* columns (rows t = 1..T); None without those columns."""
    import numpy as np

    if not os.path.isfile(path):
        return None
    rows = uo.read_rows(path)
    if not rows or "belief_mu_x" not in rows[0]:
        return None
    return np.array([[float(r[f"belief_mu_{a}"]) for a in "xyz"] for r in rows])


def summary(run_dir):
    names, baseline, base_mu, beliefs = manifest_settings(run_dir)
    table = read_csv(os.path.join(run_dir, "table.csv"))
    trials = read_csv(os.path.join(run_dir, "trials.csv"))
    lines = []
    for row in table:
        point_trials = [t for t in trials if t["human.segments"] == row["human.segments"]]
        reached = [t for t in point_trials if all(t[f"{n}_unreachable"] in ("0", "false") for n in names)]
        label = "stationary" if not segments_of(row["human.segments"]) else f"changed {row['human.segments']}"
        lines.append(f"\n**{label}**, {row['trials']} trials ({len(reached)} in which no controller lost the board)\n")
        model = next((n for n in names if beliefs.get(n) == "model"), None)  # the fixed "true" belief
        head = "| controller | belief | mean | median | wins vs " + baseline
        head += f" | wins vs {model}" if model else ""
        lines.append(head + " | unreachable | mean, all reached |")
        lines.append("|---|---|---:|---:|---:|" + ("---:|" if model else "") + "---:|---:|")
        for n in names:
            win = "" if n == baseline else f"{float(row[n + '_win_fraction']):.3f}"
            reached_mean = sum(float(t[n]) for t in reached) / len(reached) if reached else math.nan
            belief = beliefs.get(n, "?")
            if belief.startswith("{mu:"):  # the mean is what moves the control
                belief = belief[: belief.index("]") + 1] + ", ...}"
            # Paired on the same human, as table.csv's win fraction: the lower total cost wins.
            vs_model = ""
            if model:
                share = uo.win_fraction([float(t[n]) for t in point_trials],
                                        [float(t[model]) for t in point_trials])
                vs_model = " |" if n == model else f" {share:.3f} |"
            lines.append(
                f"| {n} | `{belief}` | {float(row[n]):.0f} | {float(row[n + '_median']):.0f} | {win} |{vs_model} "
                f"{float(row[n + '_unreachable_fraction']):.3f} | {reached_mean:.0f} |"
            )
    return "\n".join(lines), names, base_mu, beliefs, table


def figure(steps_dir, out_file, names, base_mu, beliefs, table):
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = sorted(glob.glob(os.path.join(steps_dir, "steps", "point*_trial*_human.csv")))
    if not files:
        fail(2, f"{steps_dir}/steps: no human traces (run with output.per_step: true)")
    online = {n: online_parameters(beliefs[n]) for n in names if online_parameters(beliefs.get(n, "")) is not None}
    fixed = {}
    for n in names:
        b = beliefs.get(n, "")
        if b == "model":
            fixed[n] = base_mu
        elif b == "none":
            fixed[n] = [0.0, 0.0, 0.0]
        elif b.startswith("{mu:"):
            fixed[n] = numbers(b[: b.index("]")])
    fig, axes = plt.subplots(1, len(table), figsize=(6 * len(table), 4.2), sharey=True, squeeze=False)
    for point, row in enumerate(table):
        ax = axes[0][point]
        paths = [f for f in files if os.path.basename(f).startswith(f"point{point:03}_")]
        if not paths:
            fail(1, f"{steps_dir}/steps: no human trace of grid point {point}")
        hs = [np.loadtxt(f, delimiter=",", skiprows=1)[:, 1:4] for f in paths]
        steps = len(hs[0]) - 1
        mu = true_mu(base_mu, segments_of(row["human.segments"]), steps)
        t = np.arange(steps + 1)
        for n, (prior, k, lam) in online.items():
            prior_mu = base_mu if prior == "model" else [0.0, 0.0, 0.0]
            planned = []
            for path, h in zip(paths, hs):
                mine = streaming_mu(h, prior_mu, k, lam)[:-1]
                own = own_mu(path.replace("_human.csv", f"_{n}.csv"))
                if own is not None:
                    # The controller's own trace, checked against the recomputation.
                    if own.shape != mine.shape or np.max(np.abs(own - mine)) > 1e-12 + 1e-9 * np.max(np.abs(mine)):
                        fail(1, f"{path}: the belief {n} planned with differs from its recomputation")
                    mine = own
                planned.append(mine)
            err = np.array([np.linalg.norm(m - mu[1:], axis=1) for m in planned])
            q25, q50, q75 = np.percentile(err, [25, 50, 75], axis=0)
            line = ax.plot(t[:-1], q50, label=f"{n} (lambda = {lam:g})")[0]
            ax.fill_between(t[:-1], q25, q75, color=line.get_color(), alpha=0.2)
        for n, m in fixed.items():
            ax.plot(t[:-1], np.linalg.norm(np.asarray(m) - mu[1:], axis=1), "--", lw=1.2, label=f"{n} (fixed)")
        title = "stationary human" if not segments_of(row["human.segments"]) else "mean reversed at step 201"
        ax.set_title(f"{title}: {len(hs)} trials")
        ax.set_xlabel("step t")
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("|mu planned with at t - mu of step t+1| (m per step)")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle("Estimation error of mu: online beliefs (median, quartiles) and fixed beliefs")
    fig.tight_layout()
    fig.savefig(out_file, dpi=110)
    print(f"wrote {out_file}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("run_dir")
    parser.add_argument("steps_dir", nargs="?")
    parser.add_argument("--figure", default=os.path.join(os.path.dirname(__file__), "..", "docs", "figures", "adaptive.png"))
    args = parser.parse_args()
    uo.rerun_under_system_python("adaptive_summary")
    text, names, base_mu, beliefs, table = summary(args.run_dir)
    print(text)
    if args.steps_dir and args.figure != "none":
        figure(args.steps_dir, os.path.normpath(args.figure), names, base_mu, beliefs, table)


if __name__ == "__main__":
    main()
