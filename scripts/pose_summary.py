#!/usr/bin/python3
"""Summarises a run of configs/pose.yaml (choosing the arm's pose, docs/pose.md).

    scripts/pose_summary.py OUT_DIR [--figure PNG]

Reads OUT_DIR/manifest.yaml (controller names) and OUT_DIR/trials.csv (output.trials:
true). Prints Markdown on stdout:

- per controller, over every trial of every grid point: mean total cost (Student t 95%
  interval), median (order-statistic 95% interval), the 95th and 99th percentiles and
  the fraction of trials flagged unreachable;
- paired comparisons on the same human draws: the fraction of trials in which A costs
  less than B (Wilson 95% interval), the mean of B - A (t interval) and the median of the
  relative difference (B - A) / B; pooled and per grid point for the main question.

Every trial index replays the same human draw at every grid point (common random numbers),
so the pooled trials are not independent: pooled intervals are computed over the trial
indices as clusters (the per-index average over the grid points, then a Student t
interval over the indices). Within one grid point the trials are independent and the
intervals are the usual ones (Wilson for the win fraction). The pooled median's interval
is a cluster bootstrap over the trial indices (400 resamples, fixed seed).

Costs differ by orders of magnitude between grid points, so the pooled mean is dominated
by the costly points; the win fractions and relative differences weigh every trial alike.
--figure writes one PNG: per grid point, the win fractions of the pairs with intervals.
Exit status 2 on a missing or malformed input.
"""
import sys

import numpy as np

import uampc_outputs as uo

# The comparisons the experiment is built for: (A, B) reads "A against B".
PAIRS = [
    ("bhu_pred", "bhu_manip"),
    ("bhu_pred", "bhu"),
    ("bhu_manip", "bhu"),
    ("nbhu_pred", "nbhu"),
    ("bhu_pred", "nbhu_pred"),
    ("bhu", "nbhu"),
]
MAIN = ("bhu_pred", "bhu_manip")


def read(out):
    try:
        names, _ = uo.manifest_controllers(open(f"{out}/manifest.yaml").read())
        if names is None:
            raise uo.OutputError("no controllers: line in manifest.yaml")
        rows = uo.read_rows(f"{out}/trials.csv")
    except (OSError, uo.OutputError) as e:
        raise SystemExit(f"pose_summary: {out}: cannot read manifest.yaml and trials.csv ({e}); "
                         "run configs/pose.yaml with output.trials: true")
    if not rows:
        raise SystemExit(f"pose_summary: {out}/trials.csv has no trials")
    missing = [n for n in names if n not in rows[0]]
    if missing:
        raise SystemExit(f"pose_summary: {out}/trials.csv lacks the columns {missing}")
    return names, rows


def fmt(x, digits=1):
    return "" if x != x else f"{x:.{digits}f}"


def mean_ci(x):
    # The two-term t quantile these summaries have always printed with.
    return uo.mean_ci(x, uo.t975_two_terms)


def trials_of(rows):
    return [int(r["trial"]) for r in rows]


def pair_stats(rows, a, b):
    ca = np.array([float(r[a]) for r in rows])
    cb = np.array([float(r[b]) for r in rows])
    wins = int(np.sum(ca < cb))
    if len({r["point"] for r in rows}) > 1:
        # Pooled over grid points: clusters by trial index (see the module's docstring).
        trial = trials_of(rows)
        p, lo, hi = mean_ci(uo.cluster_means(uo.win_indicator(ca, cb), trial))
        d, dlo, dhi = mean_ci(uo.cluster_means(cb - ca, trial))
    else:
        p, lo, hi = uo.wilson(wins, len(ca))
        d, dlo, dhi = mean_ci(cb - ca)
    rel = float(np.median((cb - ca) / cb))
    return dict(win=p, win_lo=lo, win_hi=hi, diff=d, diff_lo=dlo, diff_hi=dhi, rel=rel,
                ties=int(np.sum(ca == cb)), n=len(ca))


def main(argv):
    args = argv[1:]
    figure = None
    if "--figure" in args:
        i = args.index("--figure")
        if i + 1 >= len(args):
            print("pose_summary: --figure needs a file name", file=sys.stderr)
            return 2
        figure = args[i + 1]
        del args[i:i + 2]
    if len(args) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        names, rows = read(args[0])
    except SystemExit as e:
        print(e, file=sys.stderr)
        return 2
    by_point = uo.group_by(rows, "point")
    points = sorted(by_point)
    label = {int(r["point"]): f"{r['trajectory']} Q={r['Q']} q={r['q']}" for r in rows}

    print(f"{len(rows)} trials ({len(points)} grid points x {len(rows) // len(points)})\n")
    print("| controller | mean [95% CI] | median [95% CI] | q95 | q99 | unreachable |")
    print("|---|---|---|---|---|---|")
    for n in names:
        c = [float(r[n]) for r in rows]
        m, _, _ = mean_ci(c)
        _, mlo, mhi = mean_ci(uo.cluster_means(c, trials_of(rows))) if len(points) > 1 else mean_ci(c)
        md, dlo, dhi = (uo.cluster_bootstrap_median_ci(c, trials_of(rows)) if len(points) > 1
                        else uo.median_ci(c, uo.ranks_symmetric))
        unr = np.mean([r.get(f"{n}_unreachable", "0") == "1" for r in rows])
        print(f"| {n} | {fmt(m)} [{fmt(mlo)}, {fmt(mhi)}] | {fmt(md)} [{fmt(dlo)}, {fmt(dhi)}] | "
              f"{fmt(np.percentile(c, 95))} | {fmt(np.percentile(c, 99))} | {unr:.3f} |")

    pairs = [(a, b) for a, b in PAIRS if a in names and b in names]
    print("\nPaired, every trial (A wins when it costs less than B on the same human draw):\n")
    print("| A vs B | A wins [95% CI] | ties | mean B - A [95% CI] | median (B - A) / B |")
    print("|---|---|---|---|---|")
    for a, b in pairs:
        s = pair_stats(rows, a, b)
        print(f"| {a} vs {b} | {s['win']:.3f} [{s['win_lo']:.3f}, {s['win_hi']:.3f}] | {s['ties']} | "
              f"{fmt(s['diff'], 2)} [{fmt(s['diff_lo'], 2)}, {fmt(s['diff_hi'], 2)}] | {100 * s['rel']:+.2f}% |")

    if all(x in names for x in MAIN):
        a, b = MAIN
        print(f"\nPer grid point, {a} vs {b}:\n")
        print(f"| point | {a} mean | {b} mean | A wins [95% CI] | mean B - A [95% CI] | median (B - A) / B |")
        print("|---|---|---|---|---|---|")
        for p in points:
            pr = by_point[p]
            s = pair_stats(pr, a, b)
            print(f"| {label[p]} | {fmt(np.mean([float(r[a]) for r in pr]))} | "
                  f"{fmt(np.mean([float(r[b]) for r in pr]))} | "
                  f"{s['win']:.3f} [{s['win_lo']:.3f}, {s['win_hi']:.3f}] | "
                  f"{fmt(s['diff'], 2)} [{fmt(s['diff_lo'], 2)}, {fmt(s['diff_hi'], 2)}] | {100 * s['rel']:+.2f}% |")

    if figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(13, 5))
        x = np.arange(len(points))
        width = 0.8 / max(len(pairs), 1)
        for i, (a, b) in enumerate(pairs):
            st = [pair_stats(by_point[p], a, b) for p in points]
            w = np.array([s["win"] for s in st])
            err = np.clip(np.array([[s["win"] - s["win_lo"] for s in st], [s["win_hi"] - s["win"] for s in st]]),
                          0.0, None)  # Wilson's bounds hold p, up to rounding
            axes[0].errorbar(x + (i - (len(pairs) - 1) / 2) * width, w, yerr=err, fmt="o", ms=3,
                             capsize=2, label=f"{a} vs {b}")
        axes[0].axhline(0.5, color="grey", lw=0.8)
        axes[0].set_xticks(x, [label[p] for p in points], rotation=70, fontsize=7)
        axes[0].set_ylabel("fraction of trials A costs less than B (95% CI)")
        axes[0].set_title("paired win fractions per grid point")
        axes[0].legend(fontsize=7)
        for i, (a, b) in enumerate(pairs):
            rel = [100 * (float(r[b]) - float(r[a])) / float(r[b]) for r in rows]
            axes[1].boxplot(rel, positions=[i], widths=0.6, showfliers=False)
        axes[1].axhline(0.0, color="grey", lw=0.8)
        axes[1].set_xticks(range(len(pairs)), [f"{a}\nvs {b}" for a, b in pairs], fontsize=7)
        axes[1].set_ylabel("(B - A) / B, % (box: quartiles, whiskers 1.5 IQR)")
        axes[1].set_title("paired relative saving of A, every trial")
        fig.tight_layout()
        fig.savefig(figure, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
