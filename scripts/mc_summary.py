#!/usr/bin/env python3
"""Summarises Monte Carlo outputs of `uampc run` side by side, per grid point: each
controller's mean and median total cost, the fraction of trials flagged unreachable, and
the trials whose cost exceeds 10 times their point's median without being flagged.

    scripts/mc_summary.py LABEL=OUT_DIR [LABEL=OUT_DIR ...]

Reads OUT_DIR/table.csv, OUT_DIR/trials.csv and OUT_DIR/manifest.yaml (for the controller
names and the baseline). Prints Markdown on stdout. Exit status 2 on a missing input.
"""
import sys

import uampc_outputs as uo


def summarise(label, out):
    names, base = uo.manifest_controllers(open(f"{out}/manifest.yaml").read(), f"{out}/manifest.yaml")
    if names is None or base is None:
        raise uo.OutputError(f"{out}/manifest.yaml: no controllers: or baseline: line")
    table = uo.read_rows(f"{out}/table.csv")
    trials = uo.read_rows(f"{out}/trials.csv")
    by_point = uo.group_by(trials, "point")
    rows, largest, unflagged, flagged = [], {n: 0.0 for n in names}, 0, {n: 0 for n in names}
    for p, t in enumerate(table):
        cells = [t["trajectory"], t["Q"], t["q"]]
        for n in names:
            costs = [float(r[n]) for r in by_point[p]]
            median = uo.median(costs)
            largest[n] = max(largest[n], max(costs))
            for r in by_point[p]:
                flagged[n] += r[f"{n}_unreachable"] == "1"
                if float(r[n]) > 10 * median and r[f"{n}_unreachable"] != "1":
                    unflagged += 1
            cells += [f"{float(t[n]):.0f}", f"{float(t[n + '_median']):.0f}",
                      f"{float(t[n + '_unreachable_fraction']):.3f}"]
        rows.append(cells)
    return names, base, rows, largest, unflagged, flagged, len(trials)


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    for arg in sys.argv[1:]:
        label, out = arg.split("=", 1)
        try:
            names, base, rows, largest, unflagged, flagged, n = summarise(label, out)
        except (OSError, uo.OutputError) as e:
            print(f"mc_summary: {e}", file=sys.stderr)
            return 2
        print(f"### {label}\n")
        head = ["traj", "Q", "q"]
        for c in names:
            head += [f"{c} mean", f"{c} median", f"{c} unreachable"]
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for r in rows:
            print("| " + " | ".join(r) + " |")
        print()
        print(f"{n} trials per controller; largest total cost: "
              + ", ".join(f"{c} {largest[c]:.4g}" for c in names)
              + "; flagged unreachable: " + ", ".join(f"{c} {flagged[c]}" for c in names)
              + f"; trials above 10x their point's median and not flagged: {unflagged}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
