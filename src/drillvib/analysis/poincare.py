"""Stroboscopic Poincare sections of a run (docs/metrics.md, "Diagnostics").

Periodicity used throughout: in both models time enters the vector field only
as the motor angle ``Omega t`` (drive torque ``K_up (Omega t - phi_T)``;
``theta = Omega t`` in the axial-lateral model) and every other angle enters
through ``sin``/``cos`` of integer multiples.  Shifting t by one revolution
``T = 2 pi / Omega`` and ``phi_T``, ``lambda`` by ``2 pi`` therefore leaves it
unchanged: ``T`` is a period of the vector field and the stroboscopic map at
``T`` is a true Poincare map.  (The weight-on-bit period ``T / n`` is one only
if the unbalance is zero.  The time-decay bit-torque law breaks periodicity.)

Bifurcation diagrams (Poincare points against rotary speed, many runs) are
built on the sweep: :func:`drillvib.sweep.bifurcation_diagram`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import xarray as xr
from scipy import interpolate

from drillvib.analysis.events import analysis_window

#: variables sampled by a Poincare section unless asked otherwise
SECTION_VARIABLES = (
    "x",
    "y",
    "radial_deflection",
    "whirl_speed",
    "bit_speed",
    "table_speed",
    "pipe_twist",
    "weight_on_bit",
    "bit_axial_displacement",
)
#: piecewise-smooth variables: linearly interpolated (a cubic would overshoot at contact entry)
_NONSMOOTH = ("contact_force", "friction_force", "contact_torque")


def forcing_period(rotary_speed: float, per_revolution: int = 1) -> float:
    """Stroboscopic period ``2 pi / (per_revolution * Omega)`` [s]."""
    if not rotary_speed > 0:
        raise ValueError(f"rotary speed {rotary_speed}: must be > 0 for a stroboscopic section")
    if int(per_revolution) != per_revolution or per_revolution < 1:
        raise ValueError(f"per_revolution = {per_revolution}: must be an integer >= 1")
    return 2 * np.pi / (per_revolution * rotary_speed)


def section_discard(t_first: float, t_last: float) -> float:
    """The default ``discard`` [s] of a Poincare section or a bifurcation diagram: the first half of the run
    (``t_first`` to ``t_last`` [s]) is the transient, so the points lie on the settled orbit."""
    return float(t_first) + 0.5 * (float(t_last) - float(t_first))


def section_times(t_first: float, t_last: float, period: float, *, phase: float = 0.0) -> np.ndarray:
    """Times ``phase + k period`` (k integer) inside [t_first, t_last] [s]."""
    eps = 1e-9 * period
    k0 = math.ceil((t_first - phase - eps) / period)
    k1 = math.floor((t_last - phase + eps) / period)
    return phase + period * np.arange(k0, k1 + 1)


def poincare_section(
    ds: xr.Dataset,
    *,
    per_revolution: int = 1,
    phase: float = 0.0,
    discard: float = 0.0,
    variables: Sequence[str] | None = None,
) -> xr.Dataset:
    """Stroboscopic Poincare section of a run: the state at ``t_k = phase + k T``.

    ``T = 2 pi / (per_revolution * Omega)`` with ``Omega = attrs["rotary_speed"]``.
    ``per_revolution = 1`` (one point per motor revolution) is always a period of
    the vector field (module docstring); ``per_revolution = n`` (the WOB period
    of an n-cone bit) is one only if the unbalance ``e0`` is zero.

    Sampling: if every ``t_k`` is an output sample (to 1e-6 of a sample step;
    :func:`drillvib.sweep.bifurcation_diagram` chooses such a sample rate), the samples are
    taken as they are, exact to the integrator's tolerance.  Otherwise ``q`` is
    interpolated by cubic Hermite splines with the stored velocities ``qdot``,
    and the other variables by cubic splines (linear for the piecewise-smooth
    contact variables); the error of both cubics is O(dt^4), below 1e-5 of the
    amplitude for signal frequencies below 0.1 rad per sample step.

    Returns a Dataset over ``section`` (index k) with coordinate
    ``section_time`` [s] and the variables (units kept), ``q`` and ``qdot``
    included; ``attrs["section_method"]`` says which sampling was used.
    """
    t = ds["time"].values
    period = forcing_period(float(ds.attrs.get("rotary_speed", np.nan)), per_revolution)
    _, t_a, t_b = analysis_window(ds, discard)
    tk = section_times(t_a, t_b, period, phase=phase)
    names = [v for v in (SECTION_VARIABLES if variables is None else variables) if v in ds]
    if variables is not None and len(names) != len(variables):
        raise ValueError(f"variables {sorted(set(variables) - set(names))}: not in the dataset")
    idx = np.clip(np.searchsorted(t, tk), 0, t.size - 1)
    idx = np.where((idx > 0) & (np.abs(t[idx - 1] - tk) < np.abs(t[idx] - tk)), idx - 1, idx)
    h = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    on_grid = bool(np.all(np.abs(t[idx] - tk) <= 1e-6 * h))
    out = {}
    for name in names:
        v = ds[name].values
        if on_grid:
            val = v[idx]
        elif name in _NONSMOOTH:
            val = np.interp(tk, t, v)
        else:
            val = interpolate.CubicSpline(t, v)(tk)
        out[name] = (("section",), val, dict(ds[name].attrs))
    if "q" in ds and "qdot" in ds:
        q, qd = ds["q"].values, ds["qdot"].values
        if on_grid:
            out["q"], out["qdot"] = (("section", "dof"), q[idx]), (("section", "dof"), qd[idx])
        else:
            out["q"] = (("section", "dof"), interpolate.CubicHermiteSpline(t, q, qd, axis=0)(tk))
            out["qdot"] = (("section", "dof"), interpolate.CubicSpline(t, qd, axis=0)(tk))
    coords = {"section_time": ("section", tk, {"units": "s", "long_name": "section time t_k"})}
    if "dof" in ds.coords:
        coords["dof"] = ds["dof"].values
    sec = xr.Dataset(out, coords=coords)
    sec.attrs.update(
        title="drillvib Poincare section",
        period_s=period,
        per_revolution=int(per_revolution),
        phase_s=float(phase),
        discard_s=float(discard),
        rotary_speed=float(ds.attrs["rotary_speed"]),
        section_method="samples" if on_grid else "cubic interpolation",
        model_kind=str(ds.attrs.get("model_kind", "")),
    )
    if "config_toml" in ds.attrs:
        sec.attrs["config_toml"] = ds.attrs["config_toml"]
    return sec


def section_spread(sec: xr.Dataset, variables: Sequence[str] = ("x", "y")) -> float:
    """Largest distance of a section point from the section's mean, in the given variables."""
    pts = np.column_stack([sec[v].values for v in variables])
    return float(np.max(np.linalg.norm(pts - pts.mean(axis=0), axis=1))) if pts.size else float("nan")
