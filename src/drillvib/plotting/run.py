"""Figures of one simulation run: overview, time histories, orbit, deflection, whirl, contact.

Every function takes a result Dataset of :func:`drillvib.simulate.simulate`,
draws into new axes (``ax=None`` / ``axes=None``) or the caller's, writes the
figure only when ``path`` is given, and returns the Figure.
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
from drillvib.plotting.style import C_ALT, C_GREY, C_MAIN, C_WALL, STYLE

__all__ = ["plot_run", "plot_timeseries", "plot_orbit", "plot_deflection", "plot_whirl", "plot_contact"]

PathLike = str | os.PathLike | None


def plot_run(
    ds: xr.Dataset, path: PathLike = None, *, title: str | None = None, axes: Sequence[Axes] | None = None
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
        draw_orbit(ax_orb, ds, last_revolutions=0)
        draw_deflection(ax_r, ds)
        draw_speeds(ax_w, ds)
        draw_contact(ax_f, ds)
        ax_f.set_xlabel("time [s]")
        ax_txt.axis("off")
        lines = [
            f"model: {s['model']}    Omega = {s['rotary_speed_rad_s']:.4g} rad/s",
            f"max radial deflection: {s['max_radial_deflection_m'] * 1e3:.2f} mm (clearance {dc * 1e3:.1f} mm)",
            f"impacts: {s['impacts']}  ({s['impact_rate_per_s']:.3g} /s)",
            f"peak contact force: {s['peak_contact_force_n'] / 1e3:.4g} kN",
            f"bit speed: mean {s['mean_bit_speed_rad_s']:.3f}, range {s['min_bit_speed_rad_s']:.3f} .. {s['max_bit_speed_rad_s']:.3f} rad/s",
            f"forward whirl: {100 * s['forward_whirl_fraction']:.0f} % of the time",
            f"status: {s['message']}",
        ]
        ax_txt.text(
            0.0, 1.0, "\n".join(lines), va="top", ha="left", family="monospace", fontsize=8, transform=ax_txt.transAxes
        )
        fig.suptitle(title or f"drillvib {ds.attrs.get('drillvib_version', '')}: {s['model']} model", fontsize=12)
        return finish(fig, path, owned=owned)


def plot_timeseries(ds: xr.Dataset, path: PathLike = None, *, axes: Sequence[Axes] | None = None) -> Figure:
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
        draw_deflection(ax[0], ds)
        ax[1].plot(t, ds["bit_speed"].values, lw=0.8, color=C_ALT, label="bit")
        ax[1].plot(t, ds["table_speed"].values, lw=0.8, color=C_MAIN, label="rotary table")
        ax[1].set_ylabel("speed [rad/s]")
        ax[1].legend(loc="upper right", ncol=2)
        ax[1].set_title("Bit and rotary-table speeds")
        ax[2].plot(t, ds["weight_on_bit"].values / 1e3, lw=0.6, color=C_MAIN)
        ax[2].axhline(0, color=C_WALL, lw=0.8, ls="--")
        ax[2].set_ylabel("weight on bit [kN]")
        ax[2].set_title("Weight on bit (compression > 0)")
        ax[3].plot(t, ds["bit_torque"].values / 1e3, lw=0.6, color=C_MAIN)
        ax[3].set_ylabel("bit torque [kN m]")
        ax[3].set_title("Bit-rock torque")
        draw_contact(ax[4], ds)
        ax[4].set_xlabel("time [s]")
        if owned:
            fig.suptitle(run_title(ds, "Time histories"), fontsize=11)
        return finish(fig, path, owned=owned)


def plot_orbit(ds: xr.Dataset, path: PathLike = None, *, ax: Axes | None = None) -> Figure:
    """Orbit of the span at the monitor station inside the borehole circle [mm].

    Returns the Figure (of ``ax`` if given); writes it to ``path`` if given.
    """
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (6, 6))
        draw_orbit(ax, ds)
        if owned:
            fig.suptitle(run_title(ds, "Orbit"), fontsize=11)
        return finish(fig, path, owned=owned)


def plot_deflection(ds: xr.Dataset, path: PathLike = None, *, ax: Axes | None = None) -> Figure:
    """Radial deflection [mm] against time, with the clearance and the located impacts.

    Returns the Figure (of ``ax`` if given); writes it to ``path`` if given.
    """
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (10, 4))
        draw_deflection(ax, ds)
        dc = clearance_of(ds)
        if int(ds.sizes.get("impact", 0)) and np.isfinite(dc):
            pen = ds["impact_peak_penetration"].values
            ax.plot(
                ds["impact_peak_time"].values,
                (dc + pen) * 1e3,
                "v",
                ms=3,
                color=C_WALL,
                label="impacts (deepest point)",
            )
            ax.legend(loc="lower right")
        ax.set_xlabel("time [s]")
        if owned:
            fig.suptitle(run_title(ds, "Radial deflection"), fontsize=11)
        return finish(fig, path, owned=owned)


def plot_whirl(ds: xr.Dataset, path: PathLike = None, *, axes: Sequence[Axes] | None = None) -> Figure:
    """Whirl speed and bit speed against time (backward whirl shaded), and the whirl-speed histogram.

    ``axes``: 2 Axes, the time history and the histogram.
    Returns the Figure; writes it to ``path`` if given.
    """
    t, ws, bs = ds["time"].values, ds["whirl_speed"].values, ds["bit_speed"].values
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
        draw_speeds(ax, ds)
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
            fig.suptitle(run_title(ds, "Whirl"), fontsize=11)
        return finish(fig, path, owned=owned)


def plot_contact(
    ds: xr.Dataset, path: PathLike = None, *, bins: int = 30, axes: Sequence[Axes] | None = None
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
        draw_contact(ax, ds)
        ax.set_xlabel("time [s]")
        f = ds["impact_peak_force"].values / 1e3 if n else np.zeros(0)
        d = ds["impact_duration"].values * 1e3 if n else np.zeros(0)
        f, d = f[np.isfinite(f)], d[np.isfinite(d)]
        axf.hist(f, bins=bins, color=C_WALL)
        axf.set_xlabel("peak contact force per impact [kN]")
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
            fig.suptitle(run_title(ds, "Wall contact"), fontsize=11)
        return finish(fig, path, owned=owned)
