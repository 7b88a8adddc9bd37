"""Response metrics from a result Dataset (pure functions of the data).

The formulas (docs/metrics.md):

* impacts: the located contact events (results.py); count N, rate N / T,
  peak force max_i F_i, contact-time fraction sum_i (t_exit - t_entry) / T;
* max radial deflection: max_t r(t) over the samples;
* whirl: forward fraction = share of samples with whirl speed of the same
  sign as the spin (phi_dot * theta_dot > 0), backward the opposite sign;
* bit speed: mean, min, max, and the stick-slip severity (max - min) / mean.
"""

from __future__ import annotations

import numpy as np
import xarray as xr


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
    from .results import config_of

    try:
        return config_of(ds).contact.clearance
    except Exception:  # a dataset without its config: report NaN, not fail
        return float("nan")
