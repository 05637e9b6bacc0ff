#!/usr/bin/env python3
"""Score every reading of the paper against its Table I and write docs/readings.md.

usage: readings.py OUT_DIR MARKDOWN [FIGURE]

OUT_DIR holds one uampc output directory per reading (OUT_DIR/<name>, from
configs/readings/<name>.yaml) and, for the readings named in STEP_READINGS, a per-step run
OUT_DIR/steps_<name> (scripts/readings.sh makes both). Every number comes from the runs'
comparison_figures.csv, comparison.csv and step files; the text around them is fixed, so
the file is the same bytes whenever the runs are. FIGURE, when given, is the log-log plot
of our 36 median costs against the paper's, one marker per reading (needs matplotlib).
"""
import math
import os
import re
import sys

import uampc_outputs as uo

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
READINGS_DIR = os.path.join(ROOT, "configs", "readings")
# Readings whose per-step gap is correlated with the nominal's speed (issue of the baseline).
STEP_READINGS = ["literal", "regulator_baseline", "fitted_noise", "regulator_fitted"]
# Readings run again with independent draws per grid point (scripts/readings.sh).
INDEPENDENT_READINGS = ["literal", "fitted_noise", "regulator_fitted"]
LEVELS = ["nothing", "a stated setting", "an equation"]
TARGET = 0.30


def reading_meta(name):
    """(one-line title, what the reading departs from) from its config's header."""
    with open(os.path.join(READINGS_DIR, name + ".yaml")) as f:
        head = [line for line in f if line.startswith("#")]
    title = re.sub(r"^# Reading `[^`]+`: ", "", head[0].strip())
    m = re.match(r"# Departs from the paper in: (.*)\.", head[1].strip())
    if not m or m.group(1) not in LEVELS:
        sys.exit(f"{name}.yaml: second line must be '# Departs from the paper in: <{' | '.join(LEVELS)}>.'")
    return title, m.group(1)


class Figures:
    def __init__(self, path):
        self.rows = uo.read_rows(path)

    def get(self, stat, figure, controller="", trajectory="", Q="", q="", which="ours"):
        for r in self.rows:
            if (r["statistic"], r["figure"], r["controller"], r["trajectory"], r["Q"], r["q"]) == (
                    stat, figure, controller, trajectory, Q, q):
                return float(r[which]) if r[which] != "" else math.nan
        return math.nan

    def series(self, stat, figure, axis, which="ours"):
        """[(key, value)] of a pooled figure along Q or q, in file order."""
        out = []
        for r in self.rows:
            if r["statistic"] == stat and r["figure"] == figure and r["trajectory"] == "":
                key = r[axis]
                if key != "":
                    out.append((key, float(r[which]) if r[which] != "" else math.nan))
        return out

    def claims(self, stat):
        out = {}
        for r in self.rows:
            m = re.match(r"claim_(\d+)$", r["figure"])
            if m and r["statistic"] == stat:
                out[int(m.group(1))] = (r["ours"] == "1", None if r["paper"] == "" else r["paper"] == "1")
        return out


def fmt(x, digits=3):
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}f}"


def one_draw(fig, figure, digits=3, scale=1.0):
    """A one-draw figure with its 95% interval, as 'v [lo, hi]'."""
    v, lo, hi = (fig.get(s, figure) for s in ("one_draw", "one_draw_ci95_lo", "one_draw_ci95_hi"))
    return f"{fmt(scale * v, digits)} [{fmt(scale * lo, digits)}, {fmt(scale * hi, digits)}]"


def rising_distribution(fig):
    out, k = [], 0
    while True:
        v = fig.get("one_draw", f"gap_rises_in_series_{k}")
        if not math.isfinite(v):
            return " / ".join(out)
        out.append(f"{100 * v:.0f}")
        k += 1


def gaps(fig, stat, axis, which="ours"):
    return " / ".join(fmt(v, 0) for _, v in fig.series(stat, "gap_by_" + axis, axis, which))


def slopes(fig, stat, controller, which="ours"):
    vals = [(r["Q"], float(r[which]) if r[which] else math.nan) for r in fig.rows
            if r["statistic"] == stat and r["figure"] == "q_slope" and r["controller"] == controller
            and r["trajectory"] == ""]
    vals.sort(key=lambda kv: -float(kv[0]))  # Q = 10000 first
    return " / ".join(fmt(v, 0) for _, v in vals)


def ratio_range(rows, median):
    b, n = ("bhu_median", "nbhu_median") if median else ("bhu", "nbhu")
    rs = [float(r[n]) / float(r[b]) for r in rows]
    return f"{min(rs):.2f}-{max(rs):.2f}"


def pearson(x, y):
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else math.nan


def step_correlations(run_dir):
    """Per trajectory: Pearson r between the trial-mean per-step gap (nbhu - bhu stage cost)
    and the nominal's speed |r_xyz(t) - r_xyz(t-1)| / tau, and the share of the total gap
    taken by the fastest quarter of the steps."""
    table = uo.read_rows(os.path.join(run_dir, "table.csv"))
    steps_dir = os.path.join(run_dir, "steps")
    tau = 0.1
    out = {}
    for point, row in enumerate(table):
        traj = row["trajectory"]
        per_trial, speed = [], None
        trials = int(row["trials"])
        for trial in range(trials):
            stem = os.path.join(steps_dir, f"point{point:03d}_trial{trial:05d}")
            b = uo.read_rows(stem + "_bhu.csv")
            n = uo.read_rows(stem + "_nbhu.csv")
            g = [float(rn["stage_cost"]) - float(rb["stage_cost"]) for rb, rn in zip(b, n)]
            per_trial.append(g)
            if speed is None:
                nom = [(float(r["nominal_x"]), float(r["nominal_y"]), float(r["nominal_z"])) for r in b]
                speed = [0.0] + [math.dist(nom[t], nom[t - 1]) / tau for t in range(1, len(nom))]
        gap = [uo.median(vals) for vals in zip(*per_trial)]
        # Step 1 follows the initial error, not the trajectory: leave it out.
        gap, speed = gap[1:], speed[1:]
        order = sorted(range(len(speed)), key=lambda t: -speed[t])
        fast = order[: len(order) // 4]
        total = sum(gap)
        out[traj] = (pearson(speed, gap), sum(gap[t] for t in fast) / total if total else math.nan, total)
    return out


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    out_dir, md_path = sys.argv[1], sys.argv[2]
    figure_path = sys.argv[3] if len(sys.argv) == 4 else None
    names = sorted(os.path.splitext(f)[0] for f in os.listdir(READINGS_DIR) if f.endswith(".yaml"))
    names.remove("literal")
    names.insert(0, "literal")
    data = {}
    for n in names:
        d = os.path.join(out_dir, n)
        data[n] = dict(fig=Figures(os.path.join(d, "comparison_figures.csv")),
                       rows=uo.read_rows(os.path.join(d, "comparison.csv")),
                       meta=reading_meta(n))
    first = data["literal"]
    trials = {r["trials"] for r in first["rows"]}

    L = []
    w = L.append
    w("# Readings of the paper, scored against its Table I")
    w("")
    w("Generated by `bash scripts/readings.sh` from the configs in `configs/readings/` (each")
    w("file's header says what it changes and what the paper's text supports and contradicts")
    w(f"about it); {'/'.join(sorted(trials))} trials per grid point, the same human draws in every reading.")
    w("CI regenerates this file and compares it with the committed copy.")
    w("")
    w("Errors against the paper's 36 costs: E36 is the root mean square of ln(ours / paper)")
    w("over the 36 BHU and N-BHU costs, E_BHU and E_NBHU over each 18, E18 over the 18 ratios")
    w("N-BHU / BHU. A value of 0.30 means a typical factor of exp(0.30) = 1.35 between ours and")
    w("the paper's. All figures here use the per-point **medians** of the Monte Carlo costs (the")
    w("means, which runs that leave the robot's reach can dominate, follow below).")
    w("")
    w("| reading | departs from the paper in | E36 | E_BHU | E_NBHU | E18 | ratio N-BHU/BHU | gap by q = 1 / 2 / 4 | gap by Q = 5000 / 10000 | q-slope BHU, Q = 10000 / 5000 | q-slope N-BHU | claims (1)-(5) |")
    w("|---|---|---:|---:|---:|---:|---|---|---|---|---|---|")
    paper_claims = None
    for n in names:
        f = data[n]["fig"]
        claims = f.claims("median")
        paper_claims = {k: v[1] for k, v in claims.items()}
        cl = " ".join(f"{'yes' if claims[k][0] else 'no'}" for k in sorted(claims))
        w(f"| `{n}` | {data[n]['meta'][1]} | {fmt(f.get('median', 'E36'))} | {fmt(f.get('median', 'E_BHU', 'bhu'))} | "
          f"{fmt(f.get('median', 'E_NBHU', 'nbhu'))} | {fmt(f.get('median', 'E18'))} | {ratio_range(data[n]['rows'], True)} | "
          f"{gaps(f, 'median', 'q')} | {gaps(f, 'median', 'Q')} | {slopes(f, 'median', 'bhu')} | "
          f"{slopes(f, 'median', 'nbhu')} | {cl} |")
    f = first["fig"]
    prow = [dict(bhu_median=r["paper_bhu"], nbhu_median=r["paper_nbhu"]) for r in first["rows"]]
    pcl = " ".join("-" if paper_claims[k] is None else "yes" if paper_claims[k] else "no" for k in sorted(paper_claims))
    w(f"| the paper | | | | | | {ratio_range(prow, True)} | {gaps(f, 'median', 'q', 'paper')} | "
      f"{gaps(f, 'median', 'Q', 'paper')} | {slopes(f, 'median', 'bhu', 'paper')} | {slopes(f, 'median', 'nbhu', 'paper')} | {pcl} |")
    w("")
    w("Claims: (1) BHU costs less than N-BHU in every row; (2) the cost rises with q for both")
    w("controllers; (3) Q = 5000 costs less than Q = 10000; (4) the gap N-BHU - BHU grows with q")
    w("and with Q (on the means by q and by Q); (5) BHU has lower tracking cost and lower effort")
    w("than N-BHU in every row. Each is judged here on the per-point medians (`comparison.md`")
    w("judges them on the means; the table below shows both).")
    w("")

    # Best readings.
    def score(n):
        fg = data[n]["fig"]
        return max(fg.get("median", "E36"), fg.get("median", "E18"))
    best = min(names, key=score)
    keeps = [n for n in names if data[n]["meta"][1] != "an equation"]
    best_eq = min(keeps, key=score)
    def describe(n):
        fg = data[n]["fig"]
        return f"`{n}` (E36 {fmt(fg.get('median', 'E36'))}, E18 {fmt(fg.get('median', 'E18'))})"
    w(f"- Closest reading overall (smallest max(E36, E18)): {describe(best)}; it departs from the paper in {data[best]['meta'][1]}.")
    w(f"- Closest reading that keeps the paper's equations: {describe(best_eq)}.")
    reached = [n for n in names if score(n) <= TARGET]
    w(f"- Readings with both E36 and E18 at most {TARGET:.2f}: "
      + (", ".join(f"`{n}`" for n in reached) if reached else "none") + ".")
    w("")

    w("## One draw: would this reading print the paper's table?")
    w("")
    w("The paper's Table I is one realisation per grid point. Trial k of every grid point of a")
    w(f"reading's run is one such table ({'/'.join(sorted(trials))} per reading, all drawn alike: common random numbers,")
    w("the same standard normals at every grid point, scaled by sqrt(q)); each column says how the")
    w("paper's table sits among them (`comparison.md` and `comparison_figures.csv`, statistic")
    w("`one_draw`). [a, b] is a 95% interval: Wilson's, over the independent trials; for the count")
    w("of cells, from the cells whose percentile's interval lies wholly beyond the band to those")
    w("it reaches beyond (with 200 trials no cell is surely beyond it: 0 of 200 allows 1.9%).")
    w("")
    w("- cells outside: of the paper's 54 values (18 BHU, 18 N-BHU, 18 ratios), those below the")
    w("  0.5th or above the 99.5th percentile of the one-trial values (below / above);")
    w("- claims: the fraction of one-trial tables with the paper's verdict on claims (1)-(4) (their")
    w("  Wilson intervals, in `comparison.md`, are at most +-0.07 wide with 200 trials);")
    w("- rises in K series: the percentage of one-trial tables in which the gap N-BHU - BHU rises")
    w("  strictly with q in K = 0 .. 6 of the (trajectory, Q) series; the paper's rises in")
    paper_rising = first["fig"].get("one_draw", "gap_rises_at_least_paper", which="paper")
    growth = first["fig"].get("one_draw", "gap_growth_percentile", which="paper")
    w(f"  {fmt(paper_rising, 0)}; then the fraction with at least {fmt(paper_rising, 0)};")
    w(f"- growth percentile: the percentile of the paper's growth of the mean gap from q = 1 to q = 4")
    w(f"  ({100 * growth:+.0f}%) among the one-trial tables' growths.")
    w("")
    w(f"| reading | cells outside (below / above) | claims (1) / (2) / (3) / (4) | rises in K = 0..6 series, % | rises in >= {fmt(paper_rising, 0)} | growth percentile |")
    w("|---|---|---|---|---|---|")

    def one_draw_row(label, fg):
        outside = fg.get("one_draw", "cells_outside_band")
        cl = " / ".join(fmt(fg.get("one_draw", f"claim_{j}"), 2) for j in range(1, 5))
        w(f"| {label} | {fmt(outside, 0)} ({fmt(fg.get('one_draw', 'cells_below_band'), 0)} / "
          f"{fmt(fg.get('one_draw', 'cells_above_band'), 0)}) [{fmt(fg.get('one_draw_ci95_lo', 'cells_outside_band'), 0)}, "
          f"{fmt(fg.get('one_draw_ci95_hi', 'cells_outside_band'), 0)}] | {cl} | {rising_distribution(fg)} | "
          f"{one_draw(fg, 'gap_rises_at_least_paper', 2)} | {one_draw(fg, 'gap_growth_percentile', 1)} |")

    for n in names:
        one_draw_row(f"`{n}`", data[n]["fig"])
    w("")
    indep = [n for n in INDEPENDENT_READINGS if os.path.isdir(os.path.join(out_dir, "independent_" + n))]
    if indep:
        w("Claim (4) in one draw, with the draws shared by the grid points (`human.draws: common`,")
        w("as above) and with each grid point's own (`independent`), for the literal reading and")
        w("the two closest; claim (4) is the fraction of one-trial tables whose mean gap grows with")
        w("q and with Q, as the paper's does.")
        w("")
        w(f"| reading | draws | claim (4) | rises in K = 0..6 series, % | rises in >= {fmt(paper_rising, 0)} | growth percentile |")
        w("|---|---|---|---|---|---|")
        for n in indep:
            for label, fg in (("common", data[n]["fig"]),
                              ("independent", Figures(os.path.join(out_dir, "independent_" + n, "comparison_figures.csv")))):
                w(f"| `{n}` | {label} | {one_draw(fg, 'claim_4', 2)} | {rising_distribution(fg)} | "
                  f"{one_draw(fg, 'gap_rises_at_least_paper', 2)} | {one_draw(fg, 'gap_growth_percentile', 1)} |")
        w("")

    w("## Claim (5): tracking accuracy and energy")
    w("")
    w("The conclusion (section V) says BHU beats N-BHU \"in tracking accuracy and energy")
    w("consumption\"; Table I only gives the total. Per reading, on the per-point medians of the")
    w("tracking part sum e'Qe and the effort part sum u'Ru: the rows in which BHU's is lower, and")
    w("the sums over the 18 rows (BHU / N-BHU). A \"-\" in the paper's row: the table cannot show it.")
    w("")
    w("| reading | tracking lower | effort lower | total tracking BHU / N-BHU | total effort BHU / N-BHU |")
    w("|---|---|---|---|---|")
    for n in names:
        rows = data[n]["rows"]
        vals = {k: [float(r[k]) for r in rows] for k in (
            "bhu_tracking_median", "nbhu_tracking_median", "bhu_effort_median", "nbhu_effort_median")}
        lower_t = sum(b < a for b, a in zip(vals["bhu_tracking_median"], vals["nbhu_tracking_median"]))
        lower_u = sum(b < a for b, a in zip(vals["bhu_effort_median"], vals["nbhu_effort_median"]))
        w(f"| `{n}` | {lower_t} of {len(rows)} | {lower_u} of {len(rows)} | "
          f"{sum(vals['bhu_tracking_median']):.0f} / {sum(vals['nbhu_tracking_median']):.0f} | "
          f"{sum(vals['bhu_effort_median']):.0f} / {sum(vals['nbhu_effort_median']):.0f} |")
    w("")

    w("## The same figures from the per-point means")
    w("")
    w("| reading | E36 | E_BHU | E_NBHU | E18 | ratio N-BHU/BHU | gap by q = 1 / 2 / 4 | claims (1)-(5) |")
    w("|---|---:|---:|---:|---:|---|---|---|")
    for n in names:
        fg = data[n]["fig"]
        w(f"| `{n}` | {fmt(fg.get('mean', 'E36'))} | {fmt(fg.get('mean', 'E_BHU', 'bhu'))} | {fmt(fg.get('mean', 'E_NBHU', 'nbhu'))} | "
          f"{fmt(fg.get('mean', 'E18'))} | {ratio_range(data[n]['rows'], False)} | {gaps(fg, 'mean', 'q')} | "
          + " ".join("yes" if v[0] else "no" for _, v in sorted(fg.claims("mean").items())) + " |")
    w("")

    w("## What each reading changes")
    w("")
    for n in names:
        w(f"- `{n}`: {data[n]['meta'][0]}")
    w("")

    steps = [n for n in STEP_READINGS if os.path.isdir(os.path.join(out_dir, "steps_" + n))]
    if steps:
        w("## Is the gap related to the trajectory?")
        w("")
        w("Section IV says the per-step cost difference \"can be related to the trajectory itself\".")
        w("Per trajectory (Q = 10000, q = 1; at each step 2..400 the median over the trials of the")
        w("per-step run of the gap N-BHU - BHU in stage cost): the Pearson correlation r of that")
        w("gap with the nominal's speed |r(t) - r(t-1)| / tau, the share of the run's gap earned in")
        w("the fastest quarter of the steps (0.25 when speed does not matter), and the run's gap.")
        w("")
        w("| reading | " + " | ".join(f"{t}: r / fast-quarter share / total gap" for t in ("A", "B", "C")) + " |")
        w("|---|---|---|---|")
        for n in steps:
            c = step_correlations(os.path.join(out_dir, "steps_" + n))
            w(f"| `{n}` | " + " | ".join(f"{fmt(c[t][0], 2)} / {fmt(c[t][1], 2)} / {fmt(c[t][2], 0)}" for t in sorted(c)) + " |")
        w("")

    with open(md_path, "w") as fh:
        fh.write("\n".join(L))

    if figure_path:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        markers = "os^vD<>phx*+"
        fig, ax = plt.subplots(figsize=(7, 6))
        lo, hi = math.inf, 0.0
        ceiling = 1e5  # readings beyond it are named in the legend, not drawn
        for i, n in enumerate(names):
            rows = data[n]["rows"]
            xs = [float(r["paper_bhu"]) for r in rows] + [float(r["paper_nbhu"]) for r in rows]
            ys = [float(r["bhu_median"]) for r in rows] + [float(r["nbhu_median"]) for r in rows]
            if max(ys) > ceiling:
                ax.scatter([], [], marker=markers[i % len(markers)], label=f"{n} (off scale: up to {max(ys):.0e})")
                continue
            ax.scatter(xs, ys, marker=markers[i % len(markers)], s=22, label=n, alpha=0.8)
            lo, hi = min(lo, *xs, *ys), max(hi, *xs, *ys)
        ax.plot([lo, hi], [lo, hi], "k-", lw=0.8, label="ours = paper")
        ax.plot([lo, hi], [lo * math.exp(TARGET), hi * math.exp(TARGET)], "k:", lw=0.8, label=f"x exp(+-{TARGET:.2f})")
        ax.plot([lo, hi], [lo * math.exp(-TARGET), hi * math.exp(-TARGET)], "k:", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("paper's Table I cost")
        ax.set_ylabel("our median cost (200 trials)")
        ax.set_title("Readings of the paper: 36 costs each (BHU and N-BHU)")
        ax.legend(fontsize=7, loc="lower right")
        fig.tight_layout()
        fig.savefig(figure_path, dpi=110, metadata={"Software": None})


if __name__ == "__main__":
    main()
