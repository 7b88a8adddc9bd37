"""What the reproduction measures on a run, beyond the library's metric set.

:func:`run_metrics` is a selection from :func:`drillvib.analysis.metrics.response_metrics`
(same definitions, docs/metrics.md) plus the two things only the paper
comparison asks for: the largest deflection of the last fifth of the run, and
:func:`impact_counts`, the other impact counts a reader of the paper might have
meant.  :func:`contact_window` reads the speeds with contact off a sweep line.
No definition is tuned to hit a printed number.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr

from drillvib.analysis.metrics import response_metrics

__all__ = ["impact_counts", "run_metrics", "contact_window", "TAIL_FRACTION"]

#: share of the run at its end over which the "settled" deflection is read [1].
TAIL_FRACTION = 0.2


def impact_counts(ds: xr.Dataset, *, discard: float = 0.0) -> dict[str, float]:
    """The impact counts a reader of the paper might have meant, over ``t >= discard`` [s].

    * ``located_entries`` (ours): entries into contact located as events
      (``impact_count`` of the metric set);
    * ``sampled_contact_samples``: output samples (at ``solver.sample_rate``) with
      a nonzero contact force: time in contact times the sample rate;
    * ``sampled_entries``: rising edges of "force > 0" in the sampled series
      (contacts shorter than a sample interval are missed);
    * ``contact_force_local_maxima``: samples with force > 0 that are local maxima
      of the sampled force (several per impact if the force ripples).

    Solver steps spent in contact are not recorded by the integrator, so that
    count is NaN (``solver_steps_in_contact``).
    """
    m = response_metrics(ds, discard=discard)
    t = ds["time"].values
    f = ds["contact_force"].values[t >= discard]
    on = f > 0.0
    rising = int(np.count_nonzero(on[1:] & ~on[:-1])) + int(on[0]) if f.size else 0
    inner = f[1:-1]
    maxima = int(np.count_nonzero((inner > 0) & (inner >= f[:-2]) & (inner > f[2:]))) if f.size > 2 else 0
    return {
        "located_entries": float(m["impact_count"]),
        "sampled_contact_samples": float(np.count_nonzero(on)),
        "sampled_entries": float(rising),
        "contact_force_local_maxima": float(maxima),
        "solver_steps_in_contact": float("nan"),
    }


def run_metrics(ds: xr.Dataset) -> dict:
    """The numbers of one run that the findings read (JSON-ready floats).

    ``impacts`` is ``impact_count``, ``peak_force_n`` is ``impact_peak_force_max_n``
    and ``clearance_ratio`` is ``max_deflection_clearance_ratio`` of the metric
    set; ``tail_max_radial_deflection_m`` is the largest radial deflection over
    the last :data:`TAIL_FRACTION` of the run [m].
    """
    m = response_metrics(ds)
    r, t = ds["radial_deflection"].values, ds["time"].values
    tail = t >= t[-1] - TAIL_FRACTION * (t[-1] - t[0])
    return {
        "impacts": m["impact_count"],
        "peak_force_n": m["impact_peak_force_max_n"],
        "max_radial_deflection_m": m["max_radial_deflection_m"],
        "tail_max_radial_deflection_m": float(np.max(r[tail])),
        "clearance_ratio": m["max_deflection_clearance_ratio"],
        "whirl_direction_switches": m["whirl_direction_switches"],
        "backward_whirl_fraction": m["backward_whirl_fraction"],
        "stick_time_fraction": m["stick_time_fraction"],
        "bit_speed_min_rad_s": m["bit_speed_min_rad_s"],
        "bit_speed_max_rad_s": m["bit_speed_max_rad_s"],
        "counts": impact_counts(ds),
        "status": int(ds.attrs.get("status", 0)),
    }


def contact_window(speeds: Sequence[float], impacts: Sequence[float]) -> dict:
    """Contact window of a sweep: the speeds with impacts > 0.

    Returns ``low`` and ``high`` (smallest and largest such speed [rad/s], NaN
    if none), ``intervals`` (contiguous runs of grid points with contact) and
    ``speeds`` (all of them).  A NaN count (no result) is no contact.
    """
    s = np.asarray(speeds, dtype=float)
    hit = np.asarray(impacts, dtype=float) > 0
    if not hit.any():
        return {"low": float("nan"), "high": float("nan"), "intervals": [], "speeds": []}
    idx = np.flatnonzero(hit)
    runs, start = [], idx[0]
    for a, b in zip(idx[:-1], idx[1:]):
        if b != a + 1:
            runs.append([float(s[start]), float(s[a])])
            start = b
    runs.append([float(s[start]), float(s[idx[-1]])])
    return {"low": float(s[idx[0]]), "high": float(s[idx[-1]]), "intervals": runs, "speeds": [float(x) for x in s[hit]]}
