"""Figures along the BHA over time: the contact map of a run.

The result Dataset keeps the modal coordinates ``q`` and the contact
stations' positions; the deflection at every station is the modal sum
``r_j(t) = |Z_c[j] . (beta, gamma)|`` with the shapes of the model assembled
from the run's own configuration (:func:`drillvib.results.dataset.config_of`),
so nothing is re-simulated.  Located impacts are drawn at their station.
"""

from __future__ import annotations

import os

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from drillvib.model.assembly import assemble
from drillvib.plotting.panels import finish, new_axes
from drillvib.plotting.style import C_WALL, STYLE
from drillvib.results.dataset import config_of
from drillvib.results.units import unit_in

__all__ = ["station_gaps", "plot_contact_map"]


def station_gaps(ds: xr.Dataset) -> xr.DataArray:
    """Radial deflection over clearance at every contact station, (time, station) [-].

    1 is the wall; above 1 the station presses into it (Hertz penetration).
    """
    model = assemble(config_of(ds))
    d, lay = model.data, model.layout
    q = ds["q"].values
    r = np.hypot(q[:, lay.beta] @ d.Zc.T, q[:, lay.gamma] @ d.Zc.T)  # (time, station) [m]
    return xr.DataArray(
        r / d.clr,
        dims=("time", "station"),
        coords={"time": ds["time"].values, "station": model.station_positions},
        attrs={"units": "1", "long_name": "radial deflection / clearance at the contact station"},
    )


def plot_contact_map(
    ds: xr.Dataset, path: str | os.PathLike | None = None, *, ax: Axes | None = None, units: str = "si"
) -> Figure:
    """The contact map: deflection over clearance at every station along the BHA, over time.

    Colour: r / clearance per station (1: on the wall); black dots: the located
    impacts' peaks at their station.  Needs a real run (its configuration and
    modal coordinates).  ``units="field"`` gives the stations in [ft].  Returns the Figure (of ``ax`` if given); writes it to
    ``path`` if given.
    """
    gaps = station_gaps(ds)
    t, s = gaps["time"].values, gaps["station"].values
    unit, k = unit_in("m", units, "station")
    with plt.rc_context(STYLE):
        fig, ax, owned = new_axes(ax, (9, 4.8))
        mesh = ax.pcolormesh(t, s * k, gaps.values.T, shading="nearest", cmap="magma", vmin=0.0, vmax=1.05)
        fig.colorbar(mesh, ax=ax, label="radial deflection / clearance [-] (1: the wall)")
        if ds.sizes.get("impact", 0):
            st = ds["impact_station"].values.astype(int)
            tp = ds["impact_peak_time"].values
            ok = np.isfinite(tp)
            ax.plot(tp[ok], s[st[ok]] * k, ".", color="k", ms=3, label="impact peaks")
            ax.legend(loc="upper right", fontsize=7)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"contact station above the bit [{unit}]")
        ax.set_title("Contact along the BHA", color=C_WALL if float(np.max(gaps.values)) >= 1.0 else "k")
        return finish(fig, path, owned=owned)
