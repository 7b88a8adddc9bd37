"""Nonlinear diagnostics: spectra, stroboscopic Poincare sections, bifurcation
diagrams and the largest Lyapunov exponent (docs/metrics.md, "Diagnostics").

The spectra and sections are pure functions of a result Dataset.  The
bifurcation diagram and the model's Lyapunov exponent run the model.  The
Lyapunov exponent is computed by :func:`largest_lyapunov` (Benettin's two
nearby trajectories with periodic renormalisation) over any flow map
``advance(y, t0, dt) -> y(t0 + dt)``, and :func:`model_flow` supplies that map
for a drillvib model from the compiled integrator.

Periodicity used throughout: in both models time enters the vector field only
as the motor angle ``Omega t`` (drive torque ``K_up (Omega t - phi_T)``;
``theta = Omega t`` in the axial-lateral model) and every other angle enters
through ``sin``/``cos`` of integer multiples.  Shifting t by one revolution
``T = 2 pi / Omega`` and ``phi_T``, ``lambda`` by ``2 pi`` therefore leaves it
unchanged: ``T`` is a period of the vector field and the stroboscopic map at
``T`` is a true Poincare map.  (The weight-on-bit period ``T / n`` is one only
if the unbalance is zero.  The time-decay bit-torque law breaks periodicity.)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from scipy import interpolate, signal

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


# ---------------------------------------------------------------- spectra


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
    keep = t >= discard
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


# ---------------------------------------------------------------- Poincare sections


def forcing_period(rotary_speed: float, per_revolution: int = 1) -> float:
    """Stroboscopic period ``2 pi / (per_revolution * Omega)`` [s]."""
    if not rotary_speed > 0:
        raise ValueError(f"rotary speed {rotary_speed}: must be > 0 for a stroboscopic section")
    if int(per_revolution) != per_revolution or per_revolution < 1:
        raise ValueError(f"per_revolution = {per_revolution}: must be an integer >= 1")
    return 2 * np.pi / (per_revolution * rotary_speed)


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
    :func:`bifurcation_diagram` chooses such a sample rate), the samples are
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
    tk = section_times(max(float(t[0]), discard), float(t[-1]), period, phase=phase)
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


# ---------------------------------------------------------------- bifurcation diagram


def bifurcation_diagram(
    config,
    rotary_speeds: Sequence[float],
    *,
    duration: float | None = None,
    discard: float | None = None,
    per_revolution: int = 1,
    samples_per_period: int | None = None,
    variables: Sequence[str] = ("radial_deflection", "x", "y", "bit_speed"),
    progress: Callable[[int, float], None] | None = None,
) -> xr.Dataset:
    """Poincare points against rotary speed, one simulation per speed.

    Each run is ``config`` with ``operation.rotary_speed = Omega``, its own
    default initial state, ``duration`` [s] (default ``config.solver.duration``)
    and an output sample rate of exactly ``samples_per_period`` samples per
    section period (default: at least ``config.solver.sample_rate``), so the
    section times are output samples (no interpolation).  Points before
    ``discard`` [s] (default half the duration) are the transient and dropped.

    Returns a Dataset over (``rotary_speed`` [rad/s], ``section``) with the
    section values of ``variables`` (NaN-padded where a run has fewer points),
    and per speed ``status``, ``n_impacts`` and ``max_radial_deflection``.
    ``progress(i, Omega)`` is called before run i.
    """
    from drillvib.config.toml import dumps, override
    from drillvib.simulate import simulate

    dur = float(config.solver.duration if duration is None else duration)
    disc = 0.5 * dur if discard is None else float(discard)
    speeds = np.asarray(rotary_speeds, dtype=float)
    rows, status, n_imp, rmax = [], [], [], []
    for i, om in enumerate(speeds):
        if progress is not None:
            progress(i, float(om))
        period = forcing_period(float(om), per_revolution)
        m = samples_per_period or math.ceil(config.solver.sample_rate * period)
        cfg = override(
            config, {"operation.rotary_speed": float(om), "solver.duration": dur, "solver.sample_rate": m / period}
        )
        ds = simulate(cfg)
        sec = poincare_section(ds, per_revolution=per_revolution, discard=disc, variables=list(variables))
        rows.append(sec)
        status.append(int(ds.attrs["status"]))
        n_imp.append(int(ds.attrs["n_impacts"]))
        rmax.append(float(ds["radial_deflection"].max()))
    n_sec = max((r.sizes["section"] for r in rows), default=0)
    data = {}
    for v in variables:
        arr = np.full((speeds.size, n_sec), np.nan)
        for i, r in enumerate(rows):
            arr[i, : r.sizes["section"]] = r[v].values
        data[v] = (("rotary_speed", "section"), arr, dict(rows[0][v].attrs) if rows else {})
    tk = np.full((speeds.size, n_sec), np.nan)
    for i, r in enumerate(rows):
        tk[i, : r.sizes["section"]] = r["section_time"].values
    data["section_time"] = (("rotary_speed", "section"), tk, {"units": "s", "long_name": "section time t_k"})
    data["status"] = (("rotary_speed",), np.array(status, dtype=np.int32), {"long_name": "run status (0 finished)"})
    data["n_impacts"] = (
        ("rotary_speed",),
        np.array(n_imp, dtype=np.int64),
        {"units": "1", "long_name": "located impacts"},
    )
    data["max_radial_deflection"] = (
        ("rotary_speed",),
        np.array(rmax),
        {"units": "m", "long_name": "largest radial deflection"},
    )
    out = xr.Dataset(
        data, coords={"rotary_speed": ("rotary_speed", speeds, {"units": "rad/s", "long_name": "rotary speed Omega"})}
    )
    out.attrs.update(
        title="drillvib bifurcation diagram",
        per_revolution=int(per_revolution),
        duration_s=dur,
        discard_s=disc,
        model_kind=config.model.kind,
        clearance=float(config.contact.clearance),
        config_toml=dumps(config),
    )
    return out


# ---------------------------------------------------------------- Lyapunov exponent


@dataclass(frozen=True)
class LyapunovEstimate:
    """Result of :func:`largest_lyapunov` (plain data).

    ``exponent`` and ``stderr`` are in 1/(time unit of the flow) (1/s for
    drillvib); ``local_rates[k] = ln(d_k / d0) / interval`` for every interval,
    transient included, ending at ``times[k]``.
    """

    exponent: float
    stderr: float
    local_rates: np.ndarray
    times: np.ndarray
    interval: float
    perturbation: float
    n_transient: int
    n_blocks: int
    settings: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """Scalars only (for JSON and reports)."""
        return {
            "exponent": self.exponent,
            "stderr": self.stderr,
            "interval": self.interval,
            "perturbation": self.perturbation,
            "n_intervals": int(self.local_rates.size),
            "n_transient": self.n_transient,
            "n_blocks": self.n_blocks,
            **self.settings,
        }


def batch_means(values: np.ndarray, n_blocks: int) -> tuple[float, float]:
    """Mean and its standard error from ``n_blocks`` contiguous block means.

    Consecutive local growth rates are correlated; the means of blocks much
    longer than the correlation time are nearly independent, so
    ``std(block means, ddof=1) / sqrt(n_blocks)`` estimates the standard error
    where the naive ``std / sqrt(n)`` would understate it.
    """
    v = np.asarray(values, dtype=float)
    b = int(min(n_blocks, v.size))
    if b < 2:
        return float(np.mean(v)) if v.size else float("nan"), float("nan")
    blocks = np.array([blk.mean() for blk in np.array_split(v, b)])
    return float(np.mean(v)), float(np.std(blocks, ddof=1) / np.sqrt(b))


def largest_lyapunov(
    advance: Callable[[np.ndarray, float, float], np.ndarray],
    y0: np.ndarray,
    *,
    interval: float,
    n_intervals: int,
    t0: float = 0.0,
    perturbation: float = 1e-8,
    scale: np.ndarray | None = None,
    transient_intervals: int = 0,
    n_blocks: int = 10,
    direction: np.ndarray | None = None,
    seed: int = 0,
) -> LyapunovEstimate:
    """Largest Lyapunov exponent by Benettin's method.

    A reference trajectory and a neighbour at scaled distance ``d0`` are both
    advanced by ``interval``; the scaled distance ``d_k = |(y_b - y_a) / s|``
    gives the local rate ``ln(d_k / d0) / interval``, and the neighbour is put
    back at distance ``d0`` along the new separation (renormalisation).  The
    first ``transient_intervals`` rates (the reference settling on its
    attractor and the separation turning into the most unstable direction) are
    dropped; the exponent is the mean of the rest,

    .. math:: \\lambda_1 \\approx \\frac{1}{K\\tau}\\sum_{k} \\ln\\frac{d_k}{d_0},

    with the standard error of :func:`batch_means` over ``n_blocks`` blocks.

    Parameters
    ----------
    advance : flow map, ``advance(y, t, dt)`` returns the state at ``t + dt``.
    y0 : initial state of the reference trajectory.
    interval : renormalisation interval tau [time unit of the flow].
    n_intervals : number of intervals, transient included.
    t0 : initial time.
    perturbation : d0, the separation in scaled units (must stay in the linear
        regime over one interval, ``d0 exp(lambda tau) << 1``, and far above the
        integration error of ``advance``).
    scale : per-component scale s of the state (default 1): the distance is
        measured on ``y / s`` so that components of different units count alike.
    transient_intervals : leading intervals left out of the estimate.
    n_blocks : blocks of the standard error.
    direction : initial separation direction (scaled units); default a random
        unit vector (``seed``).

    Returns
    -------
    LyapunovEstimate
    """
    y = np.array(y0, dtype=float)
    s = np.ones_like(y) if scale is None else np.asarray(scale, dtype=float)
    if s.shape != y.shape or np.any(s <= 0):
        raise ValueError("scale must be positive, one entry per state component")
    if n_intervals <= transient_intervals:
        raise ValueError("n_intervals must exceed transient_intervals")
    if not (interval > 0 and perturbation > 0):
        raise ValueError("interval and perturbation must be > 0")
    u = np.random.default_rng(seed).standard_normal(y.size) if direction is None else np.array(direction, dtype=float)
    u /= np.linalg.norm(u)
    yb = y + perturbation * s * u
    rates = np.empty(n_intervals)
    times = t0 + interval * np.arange(1, n_intervals + 1)
    for k in range(n_intervals):
        t = t0 + k * interval
        ya = advance(y, t, interval)
        yb = advance(yb, t, interval)
        sep = (yb - ya) / s
        d = float(np.linalg.norm(sep))
        if not (np.isfinite(d) and d > 0):
            raise FloatingPointError(f"separation {d} after interval {k}: lost the neighbour trajectory")
        if perturbation < 1e-12 * float(np.linalg.norm(ya / s)):
            raise FloatingPointError(
                f"interval {k}: the separation {perturbation:g} is below the floating-point resolution "
                "of the scaled state; increase perturbation or scale"
            )
        rates[k] = math.log(d / perturbation) / interval
        y = ya
        yb = ya + (perturbation / d) * sep * s
    lam, se = batch_means(rates[transient_intervals:], n_blocks)
    return LyapunovEstimate(
        exponent=lam,
        stderr=se,
        local_rates=rates,
        times=times,
        interval=float(interval),
        perturbation=float(perturbation),
        n_transient=int(transient_intervals),
        n_blocks=int(min(n_blocks, n_intervals - transient_intervals)),
    )


def state_scale(model) -> np.ndarray:
    """Scale of each state component for distances in the drillvib state [SI].

    Lengths (axial and lateral modal coordinates, metres) by the clearance
    ``Dc``, angles by 1 rad, and each velocity by its coordinate's scale times
    the rotary speed ``Omega`` (1 rad/s if ``Omega = 0``).
    """
    lay = model.layout
    sq = np.full(lay.nq, float(model.config.contact.clearance))
    if lay.coupled:
        sq[lay.table] = sq[lay.bha] = 1.0
    om = float(model.config.operation.rotary_speed) or 1.0
    return np.concatenate([sq, sq * om])


def model_flow(model, *, method: str = "DOP853", rtol: float = 1e-10, atol: float = 1e-12):
    """Flow map ``advance(y, t0, dt)`` of a drillvib model by the compiled integrator.

    :func:`drillvib.ivp_compiled.integrate` always starts at t = 0.  The vector
    field has the period ``T = 2 pi / Omega`` (module docstring), so for
    ``t0 = k T`` the state is moved back by k revolutions (``phi_T``,
    ``lambda`` minus ``2 pi k``), integrated from 0 to ``dt`` and moved forward
    again.  ``t0`` must be a whole number of revolutions (ValueError
    otherwise); the time-decay bit-torque law is not periodic and is refused.
    Default tolerances are tight (DOP853, rtol 1e-10, atol 1e-12 in SI) so that
    the integration error stays far below the separations of
    :func:`model_lyapunov`.
    """
    from drillvib.integrate import compiled as ivp_compiled

    cfg, lay = model.config, model.layout
    if lay.coupled and cfg.bit.law != "velocity-weakening":
        raise ValueError(f"bit.law = {cfg.bit.law!r}: the vector field is not periodic in time; no flow map from t = 0")
    period = forcing_period(float(cfg.operation.rotary_speed))

    def advance(y: np.ndarray, t0: float, dt: float) -> np.ndarray:
        k = round(t0 / period)
        if abs(t0 - k * period) > 1e-9 * max(period, abs(t0)):
            raise ValueError(f"t0 = {t0} s: not a whole number of revolutions of {period} s")
        ys = np.array(y, dtype=float)
        if lay.coupled:
            ys[[lay.table, lay.bha]] -= 2 * np.pi * k
        integ = ivp_compiled.integrate(model, ys, dt, 1.0 / dt, method=method, rtol=rtol, atol=atol)
        if integ.status != 0:
            raise RuntimeError(f"integration from t0 = {t0} s: {integ.message}")
        out = np.array(integ.y_reached, dtype=float)
        if lay.coupled:
            out[[lay.table, lay.bha]] += 2 * np.pi * k
        return out

    return advance


def model_lyapunov(
    config,
    *,
    y0: np.ndarray | None = None,
    duration: float | None = None,
    transient: float = 0.0,
    interval_revolutions: int = 1,
    perturbation: float = 1e-7,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    n_blocks: int = 10,
    seed: int = 0,
) -> LyapunovEstimate:
    """Largest Lyapunov exponent of a drillvib run [1/s].

    The run of ``config`` from ``y0`` (default its initial state) over
    ``duration`` [s] (default ``config.solver.duration``, rounded down to whole
    renormalisation intervals) is the reference trajectory.  Settings:
    renormalisation every ``interval_revolutions`` motor revolutions
    (``tau = 2 pi k / Omega``), separation ``perturbation`` in the scaled state
    of :func:`state_scale` (1e-7: 5 nm of lateral deflection, 0.1 urad of
    angle), rates before ``transient`` [s] dropped, the flow of
    :func:`model_flow` with ``method``, ``rtol``, ``atol``.
    """
    from drillvib.model.initial import initial_state
    from drillvib.model.assembly import assemble

    model = assemble(config)
    y = initial_state(model) if y0 is None else np.asarray(y0, dtype=float)
    tau = interval_revolutions * forcing_period(float(config.operation.rotary_speed))
    dur = float(config.solver.duration if duration is None else duration)
    n = int(math.floor(dur / tau + 1e-9))
    n_tr = int(math.ceil(transient / tau - 1e-9))
    est = largest_lyapunov(
        model_flow(model, method=method, rtol=rtol, atol=atol),
        y,
        interval=tau,
        n_intervals=n,
        perturbation=perturbation,
        scale=state_scale(model),
        transient_intervals=n_tr,
        n_blocks=n_blocks,
        seed=seed,
    )
    settings = {
        "model_kind": config.model.kind,
        "rotary_speed_rad_s": float(config.operation.rotary_speed),
        "duration_s": n * tau,
        "transient_s": n_tr * tau,
        "interval_revolutions": int(interval_revolutions),
        "method": method,
        "rtol": rtol,
        "atol": atol,
        "scale": "lengths / clearance, angles / 1 rad, velocities / (scale * Omega)",
    }
    return dataclasses.replace(est, settings=settings)
