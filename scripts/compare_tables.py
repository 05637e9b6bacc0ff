#!/usr/bin/env python3
"""Compares two uampc CSV tables cell by cell: text cells exactly, numbers to a relative
tolerance (default 1e-9, so that compiler and library differences in the last bits do
not trip it). Exit status 0 when they agree, 1 with a list of differences otherwise.

    scripts/compare_tables.py GOLDEN.csv NEW.csv [--rtol 1e-9]
"""
import argparse
import csv
import math
import sys


def number(cell):
    try:
        return float(cell)
    except ValueError:
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("golden")
    ap.add_argument("new")
    ap.add_argument("--rtol", type=float, default=1e-9)
    args = ap.parse_args()
    with open(args.golden, newline="") as f:
        golden = list(csv.reader(f))
    with open(args.new, newline="") as f:
        new = list(csv.reader(f))
    problems = []
    if len(golden) != len(new):
        problems.append(f"{len(golden)} lines in {args.golden}, {len(new)} in {args.new}")
    for i, (g, n) in enumerate(zip(golden, new), start=1):
        if len(g) != len(n):
            problems.append(f"line {i}: {len(g)} cells vs {len(n)}")
            continue
        header = golden[0]
        for j, (a, b) in enumerate(zip(g, n)):
            x, y = number(a), number(b)
            if x is not None and y is not None and i > 1:
                if not (math.isclose(x, y, rel_tol=args.rtol, abs_tol=0.0) or (x == 0 and y == 0)):
                    problems.append(f"line {i}, {header[j]}: {a} vs {b} (rel {abs(x - y) / max(abs(x), abs(y)):.3g})")
            elif a != b:
                problems.append(f"line {i}, column {j + 1}: '{a}' vs '{b}'")
    if problems:
        print(f"tables differ ({args.golden} vs {args.new}):", file=sys.stderr)
        for p in problems[:50]:
            print("  " + p, file=sys.stderr)
        return 1
    print(f"tables agree to rtol {args.rtol}: {args.new}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
