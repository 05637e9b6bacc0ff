"""Fixtures of the uampc Python tests: the CLI of the same build tree and the source tree.

CTest runs these with PYTHONPATH at BUILD/python, UAMPC_BINARY and UAMPC_SOURCE_DIR set
(python/CMakeLists.txt)."""

import csv
import os
import struct
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("UAMPC_SOURCE_DIR", Path(__file__).resolve().parents[2]))


@pytest.fixture(scope="module")
def source():
    return SOURCE


@pytest.fixture(scope="module")
def cli():
    binary = os.environ.get("UAMPC_BINARY")
    if not binary:
        pytest.fail("UAMPC_BINARY is not set: run these tests through ctest (python.pytest)")

    def call(*args, check=True):
        p = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            pytest.fail(f"uampc {' '.join(map(str, args))} failed ({p.returncode}): {p.stderr}")
        return p

    return call


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def bits(x):
    return struct.pack("<d", float(x))


def assert_columns_equal(header, rows, columns, names):
    """Every cell of a CSV written by the CLI equals the column value bit for bit: labels as
    text, numbers parsed with float() (the CLI writes the shortest round-trip text), an
    empty cell where the value is NaN."""
    assert list(names) == header
    for j, name in enumerate(header):
        col = columns[name]
        assert len(col) == len(rows), name
        for i, row in enumerate(rows):
            cell, value = row[j], col[i]
            if isinstance(value, str) or getattr(col, "dtype", None) is not None and col.dtype.kind == "U":
                assert cell == str(value), (name, i)
            elif cell == "":
                assert value != value or abs(value) == float("inf"), (name, i, value)
            else:
                assert bits(float(cell)) == bits(value), (name, i, cell, repr(value))


def failing_at(step, result):
    """A controller factory whose plan returns zeros, then `result` (or raises it) at step `step`."""
    import numpy as np

    def factory(ctx):
        def plan(obs):
            if obs.t == step:
                if isinstance(result, Exception):
                    raise result
                return result
            return np.zeros(9)
        return plan
    return factory
