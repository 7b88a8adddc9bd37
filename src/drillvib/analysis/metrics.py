"""Response metrics from a result Dataset (pure functions of the data).

Every formula, threshold and default is written down in docs/metrics.md.  In
short, over the analysis window ``[t_a, t_b]`` (``t_a = max(t_0, discard)``,
``t_b`` the last sample, ``T = t_b - t_a``):

* impacts: the located contact events of results.py (one entry into contact =
  one impact); count N of entries with ``t_entry`` in the window, rate N / T,
  peak-force statistics and histogram, contact-duration statistics (closed
  contacts only), contact-time fraction = |union of the contact intervals
  clipped to the window| / T;
* whirl: direction d(t) = sign(whirl_speed * bit_speed) (+1 forward, -1
  backward); forward / backward fractions of time; whirl-speed statistics;
  direction switches = sign changes of d after runs shorter than
  ``min_dwell`` are dropped;
* stick-slip: severity (max - min) / mean of the bit speed; stick-time
  fraction = share of time with |bit speed| < ``stick_threshold``; where the
  run located its stick phases as events (Karnopp stick band), also their
  count and the share of time inside them;
* loss of weight on bit (bit bounce): share of time with W <= 0;
* maximum radial deflection, also relative to the clearance.

:func:`summary` (the CLI ``run`` table) keeps its historical keys and
definitions; :func:`response_metrics` is the complete flat set and
:func:`metrics_dataset` the same as a labelled ``xarray.Dataset``.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

#: default stick threshold on |bit speed| [rad/s]: twice the bit-torque
#: regularisation speed of the paper preset (0.05 rad/s), 1.7 % of 5.725 rad/s.
STICK_THRESHOLD = 0.1
#: default minimum dwell of a whirl direction [s]: 10 samples at the default
#: 200 Hz, 1/20 of a revolution at 5.725 rad/s; shorter runs are sampling noise
#: near r -> 0 or at a cusp of the orbit (docs/metrics.md).
MIN_DWELL = 0.05
#: default number of bins of the peak-force histogram.
FORCE_BINS = 20

#: name -> (units, description) of every key of :func:`response_metrics`.
METRICS: dict[str, tuple[str, str]] = {
    "window_start_s": ("s", "start of the analysis window t_a"),
    "window_duration_s": ("s", "length of the analysis window T"),
    "impact_count": ("1", "located entries into contact in the window"),
    "impact_rate_per_s": ("1/s", "impact count / T"),
    "impact_peak_force_max_n": ("N", "largest peak contact force of an impact"),
    "impact_peak_force_mean_n": ("N", "mean peak contact force per impact"),
    "impact_peak_force_median_n": ("N", "median peak contact force per impact"),
    "impact_peak_force_p90_n": ("N", "90th percentile of the peak contact force per impact"),
    "impact_peak_force_p99_n": ("N", "99th percentile of the peak contact force per impact"),
    "impact_duration_mean_s": ("s", "mean contact duration (closed contacts)"),
    "impact_duration_median_s": ("s", "median contact duration (closed contacts)"),
    "impact_duration_min_s": ("s", "shortest contact (closed contacts)"),
    "impact_duration_max_s": ("s", "longest contact (closed contacts)"),
    "contact_time_fraction": ("1", "share of the window with at least one station in contact"),
    "max_radial_deflection_m": ("m", "largest sampled radial deflection at the monitor station"),
    "mean_radial_deflection_m": ("m", "mean radial deflection at the monitor station"),
    "max_deflection_clearance_ratio": ("1", "largest radial deflection / clearance"),
    "forward_whirl_fraction": ("1", "share of time whirling with the spin"),
    "backward_whirl_fraction": ("1", "share of time whirling against the spin"),
    "whirl_speed_mean_rad_s": ("rad/s", "mean whirl speed"),
    "whirl_speed_std_rad_s": ("rad/s", "standard deviation of the whirl speed"),
    "whirl_speed_median_rad_s": ("rad/s", "median whirl speed"),
    "whirl_speed_p01_rad_s": ("rad/s", "1st percentile of the whirl speed"),
    "whirl_speed_p99_rad_s": ("rad/s", "99th percentile of the whirl speed"),
    "whirl_speed_min_rad_s": ("rad/s", "smallest whirl speed"),
    "whirl_speed_max_rad_s": ("rad/s", "largest whirl speed"),
    "whirl_direction_switches": ("1", "sign changes of the whirl direction (runs < min_dwell dropped)"),
    "whirl_direction_switch_rate_per_s": ("1/s", "whirl direction switches / T"),
    "bit_speed_mean_rad_s": ("rad/s", "mean bit speed"),
    "bit_speed_std_rad_s": ("rad/s", "standard deviation of the bit speed"),
    "bit_speed_min_rad_s": ("rad/s", "smallest bit speed"),
    "bit_speed_max_rad_s": ("rad/s", "largest bit speed"),
    "stick_slip_severity": ("1", "(max - min) / mean of the bit speed"),
    "stick_time_fraction": ("1", "share of time with |bit speed| < stick_threshold"),
    "stick_phase_count": ("1", "located entries into the stick band in the window (NaN: no located stick events)"),
    "located_stick_time_fraction": (
        "1",
        "share of the window inside located stick phases (NaN: no located stick events)",
    ),
    "wob_loss_fraction": ("1", "share of time with weight on bit <= 0 (bit bounce)"),
    "weight_on_bit_min_n": ("N", "smallest weight on bit"),
    "weight_on_bit_mean_n": ("N", "mean weight on bit"),
}


# ---------------------------------------------------------------- building blocks


def sample_weights(t: np.ndarray) -> np.ndarray:
    """Time each sample stands for, ``np.gradient(t)`` [s] (uniform sampling: dt each)."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return np.ones_like(t)
    return np.gradient(t)


def time_fraction(mask: np.ndarray, weights: np.ndarray) -> float:
    """Share of time ``sum(w[mask]) / sum(w)`` [1]; NaN for no samples."""
    w = np.asarray(weights, dtype=float)
    total = w.sum()
    return float(w[np.asarray(mask, dtype=bool)].sum() / total) if total > 0 else float("nan")


def union_length(start: np.ndarray, end: np.ndarray, t_a: float, t_b: float) -> float:
    """Length of the union of the intervals ``[start_i, end_i]`` clipped to [t_a, t_b] [s].

    An open interval (``end`` NaN: still in contact at the end) runs to ``t_b``.
    Overlapping intervals (several stations in contact at once) count once.
    """
    s = np.clip(np.asarray(start, dtype=float), t_a, t_b)
    e = np.asarray(end, dtype=float)
    e = np.clip(np.where(np.isfinite(e), e, t_b), t_a, t_b)
    order = np.argsort(s, kind="stable")
    total, cur_s, cur_e = 0.0, None, None
    for a, b in zip(s[order], e[order]):
        if cur_e is None or a > cur_e:
            if cur_e is not None:
                total += cur_e - cur_s
            cur_s, cur_e = a, b
        else:
            cur_e = max(cur_e, b)
    if cur_e is not None:
        total += cur_e - cur_s
    return float(total)


def direction_runs(direction: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Runs of constant nonzero sign: (sign of each run, its duration [s]).

    Samples with ``direction == 0`` (whirl undefined, r = 0) belong to no run and
    do not break one.
    """
    d = np.sign(np.asarray(direction, dtype=float))
    w = np.asarray(weights, dtype=float)
    keep = d != 0
    d, w = d[keep], w[keep]
    if d.size == 0:
        return np.zeros(0), np.zeros(0)
    edges = np.flatnonzero(np.diff(d) != 0) + 1
    starts = np.concatenate([[0], edges])
    return d[starts], np.add.reduceat(w, starts)


def direction_switches(direction: np.ndarray, weights: np.ndarray, min_dwell: float = MIN_DWELL) -> int:
    """Sign changes of ``direction`` that survive a minimum dwell.

    Runs of constant sign shorter than ``min_dwell`` [s] are dropped (sampling
    noise), the remaining runs of equal sign are merged, and the switches are
    the sign changes between consecutive remaining runs.
    """
    sign, dur = direction_runs(direction, weights)
    kept = sign[dur >= min_dwell]
    return int(np.count_nonzero(np.diff(kept) != 0)) if kept.size > 1 else 0


def whirl_direction(whirl_speed: np.ndarray, bit_speed: np.ndarray) -> np.ndarray:
    """Whirl direction relative to the spin, ``sign(whirl_speed * bit_speed)`` [1]:
    +1 forward, -1 backward, 0 undefined."""
    return np.sign(np.asarray(whirl_speed, dtype=float) * np.asarray(bit_speed, dtype=float))


def stick_slip_severity(bit_speed: np.ndarray) -> float:
    """(max - min) / mean of the bit speed [1]; NaN if the mean is not positive."""
    s = np.asarray(bit_speed, dtype=float)
    if s.size == 0:
        return float("nan")
    m = float(np.mean(s))
    return float((np.max(s) - np.min(s)) / m) if m > 0 else float("nan")


def impact_force_histogram(
    ds: xr.Dataset, *, bins: int | np.ndarray = FORCE_BINS, discard: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Histogram of the peak contact forces of the impacts in the window.

    Returns ``(counts, edges)``: ``counts`` [1] of length ``len(edges) - 1``,
    ``edges`` [N].  With an integer ``bins`` the edges span 0 .. max peak force.
    """
    f = _window_impacts(ds, discard)["force"]
    f = f[np.isfinite(f)]
    if np.ndim(bins) == 0:
        top = float(f.max()) if f.size else 1.0
        bins = np.linspace(0.0, top, int(bins) + 1)
    counts, edges = np.histogram(f, bins=bins)
    return counts, edges


# ---------------------------------------------------------------- the metric set


def _window(ds: xr.Dataset, discard: float) -> tuple[np.ndarray, float, float]:
    t = ds["time"].values
    if t.size == 0:
        raise ValueError("the dataset has no samples")
    t_a = max(float(t[0]), float(discard))
    t_b = float(t[-1])
    if t_a > t_b:
        raise ValueError(f"discard = {discard} s: beyond the last sample at {t_b} s")
    return t >= t_a, t_a, t_b


def _window_impacts(ds: xr.Dataset, discard: float) -> dict[str, np.ndarray]:
    _, t_a, t_b = _window(ds, discard)
    if int(ds.sizes.get("impact", 0)) == 0:
        z = np.zeros(0)
        return {"start": z, "end": z, "force": z, "duration": z, "t_a": t_a, "t_b": t_b}
    start = ds["impact_start"].values
    # a row starting at the first sample is a run that began in contact, not a located entry
    sel = (start >= t_a) & (start <= t_b) & (start > float(ds["time"].values[0]))
    return {
        "start": start[sel],
        "end": ds["impact_end"].values[sel],
        "force": ds["impact_peak_force"].values[sel],
        "duration": ds["impact_duration"].values[sel],
        "t_a": t_a,
        "t_b": t_b,
    }


def _contact_fraction(ds: xr.Dataset, t_a: float, t_b: float) -> float:
    """Share of [t_a, t_b] inside a contact (any station; contacts begun before t_a count from t_a)."""
    T = t_b - t_a
    if T <= 0:
        return float("nan")
    if int(ds.sizes.get("impact", 0)) == 0:
        return 0.0
    return union_length(ds["impact_start"].values, ds["impact_end"].values, t_a, t_b) / T


def _located_sticks(ds: xr.Dataset, t_a: float, t_b: float) -> dict[str, float]:
    """Stick phases located as events (Karnopp stick band), if the run has them."""
    if "stick_start" not in ds:
        return {"stick_phase_count": float("nan"), "located_stick_time_fraction": float("nan")}
    start, end = ds["stick_start"].values, ds["stick_end"].values
    sel = (start >= t_a) & (start <= t_b)
    T = t_b - t_a
    frac = union_length(start, end, t_a, t_b) / T if T > 0 else float("nan")
    return {"stick_phase_count": float(np.count_nonzero(sel)), "located_stick_time_fraction": frac}


def _stat(fn, a: np.ndarray) -> float:
    a = a[np.isfinite(a)]
    return float(fn(a)) if a.size else float("nan")


def response_metrics(
    ds: xr.Dataset,
    *,
    discard: float = 0.0,
    stick_threshold: float = STICK_THRESHOLD,
    min_dwell: float = MIN_DWELL,
) -> dict[str, float]:
    """All response metrics of one run as a flat dict of floats.

    Parameters
    ----------
    ds : a result of :func:`drillvib.simulate` (or any Dataset with the same
        variables: time, radial_deflection, whirl_speed, bit_speed,
        weight_on_bit and the ``impact_*`` rows).
    discard : start of the analysis window [s] (absolute time; transient).
    stick_threshold : |bit speed| below which the bit counts as stuck [rad/s].
    min_dwell : shortest run of one whirl direction that counts [s].

    Returns
    -------
    dict
        Keys and units as in :data:`METRICS` (units also in the key suffix:
        ``_n`` [N], ``_m`` [m], ``_s`` [s], ``_rad_s`` [rad/s], ``_per_s``
        [1/s]; the rest are dimensionless).  Undefined values are NaN (for
        example contact-duration statistics without a closed contact).
    """
    if stick_threshold < 0 or min_dwell < 0:
        raise ValueError("stick_threshold and min_dwell must be >= 0")
    keep, t_a, t_b = _window(ds, discard)
    T = t_b - t_a
    t = ds["time"].values[keep]
    w = sample_weights(t)
    r = ds["radial_deflection"].values[keep]
    ws = ds["whirl_speed"].values[keep]
    spin = ds["bit_speed"].values[keep]
    wob = ds["weight_on_bit"].values[keep]
    imp = _window_impacts(ds, discard)
    n = float(imp["start"].size)
    f, dur = imp["force"], imp["duration"]
    d = whirl_direction(ws, spin)
    moving = d != 0
    dc = _clearance(ds)
    sw = direction_switches(d, w, min_dwell)
    out = {
        "window_start_s": t_a,
        "window_duration_s": T,
        "impact_count": n,
        "impact_rate_per_s": n / T if T > 0 else float("nan"),
        "impact_peak_force_max_n": _stat(np.max, f) if n else 0.0,
        "impact_peak_force_mean_n": _stat(np.mean, f),
        "impact_peak_force_median_n": _stat(np.median, f),
        "impact_peak_force_p90_n": _stat(lambda a: np.percentile(a, 90), f),
        "impact_peak_force_p99_n": _stat(lambda a: np.percentile(a, 99), f),
        "impact_duration_mean_s": _stat(np.mean, dur),
        "impact_duration_median_s": _stat(np.median, dur),
        "impact_duration_min_s": _stat(np.min, dur),
        "impact_duration_max_s": _stat(np.max, dur),
        "contact_time_fraction": _contact_fraction(ds, t_a, t_b),
        "max_radial_deflection_m": float(np.max(r)),
        "mean_radial_deflection_m": float(np.mean(r)),
        "max_deflection_clearance_ratio": float(np.max(r) / dc) if np.isfinite(dc) and dc > 0 else float("nan"),
        "forward_whirl_fraction": time_fraction(d[moving] > 0, w[moving]) if moving.any() else float("nan"),
        "backward_whirl_fraction": time_fraction(d[moving] < 0, w[moving]) if moving.any() else float("nan"),
        "whirl_speed_mean_rad_s": float(np.mean(ws)),
        "whirl_speed_std_rad_s": float(np.std(ws)),
        "whirl_speed_median_rad_s": float(np.median(ws)),
        "whirl_speed_p01_rad_s": float(np.percentile(ws, 1)),
        "whirl_speed_p99_rad_s": float(np.percentile(ws, 99)),
        "whirl_speed_min_rad_s": float(np.min(ws)),
        "whirl_speed_max_rad_s": float(np.max(ws)),
        "whirl_direction_switches": float(sw),
        "whirl_direction_switch_rate_per_s": sw / T if T > 0 else float("nan"),
        "bit_speed_mean_rad_s": float(np.mean(spin)),
        "bit_speed_std_rad_s": float(np.std(spin)),
        "bit_speed_min_rad_s": float(np.min(spin)),
        "bit_speed_max_rad_s": float(np.max(spin)),
        "stick_slip_severity": stick_slip_severity(spin),
        "stick_time_fraction": time_fraction(np.abs(spin) < stick_threshold, w),
        **_located_sticks(ds, t_a, t_b),
        "wob_loss_fraction": time_fraction(wob <= 0.0, w),
        "weight_on_bit_min_n": float(np.min(wob)),
        "weight_on_bit_mean_n": float(np.mean(wob)),
    }
    return out


def metrics_dataset(
    ds: xr.Dataset,
    *,
    discard: float = 0.0,
    stick_threshold: float = STICK_THRESHOLD,
    min_dwell: float = MIN_DWELL,
    force_bins: int | np.ndarray = FORCE_BINS,
) -> xr.Dataset:
    """The metrics of :func:`response_metrics` as a labelled Dataset.

    One scalar variable per metric (``units`` and ``long_name`` attrs), the
    peak-force histogram ``impact_force_count`` over ``force_bin`` (bin centres
    [N], edges in ``force_bin_edges``), and in ``attrs`` the thresholds used and
    the run's model kind, rotary speed and status.
    """
    m = response_metrics(ds, discard=discard, stick_threshold=stick_threshold, min_dwell=min_dwell)
    counts, edges = impact_force_histogram(ds, bins=force_bins, discard=discard)
    out = xr.Dataset(
        {k: ((), v, {"units": METRICS[k][0], "long_name": METRICS[k][1]}) for k, v in m.items()},
    )
    out["impact_force_count"] = xr.DataArray(
        counts,
        dims="force_bin",
        attrs={"units": "1", "long_name": "impacts per peak-force bin"},
    )
    out = out.assign_coords(
        force_bin=("force_bin", 0.5 * (edges[1:] + edges[:-1]), {"units": "N", "long_name": "peak-force bin centre"})
    )
    out["force_bin_edges"] = xr.DataArray(
        edges, dims="force_bin_edge", attrs={"units": "N", "long_name": "peak-force bin edges"}
    )
    out.attrs.update(
        title="drillvib response metrics",
        discard_s=float(discard),
        stick_threshold_rad_s=float(stick_threshold),
        min_dwell_s=float(min_dwell),
        model_kind=str(ds.attrs.get("model_kind", "")),
        rotary_speed=float(ds.attrs.get("rotary_speed", np.nan)),
        status=int(ds.attrs.get("status", 0)),
        definitions="docs/metrics.md",
    )
    return out


def summary(ds: xr.Dataset, *, discard: float = 0.0) -> dict[str, float | int | str]:
    """Headline numbers of one run; samples before ``discard`` [s] are ignored for
    the time-series statistics (impacts are counted over the whole run)."""
    t = ds["time"].values
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    keep = t >= discard
    r = ds["radial_deflection"].values[keep]
    spin = ds["bit_speed"].values[keep]
    ws = ds["whirl_speed"].values[keep]
    n = int(ds.sizes.get("impact", 0))
    start = ds["impact_start"].values if n else np.zeros(0)
    end = ds["impact_end"].values if n else np.zeros(0)
    end = np.where(np.isfinite(end), end, t[-1] if t.size else 0.0)
    peak = ds["impact_peak_force"].values if n else np.zeros(0)
    mean_spin = float(np.mean(spin)) if spin.size else float("nan")
    sign = np.sign(ws * np.sign(spin))
    moving = sign != 0
    return {
        "status": int(ds.attrs.get("status", 0)),
        "message": str(ds.attrs.get("message", "")),
        "model": str(ds.attrs.get("model_kind", "")),
        "rotary_speed_rad_s": float(ds.attrs.get("rotary_speed", np.nan)),
        "duration_s": duration,
        "max_radial_deflection_m": float(np.max(r)) if r.size else float("nan"),
        "clearance_m": float(_clearance(ds)),
        "impacts": n,
        "impact_rate_per_s": n / duration if duration > 0 else 0.0,
        "peak_contact_force_n": float(np.nanmax(peak)) if n and np.any(np.isfinite(peak)) else 0.0,
        "contact_time_fraction": float(np.sum(end - start) / duration) if duration > 0 and n else 0.0,
        "forward_whirl_fraction": float(np.mean(sign[moving] > 0)) if moving.any() else float("nan"),
        "backward_whirl_fraction": float(np.mean(sign[moving] < 0)) if moving.any() else float("nan"),
        "mean_bit_speed_rad_s": mean_spin,
        "min_bit_speed_rad_s": float(np.min(spin)) if spin.size else float("nan"),
        "max_bit_speed_rad_s": float(np.max(spin)) if spin.size else float("nan"),
        "stick_slip_severity": float((np.max(spin) - np.min(spin)) / mean_spin) if spin.size and mean_spin else 0.0,
        "wall_time_s": float(ds.attrs.get("wall_time_s", np.nan)),
    }


def _clearance(ds: xr.Dataset) -> float:
    """Radial clearance of the run [m]: from attrs ``clearance`` or the stored config; NaN if neither."""
    if "clearance" in ds.attrs:
        return float(ds.attrs["clearance"])
    from drillvib.results.dataset import config_of

    try:
        return config_of(ds).contact.clearance
    except Exception:  # a dataset without its config: report NaN, not fail
        return float("nan")


def case_metrics(ds: xr.Dataset, *, discard: float = 0.0) -> dict:
    """Everything per run, for sweeps: :func:`summary` and :func:`response_metrics` together.

    Where both define a key (whirl fractions, contact-time fraction, impact rate, maximum
    deflection, stick-slip severity) the value of :func:`response_metrics` is kept: it
    counts overlapping contacts at several stations once (docs/metrics.md).
    """
    out = dict(summary(ds, discard=discard))
    out.update(response_metrics(ds, discard=discard))
    return out
