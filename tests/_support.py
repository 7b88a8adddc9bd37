"""Builders that several test modules share: configs, hand-made result Datasets, start states.

Test modules import these (``from _support import cfg``) instead of importing
from each other; ready-made objects (the paper config, its model, a short run)
are the fixtures of ``conftest.py``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import xarray as xr

from drillvib.config import toml as C
from drillvib.config.schema import Config

__all__ = [
    "cfg", "conservative", "short_base", "no_timing", "replace", "DC", "IMPACTS", "synthetic_run", "circular_orbit",
    "into_the_wall",
]  # fmt: skip

replace = dataclasses.replace


# ---------------------------------------------------------------- configs


def cfg(**dotted) -> Config:
    """The paper preset with dotted-path overrides: cfg(**{"model.kind": "axial-lateral"})."""
    return C.override(Config(), dotted) if dotted else Config()


def conservative(**extra) -> Config:
    """Coupled model with every dissipative and driving term off (Pf = 0 too)."""
    base = {
        "drive.stiffness": 0.0,
        "drive.damping": 0.0,
        "torsion.pipe_damping": 0.0,
        "contact.friction_coefficient": 0.0,
        "mud.drag_coefficient": 0.0,
        "bit.f0": 0.0,
        "bit.ft": 0.0,
        "damping.axial_ratio": 0.0,
        "damping.lateral_ratio": 0.0,
        "wob.fluctuation": 0.0,
        "initial.steady_twist": False,
    }
    base.update(extra)
    return cfg(**base)


def short_base(**extra) -> Config:
    """The paper preset, 0.5 s at 100 Hz: the base of the sweep and store tests."""
    return C.override(C.preset("paper"), {"solver.duration": 0.5, "solver.sample_rate": 100.0, **extra})


def no_timing(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` without its wall times (attribute and variable): what may differ between identical runs."""
    ds = ds.copy()
    ds.attrs.pop("wall_time_s", None)
    return ds.drop_vars(["wall_time_s"], errors="ignore")


# ---------------------------------------------------------------- start states


def into_the_wall(m, y0):
    """Span 5 mm short of the wall, moving outwards at 0.58 m/s: a train of Hertz impacts."""
    nq, lay = m.layout.nq, m.layout
    y0[lay.beta.start] = 0.045
    y0[nq + lay.beta.start] = 0.5
    y0[nq + lay.gamma.start] = 0.3
    return y0


# ---------------------------------------------------------------- synthetic results

DC = 0.05  # clearance of the synthetic runs [m]


def synthetic_run(
    t: np.ndarray,
    *,
    x: np.ndarray | None = None,
    y: np.ndarray | None = None,
    xd: np.ndarray | None = None,
    yd: np.ndarray | None = None,
    bit_speed: np.ndarray | float = 5.0,
    weight_on_bit: np.ndarray | float = 1e5,
    impacts: dict[str, np.ndarray] | None = None,
    rotary_speed: float = 5.0,
    clearance: float = DC,
) -> xr.Dataset:
    """A Dataset shaped like a drillvib result, from hand-made signals.

    ``whirl_speed`` is computed from the orbit as drillvib.results does,
    (x yd - y xd) / r^2, from the given positions and (analytic) velocities.
    ``impacts``: columns start, end, peak_force (and optional station).
    """
    n = t.size
    x = np.full(n, 0.01) if x is None else x
    y = np.zeros(n) if y is None else y
    xd = np.zeros(n) if xd is None else xd
    yd = np.zeros(n) if yd is None else yd
    r = np.hypot(x, y)
    ws = np.where(r > 0, (x * yd - y * xd) / np.where(r > 0, r, 1.0) ** 2, 0.0)
    bs = np.broadcast_to(np.asarray(bit_speed, dtype=float), (n,)).copy()
    wob = np.broadcast_to(np.asarray(weight_on_bit, dtype=float), (n,)).copy()
    imp = impacts or {"start": np.zeros(0), "end": np.zeros(0), "peak_force": np.zeros(0)}
    start, end = np.asarray(imp["start"], float), np.asarray(imp["end"], float)
    f = np.asarray(imp["peak_force"], float)
    data = {
        "x": ("time", x, {"units": "m"}),
        "y": ("time", y, {"units": "m"}),
        "radial_deflection": ("time", r, {"units": "m"}),
        "whirl_angle": ("time", np.unwrap(np.arctan2(y, x)), {"units": "rad"}),
        "whirl_speed": ("time", ws, {"units": "rad/s"}),
        "bit_speed": ("time", bs, {"units": "rad/s"}),
        "table_speed": ("time", np.full(n, rotary_speed), {"units": "rad/s"}),
        "bit_torque": ("time", np.full(n, -1e4), {"units": "N m"}),
        "weight_on_bit": ("time", wob, {"units": "N"}),
        "contact_force": ("time", np.zeros(n), {"units": "N"}),
        "impact_station": ("impact", np.asarray(imp.get("station", np.zeros(start.size)), dtype=np.int32)),
        "impact_start": ("impact", start, {"units": "s"}),
        "impact_end": ("impact", end, {"units": "s"}),
        "impact_duration": ("impact", end - start, {"units": "s"}),
        "impact_peak_time": ("impact", 0.5 * (start + end), {"units": "s"}),
        "impact_peak_force": ("impact", f, {"units": "N"}),
        "impact_peak_penetration": ("impact", (f / 6.71e11) ** (2 / 3), {"units": "m"}),
    }
    return xr.Dataset(
        data,
        coords={"time": ("time", t, {"units": "s"})},
        attrs={
            "title": "drillvib synthetic",
            "model_kind": "coupled",
            "rotary_speed": rotary_speed,
            "clearance": clearance,
            "status": 0,
            "message": "finished",
        },
    )


def circular_orbit(t, a, w):
    """x = a cos wt, y = a sin wt and the analytic velocities."""
    return dict(x=a * np.cos(w * t), y=a * np.sin(w * t), xd=-a * w * np.sin(w * t), yd=a * w * np.cos(w * t))


#: five impacts of known start, end and peak force [s, s, N] for synthetic runs
IMPACTS = {
    "start": np.array([1.0, 2.0, 3.5, 6.0, 8.0]),
    "end": np.array([1.01, 2.02, 3.53, 6.04, 8.05]),
    "peak_force": np.array([100e3, 300e3, 200e3, 500e3, 400e3]),
}
