"""Frequency content of a run: Welch spectra and the spectrogram, against angular frequency [rad/s].

Every function draws into new axes or the caller's, writes the figure only
when ``path`` is given, and returns the Figure.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from drillvib.analysis.spectra import power_spectrum, spectrogram
from drillvib.plotting.panels import finish, given_axes, new_axes, run_title
from drillvib.plotting.scales import scale
from drillvib.plotting.style import C_ALT, C_GREY, C_MAIN, STYLE
from drillvib.results.units import check_system

__all__ = ["plot_spectrum", "plot_spectrogram", "harmonic_marks"]


def _frequency(units: str) -> tuple[float, str]:
    """(factor, axis label) of angular frequency [rad/s]: rad/s in SI, Hz (1 / 2 pi) in field units."""
    check_system(units)
    return (1.0, "angular frequency [rad/s]") if units == "si" else (1.0 / (2 * np.pi), "frequency [Hz]")


def harmonic_marks(ax: Axes, ds: xr.Dataset, fmax: float, units: str = "si") -> None:
    """Dotted vertical lines at the multiples k Omega of the rotary speed up to ``fmax`` (both in the axis unit)."""
    om = float(ds.attrs.get("rotary_speed", 0.0) or 0.0) * _frequency(units)[0]
    if om <= 0:
        return
    for k in range(1, int(fmax / om) + 1):
        ax.axvline(k * om, color=C_GREY, lw=0.6, ls=":", label="multiples of Omega" if k == 1 else None)


def plot_spectrum(
    ds: xr.Dataset,
    path: str | os.PathLike | None = None,
    *,
    discard: float = 0.0,
    fmax: float | None = None,
    axes: Sequence[Axes] | None = None,
    units: str = "si",
) -> Figure:
    """Welch PSDs of radial deflection and bit speed against angular frequency.

    With ``units="field"`` the frequency is in [Hz], the deflection in [in] and
    the bit speed in [rpm] (their PSDs in [in^2/Hz] and [rpm^2/Hz]).

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation result.
    path : str or path-like, optional
        Write the figure there; nothing is written if None.
    discard : float
        Leading transient left out of the spectra [s].
    fmax : float, optional
        Upper end of the frequency axis [rad/s] (default 10 Omega), in SI whatever ``units``.
    axes : sequence of 2 Axes, optional
        Deflection and bit-speed panels.
    units : {"si", "field"}
        Units of the axes.

    Returns
    -------
    matplotlib.figure.Figure
    """
    with plt.rc_context(STYLE):
        owned = axes is None
        if owned:
            fig, axs = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True, layout="constrained")
        else:
            axs = given_axes(axes, 2, "plot_spectrum")
            fig = axs[0].figure
        kf, flabel = _frequency(units)
        om = float(ds.attrs.get("rotary_speed", 0.0) or 0.0)
        top = fmax or (10 * om if om > 0 else None)
        top = top * kf if top else None
        (kd, ud), (kw, uw) = scale("deflection", units), scale("speed", units)
        ud, kd = ("m", 1.0) if units == "si" else (ud, kd)  # the SI spectrum stays in m^2/Hz
        for ax, var, label, k, c in (
            (axs[0], "radial_deflection", f"PSD of radial deflection [{ud}^2/Hz]", kd, C_MAIN),
            (axs[1], "bit_speed", f"PSD of bit speed [({uw})^2/Hz]", kw, C_ALT),
        ):
            p = power_spectrum(ds, var, discard=discard)
            w, v = p["angular_frequency"].values * kf, p.values * k**2
            ax.plot(w, v, lw=0.9, color=c)
            if np.any(v > 0):
                ax.set_yscale("log")
            else:
                ax.text(0.5, 0.5, "constant signal", ha="center", va="center", transform=ax.transAxes, color=C_GREY)
            ax.set_ylabel(label)
            ax.set_title(f"Spectrum of {var.replace('_', ' ')}")
            harmonic_marks(ax, ds, top or float(w[-1]), units)
            ax.legend(loc="upper right")
        axs[1].set_xlabel(flabel)
        if top:
            for ax in axs:
                ax.set_xlim(0, top)
        if owned:
            fig.suptitle(run_title(ds, "Spectra", units), fontsize=11)
        return finish(fig, path, owned=owned)


def plot_spectrogram(
    ds: xr.Dataset,
    path: str | os.PathLike | None = None,
    *,
    variable: str = "radial_deflection",
    ax: Axes | None = None,
    units: str = "si",
) -> Figure:
    """Spectrogram (short-time PSD, log colour) of one time series ``variable``.

    ``units="field"`` gives the frequency axis in [Hz]; the PSD stays in the variable's SI unit.

    Returns the Figure (of ``ax`` if given); writes it to ``path`` if given.
    """
    s = spectrogram(ds, variable)
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (10, 4.5))
        v = s.values
        floor = np.nanmax(v) * 1e-8 if np.nanmax(v) > 0 else 1.0
        m = ax.pcolormesh(
            s["time"].values,
            2 * np.pi * s["frequency"].values * _frequency(units)[0],
            np.log10(np.maximum(v, floor)),
            shading="auto",
            cmap="viridis",
        )
        fig.colorbar(m, ax=ax, label=f"log10 PSD [{s.attrs['units']}]")
        om = float(ds.attrs.get("rotary_speed", 0.0) or 0.0)
        if om > 0:
            ax.set_ylim(0, 10 * om * _frequency(units)[0])
        ax.set_xlabel("time [s]")
        ax.set_ylabel(_frequency(units)[1])
        ax.set_title(f"Spectrogram of {variable.replace('_', ' ')}")
        if owned:
            fig.suptitle(run_title(ds, "Spectrogram", units), fontsize=11)
        return finish(fig, path, owned=owned)
