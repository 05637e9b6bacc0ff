#!/usr/bin/python3
"""Summarises the physics experiments (docs/physics.md): Table I on the MuJoCo plant with
the human coupled through the board, and the servo-gain sweep.

    scripts/physics_summary.py OUT_DIR [GAIN_DIR] [--figure PNG]

OUT_DIR is a run of configs/physics.yaml, GAIN_DIR one of configs/physics_gain.yaml; both
are read from their table.csv (the default pair bhu / nbhu, nbhu the baseline). Prints
Markdown on stdout:

- per grid point: each controller's mean total cost, the paired gap N-BHU - BHU with its
  95% interval, BHU's win fraction (Wilson 95% interval), the median paired gap relative
  to N-BHU's median cost, the RMS force the human feels with each (mean over trials), its
  paired gap with interval and the fraction of trials in which the human feels less force
  with BHU, the same for the positive work the human's hand does, and the fractions of
  trials that lose the reference (flagged unreachable);
- for GAIN_DIR, the same figures per servo gain, trajectory and q.

A positive gap means BHU is better: it costs less, or the human feels less force.
--figure writes one PNG: BHU's win fractions on cost, force and work per grid point, and
(with GAIN_DIR) the median cost lead and the relative force and work gaps against the
servo gain.
Exit status 2 on a missing or malformed input.
"""
import csv
import math
import sys


def fail(msg):
    print(f"physics_summary: {msg}", file=sys.stderr)
    sys.exit(2)


NEEDED = ["trials", "bhu", "nbhu", "diff", "diff_ci95_lo", "diff_ci95_hi", "bhu_win_fraction", "diff_median",
          "nbhu_median", "bhu_interaction_rms_mean", "nbhu_interaction_rms_mean", "diff_interaction_rms_mean",
          "diff_interaction_rms_ci95_lo", "diff_interaction_rms_ci95_hi", "bhu_interaction_rms_lower_fraction",
          "bhu_human_work_mean", "nbhu_human_work_mean", "diff_human_work_mean", "diff_human_work_ci95_lo",
          "diff_human_work_ci95_hi", "bhu_human_work_lower_fraction", "bhu_unreachable_fraction",
          "nbhu_unreachable_fraction"]


def read(out):
    try:
        with open(f"{out}/table.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"cannot read {out}/table.csv ({e})")
    if not rows:
        fail(f"{out}/table.csv has no rows")
    missing = [c for c in NEEDED if c not in rows[0]]
    if missing:
        fail(f"{out}/table.csv lacks {missing}: run a physics config (robot.plant: mujoco, coupling: spring)")
    for r in rows:
        for c in NEEDED:
            try:
                r[c] = float(r[c])
            except ValueError:
                fail(f"{out}/table.csv: column {c} is '{r[c]}', not a number")
    return rows


def wilson(p, n, z=1.959963984540054):
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def pct(x):
    return f"{100 * x:.0f}%"


def interval(mean, lo, hi, digits=0):
    return f"{mean:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def row_cells(r):
    n = int(r["trials"])

    def fraction(key):
        x = r[key]
        lo, hi = wilson(x, n)
        return f"{pct(x)} [{pct(lo)}, {pct(hi)}]"

    return [
        f"{r['bhu']:.0f} / {r['nbhu']:.0f}",
        interval(r["diff"], r["diff_ci95_lo"], r["diff_ci95_hi"]),
        fraction("bhu_win_fraction"),
        f"{100 * r['diff_median'] / r['nbhu_median']:.1f}%",
        f"{r['bhu_interaction_rms_mean']:.2f} / {r['nbhu_interaction_rms_mean']:.2f}",
        interval(r["diff_interaction_rms_mean"], r["diff_interaction_rms_ci95_lo"], r["diff_interaction_rms_ci95_hi"], 2),
        fraction("bhu_interaction_rms_lower_fraction"),
        f"{r['bhu_human_work_mean']:.0f} / {r['nbhu_human_work_mean']:.0f}",
        interval(r["diff_human_work_mean"], r["diff_human_work_ci95_lo"], r["diff_human_work_ci95_hi"], 1),
        fraction("bhu_human_work_lower_fraction"),
        f"{pct(r['bhu_unreachable_fraction'])} / {pct(r['nbhu_unreachable_fraction'])}",
    ]


HEAD = ["mean cost BHU / N-BHU", "cost gap [95%]", "BHU costs less", "median lead",
        "RMS force BHU / N-BHU (N)", "force gap [95%]", "less force with BHU", "human work BHU / N-BHU (J)",
        "work gap [95%]", "less work with BHU", "lost BHU / N-BHU"]


def table(rows, labels):
    lines = ["| " + " | ".join(labels + HEAD) + " |", "|" + "---|" * (len(labels) + len(HEAD))]
    for r in rows:
        lines.append("| " + " | ".join([r[l] for l in labels] + row_cells(r)) + " |")
    return "\n".join(lines)


def figure(path, main, gain):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = 3 if gain else 1
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels + 1.5, 4.3), squeeze=False,
                             gridspec_kw={"width_ratios": [1.6] + [1] * (panels - 1)})
    axes = axes[0]
    ax = axes[0]
    x = list(range(len(main)))
    series = [("bhu_win_fraction", "BHU costs less", "tab:red", -0.22),
              ("bhu_interaction_rms_lower_fraction", "the human feels less RMS force with BHU", "tab:blue", 0.0),
              ("bhu_human_work_lower_fraction", "the human does less work with BHU", "tab:green", 0.22)]
    for key, label, colour, dx in series:
        ys = [r[key] for r in main]
        ivs = [wilson(y, int(r["trials"])) for y, r in zip(ys, main)]
        ax.errorbar([i + dx for i in x], ys, yerr=[[y - lo for y, (lo, _) in zip(ys, ivs)],
                                                   [hi - y for y, (_, hi) in zip(ys, ivs)]],
                    fmt="o", ms=4, color=colour, label=label, capsize=2)
    ax.axhline(0.5, color="grey", lw=0.8, ls="--")
    ax.set_xticks(x)
    ax.set_xticklabels([f"{r['trajectory']} {int(float(r['Q']) / 1000)}k q{r['q']}" for r in main], rotation=90,
                       fontsize=7)
    ax.set_ylim(0, 1.02)
    ax.set_ylabel("fraction of paired trials (Wilson 95%)")
    ax.set_title(f"BHU against N-BHU under physics ({int(main[0]['trials'])} trials per point)", fontsize=10)
    ax.legend(fontsize=7, loc="lower left")
    if gain:
        gains = sorted({float(r["robot.mujoco.servo_gain"]) for r in gain})

        def mean_over_trajectories(q, value):
            out = []
            for g in gains:
                rs = [r for r in gain if float(r["robot.mujoco.servo_gain"]) == g and r["q"] == q]
                out.append(sum(value(r) for r in rs) / len(rs))
            return out

        ax = axes[1]
        for q, style in [("1", "-"), ("4", "--")]:
            ax.plot(gains, mean_over_trajectories(q, lambda r: 100 * r["diff_median"] / r["nbhu_median"]),
                    "o" + style, color="tab:red", label=f"q = {q}")
        ax.set_ylabel("median paired cost gap / N-BHU's median (%)")
        ax.set_title("BHU's cost lead against servo stiffness", fontsize=10)
        ax = axes[2]
        for q, style in [("1", "-"), ("4", "--")]:
            ax.plot(gains, mean_over_trajectories(q, lambda r: 100 * r["diff_human_work_mean"] / r["nbhu_human_work_mean"]),
                    "o" + style, color="tab:green", label=f"human work, q = {q}")
            ax.plot(gains, mean_over_trajectories(
                q, lambda r: 100 * r["diff_interaction_rms_mean"] / r["nbhu_interaction_rms_mean"]),
                "s" + style, color="tab:blue", label=f"RMS force, q = {q}")
        ax.set_ylabel("paired gap N-BHU - BHU / N-BHU's mean (%)")
        ax.set_title("What the human is spared", fontsize=10)
        for ax in axes[1:]:
            ax.set_xscale("log", base=2)
            ax.axhline(0, color="grey", lw=0.8)
            ax.set_xlabel("robot.mujoco.servo_gain (mean over A, B, C; Q = 10^4)")
            ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv):
    args, fig_path = [], None
    i = 0
    while i < len(argv):
        if argv[i] == "--figure":
            if i + 1 >= len(argv):
                fail("--figure needs a file name")
            fig_path = argv[i + 1]
            i += 2
            continue
        if argv[i].startswith("-"):
            fail(f"unknown option {argv[i]}\n{__doc__}")
        args.append(argv[i])
        i += 1
    if not 1 <= len(args) <= 2:
        fail(f"usage: physics_summary.py OUT_DIR [GAIN_DIR] [--figure PNG]\n{__doc__}")
    main_rows = read(args[0])
    print(f"## {args[0]}: per grid point ({int(main_rows[0]['trials'])} trials each)\n")
    print(table(main_rows, ["trajectory", "Q", "q"]))
    gain_rows = None
    if len(args) == 2:
        gain_rows = read(args[1])
        if "robot.mujoco.servo_gain" not in gain_rows[0]:
            fail(f"{args[1]}/table.csv does not sweep robot.mujoco.servo_gain (configs/physics_gain.yaml)")
        print(f"\n## {args[1]}: servo gain sweep ({int(gain_rows[0]['trials'])} trials each)\n")
        print(table(gain_rows, ["robot.mujoco.servo_gain", "trajectory", "Q", "q"]))
    if fig_path:
        figure(fig_path, main_rows, gain_rows)
        print(f"\nwrote {fig_path}")


if __name__ == "__main__":
    main(sys.argv[1:])
