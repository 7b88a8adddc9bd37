"""One case: run it (in a worker), its outcome, its metrics and what it keeps.

:func:`run_cases` is the one function the executors send to workers (a batch of
cases per task, to spread the cost of the round trip); it never raises for a
problem of a case: an exception becomes an ``"error"`` outcome.  What a case
keeps (:data:`KEEP`): ``"metrics"``, its metrics only (the store's arrays);
``"series"``, its time series too, decimated if asked.
Only what is kept is built: a metrics-only case builds the five series the
metrics read (:data:`drillvib.results.dataset.METRIC_SERIES`), not the other
eleven (the same metrics to the bit: tests/test_store.py).

A case is run by :func:`drillvib.simulate.simulate`, the one pipeline of a run,
from its config and, where the case has one, its explicit start state
(``start``: ``simulate(cfg, y0=start)``, the same numbers to the bit).  What a
case records is :func:`metrics`, or another of :data:`MEASURES` where the case
names one (``measure``: the attractor study records the classification of each
member's tail).  Both are part of the case key
(:func:`drillvib.sweep.provenance.case_key`).
"""

from __future__ import annotations

import json
import numbers
import time
import traceback
from collections.abc import Mapping, Sequence
from typing import Any

import drillvib.sweep.provenance as provenance
from drillvib.analysis.attractors import ATTRACTORS, FAILED, classify
from drillvib.analysis.metrics import case_metrics
from drillvib.analysis.tool_logs import tool_metrics
from drillvib.config.toml import loads
from drillvib.results.dataset import METRIC_SERIES
from drillvib.simulate import simulate
from drillvib.sweep.errors import SweepError

#: what a case can keep: its metrics only, or its time series too
KEEP = ("metrics", "series")
#: one case as a worker receives it: (config TOML, key, what it keeps, keep every N-th sample,
#: its start state or None, its measure or None)
Payload = tuple[str, str, str, int, tuple[float, ...] | None, str | None]
#: the codes of the ``attractor`` metric of the ``"attractor"`` measure: an index into this tuple
ATTRACTOR_CODES = (*ATTRACTORS, FAILED)


def keeps_series(keep: str) -> bool:
    """Whether ``keep`` asks for the time series."""
    return keep == "series"


def metrics(ds: Any, *, discard: float = 0.0) -> dict[str, float]:
    """The metrics a sweep records per case: the numeric entries of
    :func:`drillvib.analysis.metrics.case_metrics` (every one is a metric), as floats, and, where the run
    has sensors (``sensors.positions``), what each recorded (:func:`drillvib.analysis.tool_logs.tool_metrics`)."""
    return numeric(case_metrics(ds, discard=discard)) | tool_metrics(ds, discard=discard)


def attractor_metrics(ds: Any, *, radius: float, tail: float) -> dict[str, float]:
    """The ``"attractor"`` measure: :func:`drillvib.analysis.attractors.classify` of the run's last
    ``tail`` [s] with collar radius ``radius`` [m], its label as the code ``attractor`` (an index
    into :data:`ATTRACTOR_CODES`), its evidence as floats."""
    c = classify(ds, radius=radius, tail=tail)
    return {"attractor": float(ATTRACTOR_CODES.index(c.pop("label")))} | numeric(c)


#: what a case can record besides :func:`metrics`: name -> function of (Dataset, **parameters)
MEASURES = {"attractor": attractor_metrics}


def measure_text(name: str, **params: float) -> str:
    """A case's ``measure``: the JSON text of one of :data:`MEASURES` and its parameters (part of the case key)."""
    if name not in MEASURES:
        raise SweepError(f"measure {name!r}: must be one of {', '.join(MEASURES)}")
    return json.dumps({"name": name, **{k: float(v) for k, v in sorted(params.items())}})


def measured(ds: Any, measure: str | None, *, discard: float) -> dict[str, float]:
    """What a case records: :func:`metrics` over ``t >= discard``, or its ``measure`` (:func:`measure_text`)."""
    if measure is None:
        return metrics(ds, discard=discard)
    spec = json.loads(measure)
    return MEASURES[spec.pop("name")](ds, **spec)


def numeric(s: Mapping[str, Any]) -> dict[str, float]:
    """The numeric entries of a metrics mapping, as floats."""
    return {k: float(v) for k, v in s.items() if isinstance(v, numbers.Real)}


def outcome_of(status: int) -> str:
    """``finished`` (status 0), ``interrupted`` (-2) or ``failed`` (any other solver status)."""
    return "finished" if status == 0 else ("interrupted" if status == -2 else "failed")


def run_case(
    toml: str,
    key: str,
    keep: str = "metrics",
    decimate: int = 1,
    start: Sequence[float] | None = None,
    measure: str | None = None,
) -> dict[str, Any]:
    """Run one case (in a worker) and return its outcome, metrics and, if kept, its series.

    ``start``: the case's start state (default the config's initial state);
    ``measure``: what it records instead of :func:`metrics` (:func:`measured`).
    Never raises for a problem of the case: an exception becomes an ``"error"``
    outcome.  ``timing`` holds the seconds spent integrating, building the
    Dataset and computing the metrics (the benchmark's breakdown).
    """
    begin = time.perf_counter()
    timing: dict[str, float] = {}
    try:
        version = provenance.package_version()
        if provenance.case_key(toml, version, start=start, measure=measure) != key:
            raise SweepError(
                f"this worker runs drillvib {version}; the sweep was defined with another version (case key mismatch)"
            )
        cfg = loads(toml)
        t = time.perf_counter()
        variables = None if keeps_series(keep) else METRIC_SERIES  # every measure reads these series only
        ds = simulate(cfg, y0=None if start is None else list(start), variables=variables, config_toml=toml)
        timing["simulate_s"] = time.perf_counter() - t
        timing["integrate_s"] = float(ds.attrs.get("wall_time_s", float("nan")))
        t = time.perf_counter()
        status = int(ds.attrs.get("status", 0))
        res: dict[str, Any] = {
            "key": key,
            "outcome": outcome_of(status),
            "status": status,
            "message": str(ds.attrs.get("message", "")),
            "metrics": measured(ds, measure, discard=cfg.solver.discard),
            "drillvib_version": str(ds.attrs.get("drillvib_version", "")),
            "source": provenance.source_fingerprint(),
            "series": None,
        }
        timing["metrics_s"] = time.perf_counter() - t
        if res["outcome"] != "interrupted" and keeps_series(keep):
            if decimate > 1:
                ds = ds.isel(time=slice(None, None, decimate))
                ds.attrs["decimate"] = int(decimate)
            res["series"] = ds
    except Exception as exc:
        res = error_result(key, exc, traceback.format_exc(limit=8))
    res["wall_time_s"] = time.perf_counter() - begin
    res["timing"] = timing
    return res


def run_cases(payloads: Sequence[Payload]) -> list[dict[str, Any]]:
    """Run a batch of cases one after another (one task of an executor); their results in order."""
    return [run_case(*p) for p in payloads]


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
        "series": None,
    }
