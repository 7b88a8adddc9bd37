"""The public examples run: every ``>>>`` example in the package's docstrings, and the README's Python.

The docstring examples are found by reading the source (a module without one
is not imported) and run with :mod:`doctest`, one test per module; the
README's ``python`` blocks run in a temporary folder, in order, as a user
would paste them.
"""

from __future__ import annotations

import doctest
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "drillvib"


def _modules_with_examples() -> list[str]:
    out = []
    for path in sorted(SRC.rglob("*.py")):
        if ">>>" in path.read_text(encoding="utf-8"):
            parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
            out.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return out


MODULES = _modules_with_examples()


def test_some_examples_are_found():
    assert MODULES  # the search works (sweep.define has one since issue 5)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    runner = doctest.DocTestRunner(optionflags=flags)
    report: list[str] = []
    tests = [t for t in doctest.DocTestFinder().find(module, name) if t.examples]
    for t in tests:
        runner.run(t, out=report.append)
    assert tests, f"{name}: '>>>' in the source but no docstring example found"
    assert runner.failures == 0, "".join(report)


def test_readme_python_runs(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(encoding="utf-8"), flags=re.S)
    assert blocks
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    try:
        for code in blocks:
            exec(compile(code, "README.md", "exec"), scope)
    finally:
        plt.close("all")
