"""``drillvib converge`` and ``drillvib ensemble``: convergence tables and ensemble intervals.

The commands are to be registered on the main group in :mod:`drillvib.cli.main`
(``app.add_command(converge)``, ``app.add_command(ensemble)``).  The analyses
are :func:`drillvib.analysis.convergence.convergence` and
:mod:`drillvib.analysis.ensembles`; with ``--output DIR`` the cases run on the
sweep machinery (:func:`sweep_runner`: one sweep folder per study, resumable,
local processes or Dask), without it here, one after another.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from drillvib.cli.common import NETCDF_SUFFIXES, BadInput, base_config, check_output, parse_value, source_options
from drillvib.files import json_safe as _json_safe

if TYPE_CHECKING:  # the analyses are imported by the commands that use them: the CLI starts without them
    import xarray as xr

    from drillvib.analysis.convergence import Study
    from drillvib.config.schema import Config

__all__ = ["converge", "ensemble", "sweep_runner", "sweep_ensemble", "run_sweep_summary"]


def run_sweep_summary(definition, folder: Path, discard: float, workers, scheduler, progress: bool) -> xr.Dataset:
    """Run one sweep (metrics only without a transient to drop; with one, the case files are kept and
    the metrics recomputed over ``t >= discard``) and return its summary."""
    import drillvib.sweep as sw

    keep = "dataset" if discard > 0 else "metrics"
    sw.run(definition, folder, workers=workers, scheduler=scheduler, progress=progress, keep=keep)
    return sw.summarize(folder, recompute=True, discard=discard) if discard > 0 else sw.summarize(folder)


def sweep_runner(folder: str | Path, *, workers: int | None = 0, scheduler: Any = None, progress: bool = False):
    """A runner for :func:`~drillvib.analysis.convergence.convergence` on the sweep machinery.

    Each study is a 1-D sweep over its field in ``folder/<study>/`` (resumed
    when the same command runs again; ``workers``/``scheduler`` as for
    :func:`drillvib.sweep.run`, e.g. ``scheduler="local-cluster"`` for Dask).
    """
    root = Path(folder)

    def run(base: Config, study: Study, discard: float) -> xr.Dataset:
        import drillvib.sweep as sw

        definition = sw.define(base, {study.path: list(study.levels)}, derived=study.derived)
        return run_sweep_summary(definition, root / study.name, discard, workers, scheduler, progress)

    return run


def sweep_ensemble(
    cfg: Config,
    members: int,
    folder: str | Path,
    *,
    spread: float = 0.5,
    seed: int = 0,
    discard: float | None = None,
    workers: int | None = 0,
    scheduler: Any = None,
    progress: bool = False,
    confidence: float = 0.95,
    phases: bool = True,
) -> tuple[xr.Dataset, xr.Dataset]:
    """The members as a sweep axis (:data:`~drillvib.analysis.ensembles.MEMBER_AXIS`) in ``folder``, each
    with its phase (``initial.lateral_phase``, :func:`~drillvib.analysis.ensembles.member_settings`);
    returns (the sweep summary, its :func:`~drillvib.analysis.ensembles.ensemble_statistics`)."""
    import drillvib.sweep as sw
    from drillvib.analysis.convergence import default_discard
    from drillvib.analysis.ensembles import MEMBER_AXIS, ensemble_axis, ensemble_statistics, member_settings

    if discard is None:
        discard = default_discard(cfg.solver.duration)
    definition = sw.define(cfg, ensemble_axis(cfg, members, spread=spread, seed=seed),
                           derived=member_settings(cfg, members, spread=spread, seed=seed, phases=phases))  # fmt: skip
    summary = run_sweep_summary(definition, Path(folder), float(discard), workers, scheduler, progress)
    return summary, ensemble_statistics(summary, MEMBER_AXIS, confidence=confidence)


def _int_list(text: str | None, opt: str) -> tuple[int, ...] | None:
    if text is None:
        return None
    try:
        vals = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise BadInput(f"{opt} {text!r}: a list of whole numbers, e.g. 1,2,3,5,8") from None
    return vals


def _float_list(text: str | None, opt: str) -> tuple[float, ...] | None:
    if text is None:
        return None
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise BadInput(f"{opt} {text!r}: a list of numbers, e.g. 1e-5,1e-6,1e-7") from None


def _base(config, preset, sets, duration, sample_rate) -> Config:
    return base_config(
        config,
        preset,
        sets,
        **{
            "solver.duration": parse_value(duration) if duration else None,
            "solver.sample_rate": parse_value(sample_rate) if sample_rate else None,
        },
    )


_run_options = [
    click.option("--duration", "-T", default=None, help="simulated time of each case [s]"),
    click.option("--sample-rate", default=None, help="output samples per second [Hz]"),
    click.option(
        "--discard",
        type=float,
        default=None,
        help="transient left out of the metrics [s] (default: a quarter of the run)",
    ),
    click.option(
        "--output",
        "-o",
        type=click.Path(path_type=Path),
        default=None,
        help="run the cases as sweeps in this folder (resumable; --workers, --scheduler); default: here",
    ),
    click.option(
        "--workers",
        "-j",
        type=click.IntRange(min=0),
        default=0,
        help="local worker processes of the sweeps (default 0: this process)",
    ),
    click.option("--scheduler", default=None, help="Dask: tcp://HOST:PORT of a running scheduler, or local-cluster"),
    click.option("--json", "as_json", is_flag=True, help="print JSON"),
]


def _with_run_options(f):
    for opt in reversed(_run_options):
        f = opt(f)
    return f


@click.command("converge")
@source_options
@click.option(
    "--modes", default="1,2,3,5,8", help="lateral modes per direction to try (model.lateral_modes); '' for none"
)
@click.option("--stations", default=None, help="contact stations to try (contact.stations), e.g. 5,9,17,33")
@click.option("--axial-modes", default=None, help="axial modes to try (model.axial_modes), e.g. 1,2,4")
@click.option(
    "--rtol", "rtols", default=None, help="solver.rtol values to try (atol in proportion), e.g. 1e-5,1e-6,1e-7"
)
@click.option("--metrics", "metric_names", default=None,
              help="metrics to tabulate, comma-separated (default: analysis.convergence.DEFAULT_METRICS: max radial "
                   "deflection, contact-time fraction, stick-slip severity, mean bit speed, backward whirl, impacts, "
                   "whirl switches)")  # fmt: skip
@click.option("--tol", type=float, default=0.05, show_default=True, help="relative tolerance of the verdict")
@click.option(
    "--save",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="write the convergence Dataset (netCDF) for the summaries of later runs",
)
@_with_run_options
def converge(
    config,
    preset,
    sets,
    modes,
    stations,
    axial_modes,
    rtols,
    metric_names,
    tol,
    save,
    duration,
    sample_rate,
    discard,
    output,
    workers,
    scheduler,
    as_json,
):
    """Rerun a case with growing bases and tighter tolerances, one axis at a time; the smallest converged basis per metric.

    Example: drillvib converge --preset land-12in --modes 1,2,3,5,8 --duration 20 --json
    """
    from drillvib.analysis.convergence import DEFAULT_METRICS, convergence, format_table, verdicts

    cfg = _base(config, preset, sets, duration, sample_rate)
    if save is not None:  # checked before any run, like every output of the CLI
        save = check_output(save, "--save", NETCDF_SUFFIXES, ".nc")
    metrics = tuple(m.strip() for m in metric_names.split(",") if m.strip()) if metric_names else DEFAULT_METRICS
    runner = None if output is None else sweep_runner(output, workers=workers, scheduler=scheduler)
    try:
        table = convergence(
            cfg,
            lateral_modes=_int_list(modes, "--modes") or None,
            stations=_int_list(stations, "--stations"),
            axial_modes=_int_list(axial_modes, "--axial-modes"),
            tolerances=_float_list(rtols, "--rtol"),
            metrics=metrics,
            tol=tol,
            discard=discard,
            runner=runner,
        )
    except (ValueError, KeyError) as exc:
        raise BadInput(str(exc).strip("'\"")) from None
    if save is not None:
        from drillvib.results.dataset import write_netcdf  # atomic, the target checked (drillvib.files)

        write_netcdf(table, save)
    if as_json:
        click.echo(json.dumps(_json_safe(verdicts(table)), indent=2))
    else:
        click.echo(format_table(table))


@click.command("ensemble")
@source_options
@click.option("--members", "-n", type=click.IntRange(min=2), default=5, show_default=True, help="ensemble members")
@click.option(
    "--spread",
    type=float,
    default=0.5,
    show_default=True,
    help="relative spread of the start deflection initial.lateral_displacement",
)
@click.option("--seed", type=int, default=0, show_default=True, help="seed of the perturbations")
@click.option(
    "--phases/--no-phases", default=True, help="also a random phase of the start deflection (initial.lateral_phase)"
)
@click.option(
    "--window",
    type=float,
    default=None,
    help="instead of an ensemble: batch means of one run over windows of this length [s]",
)
@click.option("--confidence", type=float, default=0.95, show_default=True, help="confidence level of the intervals")
@_with_run_options
def ensemble(
    config,
    preset,
    sets,
    members,
    spread,
    seed,
    phases,
    window,
    confidence,
    duration,
    sample_rate,
    discard,
    output,
    workers,
    scheduler,
    as_json,
):
    """Each metric as a mean with a confidence interval: an ensemble of perturbed runs, or windows of one run.

    Example: drillvib ensemble --preset paper --set contact.clearance=0.035 --members 5 --duration 20
    """
    from drillvib.analysis.convergence import default_discard
    from drillvib.analysis.ensembles import ensemble_statistics, format_statistics, run_ensemble, window_statistics

    cfg = _base(config, preset, sets, duration, sample_rate)
    d = default_discard(cfg.solver.duration) if discard is None else discard
    try:
        if window is not None:
            from drillvib.simulate import simulate

            stats = window_statistics(simulate(cfg), window, discard=d, confidence=confidence)
        elif output is not None:
            _, stats = sweep_ensemble(
                cfg,
                members,
                output,
                spread=spread,
                seed=seed,
                discard=d,
                workers=workers,
                scheduler=scheduler,
                confidence=confidence,
                phases=phases,
            )
        else:
            stats = ensemble_statistics(
                run_ensemble(cfg, members, spread=spread, seed=seed, phases=phases, discard=d), confidence=confidence
            )
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    if as_json:
        out = {k: (float(v) if v.ndim == 0 else v.values.tolist()) for k, v in stats.data_vars.items()}
        click.echo(
            json.dumps(
                _json_safe({"attrs": {k: v for k, v in stats.attrs.items()}, "statistics": out}), indent=2, default=str
            )
        )
    else:
        click.echo("\n".join(format_statistics(stats)))
