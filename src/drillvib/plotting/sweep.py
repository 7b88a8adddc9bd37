"""Figures of a sweep's summary: metrics against rotary speed, heat maps over two axes.

Every function draws into new axes or the caller's, writes the figure only when
``path`` is given, and returns the Figure.  The summary is the Dataset of
:func:`drillvib.sweep.summarize`; its bifurcation diagrams
(:func:`drillvib.sweep.bifurcation`) are drawn by
:func:`drillvib.plotting.sections.plot_bifurcation`.
"""

from __future__ import annotations

import itertools
import os
import re
from collections.abc import Iterator, Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from drillvib.plotting.panels import finish, given_axes
from drillvib.plotting.style import C_ALT, C_MAIN, STYLE
from drillvib.sweep import MODEL, SPEED, contact_windows
from drillvib.sweep.summary import model_groups

__all__ = ["SPEED_PANELS", "plot_vs_speed", "plot_heatmap", "plot_all"]

#: (metric, label, scale) of the metric-against-speed figure
SPEED_PANELS = (
    ("impact_rate_per_s", "impact rate [1/s]", 1.0),
    ("peak_contact_force_n", "peak contact force [kN]", 1e-3),
    ("max_radial_deflection_m", "max radial deflection [mm]", 1e3),
    ("backward_whirl_fraction", "backward whirl fraction [-]", 1.0),
    ("stick_slip_severity", "stick-slip severity [-]", 1.0),
)
#: one line colour per model (or other group)
COLOURS = (C_MAIN, C_ALT, "#2e8b57", "#8e44ad")


def plot_vs_speed(
    summary: xr.Dataset,
    path: str | os.PathLike | None = None,
    *,
    speed: str = SPEED,
    by: str = MODEL,
    panels: Sequence[tuple[str, str, float]] = SPEED_PANELS,
    axes: Sequence[Axes] | None = None,
) -> Figure:
    """Metrics against rotary speed [rad/s], one line per model, contact windows shaded.

    Parameters
    ----------
    summary : xarray.Dataset
        A sweep summary with ``speed`` as an axis (and ``by``, if given, as another).
    path : str or path-like, optional
        Write the figure there; nothing is written if None.
    panels : sequence of (metric, label, scale)
        One panel each, the metric times ``scale`` (e.g. 1e3 for [m] shown in [mm]);
        metrics that no case has are left out.
    axes : sequence of Axes, optional
        One axes per panel that is drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    panels = [p for p in panels if p[0] in summary and np.isfinite(summary[p[0]].values).any()]
    if not panels:
        raise ValueError("plot_vs_speed: no finished case has any of the metrics to plot")
    windows = contact_windows(summary, speed=speed, by=by) if "impacts" in summary else {}
    with plt.rc_context(STYLE):
        owned = axes is None
        if owned:
            fig, axs = plt.subplots(
                len(panels), 1, figsize=(8, 1.9 * len(panels) + 0.6), sharex=True, layout="constrained"
            )
            axs = np.atleast_1d(axs)
        else:
            axs = given_axes(axes, len(panels), "plot_vs_speed")
            fig = axs[0].figure
        for j, (g, sub) in enumerate(model_groups(summary, by)):
            c = COLOURS[j % len(COLOURS)]
            for ax, (m, label, scale) in zip(axs, panels):
                ax.plot(sub[speed].values, sub[m].values * scale, ".-", ms=3, lw=0.8, color=c, label=g)
                ax.set_ylabel(label)
                for a, b in windows.get(g, []):
                    ax.axvspan(a, b, color=c, alpha=0.08, lw=0)
        axs[0].legend(loc="upper right", fontsize=8, title="model (shaded: contact)")
        axs[-1].set_xlabel(f"rotary speed [{summary[speed].attrs.get('units', 'rad/s')}]")
        sec = axs[0].secondary_xaxis("top", functions=(lambda w: w * 30 / np.pi, lambda n: n * np.pi / 30))
        sec.set_xlabel("[rpm]")
        if owned:
            fig.suptitle("drillvib sweep: response against rotary speed")
        return finish(fig, path, owned=owned)


def plot_heatmap(
    summary: xr.Dataset,
    metric: str = "stick_slip_severity",
    path: str | os.PathLike | None = None,
    *,
    x: str = SPEED,
    y: str = "wob.static",
    by: str = MODEL,
    axes: Sequence[Axes] | None = None,
) -> Figure:
    """A heat map of ``metric`` over two axes (e.g. RPM x WOB), one panel per model.

    The rotary speed is shown in [rpm]; other axes in their units from the
    summary.  ``axes``: one axes per model.
    """
    groups = model_groups(summary, by)
    lo, hi = float(np.nanmin(summary[metric].values)), float(np.nanmax(summary[metric].values))
    with plt.rc_context(STYLE):
        owned = axes is None
        if owned:
            fig, grid = plt.subplots(
                1, len(groups), figsize=(4.6 * len(groups) + 1, 4), squeeze=False, layout="constrained"
            )
            axs = list(grid[0])
        else:
            axs = given_axes(axes, len(groups), "plot_heatmap")
            fig = axs[0].figure
        for ax, (g, sub) in zip(axs, groups):
            da = sub[metric].transpose(y, x)
            xv, yv = sub[x].values, sub[y].values
            xs = xv * 30 / np.pi if x == SPEED else xv
            im = ax.pcolormesh(xs, yv, da.values, shading="nearest", vmin=lo, vmax=hi, cmap="magma")
            ax.set_title(g)
            ax.set_xlabel("rotary speed [rpm]" if x == SPEED else f"{x} [{sub[x].attrs.get('units', '')}]")
            ax.set_ylabel(f"{y} [{sub[y].attrs.get('units', '')}]")
        fig.colorbar(im, ax=axs, label=metric)
        return finish(fig, path, owned=owned)


def _slices(summary: xr.Dataset, keep: Sequence[str]) -> Iterator[tuple[str, xr.Dataset]]:
    """(file-name suffix, selection) for every combination of the axes not in ``keep``."""
    other = [d for d in summary.dims if d not in keep]
    for combo in itertools.product(*(summary[d].values for d in other)):
        sel = dict(zip(other, combo))
        suffix = "".join(
            f"_{d.split('.')[-1]}={v:g}" if isinstance(v, float) else f"_{d.split('.')[-1]}={v}" for d, v in sel.items()
        )
        yield re.sub(r"[^\w.=+-]", "_", suffix), summary.sel(sel)


def plot_all(summary: xr.Dataset, folder: str | os.PathLike) -> list[Path]:
    """The figures that fit the sweep's axes, written as PNG into ``folder``.

    The rotary speed the only numeric axis: metrics against speed.  Two numeric
    axes: heat maps of impact rate, stick-slip severity and maximum radial
    deflection.  Both with one line or panel per model, and one figure per
    value of any other (text) axis.  Bifurcation diagrams need the time series
    of every case, not the summary: :func:`drillvib.sweep.bifurcation` (the CLI
    draws them).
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
