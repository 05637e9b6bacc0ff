#!/usr/bin/python3
"""Unit test of scripts/uampc_outputs.py: each statistic against a computation that does
not share its code (numerical integration for the t quantile, exact binomial sums for the
median's ranks, hand-written formulas), and the readers on small files.

    /usr/bin/python3 tests/scripts/test_uampc_outputs.py [SOURCE_DIR]

Prints one line per failed check and exits 1 if any failed (tests/e2e/summaries_statistics.sh).
"""
import math
import os
import random
import statistics
import sys
import tempfile
from fractions import Fraction

SRC = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(SRC, "scripts"))
import uampc_outputs as uo  # noqa: E402

FAILS = []


def check(name, ok, detail=""):
    if not ok:
        FAILS.append(name)
        print(f"FAIL {name} {detail}")


def close(a, b, rel):
    return abs(a - b) <= rel * abs(b)


# ---------------------------------------------------------------- Student t

def t_density(x, nu):
    c = math.lgamma((nu + 1) / 2) - math.lgamma(nu / 2) - 0.5 * math.log(nu * math.pi)
    return math.exp(c - (nu + 1) / 2 * math.log1p(x * x / nu))


def t_quantile_by_integration(p, nu):
    """The p quantile (p > 1/2) from P(0 < T < x) = p - 1/2, Simpson's rule and bisection."""
    def mass(x, m=4000):
        h = x / m
        s = t_density(0, nu) + t_density(x, nu)
        s += sum((4 if i % 2 else 2) * t_density(i * h, nu) for i in range(1, m))
        return s * h / 3
    lo, hi = 0.0, 20.0 if nu > 1 else 40.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mass(mid) < p - 0.5 else (lo, mid)
    return 0.5 * (lo + hi)


# Published values of t_{0.975}(nu), e.g. NIST/SEMATECH e-Handbook, table 1.3.6.7.2.
KNOWN = {1: 12.706205, 2: 4.302653, 3: 3.182446, 4: 2.776445, 5: 2.570582, 10: 2.228139, 30: 2.042272,
         100: 1.983972}
for nu, want in KNOWN.items():
    rel = 1e-7 if nu < 5 else 2e-4 if nu < 30 else 2e-6
    check(f"t975({nu}) is the tabulated {want}", close(uo.t975(nu), want, rel), f"got {uo.t975(nu)}")
for nu in (5, 7, 12, 30, 60, 200):
    exact = t_quantile_by_integration(0.975, nu)
    rel = 2e-6 if nu >= 30 else 2e-4
    check(f"t975({nu}) within {rel:g} of the integrated quantile {exact:.9f}", close(uo.t975(nu), exact, rel),
          f"got {uo.t975(nu):.9f}")
for nu, rel in ((10, 2e-3), (100, 1e-5)):
    exact = t_quantile_by_integration(0.975, nu)
    check(f"t975_two_terms({nu}) within {rel:g}", close(uo.t975_two_terms(nu), exact, rel),
          f"got {uo.t975_two_terms(nu):.9f}, integrated {exact:.9f}")
check("t975 large nu tends to z", close(uo.t975(10 ** 12), 1.959963984540054, 1e-11))

# ---------------------------------------------------------------- mean and its interval

x = [3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0]
m, lo, hi = uo.mean_ci(x)
h = uo.t975(7) * statistics.stdev(x) / math.sqrt(8)
check("mean_ci centre", close(m, sum(x) / 8, 1e-15))
check("mean_ci bounds", close(lo, m - h, 1e-14) and close(hi, m + h, 1e-14), f"{lo} {hi} vs {m - h} {m + h}")
m, lo, hi = uo.mean_ci(x, uo.t975_two_terms)
check("mean_ci with another quantile", close(hi - m, uo.t975_two_terms(7) * statistics.stdev(x) / math.sqrt(8), 1e-14))
one = uo.mean_ci([2.5])
check("mean_ci of one value", one[0] == 2.5 and math.isnan(one[1]) and math.isnan(one[2]))
check("mean_ci of none", all(math.isnan(v) for v in uo.mean_ci([])))

# ---------------------------------------------------------------- median and its interval

check("median odd", uo.median([5, 1, 3]) == 3)
check("median even", uo.median([4.0, 1.0, 3.0, 2.0]) == 2.5)


def binomial_rank(n):
    """The largest l with 2 P(B <= l - 1) <= 0.05, B ~ Binomial(n, 1/2), in fractions."""
    best = 0
    for l in range(1, n + 1):
        cdf = sum(Fraction(math.comb(n, j), 2 ** n) for j in range(l))
        if 2 * cdf <= Fraction(5, 100):
            best = l
        else:
            break
    return best


# docs/outputs.md, "Intervals of the median": n = 6, 10, 100.
for n, want in ((6, (1, 6)), (10, (2, 9)), (100, (40, 61))):
    check(f"ranks_binomial({n}) = {want}", uo.ranks_binomial(n) == want, f"got {uo.ranks_binomial(n)}")
for n in range(6, 121):
    l = binomial_rank(n)
    check(f"ranks_binomial({n}) against the fractions", uo.ranks_binomial(n) == (l, n + 1 - l))
# The normal approximations the scripts print with, by hand: n/2 -+ 1.96 sqrt(n)/2.
check("ranks_symmetric(30) = (10, 21)", uo.ranks_symmetric(30) == (10, 21), f"{uo.ranks_symmetric(30)}")
check("ranks_symmetric(100) = (41, 60)", uo.ranks_symmetric(100) == (41, 60), f"{uo.ranks_symmetric(100)}")
check("ranks_floor_ceil(30) = (9, 21)", uo.ranks_floor_ceil(30) == (9, 21), f"{uo.ranks_floor_ceil(30)}")
check("ranks_floor_ceil(6) = (1, 6)", uo.ranks_floor_ceil(6) == (1, 6), f"{uo.ranks_floor_ceil(6)}")
for n in range(6, 400):
    for rule in (uo.ranks_symmetric, uo.ranks_floor_ceil, uo.ranks_binomial):
        lo_r, hi_r = rule(n)
        if not (1 <= lo_r <= (n + 1) // 2 <= hi_r <= n):
            check(f"{rule.__name__}({n}) within 1..n around the middle", False, f"{(lo_r, hi_r)}")
rng = random.Random(5)
for n in (5, 6, 7, 10, 31):
    vals = [float(v) for v in range(1, n + 1)]
    rng.shuffle(vals)
    med, lo, hi = uo.median_ci(vals, uo.ranks_binomial)
    check(f"median_ci median, n = {n}", med == (n + 1) / 2)
    if n < 6:
        check(f"median_ci has no interval below 6 values (n = {n})", math.isnan(lo) and math.isnan(hi))
    else:
        l = binomial_rank(n)
        check(f"median_ci picks the order statistics x_({l}), x_({n + 1 - l}) (n = {n})",
              (lo, hi) == (float(l), float(n + 1 - l)), f"got {(lo, hi)}")
check("median_ci of none", all(math.isnan(v) for v in uo.median_ci([])))

# ---------------------------------------------------------------- clusters (trial indices)

import numpy as np  # noqa: E402

v = [float(a) for a in (7, 3, 9, 4, 4, 12, 1, 8, 5, 6)]
for k in (2, 4):  # k grid points, each replaying every trial index: (v + ... + v) / k = v exactly
    values = v * k
    clusters = list(range(len(v))) * k
    got = uo.cluster_mean_ci(values, clusters)
    want = uo.mean_ci(v)
    check(f"cluster_mean_ci over {k} copies of one point is that point's interval", got == want,
          f"got {got}, want {want}")
    naive = uo.mean_ci(values)
    check(f"the naive interval over {k} copies is narrower", naive[2] - naive[1] < got[2] - got[1])
    check(f"cluster_means of {k} copies", list(uo.cluster_means(values, clusters)) == v)
vals3, cl3 = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0], [5, 2, 5, 9, 2, 5]
want = [(2.0 + 16.0) / 2, (1.0 + 4.0 + 32.0) / 3, 8.0]  # clusters 2, 5, 9 in sorted order
check("cluster_means of unequal clusters, sorted by label", list(uo.cluster_means(vals3, cl3)) == want,
      f"{list(uo.cluster_means(vals3, cl3))}")
m, lo, hi = uo.cluster_mean_ci(vals3, cl3)
h = uo.t975(2) * statistics.stdev(want) / math.sqrt(3)
check("cluster_mean_ci: mean of all values, half-width over the cluster means",
      m == sum(vals3) / 6 and close(hi - m, h, 1e-12) and close(m - lo, h, 1e-12))
a = uo.cluster_bootstrap_median_ci(v * 3, list(range(len(v))) * 3)
b = uo.cluster_bootstrap_median_ci(v * 3, list(range(len(v))) * 3)
check("cluster bootstrap is reproducible", a == b)
check("cluster bootstrap brackets the median", a[1] <= a[0] <= a[2] and a[0] == statistics.median(v))
flat = uo.cluster_bootstrap_median_ci([2.0] * 12, [0, 1, 2, 3] * 3)
check("cluster bootstrap of a constant", flat == (2.0, 2.0, 2.0))

# ---------------------------------------------------------------- proportions

p, lo, hi = uo.wilson(5, 10)
check("wilson(5, 10)", p == 0.5 and abs(lo - 0.236593) < 1e-6 and abs(hi - 0.763407) < 1e-6, f"{lo} {hi}")
p, lo, hi = uo.wilson(0, 20)
check("wilson(0, 20) starts at 0", p == 0 and abs(lo) < 1e-15 and abs(hi - 0.161125) < 1e-6, f"{lo} {hi}")
check("wilson of no trials", all(math.isnan(v) for v in uo.wilson(0, 0)))
a, b = [1.0, 2.0, 3.0, 5.0], [2.0, 2.0, 1.0, 6.0]
check("win_fraction without ties", uo.win_fraction(a, b) == 0.5)
check("win_fraction, a tie one half", uo.win_fraction(a, b, tie=0.5) == 0.625)
check("win_indicator", list(uo.win_indicator(a, b, tie=0.5)) == [1.0, 0.5, 0.0, 1.0])

# ---------------------------------------------------------------- readers

with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, "t.csv")
    with open(path, "w") as f:
        f.write('trajectory,Q,"a,b"\r\n"x ""y""",1e4,2\r\n\r\nz,,3\r\n')
    header, rows = uo.read_csv(path, required=("Q",))
    check("read_csv header with a quoted comma", header == ["trajectory", "Q", "a,b"], f"{header}")
    check("read_csv rows, quotes undone, empty line skipped",
          rows == [{"trajectory": 'x "y"', "Q": "1e4", "a,b": "2"}, {"trajectory": "z", "Q": "", "a,b": "3"}],
          f"{rows}")
    check("number", uo.number("1e4") == 1e4 and math.isnan(uo.number("")) and math.isnan(uo.number(None)))
    try:
        uo.read_csv(path, required=("q",))
        check("read_csv: a missing column is an error", False)
    except uo.OutputError as e:
        check("read_csv: a missing column is status 1", e.status == 1 and "missing column(s) q" in str(e), str(e))
    try:
        uo.read_rows(os.path.join(tmp, "absent.csv"))
        check("read_rows: a missing file is an error", False)
    except uo.OutputError as e:
        check("read_rows: a missing file is status 2", e.status == 2, str(e))
    with open(path, "w") as f:
        f.write("a,b\n1,2,3\n")
    try:
        uo.read_rows(path)
        check("read_rows: a short or long row is an error", False)
    except uo.OutputError as e:
        check("read_rows: a long row names its line", ":2: 3 fields" in str(e), str(e))
rows = [{"point": "1", "v": "a"}, {"point": "0", "v": "b"}, {"point": "1", "v": "c"}]
check("group_by keeps the first-seen order", list(uo.group_by(rows, "point").items())
      == [(1, [rows[0], rows[2]]), (0, [rows[1]])])
text = "controllers: [bhu, 'n b', nbhu]\nbaseline: nbhu\nresolved_config: |\n  controllers:\n    x: {}\n"
check("manifest_controllers", uo.manifest_controllers(text) == (["bhu", "n b", "nbhu"], "nbhu"))
check("manifest_controllers without the lines", uo.manifest_controllers("resolved_config: |\n  controllers: [a]\n")
      == (None, None))
try:
    uo.manifest_controllers("controllers: bhu\n")
    check("manifest_controllers: not a list is an error", False)
except uo.OutputError:
    pass

if FAILS:
    print(f"{len(FAILS)} check(s) failed")
    sys.exit(1)
print("uampc_outputs: all checks passed")
