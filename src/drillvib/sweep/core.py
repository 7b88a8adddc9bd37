"""Sweeps and operating maps: many independent runs over a grid of config fields.

A sweep is a base :class:`~drillvib.params.Config` and one or more **axes**, each a
dotted config field (``"operation.rotary_speed"``, ``"wob.static"``,
``"model.kind"``) with a list of values; the cases are their Cartesian grid.
:func:`define` builds and validates every case before anything runs, :func:`run`
runs the cases that are not finished yet and writes each one as soon as it ends,
:func:`summarize` gathers the per-case metrics of :func:`drillvib.metrics.summary`
into one Dataset over the sweep axes, :func:`contact_windows` reads the speed
intervals with contact off it, and the ``plot_*`` functions draw the maps.

Values of an axis (:func:`parse_values`):

* ``"START:STOP:STEP"`` -- a range.  START is included; STOP is included when it
  lies on the grid (``START + k STEP == STOP`` for an integer ``k``, in exact
  decimal arithmetic, so ``"3:9:0.05"`` is the 121 speeds 3, 3.05, ..., 9 and
  ``"3:9:0.5"`` the 13 speeds 3 ... 9).  This is MATLAB's colon (the paper's tool)
  and the way an operating range is said ("3 to 9 rad/s"); it avoids the
  rounding-dependent last point of ``numpy.arange``.  Each value is the double
  nearest to its decimal (3.05, not 3.0500000000000003).  A unit may follow:
  ``"30:90:5 rpm"``.
* ``"4.8, 5.725, 8"`` -- a list; items are TOML scalars or strings with a unit.
* one value, or for ``model.kind`` the word ``"both"`` -- the two models side by side.

Storage, one folder per sweep (docs/sweeps.md)::

    SWEEP_DIR/
      sweep.json      manifest: format, package version, base config, axes, case keys (written once)
      base.toml       the base config (for people; sweep.json is the reference)
      index.jsonl     one JSON line per case that ended, appended and fsync'd by the driver
      cases/KEY.nc    one result per finished case (its full config TOML and the version in attrs)
      summary.nc      the summary Dataset over the axes (rewritten at the end of each run)
      sweep.lock      flock: one run at a time on a folder

The **case key** is the first 24 hex digits of SHA-256 of the case's full config
TOML and the package version, so the same command resumes (finished cases are
skipped) and a changed config or version gives other keys: the folder's manifest
then refuses to mix them (:class:`SweepChanged`, naming what changed) unless
``if_changed="new"`` asks for a new folder.

Why JSON lines and not SQLite: one writer (the driver) appends one line per case;
a line is self-contained, human-readable (``grep``, ``jq``) and safe on network
file systems where SQLite's locking is not; the one failure mode of an append, a
torn last line after SIGKILL, is repaired on open (cut back to the last newline).
And the index is not the only truth: a case is finished when its netCDF file,
written atomically (temporary file + ``os.replace``), exists and its attrs hash
to its key.  A file without an index line (killed between the two writes) is
recovered from the file; an index line whose file is missing or damaged is run
again.  Nothing is lost, nothing is counted twice.

Executors: local processes (:class:`concurrent.futures.ProcessPoolExecutor`,
spawn, one per core) by default; ``workers=0`` runs in this process, one case
after another; ``scheduler="local-cluster"`` a :class:`distributed.LocalCluster`;
``scheduler="tcp://HOST:PORT"`` (or a :class:`distributed.Client`) an existing
Dask cluster, through ``Client.submit`` and ``distributed.as_completed``.  Every
case is deterministic, so the results are the same to the bit whichever ran them
(``wall_time_s`` aside: it is a timing).
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import functools
import hashlib
import itertools
import json
import math
import numbers
import os
import re
import signal
import sys
import threading
import time
import tomllib
import traceback
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from drillvib._version import __version__
from drillvib.config.toml import describe, dumps, loads, override
from drillvib.analysis.metrics import case_metrics as case_summary
from drillvib.config.schema import MODEL_KINDS, Config, ConfigError
from drillvib.results.dataset import read_netcdf, write_netcdf
from drillvib.simulate import simulate

__all__ = [
    "SweepError",
    "SweepChanged",
    "SourceChangedWarning",
    "Axis",
    "Case",
    "Sweep",
    "SweepResult",
    "parse_values",
    "define",
    "case_key",
    "run",
    "summarize",
    "contact_windows",
    "format_windows",
    "summary_table",
    "plot_vs_speed",
    "plot_heatmap",
    "plot_all",
    "bifurcation",
]

FORMAT = "drillvib-sweep"
FORMAT_VERSION = 1
SPEED = "operation.rotary_speed"
MODEL = "model.kind"
MAX_VALUES = 1_000_000  # per axis: a typo guard ("3:9:0.0000001"), not a limit of the design

_MANIFEST, _BASE, _INDEX, _CASES, _SUMMARY, _LOCK = (
    "sweep.json",
    "base.toml",
    "index.jsonl",
    "cases",
    "summary.nc",
    "sweep.lock",
)
#: outcomes of a case that ended; "finished" and "failed" (solver status != 0) have a file
DONE_WITH_FILE = ("finished", "failed")


class SweepError(ConfigError):
    """Bad sweep input or an unusable sweep folder (one line; the CLI exits 2)."""


class SweepChanged(SweepError):
    """The folder holds a sweep with another config, other axes or another package version."""


class SourceChangedWarning(UserWarning):
    """The package's source files changed since the sweep started, under the same version."""


def _package_version() -> str:
    return __version__


@functools.cache
def _source_fingerprint() -> str:
    """SHA-256 of the package's source files (provenance: same version, edited code)."""
    root = Path(__file__).parent
    h = hashlib.sha256()
    for p in sorted([*root.rglob("*.py"), *root.glob("presets/*.toml")]):
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes())
    return h.hexdigest()[:16]


# --------------------------------------------------------------------------- values

_NUM = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_RANGE = re.compile(rf"^\s*({_NUM})\s*:\s*({_NUM})\s*:\s*({_NUM})\s*(.*?)\s*$")


def _scalar(text: str) -> Any:
    """A TOML scalar if the text is one (``8``, ``0.2``, ``true``, ``"x"``), else the raw text ('8 in')."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _decimal_text(d: Decimal) -> str:
    s = format(d.normalize(), "f")
    return "0" if s in ("-0", "+0") else s


def parse_values(text: str) -> list[Any]:
    """The values of an axis from text: ``"3:9:0.05"``, ``"30:90:5 rpm"``, ``"4.8, 5.725, 8"`` or one value.

    A range START:STOP:STEP includes START, and STOP when ``(STOP - START) / STEP``
    is an integer in exact decimal arithmetic; STEP may be negative for a
    descending range.  Without a unit the values are floats (the double nearest
    to each decimal), with one they are strings such as ``"35 rpm"`` that the
    config converts.  Raises :class:`SweepError`.
    """
    if not isinstance(text, str):
        raise SweepError(f"axis values {text!r}: must be text such as '3:9:0.05' or '4.8, 5.725'")
    if not text.strip():
        raise SweepError("axis values '': empty; give a range START:STOP:STEP, a list a,b,c or one value")
    m = _RANGE.match(text)
    if m is not None:
        start, stop, step = (Decimal(g) for g in m.groups()[:3])
        unit = m.group(4)
        where = f"range {text.strip()!r}"
        if step == 0:
            raise SweepError(f"{where}: STEP must not be 0")
        span = stop - start
        if span != 0 and (span > 0) != (step > 0):
            raise SweepError(
                f"{where}: STEP {step} goes away from STOP; use a {'negative' if span < 0 else 'positive'} step"
            )
        try:
            n = int((span / step).to_integral_value(rounding="ROUND_FLOOR")) + 1
        except InvalidOperation:
            raise SweepError(f"{where}: cannot count its values") from None
        if n > MAX_VALUES:
            raise SweepError(f"{where}: {n} values, more than {MAX_VALUES}; is STEP right?")
        decs = [start + i * step for i in range(n)]
        if unit:
            if unit.startswith(":"):
                raise SweepError(f"{where}: a range is START:STOP:STEP, three numbers")
            return [f"{_decimal_text(d)} {unit}" for d in decs]
        return [float(d) for d in decs]
    if ":" in text and "," not in text and not re.search(r"[a-zA-Z]", text.split(":")[0]):
        raise SweepError(f"axis values {text!r}: a range is START:STOP:STEP (three numbers, e.g. 3:9:0.05)")
    items = [s.strip() for s in text.split(",")]
    if any(not s for s in items):
        raise SweepError(f"axis values {text!r}: empty item in the list")
    return [_scalar(s) for s in items]


# --------------------------------------------------------------------------- definition


@dataclass(frozen=True)
class Axis:
    """One sweep axis: a config field and its values.

    ``values`` are as given (numbers, unit strings, choices) and are what
    :func:`~drillvib.config.override` receives; ``coords`` are the validated SI
    values read back from the configs, the coordinates of the summary.
    """

    path: str
    values: tuple[Any, ...]
    coords: tuple[Any, ...]
    unit: str = ""
    doc: str = ""


@dataclass(frozen=True)
class Case:
    """One point of the grid."""

    index: tuple[int, ...]  # position along each axis
    coords: dict[str, Any]  # axis path -> SI value
    toml: str  # the complete config of the case
    key: str  # case_key(toml, version)

    @property
    def config(self) -> Config:
        return loads(self.toml)


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: base config, axes and every case, in grid (C) order."""

    base: Config
    axes: tuple[Axis, ...]
    cases: tuple[Case, ...]
    version: str

    @property
    def dims(self) -> tuple[str, ...]:
        return tuple(a.path for a in self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)

    @property
    def size(self) -> int:
        return len(self.cases)

    @property
    def sweep_id(self) -> str:
        return hashlib.sha256("\n".join([self.version, *(c.key for c in self.cases)]).encode()).hexdigest()[:24]

    def manifest(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "drillvib_version": self.version,
            "sweep_id": self.sweep_id,
            "base_config_toml": dumps(self.base),
            "axes": json.loads(json.dumps([dataclasses.asdict(a) for a in self.axes])),  # tuples as lists
            "shape": list(self.shape),
            "cases": [c.key for c in self.cases],
        }


def case_key(toml: str, version: str) -> str:
    """Identity of a case: SHA-256 of its full config TOML and the package version (24 hex digits)."""
    return hashlib.sha256(f"drillvib {version}\n{toml}".encode()).hexdigest()[:24]


def _canonical(path: str) -> str:
    return re.sub(r"\[(\d+)\]", r".\1", path.strip())


def _axis_values(path: str, spec: Any) -> list[Any]:
    if isinstance(spec, str):
        if path == MODEL and spec.strip() == "both":
            return list(MODEL_KINDS)
        vals = parse_values(spec)
    elif isinstance(spec, (bytes, Mapping)):
        raise SweepError(f"axis {path}: values {spec!r} must be text, a number or a list")
    elif isinstance(spec, np.ndarray) or (isinstance(spec, Sequence)):
        vals = [v.item() if isinstance(v, np.generic) else v for v in np.asarray(spec, dtype=object).ravel()]
    else:
        vals = [spec.item() if isinstance(spec, np.generic) else spec]
    if path == MODEL and "both" in vals:
        vals = [k for v in vals for k in (MODEL_KINDS if v == "both" else (v,))]
    if not vals:
        raise SweepError(f"axis {path}: no values")
    return vals


def define(base: Config, axes: Mapping[str, Any] | None = None) -> Sweep:
    """A validated :class:`Sweep`: the Cartesian grid of ``axes`` over ``base``.

    Parameters
    ----------
    base : the configuration every case starts from.
    axes : ``{dotted field: values}`` in the order of the grid's dimensions
        (the last varies fastest).  Values are text for :func:`parse_values`
        (``"3:9:0.05"``, ``"4.8, 8"``, ``"30:90:5 rpm"``), a list or array, or one
        value; ``{"model.kind": "both"}`` runs both models side by side.

    Every case is validated here, so bad input fails before anything runs, with
    a :class:`~drillvib.params.ConfigError` naming the field and the case.

    Examples
    --------
    >>> from drillvib.config import preset
    >>> sw = define(preset("paper"), {"model.kind": "both", "operation.rotary_speed": "3:9:0.5"})
    >>> sw.dims, sw.shape
    (('model.kind', 'operation.rotary_speed'), (2, 13))
    """
    if not isinstance(base, Config):
        raise SweepError(f"base {type(base).__name__}: must be a drillvib Config")
    params = {p.path: p for p in describe(base)}
    version = _package_version()
    built: list[Axis] = []
    for raw_path, spec in (axes or {}).items():
        path = _canonical(str(raw_path))
        if path not in params:
            close = difflib.get_close_matches(path, list(params), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else " (see `drillvib config show`)"
            raise SweepError(f"axis {raw_path}: not a parameter{hint}")
        if path in (a.path for a in built):
            raise SweepError(f"axis {path}: given twice")
        values = _axis_values(path, spec)
        coords = []
        for v in values:  # validate each value on its own; read back the SI value
            try:
                one = override(base, {path: v})
            except ConfigError as exc:
                raise SweepError(f"axis {path} = {v!r}: {exc}") from None
            coords.append(next(p.value for p in describe(one) if p.path == path))
        if len(set(coords)) != len(coords):
            dup = next(c for c in coords if coords.count(c) > 1)
            raise SweepError(f"axis {path}: the value {dup!r} appears twice")
        p = params[path]
        built.append(Axis(path, tuple(values), tuple(coords), p.unit, p.doc))
    cases = []
    for index in itertools.product(*(range(len(a.values)) for a in built)):
        changes = {a.path: a.values[i] for a, i in zip(built, index)}
        try:
            cfg = override(base, changes) if changes else base
        except ConfigError as exc:
            where = ", ".join(f"{k} = {v!r}" for k, v in changes.items())
            raise SweepError(f"case {where}: {exc}") from None
        toml = dumps(cfg)
        coords = {a.path: a.coords[i] for a, i in zip(built, index)}
        cases.append(Case(tuple(index), coords, toml, case_key(toml, version)))
    return Sweep(base, tuple(built), tuple(cases), version)


# --------------------------------------------------------------------------- storage


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _json_safe(x: Any) -> Any:
    """NaN and infinities as null (strict JSON)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


class _Index:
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
        data = (json.dumps(_json_safe(rec), separators=(",", ":"), allow_nan=False) + "\n").encode()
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
    return case_key(toml, version)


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
def _locked(folder: Path) -> Iterator[None]:
    """One run at a time on a folder (flock; the kernel drops it when the process dies, SIGKILL too)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    f = open(folder / _LOCK, "a+")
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
    if not folder.is_dir() or (folder / _MANIFEST).exists():
        return False
    for p in folder.iterdir():
        if p.name == _CASES and p.is_dir() and not any(p.iterdir()):
            continue
        if p.name not in (_LOCK, _BASE) and not p.name.endswith(".tmp"):
            return False
    return True


def _resolve_folder(folder: Path, sweep: Sweep, if_changed: str) -> tuple[Path, dict[str, Any] | None]:
    """The folder to use and its existing manifest (None: a new sweep)."""
    if if_changed not in ("error", "new"):
        raise SweepError(f"if_changed = {if_changed!r}: must be 'error' or 'new'")
    new = sweep.manifest()
    candidates = [folder] + (
        [folder.with_name(f"{folder.name}.{i}") for i in range(2, 1000)] if if_changed == "new" else []
    )
    first_problem = None
    for cand in candidates:
        man = cand / _MANIFEST
        if _is_fresh(cand):
            return cand, None
        if not cand.is_dir():
            problem = SweepError(f"{cand}: exists and is not a folder")
        elif not man.exists():
            problem = SweepError(f"{cand}: exists, is not empty and is not a drillvib sweep folder (no {_MANIFEST})")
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


def _create(folder: Path, sweep: Sweep) -> dict[str, Any]:
    (folder / _CASES).mkdir(parents=True, exist_ok=True)
    man = sweep.manifest()
    man["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    man["source_fingerprint"] = _source_fingerprint()
    _write_atomic(folder / _BASE, man["base_config_toml"])
    _write_atomic(folder / _MANIFEST, json.dumps(man, indent=1) + "\n")
    return man


def _record_from_dataset(case: Case, ds: xr.Dataset, outcome: str) -> dict[str, Any]:
    return {
        "key": case.key,
        "index": list(case.index),
        "coords": case.coords,
        "outcome": outcome,
        "status": int(ds.attrs.get("status", 0)),
        "message": str(ds.attrs.get("message", "")),
        "file": f"{_CASES}/{case.key}.nc",
        "metrics": _numeric(case_summary(ds)),
        "drillvib_version": str(ds.attrs.get("drillvib_version", "")),
        "source": None,  # unknown: the code that wrote it is not in the file
        "wall_time_s": float(ds.attrs.get("wall_time_s", math.nan)),  # the integration's, not the case's
    }


def _numeric(s: Mapping[str, Any]) -> dict[str, float]:
    """The numeric entries of a metrics summary (every one is a metric)."""
    return {k: float(v) for k, v in s.items() if isinstance(v, numbers.Real)}


def _outcome_of(status: int) -> str:
    return "finished" if status == 0 else ("interrupted" if status == -2 else "failed")


def _reconcile(folder: Path, sweep: Sweep, index: _Index, retry_errors: bool) -> dict[str, dict[str, Any]]:
    """Records of the cases that are done; recovers files that have no index line yet."""
    cases_dir = folder / _CASES
    cases_dir.mkdir(exist_ok=True)
    for tmp in cases_dir.glob("*.tmp"):  # an atomic write that SIGKILL stopped before its rename
        tmp.unlink(missing_ok=True)
    records = index.load()
    done: dict[str, dict[str, Any]] = {}
    for case in sweep.cases:
        rec = records.get(case.key)
        path = cases_dir / f"{case.key}.nc"
        has_file = path.exists() and _file_key(path) == case.key
        if path.exists() and not has_file:  # damaged: keep it aside, run the case again
            os.replace(path, path.with_name(path.name + ".damaged"))
        if rec is not None and rec.get("outcome") in DONE_WITH_FILE and has_file:
            done[case.key] = rec
        elif rec is not None and rec.get("outcome") == "error" and not retry_errors:
            done[case.key] = rec
        elif has_file:  # killed between the file and its index line
            ds = read_netcdf(path)
            rec = _record_from_dataset(case, ds, _outcome_of(int(ds.attrs.get("status", 0))))
            rec["recovered"] = True
            index.append(rec)
            done[case.key] = rec
    return done


# --------------------------------------------------------------------------- one case


def _run_case(toml: str, key: str, out: str | None) -> dict[str, Any]:
    """Run one case (in a worker); write its file when ``out`` is given, else return the Dataset.

    Never raises for a problem of the case: an exception becomes an ``"error"`` outcome.
    """
    start = time.perf_counter()
    try:
        version = _package_version()
        if case_key(toml, version) != key:
            raise SweepError(
                f"this worker runs drillvib {version}; the sweep was defined with another version (case key mismatch)"
            )
        ds = simulate(loads(toml))
        status = int(ds.attrs.get("status", 0))
        res: dict[str, Any] = {
            "key": key,
            "outcome": _outcome_of(status),
            "status": status,
            "message": str(ds.attrs.get("message", "")),
            "metrics": _numeric(case_summary(ds)),
            "drillvib_version": str(ds.attrs.get("drillvib_version", "")),
            "source": _source_fingerprint(),
            "dataset": None,
        }
        if res["outcome"] != "interrupted":
            if out is not None:
                write_netcdf(ds, out)
            else:
                res["dataset"] = ds
    except Exception as exc:
        res = _error(key, exc, traceback.format_exc(limit=8))
    res["wall_time_s"] = time.perf_counter() - start
    return res


def _error(key: str, exc: BaseException, tb: str = "") -> dict[str, Any]:
    msg = " ".join(f"{type(exc).__name__}: {exc}".split())
    return {
        "key": key,
        "outcome": "error",
        "status": None,
        "message": msg,
        "traceback": tb,
        "metrics": {},
        "dataset": None,
    }


# --------------------------------------------------------------------------- executors


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:  # the driver died (SIGKILL too): stop working for nobody
            os._exit(0)


def _worker_init(parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's: it stops the sweep
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


Task = tuple[Case, str | None]  # a case and where its worker writes it (None: the driver writes)


@contextlib.contextmanager
def _main_not_reimported() -> Iterator[None]:
    """Start spawn workers without re-running the caller's ``__main__``.

    A spawned child imports the parent's main script unless it is guarded by
    ``if __name__ == "__main__"``; an unguarded script would start the sweep again
    in every worker.  The workers here only ever run :func:`_run_case` of this
    module, so they do not need ``__main__``: it is hidden while they start.
    """
    main = sys.modules.get("__main__")
    if main is None:
        yield
        return
    saved = {k: main.__dict__[k] for k in ("__spec__", "__file__") if k in main.__dict__}
    main.__spec__ = None
    main.__dict__.pop("__file__", None)
    try:
        yield
    finally:
        main.__dict__.pop("__spec__", None)
        main.__dict__.update(saved)


def _serial(tasks: list[Task]) -> Iterator[tuple[Case, dict[str, Any]]]:
    for case, out in tasks:
        yield case, _run_case(case.toml, case.key, out)


def _processes(tasks: list[Task], workers: int) -> Iterator[tuple[Case, dict[str, Any]]]:
    """Local worker processes (spawn); a pool broken by a dead worker is restarted twice for the rest."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    ctx = multiprocessing.get_context("spawn")
    pending = list(tasks)
    for _attempt in range(3):
        broken: list[Task] = []
        pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),)
        )
        try:
            with _main_not_reimported():  # the workers start on submit
                futures = {pool.submit(_run_case, c.toml, c.key, out): (c, out) for c, out in pending}
            for fut in as_completed(futures):
                case, out = futures.pop(fut)
                try:
                    yield case, fut.result()
                except BrokenProcessPool:
                    broken.append((case, out))
                except Exception as exc:  # pickling and the like: the case's failure, not the sweep's
                    yield case, _error(case.key, exc)
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        if not broken:
            return
        pending = broken
    for case, _ in pending:
        yield case, _error(case.key, RuntimeError("a worker process died three times running the remaining cases"))


def _dask(tasks: list[Task], client: Any) -> Iterator[tuple[Case, dict[str, Any]]]:
    from distributed import as_completed

    futures = {
        client.submit(_run_case, c.toml, c.key, out, key=f"drillvib-case-{c.key}", pure=False, retries=0): (c, out)
        for c, out in tasks
    }
    try:
        for fut in as_completed(list(futures)):
            case, _ = futures.pop(fut)
            try:
                res = fut.result()
            except Exception as exc:  # KilledWorker, a lost connection...: recorded, the sweep goes on
                res = _error(case.key, exc)
            fut.release()
            yield case, res
    finally:
        for fut in futures:
            fut.cancel()


def _check_executor(workers: int | None, scheduler: Any, write_on: str) -> None:
    """Refuse bad executor arguments before the folder is touched."""
    if write_on not in ("auto", "worker", "driver"):
        raise SweepError(f"write_on = {write_on!r}: must be 'auto', 'worker' or 'driver'")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise SweepError(f"workers = {workers!r}: must be an integer >= 0 (0: in this process)")
    if scheduler is None or scheduler == "local" or not isinstance(scheduler, str):
        return
    if scheduler == "local-cluster":
        if workers == 0:
            raise SweepError("scheduler 'local-cluster': workers must be >= 1")
    elif not re.fullmatch(r"(\w+://)?(\[[0-9a-fA-F:.]+\]|[^\s:/\[\]]+):\d+/?", scheduler):
        raise SweepError(
            f"scheduler = {scheduler!r}: must be None (local processes), 'local-cluster', "
            "an address such as 'tcp://host:8786', or a distributed.Client"
        )
    elif workers is not None:
        raise SweepError("workers: a Dask scheduler's cluster has its own workers; do not give workers with an address")


@contextlib.contextmanager
def _executor(workers: int | None, scheduler: Any, write_on: str):
    """(name, run(tasks) -> iterator, whether workers write the files)."""
    _check_executor(workers, scheduler, write_on)
    if scheduler is None or scheduler == "local":
        n = _cpu_count() if workers is None else workers
        on_worker = write_on != "driver"
        if n == 0:
            yield "in-process (serial)", _serial, on_worker
        else:
            yield f"local processes ({n})", lambda t: _processes(t, n), on_worker
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise SweepError("a Dask scheduler needs the 'distributed' package (pip install 'dask[distributed]')") from None
    with contextlib.ExitStack() as stack:
        if isinstance(scheduler, Client):
            client, name, local = scheduler, f"dask {getattr(scheduler.scheduler, 'address', 'client')}", True
        elif hasattr(scheduler, "scheduler_address"):  # a Cluster object
            client = stack.enter_context(Client(scheduler))
            name, local = f"dask {scheduler.scheduler_address}", True
        elif scheduler == "local-cluster":
            n = _cpu_count() if workers is None else workers
            with _main_not_reimported():
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
            stack.enter_context(cluster)
            client = stack.enter_context(Client(cluster))
            name, local = f"dask LocalCluster ({n} workers)", True
        elif isinstance(scheduler, str):
            try:
                client = stack.enter_context(Client(scheduler, timeout=30))
            except (OSError, TimeoutError) as exc:
                raise SweepError(f"scheduler {scheduler}: cannot connect ({type(exc).__name__}: {exc})") from None
            name, local = f"dask {scheduler}", False
        else:
            raise SweepError(
                f"scheduler = {scheduler!r}: must be None (local processes), 'local-cluster', "
                "an address such as 'tcp://host:8786', or a distributed.Client"
            )
        # remote workers may not see this folder: by default they send results back
        on_worker = write_on == "worker" or (write_on == "auto" and local)
        yield name, lambda t: _dask(t, client), on_worker


# --------------------------------------------------------------------------- progress


class _NoBar:
    def update(self, failed: int) -> None:
        pass


@contextlib.contextmanager
def _progress(enabled: bool | None, total: int, skipped: int) -> Iterator[Any]:
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled or total == 0:
        yield _NoBar()
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    with Progress(
        TextColumn("sweep" + (f" ({skipped} done before)" if skipped else "")),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("[red]{task.fields[failed]} failed"),
        TimeElapsedColumn(),
        TextColumn("eta"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
    ) as prog:
        task = prog.add_task("cases", total=total, failed=0)

        class _Bar:
            def update(self, failed: int) -> None:
                prog.update(task, advance=1, failed=failed)

        yield _Bar()


# --------------------------------------------------------------------------- run


@dataclass
class SweepResult:
    """What :func:`run` did: counts, timing and the summary Dataset."""

    folder: Path
    n_cases: int
    n_skipped: int  # done before this run
    n_run: int  # ended in this run
    n_failed: int  # solver failures (status != 0), all runs
    n_errors: int  # exceptions, all runs
    wall_time_s: float
    executor: str
    summary: xr.Dataset
    failures: list[dict[str, Any]] = field(default_factory=list)

    @property
    def cases_per_minute(self) -> float:
        return 60.0 * self.n_run / self.wall_time_s if self.wall_time_s > 0 else float("nan")

    def as_dict(self) -> dict[str, Any]:
        d = {
            k: getattr(self, k)
            for k in ("n_cases", "n_skipped", "n_run", "n_failed", "n_errors", "wall_time_s", "executor")
        }
        d["folder"] = str(self.folder)
        d["cases_per_minute"] = self.cases_per_minute
        d["failures"] = self.failures
        return _json_safe(d)


def run(
    sweep: Sweep,
    folder: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler: Any = None,
    write_on: str = "auto",
    progress: bool | None = None,
    if_changed: str = "error",
    retry_errors: bool = True,
    on_case: Callable[[dict[str, Any]], None] | None = None,
) -> SweepResult:
    """Run the cases of ``sweep`` that ``folder`` does not hold yet; write each as it ends.

    Parameters
    ----------
    sweep : from :func:`define`.
    folder : the sweep folder; created if needed.  If it holds the same sweep,
        the finished cases are skipped (resume).
    workers : local worker processes (default: one per available core); ``0``
        runs the cases in this process; with ``scheduler="local-cluster"`` the
        number of Dask workers.
    scheduler : ``None`` (local processes), ``"local-cluster"`` (a Dask
        LocalCluster for this run), an address ``"tcp://HOST:PORT"`` of a running
        Dask scheduler, or a :class:`distributed.Client` / cluster object.
    write_on : who writes the case files: ``"worker"`` (needs the folder on the
        workers' file system), ``"driver"`` (results travel back), ``"auto"``
        (worker, except for a scheduler given by address).
    progress : a progress bar on stderr with ETA and failures; ``None``: when
        stderr is a terminal.
    if_changed : the folder holds a sweep with other case keys (config, axes or
        package version changed): ``"error"`` raises :class:`SweepChanged`
        naming what changed; ``"new"`` uses the first sibling ``FOLDER.2``,
        ``FOLDER.3``... that is free or holds this very sweep.
    retry_errors : run again the cases that raised an exception last time
        (solver failures, status != 0, are deterministic and are not rerun).
    on_case : called in this process with each index record as it is written.

    A solver failure (status -1) is recorded with its message and partial
    result; an exception in a case is recorded as an ``"error"`` outcome; the
    sweep goes on.  Ctrl-C stops it, keeping every finished case.
    """
    t0 = time.perf_counter()
    _check_executor(workers, scheduler, write_on)
    folder, manifest = _resolve_folder(Path(folder), sweep, if_changed)
    folder.mkdir(parents=True, exist_ok=True)
    with _locked(folder):
        if manifest is None:
            _create(folder, sweep)
        elif manifest.get("source_fingerprint") not in (None, _source_fingerprint()):
            warnings.warn(
                SourceChangedWarning(
                    f"{folder}: the drillvib source files changed since this sweep started "
                    f"(same version {sweep.version}); the finished cases were computed by the earlier code. "
                    "If the physics changed, bump the version or use a new folder."
                ),
                stacklevel=2,
            )
        index = _Index(folder / _INDEX)
        done = _reconcile(folder, sweep, index, retry_errors)
        todo = sorted((c for c in sweep.cases if c.key not in done), key=lambda c: c.key)  # mixed order: honest ETA
        n_bad = sum(r.get("outcome") != "finished" for r in done.values())
        n_run = 0
        with _executor(workers, scheduler, write_on) as (name, execute, on_worker):
            tasks = [(c, str(folder / _CASES / f"{c.key}.nc") if on_worker else None) for c in todo]
            with _progress(progress, len(todo), len(done)) as bar:
                for case, res in execute(tasks):
                    rec = _record(folder, case, res)
                    index.append(rec)
                    n_run += 1
                    if rec["outcome"] == "interrupted":  # Ctrl-C reached a case run in this process
                        raise KeyboardInterrupt
                    done[case.key] = rec
                    n_bad += rec["outcome"] in ("failed", "error")
                    bar.update(n_bad)
                    if on_case is not None:
                        on_case(rec)
        for tmp in (folder / _CASES).glob("*.tmp"):
            tmp.unlink(missing_ok=True)
        summ = summarize(folder, _records=done)
        write_netcdf(summ, folder / _SUMMARY)
    failures = [
        {"coords": r["coords"], "outcome": r["outcome"], "message": r["message"]}
        for c in sweep.cases
        if (r := done.get(c.key)) is not None and r["outcome"] in ("failed", "error")
    ]
    return SweepResult(
        folder=folder,
        n_cases=sweep.size,
        n_skipped=sweep.size - len(todo),
        n_run=n_run,
        n_failed=sum(f["outcome"] == "failed" for f in failures),
        n_errors=sum(f["outcome"] == "error" for f in failures),
        wall_time_s=time.perf_counter() - t0,
        executor=name,
        summary=summ,
        failures=failures,
    )


def _record(folder: Path, case: Case, res: dict[str, Any]) -> dict[str, Any]:
    """The index record of a case that ended (the driver writes the file if the worker did not)."""
    outcome = res["outcome"]
    ds = res.pop("dataset", None)
    path = folder / _CASES / f"{case.key}.nc"
    if ds is not None:
        try:
            write_netcdf(ds, path)
        except Exception as exc:
            res, outcome = _error(case.key, exc, traceback.format_exc(limit=8)), "error"
    rec = {
        "key": case.key,
        "index": list(case.index),
        "coords": case.coords,
        "outcome": outcome,
        "status": res.get("status"),
        "message": res.get("message", ""),
        "file": f"{_CASES}/{case.key}.nc" if outcome in DONE_WITH_FILE else None,
        "metrics": res.get("metrics", {}),
        "drillvib_version": res.get("drillvib_version", _package_version()),
        "source": res.get("source"),
        "wall_time_s": res.get("wall_time_s"),
    }
    if outcome == "error":  # no file holds its inputs: keep them here
        rec["traceback"] = res.get("traceback", "")
        rec["config_toml"] = case.toml
    return rec


# --------------------------------------------------------------------------- summary


def _load_manifest(folder: Path) -> dict[str, Any]:
    try:
        man = json.loads((folder / _MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{folder}: not a drillvib sweep folder (no {_MANIFEST})") from None
    if man.get("format") != FORMAT:
        raise SweepError(f"{folder / _MANIFEST}: not a drillvib sweep manifest")
    return man


def _coord_array(values: list[Any]) -> np.ndarray:
    if all(isinstance(v, str) for v in values):
        return np.array(values, dtype=object)
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.int64)
    return np.array(values, dtype=float)


def summarize(
    folder: str | os.PathLike,
    *,
    recompute: bool = False,
    discard: float = 0.0,
    _records: Mapping[str, dict[str, Any]] | None = None,
) -> xr.Dataset:
    """The summary Dataset of a sweep folder: one variable per numeric metric over the sweep axes.

    Dimensions and coordinates are the axes (dotted field names, SI values, their
    units in attrs).  Variables: every numeric key of
    :func:`drillvib.metrics.summary` as float64 (integers such as ``impacts``
    included, so that a case without a result can be NaN), ``outcome``
    (``finished`` / ``failed`` / ``error`` / ``pending``), ``message`` and
    ``case`` (the key; the result is ``cases/<case>.nc``).  ``recompute=True``
    reads every case file again and applies ``summary(ds, discard=discard)``
    (e.g. to drop a transient); the default uses the metrics in the index.
    """
    folder = Path(folder)
    man = _load_manifest(folder)
    if _records is None:
        _records = _Index(folder / _INDEX).load()
    keys = man["cases"]
    shape = tuple(man["shape"])
    records = {k: _records[k] for k in keys if k in _records}
    if recompute:
        for k, rec in records.items():
            if rec.get("outcome") in DONE_WITH_FILE:
                rec = dict(rec)
                rec["metrics"] = _numeric(case_summary(read_netcdf(folder / _CASES / f"{k}.nc"), discard=discard))
                records[k] = rec
    names: list[str] = []
    for rec in records.values():
        for m in rec.get("metrics") or {}:
            if m not in names:
                names.append(m)
    n = len(keys)
    metric = {m: np.full(n, np.nan) for m in names}
    outcome = np.array(["pending"] * n, dtype=object)
    message = np.array([""] * n, dtype=object)
    for i, k in enumerate(keys):
        rec = records.get(k)
        if rec is None or rec.get("outcome") == "interrupted":
            continue
        outcome[i], message[i] = rec["outcome"], rec.get("message") or ""
        for m, v in (rec.get("metrics") or {}).items():
            metric[m][i] = np.nan if v is None else v
    dims = tuple(a["path"] for a in man["axes"])
    coords = {
        a["path"]: (a["path"], _coord_array(a["coords"]), {"units": a["unit"], "long_name": a["doc"]})
        for a in man["axes"]
    }
    data = {m: (dims, v.reshape(shape), {"source": "drillvib.metrics.summary"}) for m, v in metric.items()}
    data["outcome"] = (
        dims,
        outcome.reshape(shape),
        {"long_name": "finished | failed (solver status != 0) | error | pending"},
    )
    data["message"] = (dims, message.reshape(shape), {"long_name": "solver message or exception"})
    data["case"] = (
        dims,
        np.array(keys, dtype=object).reshape(shape),
        {"long_name": "case key; result in cases/<case>.nc"},
    )
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(
        title="drillvib sweep summary",
        drillvib_version=man["drillvib_version"],
        sweep_id=man["sweep_id"],
        axes=json.dumps([a["path"] for a in man["axes"]]),
        n_cases=n,
        n_finished=int(np.sum(outcome == "finished")),
        metrics_discard_s=float(discard),
        base_config_toml=man["base_config_toml"],
    )
    return ds


# --------------------------------------------------------------------------- analysis


def contact_windows(
    summary: xr.Dataset,
    *,
    speed: str = SPEED,
    by: str = MODEL,
    metric: str = "impacts",
    threshold: float = 0.0,
) -> dict[str, list[tuple[float, float]]]:
    """The speed intervals with contact (``metric > threshold``), per model.

    Returns ``{model: [(first speed, last speed), ...]}`` of runs of consecutive
    grid speeds with contact, in [rad/s]; the true edges lie within one grid
    step outside each interval.  A case without a result (NaN) counts as no
    contact.  Other sweep axes must be selected first (``summary.sel(...)``).
    """
    if metric not in summary:
        raise KeyError(f"contact_windows: no variable {metric!r} in the summary (has {', '.join(summary.data_vars)})")
    da = summary[metric]
    if speed not in da.dims:
        raise ValueError(f"contact_windows: {speed!r} is not a sweep axis (axes: {', '.join(map(str, da.dims))})")
    other = [d for d in da.dims if d not in (speed, by)]
    if other:
        raise ValueError(
            f"contact_windows: {metric} also varies along {other}; select one value first with summary.sel"
        )
    groups = [str(g) for g in da[by].values] if by in da.dims else [_base_kind(summary)]
    out: dict[str, list[tuple[float, float]]] = {}
    for g in groups:
        line = (da.sel({by: g}) if by in da.dims else da).sortby(speed)
        x, y = line[speed].values, line.values
        hit = np.nan_to_num(y, nan=-np.inf) > threshold
        windows, start = [], None
        for i, h in enumerate(hit):
            if h and start is None:
                start = i
            if start is not None and (not h or i == len(hit) - 1):
                end = i if h else i - 1
                windows.append((float(x[start]), float(x[end])))
                start = None
        out[g] = windows
    return out


def _base_kind(summary: xr.Dataset) -> str:
    try:
        return loads(summary.attrs["base_config_toml"]).model.kind
    except (KeyError, ConfigError):
        return "model"


def format_windows(windows: Mapping[str, list[tuple[float, float]]], unit: str = "rad/s") -> str:
    """``"coupled: 4.6-6.9 rad/s; axial-lateral: none"``."""
    parts = []
    for g, ws in windows.items():
        txt = ", ".join(f"{a:g}" if a == b else f"{a:g}-{b:g}" for a, b in ws) or "none"
        parts.append(f"{g}: {txt}" + (f" {unit}" if ws else ""))
    return "; ".join(parts)


def summary_table(result: SweepResult):
    """A rich Table of a run: counts, timing, the contact windows and the first failures."""
    from rich.table import Table

    tab = Table(title=f"drillvib {__version__} sweep: {result.folder}", show_header=False)
    tab.add_row("cases", f"{result.n_cases} ({result.n_run} run now, {result.n_skipped} done before)")
    tab.add_row("solver failures", str(result.n_failed))
    tab.add_row("errors", str(result.n_errors))
    tab.add_row("executor", result.executor)
    rate = f", {result.cases_per_minute:.4g} cases/min" if result.n_run else ""
    tab.add_row("wall time", f"{result.wall_time_s:.3g} s{rate}")
    s = result.summary
    if SPEED in s.dims and "impacts" in s and all(d in (SPEED, MODEL) for d in s.dims):
        tab.add_row("contact windows", format_windows(contact_windows(s)))
    for f in result.failures[:5]:
        where = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in f["coords"].items())
        tab.add_row(f"{f['outcome']}", f"{where}: {f['message']}")
    if len(result.failures) > 5:
        tab.add_row("", f"... and {len(result.failures) - 5} more (index.jsonl)")
    tab.add_row("summary", str(result.folder / _SUMMARY))
    return tab


# --------------------------------------------------------------------------- plots

#: (metric, label, scale) of the metric-against-speed figure
SPEED_PANELS = (
    ("impact_rate_per_s", "impact rate [1/s]", 1.0),
    ("peak_contact_force_n", "peak contact force [kN]", 1e-3),
    ("max_radial_deflection_m", "max radial deflection [mm]", 1e3),
    ("backward_whirl_fraction", "backward whirl fraction [-]", 1.0),
    ("stick_slip_severity", "stick-slip severity [-]", 1.0),
)


def _groups(summary: xr.Dataset, by: str) -> list[tuple[str, xr.Dataset]]:
    if by in summary.dims:
        return [(str(g), summary.sel({by: g})) for g in summary[by].values]
    return [(_base_kind(summary), summary)]


def plot_vs_speed(
    summary: xr.Dataset,
    path: str | os.PathLike | None = None,
    *,
    speed: str = SPEED,
    by: str = MODEL,
    panels: Sequence[tuple[str, str, float]] = SPEED_PANELS,
):
    """Metrics against rotary speed, one line per model, contact windows shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drillvib.plotting.figures import STYLE

    panels = [p for p in panels if p[0] in summary and np.isfinite(summary[p[0]].values).any()]
    if not panels:
        raise ValueError("plot_vs_speed: no finished case has any of the metrics to plot")
    colours = ("#1f4e79", "#e67e22", "#2e8b57", "#8e44ad")
    windows = contact_windows(summary, speed=speed, by=by) if "impacts" in summary else {}
    with plt.rc_context(STYLE):
        fig, axs = plt.subplots(len(panels), 1, figsize=(8, 1.9 * len(panels) + 0.6), sharex=True, layout="constrained")
        axs = np.atleast_1d(axs)
        for j, (g, sub) in enumerate(_groups(summary, by)):
            c = colours[j % len(colours)]
            for ax, (m, label, scale) in zip(axs, panels):
                ax.plot(sub[speed].values, sub[m].values * scale, ".-", ms=3, lw=0.8, color=c, label=g)
                ax.set_ylabel(label)
                for a, b in windows.get(g, []):
                    ax.axvspan(a, b, color=c, alpha=0.08, lw=0)
        axs[0].legend(loc="upper right", fontsize=8, title="model (shaded: contact)")
        axs[-1].set_xlabel(f"rotary speed [{summary[speed].attrs.get('units', 'rad/s')}]")
        sec = axs[0].secondary_xaxis("top", functions=(lambda w: w * 30 / np.pi, lambda n: n * np.pi / 30))
        sec.set_xlabel("[rpm]")
        fig.suptitle("drillvib sweep: response against rotary speed")
        if path is not None:
            fig.savefig(path)
            plt.close(fig)
    return fig


def plot_heatmap(
    summary: xr.Dataset,
    metric: str = "stick_slip_severity",
    path: str | os.PathLike | None = None,
    *,
    x: str = SPEED,
    y: str = "wob.static",
    by: str = MODEL,
):
    """A heat map of ``metric`` over two axes (e.g. RPM x WOB), one panel per model."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drillvib.plotting.figures import STYLE

    groups = _groups(summary, by)
    lo, hi = float(np.nanmin(summary[metric].values)), float(np.nanmax(summary[metric].values))
    with plt.rc_context(STYLE):
        fig, axs = plt.subplots(1, len(groups), figsize=(4.6 * len(groups) + 1, 4), squeeze=False, layout="constrained")
        for ax, (g, sub) in zip(axs[0], groups):
            da = sub[metric].transpose(y, x)
            xv, yv = sub[x].values, sub[y].values
            xs = xv * 30 / np.pi if x == SPEED else xv
            im = ax.pcolormesh(xs, yv, da.values, shading="nearest", vmin=lo, vmax=hi, cmap="magma")
            ax.set_title(g)
            ax.set_xlabel("rotary speed [rpm]" if x == SPEED else f"{x} [{sub[x].attrs.get('units', '')}]")
            ax.set_ylabel(f"{y} [{sub[y].attrs.get('units', '')}]")
        fig.colorbar(im, ax=list(axs[0]), label=metric)
        if path is not None:
            fig.savefig(path)
            plt.close(fig)
    return fig


def _slices(summary: xr.Dataset, keep: Sequence[str]) -> Iterator[tuple[str, xr.Dataset]]:
    """(file-name suffix, selection) for every combination of the axes not in ``keep``."""
    other = [d for d in summary.dims if d not in keep]
    for combo in itertools.product(*(summary[d].values for d in other)):
        sel = dict(zip(other, combo))
        suffix = "".join(
            f"_{d.split('.')[-1]}={v:g}" if isinstance(v, float) else f"_{d.split('.')[-1]}={v}" for d, v in sel.items()
        )
        yield re.sub(r"[^\w.=+-]", "_", suffix), summary.sel(sel)


def bifurcation(
    folder: str | os.PathLike, summary: xr.Dataset | None = None, *, discard: float = 0.0
) -> dict[str, xr.Dataset]:
    """Bifurcation diagrams of a speed sweep, one per model: Poincare points against Omega.

    Each finished case's time series is read back from ``cases/<key>.nc`` and cut
    once per motor revolution by :func:`drillvib.diagnostics.poincare_section`
    (after ``discard`` [s]); the points are padded with NaN to a common length.
    Needs the rotary speed as the only numeric axis.  Returns ``{model: Dataset}``
    in the form :func:`drillvib.plots.plot_bifurcation` draws.
    """
    from drillvib.analysis.diagnostics import poincare_section

    folder = Path(folder)
    summary = summarize(folder) if summary is None else summary
    numeric = [d for d in summary.dims if d != MODEL and summary[d].dtype.kind in "fi"]
    if numeric != [SPEED]:
        raise SweepError(f"bifurcation diagrams need the rotary speed as the only numeric axis (axes: {list(summary.dims)})")
    clearance = float(tomllib.loads(summary.attrs["base_config_toml"])["contact"]["clearance"])
    out = {}
    for label, sub in _groups(summary, MODEL):
        speeds = sub[SPEED].values
        rows: dict[str, list[np.ndarray]] = {"radial_deflection": [], "bit_speed": []}
        for i in range(speeds.size):
            one = sub.isel({SPEED: i})
            sec = None
            if str(one["outcome"].values) == "finished":
                sec = poincare_section(read_netcdf(folder / _CASES / f"{one['case'].values}.nc"), discard=discard)
            for v in rows:
                rows[v].append(sec[v].values if sec is not None and v in sec else np.zeros(0))
        width = max((len(a) for a in rows["radial_deflection"]), default=0)
        data = {
            v: (("rotary_speed", "section"), np.array([np.pad(a, (0, width - len(a)), constant_values=np.nan) for a in arrs]))
            for v, arrs in rows.items()
        }
        out[label] = xr.Dataset(
            data,
            coords={"rotary_speed": speeds},
            attrs={"model_kind": label, "clearance": clearance, "discard_s": float(discard)},
        )
    return out


def plot_all(summary: xr.Dataset, folder: str | os.PathLike) -> list[Path]:
    """The figures that fit the sweep's axes, written as PNG into ``folder``.

    The rotary speed the only numeric axis: metrics against speed.  Two numeric
    axes: heat maps of impact rate, stick-slip severity and maximum radial
    deflection.  Both with one line or panel per model, and one figure per
    value of any other (text) axis.  Bifurcation diagrams need the time series
    of every case, not the summary: :func:`bifurcation` (the CLI draws them).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    numeric = [d for d in summary.dims if d != MODEL and summary[d].dtype.kind in "fi"]
    out: list[Path] = []
    if numeric == [SPEED]:
        for suffix, sub in _slices(summary, (SPEED, MODEL)):
            if any(m in sub and np.isfinite(sub[m].values).any() for m, _, _ in SPEED_PANELS):
                p = folder / f"metrics_vs_speed{suffix}.png"
                plot_vs_speed(sub, p)
                out.append(p)
    elif len(numeric) == 2:
        x, y = (SPEED, next(d for d in numeric if d != SPEED)) if SPEED in numeric else tuple(numeric)
        for suffix, sub in _slices(summary, (x, y, MODEL)):
            for m in ("impact_rate_per_s", "stick_slip_severity", "max_radial_deflection_m"):
                if m in sub and np.isfinite(sub[m].values).any():
                    p = folder / f"heatmap_{m}{suffix}.png"
                    plot_heatmap(sub, m, p, x=x, y=y)
                    out.append(p)
    return out
