"""One case: run it (in a worker), its outcome, its metrics and what it keeps.

:func:`run_cases` is the one function the executors send to workers (a batch of
cases per task, to spread the cost of the round trip); it never raises for a
problem of a case: an exception becomes an ``"error"`` outcome.  What a case
keeps (:data:`KEEP`): ``"metrics"``, its metrics only (the store's arrays);
``"series"`` (old name ``"dataset"``), its time series too, decimated if asked.
Only what is kept is built: a metrics-only case builds the five series the
metrics read (:data:`drillvib.results.dataset.METRIC_SERIES`), not the other
eleven (the same metrics to the bit: tests/test_store.py).
"""

from __future__ import annotations

import numbers
import time
import traceback
from collections.abc import Mapping, Sequence
from typing import Any

import drillvib.sweep.provenance as provenance
from drillvib.analysis.metrics import case_metrics
from drillvib.analysis.tool_logs import tool_metrics
from drillvib.config.toml import loads
from drillvib.sweep.errors import SweepError

#: what a case can keep: its metrics only, or its time series too ("dataset": the old name of "series")
KEEP = ("metrics", "series", "dataset")
#: one case as a worker receives it: (config TOML, key, what it keeps, keep every N-th sample)
Payload = tuple[str, str, str, int]


def keeps_series(keep: str) -> bool:
    """Whether ``keep`` asks for the time series."""
    return keep in ("series", "dataset")


def metrics(ds: Any, *, discard: float = 0.0) -> dict[str, float]:
    """The metrics a sweep records per case: the numeric entries of
    :func:`drillvib.analysis.metrics.case_metrics` (every one is a metric), as floats, and, where the run
    has sensors (``sensors.positions``), what each recorded (:func:`drillvib.analysis.tool_logs.tool_metrics`)."""
    return numeric(case_metrics(ds, discard=discard)) | tool_metrics(ds, discard=discard)


def numeric(s: Mapping[str, Any]) -> dict[str, float]:
    """The numeric entries of a metrics mapping, as floats."""
    return {k: float(v) for k, v in s.items() if isinstance(v, numbers.Real)}


def outcome_of(status: int) -> str:
    """``finished`` (status 0), ``interrupted`` (-2) or ``failed`` (any other solver status)."""
    return "finished" if status == 0 else ("interrupted" if status == -2 else "failed")


def simulate_case(cfg, variables: Sequence[str] | None, toml: str | None = None) -> tuple[Any, float]:
    """:func:`drillvib.simulate.simulate` on the compiled path, building only ``variables``
    (``None``: all, the very Dataset of ``simulate(cfg)``); ``(Dataset, integration wall time [s])``.
    ``toml``: the case's TOML text, ``cfg`` written out (kept in the attrs instead of writing it again).

    The same steps as ``simulate`` (check, memory, assembly, initial state, step
    budget, integration, labelling), so the same numbers to the bit; ``simulate``
    has no way to build a part of its Dataset.
    """
    from drillvib.integrate.common import step_budget
    from drillvib.integrate.solvers import solver_of
    from drillvib.model.assembly import assemble
    from drillvib.model.initial import initial_state
    from drillvib.results.dataset import build_dataset
    from drillvib.simulate import check_memory, check_sensors, with_configured_sensors

    s = cfg.solver
    strategy = solver_of("compiled")
    strategy.check(s.method)
    check_memory(cfg)
    model = assemble(cfg)
    y0 = initial_state(model)
    check_sensors(model, y0)
    t = time.perf_counter()
    integ = strategy.integrate(
        model, y0, s.duration, s.sample_rate, method=s.method, rtol=s.rtol, atol=s.atol, max_step=s.max_step,
        max_steps=step_budget(s.max_steps_per_second, s.duration), progress=None,
    )  # fmt: skip
    t_int = time.perf_counter() - t
    if variables is not None and cfg.sensors.positions:  # the sensors read the states
        variables = (*variables, "q", "qdot")
    ds = build_dataset(model, integ, y0, variables=variables, config_toml=toml)
    return with_configured_sensors(ds, model), t_int


def run_case(toml: str, key: str, keep: str = "metrics", decimate: int = 1) -> dict[str, Any]:
    """Run one case (in a worker) and return its outcome, metrics and, if kept, its series.

    Never raises for a problem of the case: an exception becomes an ``"error"``
    outcome.  ``timing`` holds the seconds spent integrating, building the
    Dataset and computing the metrics (the benchmark's breakdown).
    """
    from drillvib.results.dataset import METRIC_SERIES

    start = time.perf_counter()
    timing: dict[str, float] = {}
    try:
        version = provenance.package_version()
        if provenance.case_key(toml, version) != key:
            raise SweepError(
                f"this worker runs drillvib {version}; the sweep was defined with another version (case key mismatch)"
            )
        cfg = loads(toml)
        t = time.perf_counter()
        ds, timing["integrate_s"] = simulate_case(cfg, None if keeps_series(keep) else METRIC_SERIES, toml)
        timing["simulate_s"] = time.perf_counter() - t
        t = time.perf_counter()
        status = int(ds.attrs.get("status", 0))
        res: dict[str, Any] = {
            "key": key,
            "outcome": outcome_of(status),
            "status": status,
            "message": str(ds.attrs.get("message", "")),
            "metrics": metrics(ds, discard=cfg.solver.discard),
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
    res["wall_time_s"] = time.perf_counter() - start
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
