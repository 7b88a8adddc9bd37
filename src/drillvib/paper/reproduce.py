"""Reproduce the paper: every case of its Figs 4-15, its numbers and findings, beside ours.

:func:`reproduce` runs the cases of the paper (Ahmadian, Nazari & Jalali, §4) for
both models, a speed sweep that locates each model's contact window, the linear
anchors and (full run only) the Lyapunov exponents and a sensitivity study over
the modelling choices the paper leaves open; it writes one PNG per figure pair
of the paper and ``comparison.md`` / ``comparison.json``: for each finding of
:data:`drillvib.paper.findings.FINDINGS` the paper's value, ours, the verdict and
how it is judged.

Every case is evaluated under three readings of the paper
(:data:`drillvib.paper.cases.CONFIGS`): the ``paper`` preset as it is; the
*contact variant* ``bit.weight = "static"``, ``model.cubic_stiffening = false``;
and the *literal reading* of the printed text, ``bit.law = "time-decay"`` (eq. 20
as printed), ``model.cubic_stiffening = false`` (Appendix A) and
``initial.steady_twist = false`` (a run-up from rest).  Every finding gets a
verdict under each, and beside it the mechanism
(:mod:`drillvib.paper.diagnostics`): overspeed, stick share, whirl shares and
rolling, forcing at the resonances.

The cases run as sweeps (:mod:`drillvib.paper.running`, one folder per
configuration under ``OUTPUT/cases``), so a reproduction resumes where it
stopped and runs on a Dask cluster as any sweep does.  Only the cases that a
figure draws keep their time series; the others (the contact-window grids, the
sensitivity study) keep their metrics only.  Ctrl-C stops the reproduction
(:class:`KeyboardInterrupt`; ``drillvib reproduce`` exits 130) with every
finished case kept for the next run.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from drillvib.analysis.modal import modes_summary
from drillvib.config.toml import override, preset
from drillvib.files import atomic_write, json_safe
from drillvib.paper.cases import (
    CONFIGS,
    CONTACT_VARIANT,
    CRITICAL_SPEED,
    FIGURE_SPEEDS,
    LITERAL_READING,
    MODELS,
    PAPER,
    PARAMETRIC,
    PARAMETRIC_SPEED,
    SENSITIVITY,
    base_config,
    case_speeds,
    window_speeds,
)
from drillvib.paper.diagnostics import run_mechanisms
from drillvib.paper.figures import figures
from drillvib.paper.findings import evaluate
from drillvib.paper.measures import contact_window, impact_counts, run_metrics
from drillvib.paper.report import comparison_md, update_docs
from drillvib.paper.running import MODEL, SPEED, CaseRunner
from drillvib.sweep import interrupt_guard

__all__ = [
    "PAPER",
    "MODELS",
    "CONTACT_VARIANT",
    "LITERAL_READING",
    "SENSITIVITY",
    "impact_counts",
    "contact_window",
    "run_metrics",
    "reproduce",
]


def _window_sweep(summary: xr.Dataset, speeds: np.ndarray) -> dict:
    """The contact-window record of one configuration: per model, the grid speeds and what the sweep found."""
    grid = summary.sel({SPEED: [float(s) for s in speeds]})
    out = {}
    for k in MODELS:
        line = grid.sel({MODEL: k})
        imp = [float(v) for v in line["impact_count"].values]
        out[k] = {
            "speeds_rad_s": [float(x) for x in speeds],
            "impacts": imp,
            "peak_force_n": [float(v) for v in line["impact_peak_force_max_n"].values],
            "max_radial_deflection_m": [float(v) for v in line["max_radial_deflection_m"].values],
            "bit_speed_mean_rad_s": [float(v) for v in line["bit_speed_mean_rad_s"].values],
            "backward_whirl_fraction": [float(v) for v in line["backward_whirl_fraction"].values],
            "window": contact_window(speeds, imp),
        }
    return out


def _sensitivity(runner: CaseRunner, base, step: float) -> list[dict]:
    speeds = window_speeds(step)
    rows = []
    for name, (changes, why) in SENSITIVITY.items():
        res = runner.sweep(f"sensitivity {name}", base_config(base, changes), MODELS, case_speeds(step))
        at = {k: runner.metrics(res, k, CRITICAL_SPEED) for k in MODELS}
        fig = {om: {k: runner.metrics(res, k, om)["impacts"] for k in MODELS} for om in FIGURE_SPEEDS}
        sw = _window_sweep(res.summary, speeds)
        rows.append(
            {
                "variant": name,
                "changes": dict(changes),
                "why": why,
                "impacts_5.725": {k: at[k]["impacts"] for k in MODELS},
                "impacts_4.8": fig[4.8],
                "impacts_8": fig[8.0],
                "peak_force_5.725_n": {k: at[k]["peak_force_n"] for k in MODELS},
                "max_r_5.725_m": {k: at[k]["max_radial_deflection_m"] for k in MODELS},
                "window": {k: sw[k]["window"] for k in MODELS},
            }
        )
    return rows


def reproduce(
    output_dir: str | os.PathLike,
    *,
    progress: Callable[[str], None] | None = None,
    quick: bool = False,
    workers: int | None = None,
    scheduler: Any = None,
    cases_dir: str | os.PathLike | None = None,
    docs: str | os.PathLike | None = None,
    dpi: int = 90,
) -> dict:
    """Run every case of the paper and write figures, ``comparison.md`` and ``comparison.json``.

    Parameters
    ----------
    output_dir : folder for the files (created if missing).
    progress : called with a short message before each stage.
    quick : a coarse sweep (1 rad/s steps), no sensitivity study and no
        Lyapunov exponents; the cases of the figures stay 100 s long.
    workers : processes for the cases (default: up to 2 cores; 1, this
        process, in quick mode); with ``scheduler="local-cluster"`` Dask workers.
    scheduler : run the cases on Dask, as :func:`drillvib.sweep.run` does
        (``"local-cluster"``, ``"tcp://HOST:PORT"`` or a ``distributed.Client``).
    cases_dir : the sweep folders of the cases (default ``output_dir/cases``);
        a second call with the same folder runs only the cases not finished yet.
    docs : a Markdown file whose generated section (docs/reproduction.md) is
        rewritten from this run; ``None``: no docs are touched.
    dpi : resolution of the PNG files.

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C, at once or at the end of the running case (also where
        Python lost the exception in a finalizer: :func:`drillvib.sweep.interrupt_guard`);
        the finished cases are kept, a second call resumes.

    Returns
    -------
    dict
        The content of ``comparison.json``: ``findings`` (rows with ``id``,
        ``finding``, ``paper``, ``ours``, ``agree``, ``ours_variant``,
        ``agree_variant``, ``ours_literal``, ``agree_literal``, ``mechanism``
        (per reading), ``reason``), ``runs``, ``mechanisms`` (per reading, model
        and case), ``sweep``, ``linear``, ``parametric``, ``sensitivity``,
        ``figures``, ``wall_time_s``.
    """
    with interrupt_guard() as interrupt:

        def say(msg: str) -> None:  # every stage starts here: a Ctrl-C that was lost stops it
            interrupt.check()
            if progress is not None:
                progress(msg)

        out = Path(output_dir)
        out.mkdir(parents=True, exist_ok=True)
        workers = (1 if quick else min(2, os.cpu_count() or 1)) if workers is None else int(workers)
        cases = out / "cases" if cases_dir is None else cases_dir
        with CaseRunner(cases, workers=workers, scheduler=scheduler, progress=say) as runner:
            R = _reproduce(out, runner, say, quick, dpi)
        interrupt.check()
    if docs is not None:
        update_docs(docs, R)
    return R


def _reproduce(out: Path, runner: CaseRunner, say: Callable[[str], None], quick: bool, dpi: int) -> dict:
    from drillvib._version import __version__

    t_start = time.perf_counter()
    base = preset("paper")
    R: dict = {"version": __version__, "quick": bool(quick), "sample_rate_hz": float(base.solver.sample_rate)}
    R["initial_deflection_m"] = float(base.initial.lateral_displacement)

    say("linear analysis")
    R["linear"] = {k: modes_summary(override(base, {"model.kind": k})) for k in MODELS}

    step = 1.0 if quick else 0.1
    speeds = window_speeds(step)
    radius = float(base.collar.outer_diameter) / 2
    D: dict[str, xr.Dataset] = {}
    R["runs"], R["parametric"] = {c: {} for c in CONFIGS}, {c: {} for c in CONFIGS}
    R["mechanisms"] = {c: {} for c in CONFIGS}
    R["sweep_step"], R["sweep"] = step, {}
    prefix = {"preset": "", "variant": "var:", "literal": "lit:"}

    def mech(c: str, key: str, k: str, ds: xr.Dataset, e0: float) -> None:
        R["mechanisms"][c][f"{k}@{key}"] = run_mechanisms(ds, R["linear"][k], radius=radius, eccentricity=e0)

    for c, changes in CONFIGS.items():
        # every figure speed keeps its time series: the figures draw some, the mechanisms read all
        drawn = {(k, om) for om in FIGURE_SPEEDS for k in MODELS}
        cfg = base_config(base, changes)
        res = runner.sweep(c, cfg, MODELS, case_speeds(step), datasets=drawn)
        for om in FIGURE_SPEEDS:
            for k in MODELS:
                ds = D[f"{prefix.get(c, c + ':')}d{om:g}:{k}"] = runner.dataset(res, k, om)
                R["runs"][c][f"{k}@{om:g}"] = runner.metrics(res, k, om)
                mech(c, f"{om:g}", k, ds, cfg.unbalance.eccentricity)
        R["sweep"][c] = _window_sweep(res.summary, speeds)
        drawn = {(k, PARAMETRIC_SPEED) for k in MODELS}
        res = runner.sweep(
            f"{c} parametric n=3 e0=0",
            base_config(base, {**changes, **PARAMETRIC}),
            MODELS,
            [PARAMETRIC_SPEED],
            datasets=drawn,
        )
        for k in MODELS:
            ds = runner.dataset(res, k, PARAMETRIC_SPEED)
            if c == "preset":
                D[f"par:{k}"] = ds
            R["parametric"][c][k] = runner.metrics(res, k, PARAMETRIC_SPEED)
            mech(c, "parametric", k, ds, 0.0)

    if not quick:
        from drillvib.analysis.lyapunov import model_lyapunov

        say(f"Lyapunov exponents at {CRITICAL_SPEED:g} rad/s")
        R["lyapunov"] = {
            c: {
                k: model_lyapunov(
                    override(base_config(base, changes), {MODEL: k, SPEED: CRITICAL_SPEED}), transient=20.0
                ).as_dict()
                for k in MODELS
            }
            for c, changes in CONFIGS.items()
            # the time-decay law makes the vector field non-autonomous: no flow map, no exponent (chaos: n/a)
            if changes.get("bit.law") != "time-decay"
        }
        sstep = 0.1
        say(f"sensitivity study ({len(SENSITIVITY)} variants, sweep step {sstep:g} rad/s)")
        R["sensitivity_step"] = sstep
        R["sensitivity"] = _sensitivity(runner, base, sstep)

    say("figures")
    R["figures"] = figures(out, D, R["sweep"], dpi)
    R["findings"] = evaluate(R)
    R["wall_time_s"] = time.perf_counter() - t_start
    R = json_safe(R)
    atomic_write(out / "comparison.json", json.dumps(R, indent=1, allow_nan=False))
    atomic_write(out / "comparison.md", comparison_md(R))
    return R
