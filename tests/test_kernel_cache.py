"""Numba's cache keyed by the hash of the kernels' sources (:mod:`drillvib.model.kernel_cache`).

The cache must not go stale when a callee in another file changes.  The tiny packages here are
named ``drillvib`` (the key follows ``drillvib`` imports) and built in a temporary folder with a
copy of the real ``kernel_cache.py``.  Every check is exact (a set of files, equal or different
keys, a printed number): nothing here has a tolerance.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import drillvib
from drillvib.model import kernel_cache

pytestmark = pytest.mark.unit

REAL = Path(kernel_cache.__file__)


def _package(root: Path, files: dict[str, str]) -> Path:
    """A package ``root/drillvib`` holding ``files`` and a copy of kernel_cache.py in model/."""
    pkg = root / "drillvib"
    for name, text in {"__init__.py": "", "model/__init__.py": "", **files}.items():
        (pkg / name).parent.mkdir(parents=True, exist_ok=True)
        (pkg / name).write_text(textwrap.dedent(text))
    (pkg / "model" / "kernel_cache.py").write_text(REAL.read_text())
    return pkg


TINY = {
    "__init__.py": "from drillvib.model import kernel_cache as _kc  # noqa\n",
    "caller.py": """
        import numba
        from drillvib.callee import scale, GAIN

        @numba.njit(cache=True)
        def twice_scaled(x):
            return 2.0 * scale(x) + GAIN
        """,
    "callee.py": """
        import numba

        GAIN = 0.0

        @numba.njit(cache=True)
        def scale(x):
            return 10.0 * x
        """,
    "plotting.py": "import drillvib.caller\n\nTITLE = 'not compiled code'\n",
}


def test_the_key_follows_a_callee_in_another_file_and_nothing_else(tmp_path):
    pkg = _package(tmp_path, TINY)
    files = {p.relative_to(pkg).as_posix() for p in kernel_cache.kernel_sources(pkg)}
    # the files that import numba and what they import (the top __init__, imported by everything,
    # is not: no compiled code reads it); plotting.py imports compiled code but is not imported by it
    assert files == {"caller.py", "callee.py"}
    key = kernel_cache.source_key(pkg)
    (pkg / "plotting.py").write_text("TITLE = 'edited'\n")
    assert kernel_cache.source_key(pkg) == key
    callee = pkg / "callee.py"
    callee.write_text(callee.read_text().replace("GAIN = 0.0", "GAIN = 1.0"))  # a constant the caller reads
    assert kernel_cache.source_key(pkg) != key
    assert len(kernel_cache.source_key(pkg)) == 16


def test_the_real_kernels_and_what_they_call_are_hashed():
    files = {p.relative_to(kernel_cache.PACKAGE).as_posix() for p in kernel_cache.kernel_sources()}
    # a caller and its callee in another file; constants read by compiled code; the force laws
    for f in ("integrate/steps.py", "model/kernels.py", "model/record.py", "physics/forces.py", "model/borrow.py"):
        assert f in files, f
    for f in ("cli/main.py", "plotting/run.py", "paper/report.py"):  # above the compiled code: not hashed
        assert f not in files, f


def test_the_cache_folder_falls_back_to_the_user_cache_when_the_sources_are_read_only(tmp_path, monkeypatch):
    pkg = _package(tmp_path / "site", TINY)
    key = kernel_cache.source_key(pkg)
    assert kernel_cache.cache_dir(pkg) == pkg / "__pycache__" / f"kernels-{key}"
    other = _package(tmp_path / "readonly", TINY)
    (other / "__pycache__").write_text("a file where the folder would go: nothing can be made here, even as root")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "user"))
    assert kernel_cache.cache_dir(other) == tmp_path / "user" / "drillvib" / f"kernels-{key}"
    monkeypatch.setenv("XDG_CACHE_HOME", str(other / "__pycache__"))  # nothing writable at all
    assert kernel_cache.cache_dir(other) is None


def _run(pkg: Path, code: str, **env) -> str:
    environ = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", kernel_cache.MARK)}
    environ.update(PYTHONPATH=str(pkg.parent), **env)
    r = subprocess.run([sys.executable, "-c", code], env=environ, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


def test_drillvib_points_numba_at_the_keyed_folder_unless_the_user_chose_one(tmp_path):
    code = "import drillvib, numba; print(numba.config.CACHE_DIR)"
    src = Path(drillvib.__file__).parent
    assert _run(src, code) == str(kernel_cache.cache_dir())
    assert _run(src, code, NUMBA_CACHE_DIR=str(tmp_path)) == str(tmp_path)
    # a child of a process that chose the folder chooses again (the value is marked as not the user's)
    assert _run(src, code, NUMBA_CACHE_DIR=str(tmp_path), **{kernel_cache.MARK: str(tmp_path)}) == str(
        kernel_cache.cache_dir()
    )


def test_an_edited_callee_is_recompiled_in_the_next_process(tmp_path):
    """End to end with Numba: the caller's cached machine code inlines the callee; after an edit of
    the callee's file alone, the keyed cache gives the new answer, Numba's own keying the old one."""
    code = "import drillvib.caller as c; print(c.twice_scaled(1.0))"
    keyed = _package(tmp_path / "keyed", TINY)
    plain = _package(tmp_path / "plain", TINY)
    fixed = {"NUMBA_CACHE_DIR": str(tmp_path / "numba-own-keying")}  # a folder of the user's: no source key
    assert _run(keyed, code) == "20.0"
    assert _run(plain, code, **fixed) == "20.0"
    for pkg in (keyed, plain):
        callee = pkg / "callee.py"
        callee.write_text(callee.read_text().replace("10.0 * x", "100.0 * x"))
    assert _run(keyed, code) == "200.0"
    assert _run(plain, code, **fixed) == "20.0", "Numba now notices edits of callees: kernel_cache may be unneeded"
