"""What ``uampc.run`` returns: the table, the trial rows and the per-step arrays as numpy
columns, their paired comparisons under names that do not depend on the controller set,
and all of them as pandas DataFrames."""

from __future__ import annotations

import re

import numpy as np

# --- labels typed as their values ----------------------------------------------------------

# A grid label is the YAML text of a sweep value as the user wrote it (a quoted string shows
# as 'text'). Plain scalars are read as YAML's core schema reads them.
_INT = re.compile(r"[-+]?[0-9]+")
_FLOAT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")
_SPECIAL = {".inf": float("inf"), "+.inf": float("inf"), "-.inf": float("-inf"), ".nan": float("nan")}
_BOOL = {"true": True, "false": False}


def label_value(text: str):
    """A grid label's text as its value: ``'10000'`` -> 10000, ``'0.5'`` / ``'1e4'`` -> float,
    ``'true'`` -> True, ``'null'`` -> None, a quoted string (``"'1'"``) -> ``'1'``; anything else
    (a name such as ``A``, a list's flow text ``[0.1, 0.2]``) stays the text."""
    if len(text) >= 2 and text[0] == text[-1] == "'":
        return text[1:-1]
    if _INT.fullmatch(text):
        return int(text)
    if _FLOAT.fullmatch(text):
        return float(text)
    low = text.lower()
    if low in _SPECIAL:
        return _SPECIAL[low]
    if low in _BOOL and text in (low, low.capitalize(), low.upper()):
        return _BOOL[low]
    if text in ("null", "Null", "NULL", "~"):
        return None
    return text


def label_column(texts) -> np.ndarray:
    """A column of label texts as one array: bool when every value is a bool, int64 when every
    one is an integer, float64 when every one is a number, str when every one is a string,
    else an object array of the values."""
    values = [label_value(str(t)) for t in texts]
    if values and all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    numbers = [v for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
    if values and len(numbers) == len(values):
        if all(isinstance(v, int) for v in values) and all(-2**63 <= v < 2**63 for v in values):
            return np.array(values, dtype=np.int64)
        return np.array(values, dtype=np.float64)
    if all(isinstance(v, str) for v in values):
        return np.array(values, dtype=str)
    out = np.empty(len(values), dtype=object)
    out[:] = values
    return out


# --- paired comparisons under stable names ---------------------------------------------------

_INTERVALS = ("sd", "se", "ci95_lo", "ci95_hi")
_MEAN_FIELDS = ("mean", "ci95_lo", "ci95_hi")
_DIFF_PARTS = ("tracking", "effort")

PAIRED_DOC = """The columns of ``Results.paired`` after the labels (one row per grid point and compared
controller, in table order then file order):
    controller, baseline, trials, ratio (mean(baseline) / mean(controller)), diff (mean of
    baseline - controller per trial), diff_sd, diff_se, diff_ci95_lo, diff_ci95_hi,
    win_fraction, diff_median, diff_tracking_mean, diff_tracking_ci95_lo,
    diff_tracking_ci95_hi, diff_effort_mean, diff_effort_ci95_lo, diff_effort_ci95_hi, then
    per plant measure m: diff_m_mean, diff_m_ci95_lo, diff_m_ci95_hi, m_lower_fraction."""


def paired_names(controllers, baseline, measures, trials=False):
    """For each compared controller c (file order): [(stable name, column of table.csv or, with
    ``trials``, of trials.csv)], the columns of c's comparison with the baseline. table.csv
    drops the suffix _c when one controller is compared (docs/outputs.md, the suffix rule);
    the stable names never carry it."""
    compared = [c for c in controllers if c != baseline]
    single = len(compared) == 1
    out = {}
    for c in compared:
        d = "diff" if single else f"diff_{c}"
        r = "ratio" if single else f"ratio_{c}"
        if trials:
            out[c] = [("diff", d)]
            continue
        names = [("ratio", r), ("diff", d)]
        names += [(f"diff_{f}", f"{d}_{f}") for f in _INTERVALS]
        names += [("win_fraction", f"{c}_win_fraction"), ("diff_median", f"{d}_median")]
        names += [(f"diff_{p}_{f}", f"{d}_{p}_{f}") for p in _DIFF_PARTS for f in _MEAN_FIELDS]
        for k in measures:
            names += [(f"diff_{k}_{f}", f"{d}_{k}_{f}") for f in _MEAN_FIELDS]
            names.append((f"{k}_lower_fraction", f"{c}_{k}_lower_fraction"))
        out[c] = names
    return out


def _long(columns, keys, controllers, baseline, names, rows):
    """Stacks the paired columns of every compared controller: ``keys`` (the label columns and
    counts repeated per controller), then controller and baseline, then the stable names."""
    compared = list(names)
    out = {}
    for k in keys:
        out[k] = np.concatenate([columns[k]] * len(compared)) if compared else columns[k][:0]
    out["controller"] = np.repeat(np.array(compared, dtype=str), rows)
    out["baseline"] = np.array([baseline] * (rows * len(compared)), dtype=str)
    if compared:
        for stable, _ in names[compared[0]]:
            out[stable] = np.concatenate([columns[dict(names[c])[stable]] for c in compared])
    return out


# --- the results -----------------------------------------------------------------------------

_STEP_GROUPS = (
    ("pose", ("x", "y", "z", "roll", "pitch", "yaw")),
    ("nominal", tuple(f"nominal_{a}" for a in ("x", "y", "z", "roll", "pitch", "yaw"))),
    ("reference", tuple(f"ref_{a}" for a in ("x", "y", "z", "roll", "pitch", "yaw"))),
    ("error", tuple(f"e_{a}" for a in ("x", "y", "z", "roll", "pitch", "yaw"))),
)
_STEP_SCALARS = ("stage_cost", "cumulative_cost", "stage_tracking", "stage_effort")


class Results:
    """What ``run`` returns.

    - ``table``: table.csv's columns by name (``header`` in file order): labels typed as
      their values (``label_header``: int64, float64, bool or str arrays, see
      ``label_value``), ``trials`` as int64, every statistic as float64, NaN where
      table.csv has an empty cell. The same doubles as ``uampc run`` writes. The paired
      columns' names depend on the controller set (``ratio`` with one compared controller,
      ``ratio_c`` with several: docs/outputs.md); ``paired`` has names that do not.
    - ``paired``: one row per grid point and compared controller (every controller but the
      baseline): the labels, ``controller``, ``baseline``, ``trials`` and the comparison's
      columns under stable names: ``ratio``, ``diff``, ``diff_sd``, ..., ``win_fraction``
      (``PAIRED_COLUMNS`` lists them).
    - ``trials``: trials.csv's columns (``trial_header``), one row per trial, when trial
      rows were kept (``run(..., trial_rows=True)`` or the file's ``output.trials: true``);
      else None. ``paired_trials``: per trial and compared controller, ``diff`` (baseline -
      controller), keyed by point, the labels, trial, controller and baseline.
    - ``steps``: with per-step arrays kept (``per_step=True`` or the file's
      ``output.per_step: true``), ``steps[point, trial]`` is a dict with ``"human"``
      (h(0..T) in metres, shape (T + 1, 3)) and, per controller, a dict of arrays, row i
      being step t = i + 1 (the per-step files' rows): ``t`` (T,) = 1..T, ``pose`` s(t),
      ``nominal`` r(t), ``reference`` r(t) + D h(t), ``error`` e(t) (T, 6; m and rad),
      ``u`` u(t-1) (T, 9; m/s, rad/s: the input decided at the observation of step t - 1),
      ``stage_cost``, ``cumulative_cost``, ``stage_tracking``, ``stage_effort`` (T,) and
      ``diagnostics`` (name -> (T,)). So ``steps[...]["nominal"] == obs.nominal[1:]`` and
      row i's ``u`` is what ``plan`` returned for ``obs.t == i``.
    - ``controllers``, ``baseline``, ``measures`` (the plants' per-trial measures),
      ``threads`` (worker threads used).
    - ``to_pandas(which)``: any of these as a DataFrame.
    """

    def __init__(self, raw):
        self.header = list(raw["header"])
        self.trial_header = list(raw["trial_header"])
        self.controllers = list(raw["controllers"])
        self.baseline = raw["baseline"]
        self.measures = list(raw.get("measures", []))
        self.threads = raw["threads"]
        self.label_header = self.header[:self.header.index("trials")]
        self.table = self._columns(raw["table"])
        self.trials = None if raw["trials"] is None else self._columns(raw["trials"])
        self.steps = raw["steps"]
        n = len(self.table["trials"])
        self.paired = _long(self.table, self.label_header + ["trials"], self.controllers, self.baseline,
                            paired_names(self.controllers, self.baseline, self.measures), n)
        if self.trials is None:
            self.paired_trials = None
        else:
            self.paired_trials = _long(self.trials, ["point"] + self.label_header + ["trial"], self.controllers,
                                       self.baseline, paired_names(self.controllers, self.baseline, self.measures,
                                                                   trials=True), len(self.trials["trial"]))

    def _columns(self, cols):
        return {k: (label_column(v) if k in self.label_header else v) for k, v in cols.items()}

    def steps_columns(self) -> dict:
        """The per-step arrays in long format, one row per grid point, trial, controller and
        step: ``point``, the labels, ``trial``, ``controller``, ``t`` (1..T), the per-step
        files' columns (x..yaw, nominal_*, ref_*, e_*, u1..u9, stage_cost, cumulative_cost,
        stage_tracking, stage_effort), ``hx``, ``hy``, ``hz`` (h(t), m), then every declared
        diagnostic (NaN in the rows of a controller that does not declare it)."""
        if not self.steps:
            raise ValueError("no per-step arrays were kept: run(..., per_step=True) keeps them")
        parts = []
        diagnostics = []
        for key in sorted(self.steps):
            trial = self.steps[key]
            for c in self.controllers:
                for d in trial[c]["diagnostics"]:
                    if d not in diagnostics:
                        diagnostics.append(d)
        for (point, trial_index), trial in sorted(self.steps.items()):
            human = trial["human"]
            for c in self.controllers:
                s = trial[c]
                n = len(s["t"])
                cols = {"point": np.full(n, point, dtype=np.int64)}
                for label in self.label_header:
                    cols[label] = np.repeat(self.table[label][point:point + 1], n)
                cols["trial"] = np.full(n, trial_index, dtype=np.int64)
                cols["controller"] = np.full(n, c, dtype=object)
                cols["t"] = s["t"]
                for group, names in _STEP_GROUPS:
                    for j, name in enumerate(names):
                        cols[name] = s[group][:, j]
                for j in range(s["u"].shape[1]):
                    cols[f"u{j + 1}"] = s["u"][:, j]
                for name in _STEP_SCALARS:
                    cols[name] = s[name]
                for j, name in enumerate(("hx", "hy", "hz")):
                    cols[name] = human[s["t"], j]
                for d in diagnostics:
                    cols[d] = s["diagnostics"].get(d, np.full(n, np.nan))
                parts.append(cols)
        out = {}
        for k in parts[0]:
            out[k] = np.concatenate([p[k] for p in parts])
        out["controller"] = out["controller"].astype(str)
        return out

    def to_pandas(self, which="table"):
        """A pandas DataFrame of ``which``: ``"table"`` (table.csv's columns), ``"paired"``
        (``paired``), ``"trials"`` (trials.csv's), ``"paired_trials"`` or ``"steps"`` (the
        per-step arrays in long format, ``steps_columns``). Labels keep their types."""
        choices = ("table", "paired", "trials", "paired_trials", "steps")
        if which not in choices:
            raise ValueError(f"which must be one of {', '.join(map(repr, choices))}, got {which!r}")
        if which in ("trials", "paired_trials") and self.trials is None:
            raise ValueError("the trial rows were not kept: run(..., trial_rows=True) keeps them")
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("Results.to_pandas needs pandas (apt-get install python3-pandas)") from e
        if which == "table":
            cols, order = self.table, self.header
        elif which == "trials":
            cols, order = self.trials, self.trial_header
        elif which == "paired":
            cols = self.paired
            order = list(cols)
        elif which == "paired_trials":
            cols = self.paired_trials
            order = list(cols)
        else:
            cols = self.steps_columns()
            order = list(cols)
        return pd.DataFrame({k: cols[k] for k in order}, columns=order)

    def __repr__(self):
        n = len(self.table["trials"])
        return f"<uampc.Results: {n} rows, {len(self.header)} columns, controllers {', '.join(self.controllers)}>"


def paired_columns(measures=()):
    """The stable names of ``Results.paired``'s comparison columns (after the labels,
    controller, baseline and trials), for a run whose plants declare ``measures``."""
    names = paired_names(["c", "b"], "b", list(measures))["c"]
    return [stable for stable, _ in names]
