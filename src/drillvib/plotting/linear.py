"""Charts of the linear analyses: the Campbell diagram and the Floquet stability chart.

Every function draws into new axes or the caller's, writes the figure only
when ``path`` is given, and returns the Figure.
"""

from __future__ import annotations

import os

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from drillvib.plotting.panels import finish, new_axes
from drillvib.plotting.style import C_ALT, C_MAIN, C_WALL, STYLE

__all__ = ["plot_campbell", "plot_stability_chart"]


def plot_campbell(cd: xr.Dataset, path: str | os.PathLike | None = None, *, ax: Axes | None = None) -> Figure:
    """Campbell diagram: whirl frequencies [rad/s] against Omega [rad/s], and the excitation lines.

    ``cd`` is the Dataset of :func:`drillvib.analysis.campbell.campbell`.  The
    lines are 1x (unbalance), n x (bit, bit factor n) and n x / 2 (parametric);
    their crossings with the branches are the critical speeds.
    Returns the Figure (of ``ax`` if given); writes it to ``path`` if given.
    """
    if "direction" not in cd.dims or "frequency" not in cd:
        raise ValueError("plot_campbell needs the Dataset of drillvib.analysis.campbell.campbell")
    om = cd["rotary_speed"].values
    n = int(cd.attrs.get("bit_factor", 1))
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (8, 5.5))
        for d, color in (("forward", C_MAIN), ("backward", C_ALT)):
            for k, mode in enumerate(cd["mode"].values):
                ax.plot(om, cd["frequency"].sel(direction=d, mode=mode).values, color=color, lw=1.6,
                        label=f"{d} whirl" if k == 0 else None)  # fmt: skip
        ax.plot(om, om, color="k", lw=1, ls="--", label="1x (unbalance)")
        if n != 1:
            ax.plot(om, n * om, color="k", lw=1, ls=":", label=f"{n}x (bit)")
        ax.plot(om, n * om / 2.0, color=C_WALL, lw=1, ls="-.", label=f"{n}x/2 (parametric)")
        top = float(np.nanmax(cd["frequency"].values)) * 1.3
        ax.set_ylim(0, top)
        ax.set_xlim(om[0], om[-1])
        ax.set_xlabel("rotary speed Omega [rad/s]")
        ax.set_ylabel("whirl frequency [rad/s]")
        ax.set_title("Campbell diagram of the lateral span (crossings with the lines: critical speeds)")
        ax.legend(loc="upper left", fontsize=8)
        return finish(fig, path, owned=owned)


def plot_stability_chart(sc: xr.Dataset, path: str | os.PathLike | None = None, *, ax: Axes | None = None) -> Figure:
    """Floquet stability chart: the largest multiplier |mu| [-] over (Omega [rad/s], |Pf| [kN]).

    ``sc`` is the Dataset of :func:`drillvib.analysis.floquet.stability_chart`;
    the red contour is |mu| = 1, the edge of the parametric instability tongues.
    Returns the Figure (of ``ax`` if given); writes it to ``path`` if given.
    """
    if "max_multiplier" not in sc:
        raise ValueError("plot_stability_chart needs the Dataset of drillvib.analysis.floquet.stability_chart")
    om = sc["rotary_speed"].values
    pf = np.abs(sc["fluctuation"].values) / 1e3
    mu = sc["max_multiplier"].values
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (8, 5))
        mesh = ax.pcolormesh(om, pf, mu, shading="auto", cmap="viridis")
        ax.contour(om, pf, mu, levels=[1.0], colors=C_WALL, linewidths=1.5)
        fig.colorbar(mesh, ax=ax, label="largest Floquet multiplier |mu| [-]")
        ax.set_xlabel("rotary speed Omega [rad/s]")
        ax.set_ylabel("WOB fluctuation |Pf| [kN]")
        ax.set_title(f"Parametric stability, bit factor n = {sc.attrs.get('bit_factor', '?')} (red: |mu| = 1)")
        return finish(fig, path, owned=owned)
