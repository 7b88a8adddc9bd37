"""Numba's on-disk cache of the compiled kernels, keyed by the hash of their sources.

Why: Numba (``cache=True``) keys a cached function by its own file's modification time and
size only.  A compiled function that calls one from another file (``integrate/steps.py``
calls ``model/kernels.py``'s ``rhs_into``), or reads a constant imported from one
(``model/record.py``'s flags), keeps the old machine code after that other file is edited.

:func:`configure`, run when this module is imported (``drillvib/__init__.py`` imports it
first, before any compiled function is decorated), points Numba's cache directory (``numba.config.CACHE_DIR``, the
``NUMBA_CACHE_DIR`` that Numba's ``UserProvidedCacheLocator`` reads when a function with
``cache=True`` is decorated) at a folder named by :func:`source_key`: the hash of every file
of the package that holds compiled code (imports Numba) or that such a file imports from
the package, directly or through others.  Any edit of those files gives a new folder, so
the cache cannot go stale, and unchanged sources find the cache of the last process.

Where: ``drillvib/__pycache__/kernels-<key>`` beside the sources if that is writable (a
development checkout, an ordinary install); otherwise, as for an installed release in a
read-only site-packages, ``$XDG_CACHE_HOME/drillvib/kernels-<key>`` (default
``~/.cache``).  A ``NUMBA_CACHE_DIR`` set by the user is left as it is.  Inside the folder,
Numba keeps one subfolder per source file (named by the file's path), so several copies of
the package can share a user cache.  ``make clean-kernels`` deletes these folders (old keys
are never read again; nothing else needs them).
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
import tempfile
from pathlib import Path

__all__ = ["configure", "closure", "kernel_sources", "source_key", "cache_dir"]

#: the package's root folder (src/drillvib, or site-packages/drillvib)
PACKAGE = Path(__file__).resolve().parents[1]

#: set in the environment beside NUMBA_CACHE_DIR when :func:`configure` chose it, so that a
#: child process (a sweep's worker) knows the value is not the user's and chooses again
MARK = "DRILLVIB_KERNEL_CACHE"

_USES_NUMBA = re.compile(r"^[ \t]*(?:import numba|from numba[\s.])", re.M)
_IMPORT = re.compile(
    r"^[ \t]*(?:from\s+(drillvib(?:\.\w+)*)\s+import\s+([\w\s,()]+)|import\s+(drillvib(?:\.\w+)*))", re.M
)


def _modules(root: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package at ``root``."""
    out = {}
    for path in root.rglob("*.py"):
        parts = path.relative_to(root).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(("drillvib", *parts))] = path
    return out


def closure(root: str | os.PathLike, start: list[Path]) -> list[Path]:
    """The files of the package at ``root`` that the files ``start`` import, directly or through
    others, with ``start`` itself where it lies in the package; sorted.

    Imports are read as text with regular expressions (``from drillvib.x import y``, ``import
    drillvib.x``, also inside functions; ``y`` a module counts too, and the ``__init__`` of each
    subpackage on the way; the top ``drillvib/__init__.py``, which every import runs, does not).
    ``start`` may lie outside the package (a benchmark script).
    """
    modules = _modules(Path(root))
    text = {path: path.read_text(encoding="utf-8") for path in modules.values()}
    inside = set(text)
    todo = list(start)
    seen: set[Path] = set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        if path not in text:
            text[path] = path.read_text(encoding="utf-8")
        for m in _IMPORT.finditer(text[path]):
            module = m.group(1) or m.group(3)
            names = re.findall(r"\w+", m.group(2) or "")
            for dotted in [module, *(f"{module}.{n}" for n in names)]:
                parts = dotted.split(".")
                for i in range(2, len(parts) + 1):  # the packages on the way, then the module
                    found = modules.get(".".join(parts[:i]))
                    if found is not None and found not in seen:
                        todo.append(found)
    return sorted(seen & inside)


def kernel_sources(root: str | os.PathLike = PACKAGE) -> list[Path]:
    """The files of the package at ``root`` that compiled code depends on, sorted: every file that
    imports Numba and its :func:`closure`.  Read as text (about 15 ms for the whole package), not
    imported: it runs before anything compiles.
    """
    root = Path(root)
    numba_files = []
    for path in _modules(root).values():
        t = path.read_text(encoding="utf-8")
        if "numba" in t and _USES_NUMBA.search(t):
            numba_files.append(path)
    return closure(root, numba_files)


def source_key(root: str | os.PathLike = PACKAGE) -> str:
    """16 hex digits of the SHA-256 of :func:`kernel_sources` (their paths relative to ``root``
    and their bytes) and of the Python and Numba versions: the name of the cache folder."""
    root = Path(root)
    h = hashlib.sha256()
    h.update(sys.version.encode())
    try:
        from importlib.metadata import version

        h.update(version("numba").encode())
    except Exception:  # no metadata (a vendored Numba): the versions are in Numba's index anyway
        pass
    for path in kernel_sources(root):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    """Whether ``folder`` exists or can be made, and a file can be created in it (as Numba checks)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
        return True
    except OSError:
        return False


def _user_cache() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "drillvib"


def cache_dir(root: str | os.PathLike = PACKAGE, *, key: str | None = None) -> Path | None:
    """The folder of the compiled kernels of the sources at ``root`` (module docstring), made if
    needed; None if neither beside the sources nor in the user cache can a file be written."""
    name = f"kernels-{key or source_key(root)}"
    for folder in (Path(root) / "__pycache__" / name, _user_cache() / name):
        if _writable(folder):
            return folder
    return None


def configure() -> str | None:
    """Point Numba's cache at :func:`cache_dir` unless the user set ``NUMBA_CACHE_DIR``; returns the
    folder in use (None: Numba's own choice).  Call before any ``cache=True`` function is decorated."""
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env and os.environ.get(MARK) != env:
        return env  # the user's
    folder = cache_dir()
    if folder is None:
        return None
    os.environ["NUMBA_CACHE_DIR"] = os.environ[MARK] = str(folder)
    config = sys.modules.get("numba.core.config")
    if config is not None:  # Numba already imported: it read the environment then
        config.CACHE_DIR = str(folder)
    return str(folder)


configure()
