"""The layout tables name every subpackage: the README's and the package docstring's.

A new subpackage (or a removed one) must show in both tables; the check is exact (sets of
names), no tolerance.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import drillvib

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "drillvib"


def _layers() -> set[str]:
    """The subpackages (``name/``) and public top-level modules (``name.py``) of src/drillvib."""
    packages = {p.parent.name + "/" for p in SRC.glob("*/__init__.py")}
    modules = {p.name for p in SRC.glob("*.py") if not p.name.startswith("_")}
    return packages | modules


def test_the_readme_layout_table_lists_every_subpackage():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Layout", 1)[1].split("\n## ", 1)[0]
    rows = set(re.findall(r"^\| `([\w.]+/?)` \|", section, flags=re.M))
    assert rows == _layers(), f"README.md ## Layout: missing {_layers() - rows}, not in src/drillvib {rows - _layers()}"


def test_the_package_docstring_table_lists_every_subpackage():
    rows = set(re.findall(r"^(\w+)\s{2,}\S", drillvib.__doc__, flags=re.M)) - {"subpackage"}
    want = {name.rstrip("/").removesuffix(".py") for name in _layers()}
    assert rows == want, f"drillvib/__init__.py's table: missing {want - rows}, not in src/drillvib {rows - want}"
