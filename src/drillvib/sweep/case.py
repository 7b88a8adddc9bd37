"""One case: run it (in a worker), its outcome and its metrics.

:func:`run_case` is the one function the executors send to workers; it never
raises for a problem of the case: an exception becomes an ``"error"`` outcome.
What a case keeps (:data:`KEEP`): ``"dataset"``, its result file and its
metrics; ``"metrics"``, its metrics only (the index record; no file is
written and no Dataset travels back).
"""

from __future__ import annotations

import numbers
import time
import traceback
from collections.abc import Mapping
from typing import Any

import xarray as xr

import drillvib.sweep.provenance as provenance
from drillvib.analysis.metrics import case_metrics
from drillvib.config.toml import loads
from drillvib.results.dataset import write_netcdf
from drillvib.simulate import simulate
from drillvib.sweep.errors import SweepError

#: what a case can keep: its result file and metrics, or its metrics only
KEEP = ("dataset", "metrics")


def metrics(ds: xr.Dataset, *, discard: float = 0.0) -> dict[str, float]:
    """The metrics a sweep records per case: the numeric entries of
    :func:`drillvib.analysis.metrics.case_metrics` (every one is a metric), as floats."""
    return numeric(case_metrics(ds, discard=discard))


def numeric(s: Mapping[str, Any]) -> dict[str, float]:
    """The numeric entries of a metrics mapping, as floats."""
    return {k: float(v) for k, v in s.items() if isinstance(v, numbers.Real)}


def outcome_of(status: int) -> str:
    """``finished`` (status 0), ``interrupted`` (-2) or ``failed`` (any other solver status)."""
    return "finished" if status == 0 else ("interrupted" if status == -2 else "failed")


def run_case(toml: str, key: str, out: str | None, keep: str = "dataset") -> dict[str, Any]:
    """Run one case (in a worker) and return its outcome and metrics.

    ``keep="dataset"``: write the result file when ``out`` is given, else
    return the Dataset (the driver writes it); ``keep="metrics"``: neither.
    Never raises for a problem of the case: an exception becomes an ``"error"`` outcome.
    """
    start = time.perf_counter()
    try:
        version = provenance.package_version()
        if provenance.case_key(toml, version) != key:
            raise SweepError(
                f"this worker runs drillvib {version}; the sweep was defined with another version (case key mismatch)"
            )
        ds = simulate(loads(toml))
        status = int(ds.attrs.get("status", 0))
        res: dict[str, Any] = {
            "key": key,
            "outcome": outcome_of(status),
            "status": status,
            "message": str(ds.attrs.get("message", "")),
            "metrics": metrics(ds),
            "drillvib_version": str(ds.attrs.get("drillvib_version", "")),
            "source": provenance.source_fingerprint(),
            "dataset": None,
        }
        if res["outcome"] != "interrupted" and keep == "dataset":
            if out is not None:
                write_netcdf(ds, out)
            else:
                res["dataset"] = ds
    except Exception as exc:
        res = error_result(key, exc, traceback.format_exc(limit=8))
    res["wall_time_s"] = time.perf_counter() - start
    return res


def error_result(key: str, exc: BaseException, tb: str = "") -> dict[str, Any]:
    """The result of a case that raised ``exc`` (or that an executor lost)."""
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
