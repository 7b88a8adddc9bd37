"""The sweep folder: manifest, case files, the JSON-lines index, resume, the lock.

Storage, one folder per sweep (docs/sweeps.md)::

    SWEEP_DIR/
      sweep.json      manifest: format, package version, base config, axes, case keys (written once)
      base.toml       the base config (for people; sweep.json is the reference)
      index.jsonl     one JSON line per case that ended (its metrics), appended and fsync'd by the driver
      cases/KEY.nc    the result of each finished case that keeps its dataset (its full config
                      TOML and the version in attrs); none for a case that keeps its metrics only
      summary.nc      the summary Dataset over the axes (rewritten at the end of each run)
      sweep.lock      flock: one run at a time on a folder

A changed config or version gives other case keys: the folder's manifest then
refuses to mix them (:class:`~drillvib.sweep.errors.SweepChanged`, naming what
changed) unless ``if_changed="new"`` asks for a new folder.

Why JSON lines and not SQLite: one writer (the driver) appends one line per case;
a line is self-contained, human-readable (``grep``, ``jq``) and safe on network
file systems where SQLite's locking is not; the one failure mode of an append, a
torn last line after SIGKILL, is repaired on open (cut back to the last newline).
And the index is not the only truth: a case is finished when its netCDF file,
written atomically (temporary file + ``os.replace``), exists and its attrs hash
to its key.  A file without an index line (killed between the two writes) is
recovered from the file; an index line whose file is missing or damaged is run
again.  Nothing is lost, nothing is counted twice.

A case that keeps its metrics only (``keep="metrics"``: no file) is done when
its index line says so (``"kept": "metrics"``): the line, appended and fsync'd
in one write, is then its one truth; a torn line is cut and the case run again.
Such a case counts as done for a later run that asks metrics only of it; a run
that asks its dataset runs it again and writes the file (the last line wins).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import xarray as xr

import drillvib.sweep.provenance as provenance
from drillvib.config.schema import ConfigError
from drillvib.config.toml import describe, loads
from drillvib.results.dataset import read_netcdf
from drillvib.sweep.axes import FORMAT, Case, Sweep
from drillvib.sweep.case import metrics, outcome_of
from drillvib.sweep.errors import SweepChanged, SweepError

MANIFEST, BASE, INDEX, CASES, SUMMARY, LOCK = (
    "sweep.json",
    "base.toml",
    "index.jsonl",
    "cases",
    "summary.nc",
    "sweep.lock",
)
#: outcomes of a case that ended with a result (solver status 0 or not); a file if it keeps its dataset
DONE_WITH_FILE = ("finished", "failed")


def case_file(folder: Path, key: str) -> Path:
    """Where the result of case ``key`` lives."""
    return folder / CASES / f"{key}.nc"


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file, fsync it and rename it over ``path``."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def json_safe(x: Any) -> Any:
    """NaN and infinities as null (strict JSON)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    return x


class Index:
    """The append-only JSON-lines index; the last line of a key wins."""

    def __init__(self, path: Path):
        self.path = path
        self.skipped_lines = 0

    def load(self) -> dict[str, dict[str, Any]]:
        """Records by key, after cutting a torn last line (a write that SIGKILL interrupted)."""
        if not self.path.exists():
            return {}
        raw = self.path.read_bytes()
        end = raw.rfind(b"\n") + 1
        if end != len(raw):
            with open(self.path, "r+b") as f:
                f.truncate(end)
                f.flush()
                os.fsync(f.fileno())
            raw = raw[:end]
        out: dict[str, dict[str, Any]] = {}
        for line in raw.splitlines():
            try:
                rec = json.loads(line)
                out[rec["key"]] = rec
            except (ValueError, KeyError, TypeError):  # damaged in the middle: the files decide
                self.skipped_lines += 1
        return out

    def append(self, rec: dict[str, Any]) -> None:
        data = (json.dumps(json_safe(rec), separators=(",", ":"), allow_nan=False) + "\n").encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, data)
            os.fsync(fd)
        finally:
            os.close(fd)


def _file_key(path: Path) -> str | None:
    """The case key a result file's own attrs hash to; None if it cannot be read."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            toml, version = f.attrs["config_toml"], f.attrs["drillvib_version"]
    except Exception:  # missing, torn or foreign: not a finished case
        return None
    toml = toml.decode() if isinstance(toml, bytes) else str(toml)
    version = version.decode() if isinstance(version, bytes) else str(version)
    return provenance.case_key(toml, version)


def _diff_manifest(old: Mapping[str, Any], new: Mapping[str, Any]) -> str:
    """What changed between two manifests, in one line."""
    parts = []
    if old.get("drillvib_version") != new["drillvib_version"]:
        parts.append(f"package version {old.get('drillvib_version')} -> {new['drillvib_version']}")
    old_axes = {a["path"]: a for a in old.get("axes", [])}
    new_axes = {a["path"]: a for a in new["axes"]}
    if list(old_axes) != list(new_axes):
        parts.append(f"axes {list(old_axes)} -> {list(new_axes)}")
    for p in new_axes:
        if p in old_axes and old_axes[p]["coords"] != new_axes[p]["coords"]:
            o, n = old_axes[p]["coords"], new_axes[p]["coords"]
            parts.append(f"axis {p}: {len(o)} values {o[0]!r}..{o[-1]!r} -> {len(n)} values {n[0]!r}..{n[-1]!r}")
    try:
        before = {p.path: p.value for p in describe(loads(old.get("base_config_toml", "")))}
    except ConfigError:
        before = {}
    after = {p.path: p.value for p in describe(loads(new["base_config_toml"]))}
    changed = [
        f"{k}: {before.get(k, '(absent)')!r} -> {v!r}"
        for k, v in after.items()
        if k not in new_axes and before.get(k, object()) != v
    ]
    changed += [f"{k}: removed" for k in before if k not in after]
    if changed:
        more = f" (and {len(changed) - 3} more)" if len(changed) > 3 else ""
        parts.append("config " + "; ".join(changed[:3]) + more)
    return "; ".join(parts) or "the case keys differ"


@contextlib.contextmanager
def locked(folder: Path) -> Iterator[None]:
    """One run at a time on a folder (flock; the kernel drops it when the process dies, SIGKILL too)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    f = open(folder / LOCK, "a+")
    try:
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            who = f.read().strip() or "?"
            raise SweepError(f"{folder}: another drillvib sweep is running on this folder (pid {who})") from None
        f.seek(0)
        f.truncate()
        f.write(str(os.getpid()))
        f.flush()
        yield
    finally:
        f.close()


def _is_fresh(folder: Path) -> bool:
    """Absent, empty, or holding only what a start killed before its manifest leaves."""
    if not folder.exists():
        return True
    if not folder.is_dir() or (folder / MANIFEST).exists():
        return False
    for p in folder.iterdir():
        if p.name == CASES and p.is_dir() and not any(p.iterdir()):
            continue
        if p.name not in (LOCK, BASE) and not p.name.endswith(".tmp"):
            return False
    return True


def resolve_folder(folder: Path, sweep: Sweep, if_changed: str) -> tuple[Path, dict[str, Any] | None]:
    """The folder to use and its existing manifest (None: a new sweep)."""
    if if_changed not in ("error", "new"):
        raise SweepError(f"if_changed = {if_changed!r}: must be 'error' or 'new'")
    new = sweep.manifest()
    candidates = [folder] + (
        [folder.with_name(f"{folder.name}.{i}") for i in range(2, 1000)] if if_changed == "new" else []
    )
    first_problem = None
    for cand in candidates:
        man = cand / MANIFEST
        if _is_fresh(cand):
            return cand, None
        if not cand.is_dir():
            problem = SweepError(f"{cand}: exists and is not a folder")
        elif not man.exists():
            problem = SweepError(f"{cand}: exists, is not empty and is not a drillvib sweep folder (no {MANIFEST})")
        else:
            try:
                old = json.loads(man.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise SweepError(f"{man}: unreadable manifest ({exc})") from None
            if old.get("format") != FORMAT:
                problem = SweepError(f"{man}: not a drillvib sweep manifest")
            elif old.get("cases") == new["cases"] and old.get("drillvib_version") == new["drillvib_version"]:
                return cand, old
            else:
                problem = SweepChanged(
                    f"{cand} holds another sweep: {_diff_manifest(old, new)}; "
                    "finished cases are not mixed with new ones: use another output folder "
                    "(or if_changed='new' / --if-changed new)"
                )
        first_problem = first_problem or problem
        if if_changed == "error" or not isinstance(problem, SweepChanged):
            raise problem
    raise first_problem or SweepError(f"{folder}: no free sibling folder")


def create(folder: Path, sweep: Sweep) -> dict[str, Any]:
    """Start a new sweep folder: ``cases/``, ``base.toml`` and the manifest (written last)."""
    (folder / CASES).mkdir(parents=True, exist_ok=True)
    man = sweep.manifest()
    man["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    man["source_fingerprint"] = provenance.source_fingerprint()
    write_atomic(folder / BASE, man["base_config_toml"])
    write_atomic(folder / MANIFEST, json.dumps(man, indent=1) + "\n")
    return man


def load_manifest(folder: Path) -> dict[str, Any]:
    """The manifest of a sweep folder; :class:`SweepError` if it is not one."""
    try:
        man = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{folder}: not a drillvib sweep folder (no {MANIFEST})") from None
    if man.get("format") != FORMAT:
        raise SweepError(f"{folder / MANIFEST}: not a drillvib sweep manifest")
    return man


def _record_from_dataset(case: Case, ds: xr.Dataset, outcome: str) -> dict[str, Any]:
    return {
        "key": case.key,
        "index": list(case.index),
        "coords": case.coords,
        "outcome": outcome,
        "status": int(ds.attrs.get("status", 0)),
        "message": str(ds.attrs.get("message", "")),
        "file": f"{CASES}/{case.key}.nc",
        "kept": "dataset",
        "metrics": metrics(ds),
        "drillvib_version": str(ds.attrs.get("drillvib_version", "")),
        "source": None,  # unknown: the code that wrote it is not in the file
        "wall_time_s": float(ds.attrs.get("wall_time_s", math.nan)),  # the integration's, not the case's
    }


def has_dataset(rec: Mapping[str, Any]) -> bool:
    """Whether an index record's case has a result file (it ended with a result and kept its dataset)."""
    return rec.get("outcome") in DONE_WITH_FILE and rec.get("kept", "dataset") == "dataset"


def reconcile(
    folder: Path,
    sweep: Sweep,
    index: Index,
    retry_errors: bool,
    keeps: Callable[[Case], str] = lambda case: "dataset",
) -> dict[str, dict[str, Any]]:
    """Records of the cases that are done; recovers files that have no index line yet.

    ``keeps(case)`` is what this run asks a case to keep: a case whose record
    kept metrics only is done unless its dataset is asked now.
    """
    cases_dir = folder / CASES
    cases_dir.mkdir(exist_ok=True)
    for tmp in cases_dir.glob("*.tmp"):  # an atomic write that SIGKILL stopped before its rename
        tmp.unlink(missing_ok=True)
    records = index.load()
    done: dict[str, dict[str, Any]] = {}
    for case in sweep.cases:
        rec = records.get(case.key)
        path = case_file(folder, case.key)
        has_file = path.exists() and _file_key(path) == case.key
        if path.exists() and not has_file:  # damaged: keep it aside, run the case again
            os.replace(path, path.with_name(path.name + ".damaged"))
        if rec is not None and rec.get("outcome") in DONE_WITH_FILE and has_file:
            done[case.key] = rec
        elif rec is not None and rec.get("kept") == "metrics" and rec.get("outcome") in DONE_WITH_FILE:
            if keeps(case) == "metrics":
                done[case.key] = rec
        elif rec is not None and rec.get("outcome") == "error" and not retry_errors:
            done[case.key] = rec
        elif has_file:  # killed between the file and its index line
            ds = read_netcdf(path)
            rec = _record_from_dataset(case, ds, outcome_of(int(ds.attrs.get("status", 0))))
            rec["recovered"] = True
            index.append(rec)
            done[case.key] = rec
    return done
