"""The optional extras: the symbolic verification needs SymPy (extra ``verify``) and nothing else does."""

from __future__ import annotations

import ast
import importlib
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "drillvib"


def test_verification_without_sympy_is_one_clear_import_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "sympy", None)  # as if SymPy were not installed
    for name in [m for m in sys.modules if m.startswith("drillvib.verification.")]:
        monkeypatch.delitem(sys.modules, name)  # a fresh import, as in a process without SymPy
    importlib.import_module("drillvib.verification")  # the package itself needs nothing optional
    with pytest.raises(ImportError) as info:
        importlib.import_module("drillvib.verification.derivation")
    msg = str(info.value)
    assert "pip install drillvib[verify]" in msg and "\n" not in msg


def test_only_verification_imports_sympy():
    bad = []
    for path in SRC.rglob("*.py"):
        if "verification" in path.relative_to(SRC).parts:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            bad += [f"{path.relative_to(SRC)}: {n}" for n in names if n.split(".")[0] == "sympy"]
    assert not bad, "\n".join(bad)
