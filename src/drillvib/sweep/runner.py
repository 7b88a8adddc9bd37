"""The runner: run the cases a sweep folder does not hold yet, write each as it ends."""

from __future__ import annotations

import os
import time
import traceback
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import xarray as xr

import drillvib.sweep.provenance as provenance
from drillvib.results.dataset import read_netcdf, write_netcdf
from drillvib.sweep.axes import Case, Sweep
from drillvib.sweep.case import KEEP, error_result
from drillvib.sweep.errors import SourceChangedWarning, SweepError
from drillvib.sweep.executors import check_executor, executor
from drillvib.sweep.interrupt import interrupt_guard
from drillvib.sweep.progress import progress_bar
from drillvib.sweep.store import (
    CASES,
    DONE_WITH_FILE,
    INDEX,
    SUMMARY,
    Index,
    case_file,
    create,
    json_safe,
    locked,
    reconcile,
    resolve_folder,
)
from drillvib.sweep.summary import summarize

#: what :func:`run` takes as ``keep``: one of :data:`~drillvib.sweep.case.KEEP` for every
#: case, or a function of the case that returns one
Keep = str | Callable[[Case], str]


@dataclass
class SweepResult:
    """What :func:`run` did: counts, timing and the summary Dataset; :meth:`dataset` reads one case."""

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
        return json_safe(d)

    def dataset(self, coords: Mapping[str, Any] | None = None, /, **kw: Any) -> xr.Dataset:
        """The result Dataset of one case, by its coordinates on the axes (where it was kept).

        ``result.dataset({"model.kind": "coupled", "operation.rotary_speed": 5.725})``;
        axes that are plain names may be given as keywords.  Raises
        :class:`~drillvib.sweep.errors.SweepError` for a case that kept its
        metrics only, or that ended without a result (error, pending).
        """
        where = {**(coords or {}), **kw}
        missing = [d for d in self.summary.dims if d not in where]
        if missing:
            raise SweepError(f"dataset: give a value of every axis (missing: {', '.join(map(str, missing))})")
        one = self.summary.sel(where)
        key, outcome = str(one["case"].item()), str(one["outcome"].item())
        path = case_file(self.folder, key)
        if outcome not in DONE_WITH_FILE:
            raise SweepError(f"dataset: the case at {where} has no result (outcome {outcome})")
        if not path.exists():
            raise SweepError(f"dataset: the case at {where} kept its metrics only (run it with keep='dataset')")
        return read_netcdf(path)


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
    keep: Keep = "dataset",
) -> SweepResult:
    """Run the cases of ``sweep`` that ``folder`` does not hold yet; write each as it ends.

    Parameters
    ----------
    sweep : from :func:`~drillvib.sweep.axes.define`.
    folder : the sweep folder; created if needed.  If it holds the same sweep,
        the finished cases are skipped (resume).
    workers : local worker processes (default: one per available core); ``0``
        runs the cases in this process; with ``scheduler="local-cluster"`` the
        number of Dask workers.
    scheduler : ``None`` (local processes), ``"local-cluster"`` (a Dask
        LocalCluster for this run), an address ``"tcp://HOST:PORT"`` of a running
        Dask scheduler, a :class:`distributed.Client` / cluster object, or a
        :class:`~drillvib.sweep.executors.LocalPool` (local processes shared
        by several runs).
    write_on : who writes the case files: ``"worker"`` (needs the folder on the
        workers' file system), ``"driver"`` (results travel back), ``"auto"``
        (worker, except for a scheduler given by address).
    progress : a progress bar on stderr with ETA and failures; ``None``: when
        stderr is a terminal.
    if_changed : the folder holds a sweep with other case keys (config, axes or
        package version changed): ``"error"`` raises
        :class:`~drillvib.sweep.errors.SweepChanged` naming what changed;
        ``"new"`` uses the first sibling ``FOLDER.2``, ``FOLDER.3``... that is
        free or holds this very sweep.
    retry_errors : run again the cases that raised an exception last time
        (solver failures, status != 0, are deterministic and are not rerun).
    on_case : called in this process with each index record as it is written.
    keep : what a case keeps: ``"dataset"`` (its result file ``cases/KEY.nc``
        and its metrics), ``"metrics"`` (its metrics in the index only: no
        file, nothing travels back but the metrics), or a function of the
        :class:`~drillvib.sweep.axes.Case` that returns one of the two.  Not
        part of the case keys: a case that kept its metrics is done for a later
        run that asks metrics only, and is run again by one that asks its dataset.

    A solver failure (status -1) is recorded with its message and partial
    result; an exception in a case is recorded as an ``"error"`` outcome; the
    sweep goes on.  Ctrl-C stops it (:class:`KeyboardInterrupt`), keeping every
    finished case, even where Python lost the exception in a finalizer
    (:mod:`drillvib.sweep.interrupt`).
    """
    t0 = time.perf_counter()
    check_executor(workers, scheduler, write_on)
    keeps = _keeps(keep)
    folder, manifest = resolve_folder(Path(folder), sweep, if_changed)
    folder.mkdir(parents=True, exist_ok=True)
    with locked(folder):
        if manifest is None:
            create(folder, sweep)
        elif manifest.get("source_fingerprint") not in (None, provenance.source_fingerprint()):
            warnings.warn(
                SourceChangedWarning(
                    f"{folder}: the drillvib source files changed since this sweep started "
                    f"(same version {sweep.version}); the finished cases were computed by the earlier code. "
                    "If the physics changed, bump the version or use a new folder."
                ),
                stacklevel=2,
            )
        index = Index(folder / INDEX)
        done = reconcile(folder, sweep, index, retry_errors, keeps)
        todo = sorted((c for c in sweep.cases if c.key not in done), key=lambda c: c.key)  # mixed order: honest ETA
        n_bad = sum(r.get("outcome") != "finished" for r in done.values())
        n_run = 0
        with interrupt_guard() as interrupt, executor(workers, scheduler, write_on) as (name, execute, on_worker):
            tasks = [(c, str(case_file(folder, c.key)) if on_worker else None, keeps(c)) for c in todo]
            with progress_bar(progress, len(todo), len(done)) as bar:
                for case, res in execute(tasks):
                    rec = _record(folder, case, res, keeps(case))
                    index.append(rec)
                    n_run += 1
                    if rec["outcome"] == "interrupted":  # Ctrl-C reached a case run in this process
                        raise KeyboardInterrupt
                    done[case.key] = rec
                    n_bad += rec["outcome"] in ("failed", "error")
                    bar.update(n_bad)
                    if on_case is not None:
                        on_case(rec)
                    interrupt.check()  # a Ctrl-C whose exception a finalizer swallowed
            interrupt.check()
        for tmp in (folder / CASES).glob("*.tmp"):
            tmp.unlink(missing_ok=True)
        summ = summarize(folder, records=done)
        write_netcdf(summ, folder / SUMMARY)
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


def _keeps(keep: Keep) -> Callable[[Case], str]:
    """``keep`` as a checked function of the case."""
    if not callable(keep):
        if keep not in KEEP:
            raise SweepError(f"keep = {keep!r}: must be one of {', '.join(map(repr, KEEP))} or a function of the case")
        return lambda case, k=keep: k

    def checked(case: Case) -> str:
        k = keep(case)
        if k not in KEEP:
            raise SweepError(f"keep({case.coords}) = {k!r}: must be one of {', '.join(map(repr, KEEP))}")
        return k

    return checked


def _record(folder: Path, case: Case, res: dict[str, Any], keep: str = "dataset") -> dict[str, Any]:
    """The index record of a case that ended (the driver writes the file if the worker did not)."""
    outcome = res["outcome"]
    ds = res.pop("dataset", None)
    path = case_file(folder, case.key)
    if ds is not None:
        try:
            write_netcdf(ds, path)
        except Exception as exc:
            res, outcome = error_result(case.key, exc, traceback.format_exc(limit=8)), "error"
    with_file = outcome in DONE_WITH_FILE and keep == "dataset"
    rec = {
        "key": case.key,
        "index": list(case.index),
        "coords": case.coords,
        "outcome": outcome,
        "status": res.get("status"),
        "message": res.get("message", ""),
        "file": f"{CASES}/{case.key}.nc" if with_file else None,
        "kept": keep if outcome in DONE_WITH_FILE else None,
        "metrics": res.get("metrics", {}),
        "drillvib_version": res.get("drillvib_version", provenance.package_version()),
        "source": res.get("source"),
        "wall_time_s": res.get("wall_time_s"),
    }
    if outcome == "error":  # no file holds its inputs: keep them here
        rec["traceback"] = res.get("traceback", "")
        rec["config_toml"] = case.toml
    return rec
