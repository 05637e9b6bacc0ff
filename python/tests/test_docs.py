"""Every code block of docs/python.md runs: the python blocks in order as one session
started in the source tree (as a notebook runs its cells), the sh blocks in a shell whose
build/ is this build tree."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import uampc

FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.M | re.S)


def blocks(text):
    """(language, code, line) of each fenced block."""
    return [(m.group(1), m.group(2), text.count("\n", 0, m.start()) + 1) for m in FENCE.finditer(text)]


def test_the_fences_are_found():
    found = blocks("a\n```python\nx = 1\n```\nb\n```sh\necho\n```\n")
    assert found == [("python", "x = 1\n", 2), ("sh", "echo\n", 6)]


def test_every_python_block_of_python_md_runs_in_order(source, monkeypatch):
    pytest.importorskip("pandas")
    pytest.importorskip("matplotlib")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(source)
    doc = source / "docs" / "python.md"
    code = [(c, line) for lang, c, line in blocks(doc.read_text()) if lang == "python"]
    assert len(code) >= 8
    session = {"__name__": "__docs__"}
    for text, line in code:
        try:
            exec(compile(text, f"{doc}:{line}", "exec"), session)
        except Exception as e:
            pytest.fail(f"docs/python.md, the block at line {line}: {type(e).__name__}: {e}")
    import matplotlib.pyplot as plt
    plt.close("all")


def test_every_sh_block_of_python_md_runs(source, tmp_path):
    doc = source / "docs" / "python.md"
    code = [(c, line) for lang, c, line in blocks(doc.read_text()) if lang == "sh"]
    assert code
    # build/python of the blocks: the package this test imports.
    (tmp_path / "build").mkdir()
    (tmp_path / "build" / "python").symlink_to(Path(uampc.__file__).resolve().parents[1])
    for text, line in code:
        p = subprocess.run(["bash", "-euc", text], cwd=tmp_path, capture_output=True, text=True,
                           env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
        assert p.returncode == 0, f"docs/python.md, the block at line {line}: {p.stderr}"
    assert p.stdout.strip() == uampc.__version__
