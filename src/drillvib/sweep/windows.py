"""Contact windows of a sweep summary: the rotary-speed intervals with contact, per model.

The definition of a window is :func:`drillvib.analysis.windows.contact_intervals`
(one definition, shared with the paper reproduction); this module only picks
the lines of the summary it applies to.
"""

from __future__ import annotations

from collections.abc import Mapping

import xarray as xr

from drillvib.analysis.windows import contact_intervals
from drillvib.sweep.axes import MODEL, SPEED
from drillvib.sweep.summary import base_kind


def contact_windows(
    summary: xr.Dataset,
    *,
    speed: str = SPEED,
    by: str = MODEL,
    metric: str = "impacts",
    threshold: float = 0.0,
) -> dict[str, list[tuple[float, float]]]:
    """The speed intervals with contact (``metric > threshold``), per model.

    Returns ``{model: [(first speed, last speed), ...]}`` of runs of consecutive
    grid speeds with contact, in [rad/s], by
    :func:`~drillvib.analysis.windows.contact_intervals`: the true edges lie
    within one grid step outside each interval, and a case without a result
    (NaN) counts as no contact.  Other sweep axes must be selected first
    (``summary.sel(...)``).
    """
    if metric not in summary:
        raise KeyError(f"contact_windows: no variable {metric!r} in the summary (has {', '.join(summary.data_vars)})")
    da = summary[metric]
    if speed not in da.dims:
        raise ValueError(f"contact_windows: {speed!r} is not a sweep axis (axes: {', '.join(map(str, da.dims))})")
    other = [d for d in da.dims if d not in (speed, by)]
    if other:
        raise ValueError(
            f"contact_windows: {metric} also varies along {other}; select one value first with summary.sel"
        )
    groups = [str(g) for g in da[by].values] if by in da.dims else [base_kind(summary)]
    out: dict[str, list[tuple[float, float]]] = {}
    for g in groups:
        line = da.sel({by: g}) if by in da.dims else da
        out[g] = contact_intervals(line[speed].values, line.values, threshold=threshold)
    return out


def format_windows(windows: Mapping[str, list[tuple[float, float]]], unit: str = "rad/s") -> str:
    """``"coupled: 4.6-6.9 rad/s; axial-lateral: none"``."""
    parts = []
    for g, ws in windows.items():
        txt = ", ".join(f"{a:g}" if a == b else f"{a:g}-{b:g}" for a, b in ws) or "none"
        parts.append(f"{g}: {txt}" + (f" {unit}" if ws else ""))
    return "; ".join(parts)
