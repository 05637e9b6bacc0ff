"""Reading the outputs of `uampc run` and the statistics the summaries compute over them.

The scripts in this directory import it (`import uampc_outputs as uo`); they are run as
`python3 scripts/X.py`, so this file's directory is on sys.path. It uses only the standard
library at import time: numpy is imported inside the statistics, so that a script can
call `rerun_under_system_python` before anything needs numpy.

Readers
    OutputError, missing      an input that is malformed (status 1) or missing (status 2)
    number                    the float of a CSV cell, NaN for an empty or non-numeric one
    read_csv                  (header, rows as dicts) of a CSV file, columns checked
    read_rows                 the rows alone
    manifest_controllers      the top-level `controllers: [...]` and `baseline:` lines
    group_by                  rows grouped by a column, in first-seen order
    rerun_under_system_python re-executes a script under Debian's python3 when the running
                              interpreter lacks numpy or matplotlib

Statistics (all 95%, two-sided; see docs/outputs.md for the ones table.csv holds)
    t975, t975_two_terms      Student t quantile at 0.975
    half_width, mean_ci       the mean and its Student t interval
    median                    the median of a list (no numpy)
    median_ci                 the median and an order-statistic interval; the ranks come
                              from one of ranks_symmetric, ranks_floor_ceil, ranks_binomial
    cluster_means             per-cluster means (a cluster = a trial index, replayed at
                              every grid point)
    cluster_mean_ci           the mean with a t interval over the cluster means
    cluster_bootstrap_median_ci  the median with a cluster-bootstrap interval
    wilson                    a binomial proportion with Wilson's interval
    win_indicator, win_fraction  paired wins of a over b (a costs less), a tie counting `tie`

Where the C++ already writes a statistic (the per-point means, Student t intervals,
quantiles, win and unreachable fractions of table.csv), the scripts read it from there;
these functions serve what table.csv does not hold (pooled over grid points, over a
subset of the trials, or over the steps of a run).
"""

import csv
import math
import os
import re
import sys

SYSTEM_PYTHON = "/usr/bin/python3"
Z975 = 1.959963984540054  # the standard normal's 97.5% point
NAN = float("nan")


# ---------------------------------------------------------------------------- reading


class OutputError(Exception):
    """An input is missing (status 2) or malformed (status 1)."""

    def __init__(self, message, status=1):
        super().__init__(message)
        self.status = status


def missing(message):
    """An OutputError with status 2 (a missing input)."""
    return OutputError(message, status=2)


def rerun_under_system_python(prog, modules=("numpy", "matplotlib"),
                              install="python3-numpy and python3-matplotlib"):
    """Re-executes the running script under Debian's python3 when the running interpreter
    cannot import `modules`; exits with a message naming `install` when that one cannot
    either. An environment variable (UAMPC_<PROG>_REEXEC) stops a second re-execution."""
    from importlib.util import find_spec
    absent = [m for m in modules if find_spec(m) is None]
    if not absent:
        return
    flag = "UAMPC_" + re.sub(r"\W", "_", prog).upper() + "_REEXEC"
    here = os.path.realpath(sys.executable or "")
    if os.path.exists(SYSTEM_PYTHON) and here != os.path.realpath(SYSTEM_PYTHON) and not os.environ.get(flag):
        os.environ[flag] = "1"
        os.execv(SYSTEM_PYTHON, [SYSTEM_PYTHON] + sys.argv)
    sys.exit(f"{prog}: error: {sys.executable} cannot import {', '.join(absent)}; install Debian's "
             f"{install} (scripts/setup.sh does)")


def number(text):
    """The float in a CSV cell; NaN for an empty cell or text that is not a number."""
    try:
        return float(text)
    except (TypeError, ValueError):
        return NAN


def read_csv(path, required=()):
    """(header, rows as dicts) of a CSV file (RFC 4180, as uampc writes them). Raises
    OutputError: status 2 when the file is absent, 1 when a required column is missing or
    a row has another number of fields than the header. Empty lines are skipped."""
    if not os.path.isfile(path):
        raise missing(f"{path}: no such file")
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise OutputError(f"{path}: empty file (expected a CSV header)")
        absent = [c for c in required if c not in header]
        if absent:
            raise OutputError(f"{path}:1: missing column(s) {', '.join(absent)} in header "
                              f"'{','.join(header)}'")
        rows = []
        for n, cells in enumerate(reader, start=2):
            if not cells:
                continue
            if len(cells) != len(header):
                raise OutputError(f"{path}:{n}: {len(cells)} fields, the header has {len(header)}")
            rows.append(dict(zip(header, cells)))
    return header, rows


def read_rows(path, required=()):
    """The rows of read_csv(path, required) as dicts keyed by the header."""
    return read_csv(path, required)[1]


def _yaml_scalar(text):
    text = text.strip()
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        text = text[1:-1]
    return text


def manifest_controllers(text, path="manifest.yaml"):
    """(names, baseline) from the top-level `controllers: [a, b, ...]` and `baseline: NAME`
    lines of a manifest's text; either is None when its line is absent (the resolved config
    below is indented, so its own `controllers:` section does not count). Raises
    OutputError when the controllers line is not a flow list."""
    lst = re.search(r"^controllers:[ \t]*(.*?)[ \t]*$", text, re.M)
    base = re.search(r"^baseline:[ \t]*(.*?)[ \t]*$", text, re.M)
    names = None
    if lst:
        flow = lst.group(1)
        if not (flow.startswith("[") and flow.endswith("]")):
            raise OutputError(f"{path}: 'controllers: {flow}' is not a list like [bhu, nbhu]")
        names = [_yaml_scalar(n) for n in flow[1:-1].split(",") if n.strip()]
    return names, (_yaml_scalar(base.group(1)) if base else None)


def group_by(rows, key, convert=int):
    """{convert(row[key]): [rows]} in the order the keys first appear."""
    out = {}
    for r in rows:
        out.setdefault(convert(r[key]), []).append(r)
    return out


# ---------------------------------------------------------------------------- statistics


def t975(nu):
    """Student's t quantile at 0.975 with nu degrees of freedom: tabulated below 5, else the
    Cornish-Fisher expansion to nu^-4 (better than 2e-4 relative for nu >= 5, 2e-6 for
    nu >= 30)."""
    if nu < 5:
        return (12.706204736, 4.302652730, 3.182446305, 2.776445105)[int(nu) - 1]
    z = Z975
    return (z + (z ** 3 + z) / (4 * nu) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * nu ** 2)
            + (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / (384 * nu ** 3)
            + (79 * z ** 9 + 776 * z ** 7 + 1482 * z ** 5 - 1920 * z ** 3 - 945 * z) / (92160 * nu ** 4))


def t975_two_terms(nu):
    """The Cornish-Fisher expansion of t975 to nu^-2 only, no table: 2e-3 relative at
    nu = 10, 1e-5 at nu = 100, too small below nu = 10. pose_summary.py and
    risk_summary.py print their intervals with it (their runs have hundreds of trial
    indices), so that their summaries stay what they were."""
    z = Z975
    return z + (z ** 3 + z) / 4 / nu + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96 / nu ** 2


def half_width(x, t=t975):
    """t(n - 1) times the standard error of the mean of x; NaN below 2 values."""
    import numpy as np
    n = len(x)
    if n < 2:
        return NAN
    return t(n - 1) * float(np.std(x, ddof=1) / math.sqrt(n))


def mean_ci(x, t=t975):
    """(mean, lo, hi): the mean of x and its 95% Student t interval (t: the quantile
    function); NaN bounds below 2 values, all NaN for none."""
    import numpy as np
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return NAN, NAN, NAN
    m = float(np.mean(x))
    h = half_width(x, t)
    return m, m - h, m + h


def median(values):
    """The median of a sequence of numbers: the middle one, or the mean of the two."""
    v = sorted(values)
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def ranks_symmetric(n, z=Z975):
    """1-based ranks (k + 1, n - k) with k = floor(n/2 - z sqrt(n)/2): the normal
    approximation of the binomial count below the median, symmetric (pose_summary.py)."""
    k = int(math.floor(n / 2 - z * math.sqrt(n) / 2))
    return max(k, 0) + 1, min(n - 1 - k, n - 1) + 1


def ranks_floor_ceil(n, z=1.959964):
    """1-based ranks (floor(n/2 - z sqrt(n)/2), ceil(n/2 + z sqrt(n)/2)), clamped to 1..n:
    the normal approximation rounded outwards on both sides (gap_law.py; not symmetric,
    e.g. (9, 21) at n = 30)."""
    j = max(int(math.floor(n / 2 - z * math.sqrt(n) / 2)), 1)
    k = min(int(math.ceil(n / 2 + z * math.sqrt(n) / 2)), n)
    return j, k


def ranks_binomial(n):
    """1-based ranks (l, n + 1 - l), l the largest rank with 2 P(B <= l - 1) <= 0.05 for
    B ~ Binomial(n, 1/2), in exact integer arithmetic: the interval table.csv's
    `_median_ci95_*` cells use (docs/outputs.md, "Intervals of the median")."""
    total, below, l = 2 ** n, 0, 0
    for i in range(n // 2 + 1):  # below = sum_{j < i + 1} C(n, j)
        below += math.comb(n, i)
        if 40 * below > total:
            break
        l = i + 1
    return l, n + 1 - l


def median_ci(x, ranks=ranks_symmetric):
    """(median, lo, hi): the median of x and the order statistics at the 1-based ranks
    ranks(n) as its distribution-free 95% interval; NaN bounds below 6 values (no pair of
    order statistics covers 95% there), all NaN for none."""
    import numpy as np
    x = np.sort(np.asarray(x, dtype=float))
    n = len(x)
    if n < 6:
        return (float(np.median(x)) if n else NAN), NAN, NAN
    lo, hi = ranks(n)
    return float(np.median(x)), float(x[lo - 1]), float(x[hi - 1])


def cluster_means(values, clusters):
    """The mean of `values` per cluster label (sorted labels), summed in the values' order.
    The clusters here are trial indices: every index replays one human draw at every grid
    point, so the trials of one index are not independent."""
    import numpy as np
    _, inverse = np.unique(np.asarray(clusters), return_inverse=True)
    return np.bincount(inverse, weights=np.asarray(values, dtype=float)) / np.bincount(inverse)


def cluster_mean_ci(values, clusters, t=t975):
    """(mean, lo, hi): the mean of all `values`, with the half-width of a t interval over
    the cluster means (as wide as one cluster's when every cluster repeats one value)."""
    import numpy as np
    m = float(np.mean(np.asarray(values, dtype=float)))
    h = half_width(cluster_means(values, clusters), t)
    return m, m - h, m + h


def cluster_bootstrap_median_ci(values, clusters, resamples=400, seed=20240611):
    """(median, lo, hi): the median of `values` and the 2.5% and 97.5% percentiles of the
    medians of `resamples` cluster-bootstrap resamples (whole clusters drawn with
    replacement; a fixed seed, so the interval is reproducible)."""
    import numpy as np
    values = np.asarray(values, dtype=float)
    clusters = np.asarray(clusters)
    ids = np.unique(clusters)
    groups = [values[clusters == i] for i in ids]
    rng = np.random.default_rng(seed)
    meds = [np.median(np.concatenate([groups[i] for i in rng.integers(0, len(ids), len(ids))]))
            for _ in range(resamples)]
    lo, hi = np.percentile(meds, [2.5, 97.5])
    return float(np.median(values)), float(lo), float(hi)


def wilson(wins, n, z=Z975):
    """(p, lo, hi): the proportion wins / n with Wilson's score interval; all NaN for n = 0."""
    if n == 0:
        return NAN, NAN, NAN
    p = wins / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return p, c - h, c + h


def win_indicator(a, b, tie=0.0):
    """Per trial: 1 where a costs less than b, `tie` where they are equal, else 0 (floats)."""
    import numpy as np
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return (a < b) + tie * (a == b)


def win_fraction(a, b, tie=0.0):
    """The mean of win_indicator(a, b, tie): the paired share of trials a wins."""
    import numpy as np
    return float(np.mean(win_indicator(a, b, tie)))
