"""Spectra of a run: Welch power spectral densities and spectrograms (docs/metrics.md, "Diagnostics").

Pure functions of a result Dataset on a uniform time grid.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy import signal

from drillvib.analysis.events import analysis_window


def _uniform_rate(t: np.ndarray) -> float:
    """Sample rate of a uniform time grid [Hz]; ValueError if it is not uniform."""
    if t.size < 2:
        raise ValueError("need at least two samples")
    dt = np.diff(t)
    h = float(np.median(dt))
    if h <= 0 or np.max(np.abs(dt - h)) > 1e-6 * h:
        raise ValueError("the time grid is not uniform: spectra need uniform sampling")
    return 1.0 / h


def _series(ds: xr.Dataset, variable: str, discard: float) -> tuple[np.ndarray, np.ndarray]:
    if variable not in ds or ds[variable].dims != ("time",):
        raise ValueError(f"variable {variable!r}: not a time series of this dataset")
    t = ds["time"].values
    keep = analysis_window(ds, discard)[0]
    if keep.sum() < 2:
        raise ValueError(f"discard = {discard} s leaves fewer than two samples")
    return t[keep], ds[variable].values[keep]


def power_spectrum(
    ds: xr.Dataset,
    variable: str = "radial_deflection",
    *,
    discard: float = 0.0,
    segment: float | None = None,
    window: str = "hann",
) -> xr.DataArray:
    """One-sided Welch power spectral density of a time series.

    Parameters
    ----------
    ds : result Dataset (uniform time grid).
    variable : name of a ``(time,)`` variable, e.g. ``"radial_deflection"`` or
        ``"bit_speed"``.
    discard : samples before this time are left out [s].
    segment : Welch segment length [s]; default a quarter of the analysed
        record (7 half-overlapping segments, resolution 4 / record length).
    window : window of :func:`scipy.signal.welch`.

    Returns
    -------
    xarray.DataArray
        PSD [unit^2/Hz] over ``frequency`` [Hz], with the coordinate
        ``angular_frequency`` [rad/s]; the mean is removed (``detrend="constant"``).
    """
    t, v = _series(ds, variable, discard)
    fs = _uniform_rate(t)
    nper = v.size // 4 if segment is None else int(round(segment * fs))
    nper = int(min(max(nper, 8), v.size))
    f, p = signal.welch(v, fs=fs, window=window, nperseg=nper, detrend="constant", scaling="density")
    unit = ds[variable].attrs.get("units", "1")
    return xr.DataArray(
        p,
        dims="frequency",
        coords={
            "frequency": ("frequency", f, {"units": "Hz", "long_name": "frequency"}),
            "angular_frequency": ("frequency", 2 * np.pi * f, {"units": "rad/s", "long_name": "angular frequency"}),
        },
        name=f"psd_{variable}",
        attrs={
            "units": f"({unit})^2/Hz",
            "long_name": f"Welch PSD of {variable}",
            "nperseg": nper,
            "sample_rate_hz": fs,
            "discard_s": float(discard),
            "window": window,
        },
    )


def dominant_frequency(psd: xr.DataArray) -> float:
    """Frequency of the largest PSD value above zero frequency [Hz]."""
    f = psd["frequency"].values
    p = np.where(f > 0, psd.values, -np.inf)
    return float(f[int(np.argmax(p))])


def spectrogram(
    ds: xr.Dataset,
    variable: str = "radial_deflection",
    *,
    discard: float = 0.0,
    segment: float | None = None,
    overlap: float = 0.5,
) -> xr.DataArray:
    """Short-time power spectral density (:func:`scipy.signal.spectrogram`).

    ``segment`` [s] defaults to 8 motor revolutions (``attrs["rotary_speed"]``),
    or a sixteenth of the record without one; ``overlap`` is the fraction of a
    segment shared by neighbours.  Returns the PSD [unit^2/Hz] over
    (``frequency`` [Hz], ``time`` [s], the segment centres).
    """
    t, v = _series(ds, variable, discard)
    fs = _uniform_rate(t)
    om = float(ds.attrs.get("rotary_speed", 0.0) or 0.0)
    if segment is None:
        segment = 8 * 2 * np.pi / om if om > 0 else (t[-1] - t[0]) / 16
    nper = int(min(max(int(round(segment * fs)), 8), v.size))
    f, tc, s = signal.spectrogram(v, fs=fs, nperseg=nper, noverlap=int(overlap * nper), detrend="constant")
    unit = ds[variable].attrs.get("units", "1")
    return xr.DataArray(
        s,
        dims=("frequency", "time"),
        coords={
            "frequency": ("frequency", f, {"units": "Hz", "long_name": "frequency"}),
            "time": ("time", t[0] + tc, {"units": "s", "long_name": "segment centre"}),
        },
        name=f"spectrogram_{variable}",
        attrs={"units": f"({unit})^2/Hz", "long_name": f"spectrogram of {variable}", "nperseg": nper},
    )
