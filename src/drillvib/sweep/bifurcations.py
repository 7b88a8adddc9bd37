"""Bifurcation diagrams: Poincare points against rotary speed, from the cases of a speed sweep.

Many runs, so built on the sweep (:func:`~drillvib.sweep.runner.run`): a
diagram resumes, and runs on local processes or Dask, like any sweep.
:func:`bifurcation` reads the diagrams of a finished speed sweep folder, one per
model; :func:`bifurcation_diagram` defines and runs that sweep for one config
first, with the output sample rate locked to the section period.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from drillvib.analysis.metrics import response_metrics
from drillvib.analysis.poincare import forcing_period, poincare_section, section_discard
from drillvib.config.schema import Config
from drillvib.config.toml import dumps, loads, override
from drillvib.sweep.axes import MODEL, SPEED, define
from drillvib.sweep.errors import SweepError
from drillvib.sweep.runner import run
from drillvib.sweep.store import DONE_WITH_RESULT, case_dataset, load_manifest
from drillvib.sweep.summary import model_groups, summarize

#: variables sampled at the sections unless asked otherwise
DIAGRAM_VARIABLES = ("radial_deflection", "x", "y", "bit_speed")


def bifurcation(
    folder: str | os.PathLike,
    summary: xr.Dataset | None = None,
    *,
    discard: float = 0.0,
    per_revolution: int = 1,
    variables: Sequence[str] = DIAGRAM_VARIABLES,
) -> dict[str, xr.Dataset]:
    """Bifurcation diagrams of a speed sweep folder, one per model: Poincare points against Omega.

    Each case with a result (finished, or failed with its partial result)
    is read back from the sweep's store (a case that kept its metrics only has
    no series: :class:`~drillvib.sweep.errors.SweepError`) and cut once per ``1 / per_revolution``
    motor revolution by :func:`drillvib.analysis.poincare.poincare_section`,
    after ``discard`` [s].  Needs the rotary speed as the only numeric axis.

    Returns
    -------
    dict of xarray.Dataset
        ``{model: Dataset}`` over (``rotary_speed`` [rad/s], ``section``): the
        section values of ``variables`` and ``section_time`` [s], NaN-padded
        where a run has fewer points; per speed ``status``, ``n_impacts`` and
        ``max_radial_deflection`` [m] (float, NaN for a case without a result).
        The form :func:`drillvib.plotting.plot_bifurcation` draws.
    """
    folder = Path(folder)
    summary = summarize(folder) if summary is None else summary
    numeric = [d for d in summary.dims if d != MODEL and summary[d].dtype.kind in "fi"]
    if numeric != [SPEED]:
        raise SweepError(
            f"bifurcation diagrams need the rotary speed as the only numeric axis (axes: {list(summary.dims)})"
        )
    base = loads(summary.attrs["base_config_toml"])
    out = {}
    for label, sub in model_groups(summary, MODEL):
        cfg = override(base, {MODEL: label}) if MODEL in summary.dims else base
        out[label] = _diagram(folder, sub, cfg, label, discard, per_revolution, list(variables))
    return out


def _diagram(
    folder: Path,
    sub: xr.Dataset,
    cfg: Config,
    label: str,
    discard: float,
    per_revolution: int,
    variables: list[str],
) -> xr.Dataset:
    man = load_manifest(folder)
    speeds = sub[SPEED].values
    n = speeds.size
    sections: list[xr.Dataset | None] = []
    status, n_imp, rmax = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    for i in range(n):
        one = sub.isel({SPEED: i})
        sec = None
        if str(one["outcome"].values) in DONE_WITH_RESULT:
            try:
                ds = case_dataset(folder, str(one["case"].values), man)
            except (SweepError, FileNotFoundError):
                raise SweepError(
                    f"{folder}: the case at {speeds[i]:g} rad/s ({label}) kept its metrics only; "
                    "bifurcation diagrams read the cases' time series (run the sweep with keep='series')"
                ) from None
            sec = poincare_section(ds, per_revolution=per_revolution, discard=discard, variables=variables)
            m = response_metrics(ds, discard=discard)  # the same window as the section points
            status[i], n_imp[i], rmax[i] = int(ds.attrs["status"]), m["impact_count"], m["max_radial_deflection_m"]
        sections.append(sec)
    n_sec = max((s.sizes["section"] for s in sections if s is not None), default=0)
    data: dict[str, Any] = {}
    for v in [*variables, "section_time"]:
        arr = np.full((n, n_sec), np.nan)
        for i, s in enumerate(sections):
            if s is not None:
                arr[i, : s.sizes["section"]] = s[v].values
        first = next((s for s in sections if s is not None), None)
        attrs = dict(first[v].attrs) if first is not None else {}
        data[v] = (("rotary_speed", "section"), arr, attrs)
    data["status"] = (("rotary_speed",), status, {"long_name": "run status (0 finished)"})
    data["n_impacts"] = (("rotary_speed",), n_imp, {"units": "1", "long_name": "located impacts after the discard"})
    data["max_radial_deflection"] = (
        ("rotary_speed",),
        rmax,
        {"units": "m", "long_name": "largest radial deflection after the discard"},
    )
    return xr.Dataset(
        data,
        coords={"rotary_speed": ("rotary_speed", speeds, {"units": "rad/s", "long_name": "rotary speed Omega"})},
        attrs={
            "title": "drillvib bifurcation diagram",
            "per_revolution": int(per_revolution),
            "duration_s": float(cfg.solver.duration),
            "discard_s": float(discard),
            "model_kind": label,
            "clearance": float(cfg.contact.clearance),
            "config_toml": dumps(cfg),
        },
    )


def bifurcation_diagram(
    config: Config,
    rotary_speeds: Sequence[float],
    *,
    duration: float | None = None,
    discard: float | None = None,
    per_revolution: int = 1,
    samples_per_period: int | None = None,
    variables: Sequence[str] = DIAGRAM_VARIABLES,
    progress: Callable[[int, float], None] | None = None,
    folder: str | os.PathLike | None = None,
    workers: int | None = 0,
    scheduler: Any = None,
) -> xr.Dataset:
    """Poincare points against rotary speed, one run per speed, as a sweep.

    Each run is ``config`` with ``operation.rotary_speed = Omega``, its own
    default initial state, ``duration`` [s] (default ``config.solver.duration``)
    and an output sample rate of exactly ``samples_per_period`` samples per
    section period (default: at least ``config.solver.sample_rate``), so the
    section times are output samples (no interpolation).  Points before
    ``discard`` [s] (default half the duration) are the transient and dropped.

    Parameters
    ----------
    progress : ``progress(i, Omega)`` is called as the run of speed i ends.
    folder : the sweep folder (resumed if it holds this very sweep); default a
        temporary folder, deleted at the end.
    workers, scheduler : the executor, as for :func:`~drillvib.sweep.runner.run`;
        default ``workers=0``, one run after another in this process.

    Returns
    -------
    xarray.Dataset
        The diagram of :func:`bifurcation` for ``config.model.kind``, with
        ``status`` (int32) and ``n_impacts`` (int64) per speed.  A run that
        raised raises :class:`~drillvib.sweep.errors.SweepError` naming it.
    """
    dur = float(config.solver.duration if duration is None else duration)
    disc = section_discard(0.0, dur) if discard is None else float(discard)
    speeds = [float(om) for om in np.asarray(rotary_speeds, dtype=float).ravel()]
    rate = config.solver.sample_rate

    def locked_sample_rate(cfg: Config) -> dict[str, float]:
        period = forcing_period(float(cfg.operation.rotary_speed), per_revolution)
        m = samples_per_period or math.ceil(rate * period)
        return {"solver.sample_rate": m / period}

    sweep = define(override(config, {"solver.duration": dur}), {SPEED: speeds}, derived=locked_sample_rate)
    position = {c.key: c.index[0] for c in sweep.cases}

    def on_case(rec: dict[str, Any]) -> None:
        i = position[rec["key"]]
        progress(i, speeds[i])

    with contextlib.ExitStack() as stack:
        if folder is None:
            folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="drillvib-bifurcation-"))) / "sweep"
        res = run(
            sweep,
            folder,
            workers=workers,
            scheduler=scheduler,
            progress=False,
            on_case=None if progress is None else on_case,
            keep="series",
        )
        errors = [f for f in res.failures if f["outcome"] == "error"]
        if errors:
            raise SweepError(
                f"bifurcation diagram: {len(errors)} of {res.n_cases} runs raised; "
                f"first at {errors[0]['coords']}: {errors[0]['message']}"
            )
        (bd,) = bifurcation(
            res.folder, res.summary, discard=disc, per_revolution=per_revolution, variables=variables
        ).values()
    bd["status"] = bd["status"].astype(np.int32)
    bd["n_impacts"] = bd["n_impacts"].astype(np.int64)
    bd.attrs.update(duration_s=dur, config_toml=dumps(config))
    return bd
