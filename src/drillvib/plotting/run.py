"""Figures of one simulation run: overview, time histories, orbit, deflection, whirl, contact.

Every function takes a result Dataset of :func:`drillvib.simulate.simulate`,
draws into new axes (``ax=None`` / ``axes=None``) or the caller's, writes the
figure only when ``path`` is given, and returns the Figure.  ``units="si"``
(default: mm, kN, kN m, rad/s) or ``"field"`` (in, klbf, kft lbf, rpm) picks the
units of the axes (:mod:`.scales`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from drillvib.analysis.metrics import clearance_of, summary
from drillvib.analysis.series import whirl_direction
from drillvib.plotting.panels import (
    draw_contact,
    draw_deflection,
    draw_orbit,
    draw_speeds,
    finish,
    given_axes,
    new_axes,
    run_title,
)
from drillvib.plotting.scales import label, scale
from drillvib.plotting.style import C_ALT, C_GREY, C_MAIN, C_WALL, STYLE
from drillvib.results.units import quantity

__all__ = ["plot_run", "plot_timeseries", "plot_orbit", "plot_deflection", "plot_whirl", "plot_contact"]

PathLike = str | os.PathLike | None


def plot_run(
    ds: xr.Dataset,
    path: PathLike = None,
    *,
    title: str | None = None,
    axes: Sequence[Axes] | None = None,
    units: str = "si",
) -> Figure:
    """Four-panel overview: orbit with the borehole, radial deflection, speeds, contact force, and a summary.

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation result.
    path : str or path-like, optional
        Write the figure there (PNG, PDF... by suffix); nothing is written if None.
    title : str, optional
        Figure title (default: the version and the model).
    axes : sequence of 5 Axes, optional
        Orbit, deflection, speeds, contact force and the summary text, in this order.
    units : {"si", "field"}
        Units of the axes and the summary text.

    Returns
    -------
    matplotlib.figure.Figure
    """
    s = summary(ds)
    dc = s["clearance_m"]
    with plt.rc_context(STYLE):
        owned = axes is None
        if owned:
            fig = plt.figure(figsize=(11, 7.5), layout="constrained")
            gs = fig.add_gridspec(3, 2, width_ratios=[1, 1.6])
            ax_orb = fig.add_subplot(gs[:2, 0])
            ax_r = fig.add_subplot(gs[0, 1])
            ax_w = fig.add_subplot(gs[1, 1], sharex=ax_r)
            ax_f = fig.add_subplot(gs[2, 1], sharex=ax_r)
            ax_txt = fig.add_subplot(gs[2, 0])
        else:
            ax_orb, ax_r, ax_w, ax_f, ax_txt = given_axes(axes, 5, "plot_run")
            fig = ax_orb.figure
        draw_orbit(ax_orb, ds, last_revolutions=0, units=units)
        draw_deflection(ax_r, ds, units=units)
        draw_speeds(ax_w, ds, units=units)
        draw_contact(ax_f, ds, units=units)
        ax_f.set_xlabel("time [s]")
        ax_txt.axis("off")
        kd, ud = scale("deflection", units)
        kf, uf = scale("force", units)
        kw, uw = scale("speed", units)
        lines = [
            f"model: {s['model']}    Omega = {quantity(s['rotary_speed_rad_s'], 'rad/s', units)}",
            f"max radial deflection: {s['max_radial_deflection_m'] * kd:.3g} {ud} (clearance {dc * kd:.3g} {ud})",
            f"impacts: {s['impacts']}  ({s['impact_rate_per_s']:.3g} /s)",
            f"peak contact force: {s['peak_contact_force_n'] * kf:.4g} {uf}",
            f"bit speed: mean {s['mean_bit_speed_rad_s'] * kw:.4g}, range {s['min_bit_speed_rad_s'] * kw:.4g} .. "
            f"{s['max_bit_speed_rad_s'] * kw:.4g} {uw}",
            f"forward whirl: {100 * s['forward_whirl_fraction']:.0f} % of the time",
            f"status: {s['message']}",
        ]
        ax_txt.text(
            0.0, 1.0, "\n".join(lines), va="top", ha="left", family="monospace", fontsize=8, transform=ax_txt.transAxes
        )
        fig.suptitle(title or f"drillvib {ds.attrs.get('drillvib_version', '')}: {s['model']} model", fontsize=12)
        return finish(fig, path, owned=owned)


def plot_timeseries(
    ds: xr.Dataset, path: PathLike = None, *, axes: Sequence[Axes] | None = None, units: str = "si"
) -> Figure:
    """Stacked time histories: radial deflection, speeds, weight on bit, bit torque, contact force.

    ``axes``: 5 Axes, in this order (default: a new figure with a shared time axis).
    Returns the Figure; writes it to ``path`` if given.
    """
    t = ds["time"].values
    with plt.rc_context(STYLE):
        owned = axes is None
        if owned:
            fig, ax = plt.subplots(5, 1, figsize=(10, 9), sharex=True, layout="constrained")
        else:
            ax = given_axes(axes, 5, "plot_timeseries")
            fig = ax[0].figure
        draw_deflection(ax[0], ds, units=units)
        kw, kf, kt = (scale(q, units)[0] for q in ("speed", "force", "torque"))
        ax[1].plot(t, ds["bit_speed"].values * kw, lw=0.8, color=C_ALT, label="bit")
        ax[1].plot(t, ds["table_speed"].values * kw, lw=0.8, color=C_MAIN, label="rotary table")
        ax[1].set_ylabel(label("speed", "speed", units))
        ax[1].legend(loc="upper right", ncol=2)
        ax[1].set_title("Bit and rotary-table speeds")
        ax[2].plot(t, ds["weight_on_bit"].values * kf, lw=0.6, color=C_MAIN)
        ax[2].axhline(0, color=C_WALL, lw=0.8, ls="--")
        ax[2].set_ylabel(label("weight on bit", "force", units))
        ax[2].set_title("Weight on bit (compression > 0)")
        ax[3].plot(t, ds["bit_torque"].values * kt, lw=0.6, color=C_MAIN)
        ax[3].set_ylabel(label("bit torque", "torque", units))
        ax[3].set_title("Bit-rock torque")
        draw_contact(ax[4], ds, units=units)
        ax[4].set_xlabel("time [s]")
        if owned:
            fig.suptitle(run_title(ds, "Time histories", units), fontsize=11)
        return finish(fig, path, owned=owned)


def plot_orbit(ds: xr.Dataset, path: PathLike = None, *, ax: Axes | None = None, units: str = "si") -> Figure:
    """Orbit of the span at the monitor station inside the borehole circle [mm or in].

    Returns the Figure (of ``ax`` if given); writes it to ``path`` if given.
    """
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (6, 6))
        draw_orbit(ax, ds, units=units)
        if owned:
            fig.suptitle(run_title(ds, "Orbit", units), fontsize=11)
        return finish(fig, path, owned=owned)


def plot_deflection(ds: xr.Dataset, path: PathLike = None, *, ax: Axes | None = None, units: str = "si") -> Figure:
    """Radial deflection [mm or in] against time, with the clearance and the located impacts.

    Returns the Figure (of ``ax`` if given); writes it to ``path`` if given.
    """
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (10, 4))
        draw_deflection(ax, ds, units=units)
        dc = clearance_of(ds)
        if int(ds.sizes.get("impact", 0)) and np.isfinite(dc):
            pen = ds["impact_peak_penetration"].values
            ax.plot(
                ds["impact_peak_time"].values,
                (dc + pen) * scale("deflection", units)[0],
                "v",
                ms=3,
                color=C_WALL,
                label="impacts (deepest point)",
            )
            ax.legend(loc="lower right")
        ax.set_xlabel("time [s]")
        if owned:
            fig.suptitle(run_title(ds, "Radial deflection", units), fontsize=11)
        return finish(fig, path, owned=owned)


def plot_whirl(
    ds: xr.Dataset, path: PathLike = None, *, axes: Sequence[Axes] | None = None, units: str = "si"
) -> Figure:
    """Whirl speed and bit speed against time (backward whirl shaded), and the whirl-speed histogram.

    ``axes``: 2 Axes, the time history and the histogram.
    Returns the Figure; writes it to ``path`` if given.
    """
    k = scale("speed", units)[0]
    t, ws, bs = ds["time"].values, ds["whirl_speed"].values * k, ds["bit_speed"].values * k
    back = whirl_direction(ws, bs) < 0
    with plt.rc_context(STYLE):
        owned = axes is None
        if owned:
            fig = plt.figure(figsize=(11, 5.5), layout="constrained")
            gs = fig.add_gridspec(1, 2, width_ratios=[2.6, 1])
            ax = fig.add_subplot(gs[0, 0])
        else:
            ax, axh = given_axes(axes, 2, "plot_whirl")
            fig = ax.figure
        draw_speeds(ax, ds, units=units)
        lo, hi = ax.get_ylim()
        ax.fill_between(t, lo, hi, where=back, color=C_WALL, alpha=0.15, lw=0, label="backward whirl")
        ax.set_ylim(lo, hi)
        ax.legend(loc="lower right", ncol=3)
        ax.set_xlabel("time [s]")
        if owned:
            axh = fig.add_subplot(gs[0, 1], sharey=ax)
        bins = np.linspace(lo, hi, 61)
        axh.hist(ws[~back], bins=bins, orientation="horizontal", color=C_MAIN, alpha=0.8, label="forward")
        axh.hist(ws[back], bins=bins, orientation="horizontal", color=C_WALL, alpha=0.8, label="backward")
        axh.set_ylim(lo, hi)
        axh.set_xlabel("samples [1]")
        axh.set_title("Whirl-speed histogram")
        axh.legend(loc="lower right")
        if owned:
            fig.suptitle(run_title(ds, "Whirl", units), fontsize=11)
        return finish(fig, path, owned=owned)


def plot_contact(
    ds: xr.Dataset,
    path: PathLike = None,
    *,
    bins: int = 30,
    axes: Sequence[Axes] | None = None,
    units: str = "si",
) -> Figure:
    """Contact-force history with the located peaks; histograms of peak force and contact duration.

    ``axes``: 3 Axes, the history and the two histograms.
    Returns the Figure; writes it to ``path`` if given.
    """
    n = int(ds.sizes.get("impact", 0))
    with plt.rc_context(STYLE):
        owned = axes is None
        if owned:
            fig = plt.figure(figsize=(11, 6.5), layout="constrained")
            gs = fig.add_gridspec(2, 2)
            ax = fig.add_subplot(gs[0, :])
            axf = fig.add_subplot(gs[1, 0])
            axd = fig.add_subplot(gs[1, 1])
        else:
            ax, axf, axd = given_axes(axes, 3, "plot_contact")
            fig = ax.figure
        draw_contact(ax, ds, units=units)
        ax.set_xlabel("time [s]")
        f = ds["impact_peak_force"].values * scale("force", units)[0] if n else np.zeros(0)
        d = ds["impact_duration"].values * 1e3 if n else np.zeros(0)
        f, d = f[np.isfinite(f)], d[np.isfinite(d)]
        axf.hist(f, bins=bins, color=C_WALL)
        axf.set_xlabel(label("peak contact force per impact", "force", units))
        axf.set_ylabel("impacts [1]")
        axf.set_title(f"Peak-force distribution ({n} impacts)")
        axd.hist(d, bins=bins, color=C_MAIN)
        axd.set_xlabel("contact duration [ms]")
        axd.set_ylabel("impacts [1]")
        axd.set_title("Contact durations")
        for a, v in ((axf, f), (axd, d)):
            if not v.size:
                a.text(0.5, 0.5, "no impacts", ha="center", va="center", transform=a.transAxes, color=C_GREY)
        if owned:
            fig.suptitle(run_title(ds, "Wall contact", units), fontsize=11)
        return finish(fig, path, owned=owned)
