"""The identity of a case: its key, the package version and the source fingerprint.

The **case key** is the first 24 hex digits of SHA-256 of the case's full config
TOML and the package version, so the same command resumes (finished cases are
skipped) and a changed config or version gives other keys.  The source
fingerprint is provenance only: same version, edited code (a warning, not a
new key; docs/sweeps.md, "Resume semantics").
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from drillvib._version import __version__

#: the drillvib package folder, whose source files the fingerprint covers
PACKAGE_ROOT = Path(__file__).resolve().parents[1]


def package_version() -> str:
    """The drillvib version that case keys are made with (one place, so tests can patch it)."""
    return __version__


@functools.cache
def source_fingerprint() -> str:
    """SHA-256 of the package's source files and presets, 16 hex digits."""
    root = PACKAGE_ROOT
    h = hashlib.sha256()
    for p in sorted([*root.rglob("*.py"), *root.rglob("presets/*.toml")]):
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes())
    return h.hexdigest()[:16]


def case_key(toml: str, version: str, *, start=None, measure: str | None = None) -> str:
    """Identity of a case: SHA-256 of its full config TOML and the package version (24 hex digits),
    and, where the case has them, its explicit start state (every float exactly, as hex) and its
    measure (the JSON text of what it records; :mod:`drillvib.sweep.case`)."""
    text = f"drillvib {version}\n{toml}"
    if start is not None:
        text += "\nstart = [" + ", ".join(float(v).hex() for v in start) + "]"
    if measure is not None:
        text += f"\nmeasure = {measure}"
    return hashlib.sha256(text.encode()).hexdigest()[:24]
