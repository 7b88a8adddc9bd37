"""The located event rows of a run (impacts, stick phases) and the analysis window.

==================  =========================================================
function            returns
==================  =========================================================
analysis_window     samples of [t_a, t_b], t_a = max(t_0, discard)
entry_rows          which rows are located entries in the window
locates             whether the run located contacts / stick phases at all
window_impacts      the impact rows that are entries in the window
==================  =========================================================

Definitions in docs/metrics.md §1-2, §5.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

__all__ = ["analysis_window", "entry_rows", "locates", "window_impacts", "impacts_by_station"]


def analysis_window(ds: xr.Dataset, discard: float) -> tuple[np.ndarray, float, float]:
    """The analysis window: (mask of its samples, t_a [s], t_b [s]), t_a = max(t_0, discard).

    The one window of every analysis of a run (docs/metrics.md §1): the metrics,
    tool logs, spectra, Poincare sections, mechanisms and the attractor's tail
    (the last L seconds: ``discard = t_b - L``).  Raises ``ValueError`` for a run
    without samples, a NaN ``discard`` or one beyond the last sample.
    """
    t = ds.variables["time"].values
    if t.size == 0:
        raise ValueError("the dataset has no samples")
    if np.isnan(discard):
        raise ValueError("discard = nan s: must be a number of seconds")
    t_a = max(float(t[0]), float(discard))
    t_b = float(t[-1])
    if t_a > t_b:
        raise ValueError(f"discard = {discard} s: beyond the last sample at {t_b} s")
    return t >= t_a, t_a, t_b


def entry_rows(start: np.ndarray, t_0: float, t_a: float, t_b: float) -> np.ndarray:
    """Rows that are entries in the window: t_a <= start <= t_b and start > t_0.

    A row starting at the first sample t_0 is a run begun in that state (a
    contact or a stick phase open at t = t_0), not a located entry.
    """
    return (start >= t_a) & (start <= t_b) & (start > t_0)


def locates(ds: xr.Dataset, what: str) -> bool:
    """Whether the run located ``what`` (``"contacts"`` or ``"sticks"``) as events.

    ``attrs["locates_<what>"] == 0`` (the integrator's declaration) means no.
    Stick phases also count as not located when the run has no ``stick_start``
    table or only NaN rows in it.  A result without an impact table is read as
    one without impacts (every drillvib result has the table, possibly empty).
    """
    if what not in ("contacts", "sticks"):
        raise ValueError(f"locates: {what!r} must be 'contacts' or 'sticks'")
    flag = ds.attrs.get(f"locates_{what}")
    if flag is not None and not int(flag):
        return False
    if what == "sticks":
        if "stick_start" not in ds:
            return False
        start = np.asarray(ds.variables["stick_start"].values, dtype=float)
        return not (start.size and np.all(np.isnan(start)))
    return True


def window_impacts(ds: xr.Dataset, discard: float) -> dict[str, np.ndarray]:
    """The impact rows that are entries in the window (:func:`entry_rows`).

    Returns ``start``, ``end`` [s], ``force`` (peak contact force [N]) and
    ``duration`` [s] of those rows, and the window ends ``t_a``, ``t_b`` [s].
    """
    _, t_a, t_b = analysis_window(ds, discard)
    if int(ds.sizes.get("impact", 0)) == 0:
        z = np.zeros(0)
        return {"start": z, "end": z, "force": z, "duration": z, "t_a": t_a, "t_b": t_b}
    start = ds.variables["impact_start"].values
    sel = entry_rows(start, float(ds.variables["time"].values[0]), t_a, t_b)
    return {
        "start": start[sel],
        "end": ds.variables["impact_end"].values[sel],
        "force": ds.variables["impact_peak_force"].values[sel],
        "duration": ds.variables["impact_duration"].values[sel],
        "t_a": t_a,
        "t_b": t_b,
    }


def impacts_by_station(ds: xr.Dataset, *, discard: float = 0.0) -> list[dict]:
    """Where the impacts of the window happened: one entry per station that had any, most impacts first.

    Each entry: ``station`` (index), ``position_m`` (above the bit), ``component``
    (the name of the string section the station lies on, from the run's own
    configuration; "" if the result carries none), ``impacts`` (located entries,
    :func:`window_impacts`) and ``peak_force_max_n`` [N].
    """
    if int(ds.sizes.get("impact", 0)) == 0:
        return []
    start = ds.variables["impact_start"].values
    sel = entry_rows(start, float(ds.variables["time"].values[0]), *analysis_window(ds, discard)[1:])
    st = ds.variables["impact_station"].values[sel].astype(int)
    force = ds.variables["impact_peak_force"].values[sel]
    pos = ds.variables["station"].values if "station" in ds.coords else np.full(int(st.max(initial=0)) + 1, np.nan)
    names = _component_names(ds, pos)
    out = []
    for j in np.unique(st):
        f = force[st == j]
        out.append(
            {
                "station": int(j),
                "position_m": float(pos[j]),
                "component": names[j],
                "impacts": int(np.sum(st == j)),
                "peak_force_max_n": float(np.nanmax(f)) if np.any(np.isfinite(f)) else float("nan"),
            }
        )
    return sorted(out, key=lambda e: (-e["impacts"], e["position_m"]))


def _component_names(ds: xr.Dataset, positions: np.ndarray) -> list[str]:
    """The name of the string section at each position above the bit [m] ("" without a configuration)."""
    if "config_toml" not in ds.attrs:
        return [""] * len(positions)
    from drillvib.results.dataset import config_of

    sections = config_of(ds).string.sections
    tops = np.cumsum([sec.length for sec in sections])
    idx = np.minimum(np.searchsorted(tops, positions), len(sections) - 1)
    return [sections[i].name for i in idx]
