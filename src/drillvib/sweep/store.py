"""The sweep folder: manifest, the one Zarr store, the JSON-lines journal, resume, the lock.

Storage, one folder per sweep (docs/sweeps.md, "Storage")::

    SWEEP_DIR/
      sweep.json      manifest: format, package version, base config, axes, case keys (written once)
      base.toml       the base config (for people; sweep.json is the reference)
      store.zarr/     one chunked, compressed Zarr store (zarr v3) over the flat case index:
                      outcome, status, message, checksum, wall_time_s (case,) and metrics
                      (case, metric); series/KEY/: the time series of a case that keeps them
                      (xarray's Zarr encoding, decimated if asked)
      index.jsonl     the journal: one JSON line per case that ended, appended and fsync'd
                      *after* its data is in the store; it marks the case done and holds the
                      checksum of its content
      summary.nc      the summary Dataset over the axes (rewritten at the end of each run)
      sweep.lock      flock: one run at a time on a folder

One writer: the driver.  Workers send their results back; the driver writes a
batch of them into the store (Zarr's local store writes each chunk to a
temporary file and renames it, so a chunk is the old one or the new one), then
appends their journal lines in one write and fsyncs.  A case is **done** when
its journal line exists *and* the store's content at its position hashes to the
line's checksum.  So a SIGKILL at any moment loses no finished case (its chunk
is whole, its line is there) and counts none twice (the last line of a key
wins; a case without a line is run again, over whatever the store held for
it); a torn last line is cut on open; a damaged or edited case (store content
or journal line) fails its checksum and is run again, and the run says how
many (:attr:`Reconciled.damaged`).

A sweep folder of another layout (its manifest's ``format_version``, e.g. the
first layout's netCDF file per case) is refused in one line
(:func:`resolve_folder`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import shutil
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import drillvib.sweep.provenance as provenance
from drillvib.config.schema import ConfigError
from drillvib.config.toml import describe, loads
from drillvib.files import append, atomic_write, is_temporary, json_safe
from drillvib.sweep.axes import FORMAT, FORMAT_VERSION, Case, Sweep
from drillvib.sweep.errors import SweepChanged, SweepError

MANIFEST, BASE, INDEX, STORE, SUMMARY, LOCK = (
    "sweep.json",
    "base.toml",
    "index.jsonl",
    "store.zarr",
    "summary.nc",
    "sweep.lock",
)
#: outcomes of a case that ended with a result (solver status 0 or not)
DONE_WITH_RESULT = ("finished", "failed")
#: outcome codes in the store (0: no result written)
OUTCOMES = ("pending", "finished", "failed", "error", "interrupted")
#: the store's ``status`` of a case without a solver status (an exception)
NO_STATUS = -100
#: cases per chunk along the case dimension
CASE_CHUNK = 1024


# --------------------------------------------------------------------------- the journal


class Index:
    """The append-only JSON-lines journal; the last line of a key wins."""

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
            except (ValueError, KeyError, TypeError):  # damaged in the middle: that case runs again
                self.skipped_lines += 1
        return out

    def append(self, recs: dict[str, Any] | Sequence[dict[str, Any]]) -> None:
        """Append one record or several in one write, then fsync."""
        if isinstance(recs, dict):
            recs = [recs]
        if not recs:
            return
        data = b"".join(
            (json.dumps(json_safe(r), separators=(",", ":"), allow_nan=False) + "\n").encode() for r in recs
        )
        append(self.path, data)


# --------------------------------------------------------------------------- checksums


def series_digest(ds: Any) -> str:
    """SHA-256 (24 hex digits) of a kept time series: every variable's name, shape and values.

    Strings are hashed as text, so the digest of a Dataset and of its Zarr
    round trip agree (object and NumPy string dtypes alike).
    """
    h = hashlib.sha256()
    for name in sorted(map(str, ds.variables)):
        v = np.asarray(ds[name].values)
        h.update(f"{name}\0{v.shape}\0{v.dtype.kind in 'OUST'}\0".encode())
        if v.dtype.kind in "OUST":
            h.update("\0".join(map(str, v.ravel())).encode())
        else:
            h.update(np.ascontiguousarray(v).tobytes())
    return h.hexdigest()[:24]


def checksum(
    key: str, outcome: str, status: int, message: str, names: Sequence[str], values: np.ndarray, series: str = ""
) -> str:
    """SHA-256 (24 hex digits) of what the store holds of one case: key, outcome, status,
    message, the metric names and their float64 values (none for an exception), the digest of
    its kept series."""
    if outcome == "error":
        names, values = (), np.empty(0)
    h = hashlib.sha256(f"{key}\0{outcome}\0{int(status)}\0{message}\0{','.join(names)}\0{series}\0".encode())
    h.update(np.ascontiguousarray(np.asarray(values, dtype="<f8")).tobytes())
    return h.hexdigest()[:24]


# --------------------------------------------------------------------------- the store


def _zarr():
    import zarr

    return zarr


class CaseStore:
    """The one Zarr store of a sweep: arrays over the flat case index, kept series in groups.

    Only the driver writes (:meth:`write`, ``writer=True``, under the folder's
    lock); a reader (``writer=False``) opens it read-only and changes nothing,
    so a summary can be read while a sweep runs.  Every case's position is its
    place in the grid's C order (``Sweep.cases``).
    """

    def __init__(self, folder: Path, n_cases: int, *, create: bool = False, writer: bool = False):
        zarr = _zarr()
        self.path = folder / STORE
        self.n = n_cases
        if not writer and not (self.path / "zarr.json").exists():
            raise SweepError(f"{folder}: no sweep store ({STORE}); the sweep has not stored a case yet")
        if create or not (self.path / "zarr.json").exists():
            self.root = zarr.open_group(str(self.path), mode="a", zarr_format=3)
            kw = {"shape": (n_cases,), "chunks": (min(CASE_CHUNK, max(n_cases, 1)),), "dimension_names": ("case",)}
            for name, dtype, fill in (
                ("outcome", "i1", 0),
                ("status", "i4", NO_STATUS),
                ("message", str, ""),
                ("checksum", str, ""),
                ("wall_time_s", "f8", np.nan),
            ):
                if name not in self.root:
                    self.root.create_array(name, dtype=dtype, fill_value=fill, **kw)
            self.root.attrs.update(n_cases=n_cases)
        else:
            self.root = zarr.open_group(str(self.path), mode="a" if writer else "r", zarr_format=3)
        if writer:  # under the folder's lock: no other writer
            for p in self.path.rglob("*.partial"):  # a chunk write that SIGKILL stopped before its rename
                p.unlink(missing_ok=True)

    # ----------------------------------------------------------------- names and arrays

    @property
    def metric_names(self) -> list[str]:
        return list(self.root.attrs.get("metric_names", []))

    def _metrics_array(self, names: Sequence[str]):
        """The (case, metric) array, created with ``names`` at the first write."""
        if "metrics" not in self.root:
            self.root.attrs["metric_names"] = list(names)
            self.root.create_array(
                "metrics",
                shape=(self.n, len(names)),
                chunks=(min(CASE_CHUNK, max(self.n, 1)), max(len(names), 1)),
                dtype="f8",
                fill_value=np.nan,
                dimension_names=("case", "metric"),
            )
        return self.root["metrics"]

    # ----------------------------------------------------------------- writing

    def write(self, batch: Sequence[tuple[int, dict[str, Any]]]) -> list[str]:
        """Write the results of a batch ``[(position, result), ...]``; their checksums, in order.

        The series of a case that kept them go first (one group each), then the
        arrays; the caller appends the journal lines after (that marks them done).
        """
        if not batch:
            return []
        pos = np.array([i for i, _ in batch], dtype=np.int64)
        order = np.argsort(pos)
        names = self.metric_names
        first = next((r["metrics"] for _, r in batch if r.get("metrics")), None)
        if not names and first:
            names = list(first)
        values = np.full((len(batch), len(names)), np.nan)
        sums = []
        for j, (_, r) in enumerate(batch):
            m = r.get("metrics") or {}
            for k, name in enumerate(names):
                v = m.get(name)
                values[j, k] = np.nan if v is None else float(v)
            digest = ""
            ds = r.get("series")
            if ds is not None:
                self.write_series(r["key"], ds)
                digest = series_digest(ds)
            r["series_digest"] = digest
            status = NO_STATUS if r.get("status") is None else int(r["status"])
            sums.append(checksum(r["key"], r["outcome"], status, r.get("message", ""), names, values[j], digest))
        pos_s = pos[order]
        if names:
            self._metrics_array(names).oindex[pos_s, :] = values[order]
        self.root["outcome"].oindex[pos_s] = np.array([OUTCOMES.index(batch[j][1]["outcome"]) for j in order], "i1")
        st = [NO_STATUS if batch[j][1].get("status") is None else int(batch[j][1]["status"]) for j in order]
        self.root["status"].oindex[pos_s] = np.array(st, "i4")
        self.root["message"].oindex[pos_s] = np.array([batch[j][1].get("message", "") for j in order], dtype=object)
        self.root["checksum"].oindex[pos_s] = np.array([sums[j] for j in order], dtype=object)
        wall = [batch[j][1].get("wall_time_s") for j in order]
        self.root["wall_time_s"].oindex[pos_s] = np.array([np.nan if w is None else w for w in wall], "f8")
        return sums

    def write_series(self, key: str, ds: Any) -> None:
        """The time series of case ``key`` into ``series/KEY`` (replacing what a killed run left)."""
        ds.to_zarr(str(self.path), group=f"series/{key}", mode="w", consolidated=False, zarr_format=3)

    # ----------------------------------------------------------------- reading

    def arrays(self) -> dict[str, np.ndarray]:
        """Every per-case array, loaded: outcome (str), status, message, checksum, wall_time_s, metrics."""
        out = {k: self.root[k][:] for k in ("outcome", "status", "message", "checksum", "wall_time_s")}
        out["outcome"] = np.array(OUTCOMES, dtype=object)[np.clip(out["outcome"], 0, len(OUTCOMES) - 1)]
        names = self.metric_names
        out["metrics"] = self.root["metrics"][:] if names and "metrics" in self.root else np.full((self.n, 0), np.nan)
        return out

    def has_series(self, key: str) -> bool:
        return (self.path / "series" / key / "zarr.json").exists()

    def series(self, key: str):
        """The kept time series of case ``key`` (fully loaded)."""
        import xarray as xr

        with xr.open_zarr(str(self.path), group=f"series/{key}", consolidated=False, chunks=None) as ds:
            return ds.load()

    def stored_checksum(
        self, i: int, key: str, a: Mapping[str, np.ndarray], with_series: bool, digest: str = ""
    ) -> str:
        """The checksum of what the store holds at position ``i`` now (``a``: :meth:`arrays`).

        ``with_series``: read the case's series back and hash them (resume); else use
        ``digest``, the series digest its journal line recorded (reading a summary: the
        metrics are verified, the series are not read).
        """
        if with_series:
            try:
                digest = series_digest(self.series(key))
            except Exception:  # missing or damaged group
                digest = "unreadable"
        return checksum(
            key, str(a["outcome"][i]), int(a["status"][i]), str(a["message"][i]), self.metric_names,
            a["metrics"][i], digest,
        )  # fmt: skip


# --------------------------------------------------------------------------- records


def _record(case: Case, pos: int, line: Mapping[str, Any], a: Mapping[str, np.ndarray], names: list[str]) -> dict:
    """The in-memory record of a done case: its journal line with the store's content."""
    status = int(a["status"][pos])
    rec = dict(line)
    rec.update(
        key=case.key,
        index=list(case.index),
        coords=case.coords,
        outcome=str(a["outcome"][pos]),
        status=None if status == NO_STATUS else status,
        message=str(a["message"][pos]),
        metrics=({} if rec.get("outcome") == "error" else dict(zip(names, map(float, a["metrics"][pos])))),
        wall_time_s=float(a["wall_time_s"][pos]),
    )
    return rec


@dataclasses.dataclass
class Reconciled:
    """What resume found: the done cases' records by key, and the keys run again because their
    content did not match its checksum (damaged store, edited journal line)."""

    done: dict[str, dict[str, Any]]
    damaged: list[str]
    torn_lines: int = 0


def reconcile(
    folder: Path,
    sweep: Sweep,
    index: Index,
    store: CaseStore,
    retry_errors: bool,
    keeps: Callable[[Case], str] = lambda case: "metrics",
) -> Reconciled:
    """The cases that are done, each verified against its checksum (module docstring)."""
    lines = index.load()
    a = store.arrays()
    names = store.metric_names
    done: dict[str, dict[str, Any]] = {}
    damaged: list[str] = []
    for pos, case in enumerate(sweep.cases):
        line = lines.get(case.key)
        if line is None or line.get("outcome") not in (*DONE_WITH_RESULT, "error"):
            continue  # not run, or interrupted: run it
        if line.get("outcome") == "error" and retry_errors:
            continue
        with_series = line.get("kept") == "series"
        if line.get("checksum") != store.stored_checksum(pos, case.key, a, with_series) or str(
            a["outcome"][pos]
        ) != line.get("outcome"):
            damaged.append(case.key)
            continue
        if line.get("outcome") in DONE_WITH_RESULT and keeps(case) == "series" and not with_series:
            continue  # kept its metrics only; this run asks its series
        done[case.key] = _record(case, pos, line, a, names)
    return Reconciled(done, damaged, index.skipped_lines)


def records(folder: Path, man: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The records of a folder's done cases by key, for reading (checksums verified, the kept
    series by the digest their line recorded, without reading them)."""
    keys = man["cases"]
    store = CaseStore(folder, len(keys)) if (folder / STORE / "zarr.json").exists() else None
    if store is None:
        return {}
    lines = Index(folder / INDEX).load()
    a = store.arrays()
    names = store.metric_names
    out = {}
    for pos, key in enumerate(keys):
        line = lines.get(key)
        if line is None or line.get("outcome") not in (*DONE_WITH_RESULT, "error"):
            continue
        if line.get("checksum") != store.stored_checksum(pos, key, a, False, line.get("series_digest") or ""):
            continue
        case = Case(tuple(line.get("index", ())), line.get("coords", {}), "", key)
        out[key] = _record(case, pos, line, a, names)
    return out


def has_series(rec: Mapping[str, Any]) -> bool:
    """Whether a record's case kept its time series."""
    return rec.get("outcome") in DONE_WITH_RESULT and rec.get("kept") == "series"


def case_dataset(folder: Path, key: str, man: Mapping[str, Any] | None = None):
    """The kept time series of case ``key`` of a sweep folder, checked against the
    digest its journal line recorded (:class:`SweepError` if damaged)."""
    man = load_manifest(folder) if man is None else man
    store = CaseStore(folder, len(man["cases"]))
    if not store.has_series(key):
        raise SweepError(f"{folder}: case {key} kept its metrics only (run it with keep='series')")
    ds = store.series(key)
    want = (Index(folder / INDEX).load().get(key) or {}).get("series_digest")
    if want and series_digest(ds) != want:
        raise SweepError(f"{folder}: the stored series of case {key} do not match their checksum (damaged); "
                         "run the sweep again to recompute it")  # fmt: skip
    return ds


# --------------------------------------------------------------------------- manifest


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
        if p.name == STORE and p.is_dir() and not any(p.iterdir()):
            continue
        if p.name not in (LOCK, BASE) and not is_temporary(p.name):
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
            elif int(old.get("format_version", 1)) != FORMAT_VERSION:
                problem = SweepError(
                    f"{cand}: a sweep folder of another layout (format {old.get('format_version', 1)}, this drillvib "
                    f"writes {FORMAT_VERSION}); it is not read or resumed: run the sweep into another folder"
                )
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
    """Start a new sweep folder: the store, ``base.toml`` and the manifest (written last)."""
    if (folder / STORE).exists():  # left by a start killed before its manifest
        shutil.rmtree(folder / STORE)
    CaseStore(folder, sweep.size, create=True, writer=True)
    man = sweep.manifest()
    man["format_version"] = FORMAT_VERSION
    man["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    man["source_fingerprint"] = provenance.source_fingerprint()
    atomic_write(folder / BASE, man["base_config_toml"])
    atomic_write(folder / MANIFEST, json.dumps(man, indent=1) + "\n")
    return man


def load_manifest(folder: Path) -> dict[str, Any]:
    """The manifest of a sweep folder; :class:`SweepError` if it is not one."""
    try:
        man = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{folder}: not a drillvib sweep folder (no {MANIFEST})") from None
    except (OSError, ValueError) as exc:
        raise SweepError(f"{folder / MANIFEST}: unreadable manifest ({exc})") from None
    if man.get("format") != FORMAT:
        raise SweepError(f"{folder / MANIFEST}: not a drillvib sweep manifest")
    return man
