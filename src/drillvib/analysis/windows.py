"""Contact windows of a speed sweep: the runs of consecutive grid speeds with contact.

One definition, read by the sweep (:func:`drillvib.sweep` summaries) and the
paper reproduction: on the speed grid sorted ascending, a grid point is "in
contact" where its value (the impact count, by default) is above
``threshold``; a NaN value (a case without a result) counts as no contact.
A window is a maximal run of consecutive such grid points, reported by its
first and last speed; the true edges lie within one grid step outside it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["contact_intervals", "contact_window"]


def _grid(speeds: Sequence[float], values: Sequence[float], threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """(speeds ascending, in contact) -- the one test of "in contact"."""
    s = np.asarray(speeds, dtype=float)
    v = np.asarray(values, dtype=float)
    if s.shape != v.shape or s.ndim != 1:
        raise ValueError(f"contact windows: speeds {s.shape} and values {v.shape} must be two equal 1-D sequences")
    order = np.argsort(s, kind="stable")
    return s[order], np.nan_to_num(v[order], nan=-np.inf) > threshold


def contact_intervals(
    speeds: Sequence[float], values: Sequence[float], *, threshold: float = 0.0
) -> list[tuple[float, float]]:
    """The contact windows ``[(first speed, last speed), ...]`` [rad/s], ascending.

    Parameters
    ----------
    speeds : grid rotary speeds [rad/s], any order
    values : one value per speed, e.g. the impact count [1]; NaN counts as no contact
    threshold : a grid point is in contact where ``value > threshold``
    """
    s, hit = _grid(speeds, values, threshold)
    out, start = [], None
    for i, h in enumerate(hit):
        if h and start is None:
            start = i
        if start is not None and (not h or i == hit.size - 1):
            end = i if h else i - 1
            out.append((float(s[start]), float(s[end])))
            start = None
    return out


def contact_window(speeds: Sequence[float], values: Sequence[float], *, threshold: float = 0.0) -> dict:
    """The contact windows of :func:`contact_intervals` as a JSON-ready dict.

    Returns ``low`` and ``high`` (smallest and largest speed in contact [rad/s],
    NaN if none), ``intervals`` (``[[first, last], ...]``) and ``speeds`` (every
    speed in contact, ascending).
    """
    runs = contact_intervals(speeds, values, threshold=threshold)
    if not runs:
        return {"low": float("nan"), "high": float("nan"), "intervals": [], "speeds": []}
    s, hit = _grid(speeds, values, threshold)
    return {
        "low": runs[0][0],
        "high": runs[-1][1],
        "intervals": [[a, b] for a, b in runs],
        "speeds": [float(x) for x in s[hit]],
    }
