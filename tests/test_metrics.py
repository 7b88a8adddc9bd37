"""Response metrics on synthetic datasets with known answers (tier 1-2), and on a short real run."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from drillvib.analysis import metrics as M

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

    ``whirl_speed`` is computed from the orbit as results.py does,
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


T_GRID = np.linspace(0.0, 10.0, 10_001)  # dt = 1 ms


# ---------------------------------------------------------------- whirl


@pytest.mark.parametrize(
    "w,spin,forward",
    [(3.0, 5.0, 1.0), (-3.0, 5.0, 0.0), (-3.0, -5.0, 1.0), (3.0, -5.0, 0.0)],
)
def test_circular_orbit_whirl_direction_and_speed(w, spin, forward):
    ds = synthetic_run(T_GRID, **circular_orbit(T_GRID, 0.02, w), bit_speed=spin)
    m = M.response_metrics(ds)
    # exact: every sample has the same sign of whirl_speed * bit_speed
    assert m["forward_whirl_fraction"] == forward
    assert m["backward_whirl_fraction"] == 1.0 - forward
    # whirl speed of a circle is w to rounding (1e-12: a few ulps of (x yd - y xd) / r^2)
    assert m["whirl_speed_mean_rad_s"] == pytest.approx(w, abs=1e-12)
    assert m["whirl_speed_std_rad_s"] < 1e-12
    assert m["whirl_direction_switches"] == 0.0
    # r = 0.02 m exactly up to rounding of hypot
    assert m["max_radial_deflection_m"] == pytest.approx(0.02, rel=1e-14)
    assert m["max_deflection_clearance_ratio"] == pytest.approx(0.4, rel=1e-14)


def _reversing_orbit(t, w, t_back):
    """Circular orbit, whirl speed +w but -w on the intervals t_back (list of (a, b))."""
    sgn = np.ones_like(t)
    for a, b in t_back:
        sgn[(t >= a) & (t < b)] = -1.0
    phase = np.concatenate([[0.0], np.cumsum(0.5 * (sgn[1:] + sgn[:-1]) * np.diff(t))]) * w
    a = 0.02
    return dict(
        x=a * np.cos(phase), y=a * np.sin(phase), xd=-a * w * sgn * np.sin(phase), yd=a * w * sgn * np.cos(phase)
    )


def test_direction_switches_with_a_minimum_dwell():
    # backward for 2 s in the middle of 10 s: two real switches
    ds = synthetic_run(T_GRID, **_reversing_orbit(T_GRID, 4.0, [(4.0, 6.0)]))
    m = M.response_metrics(ds)
    assert m["whirl_direction_switches"] == 2.0
    assert m["whirl_direction_switch_rate_per_s"] == pytest.approx(0.2)
    # 2000 of 10001 equally weighted samples are backward (t in [4, 6)): np.gradient
    # gives the end samples dt as well, so the weights are uniform
    assert m["backward_whirl_fraction"] == pytest.approx(2000 / 10001, rel=1e-12)
    # add 3-sample blips (3 ms < min_dwell 50 ms) every 0.5 s: noise, not switches
    blips = [(s, s + 0.003) for s in np.arange(0.25, 10.0, 0.5) if not 3.9 < s < 6.1]
    noisy = synthetic_run(T_GRID, **_reversing_orbit(T_GRID, 4.0, [(4.0, 6.0), *blips]))
    assert M.response_metrics(noisy)["whirl_direction_switches"] == 2.0
    # without the dwell every blip counts twice: the test can fail if the dwell is ignored
    assert M.response_metrics(noisy, min_dwell=0.0)["whirl_direction_switches"] == 2.0 + 2 * len(blips)


def test_direction_runs_ignore_undefined_samples():
    d = np.array([1, 1, 0, 1, -1, -1, 0, -1, 1])
    sign, dur = M.direction_runs(d, np.ones(d.size))
    assert sign.tolist() == [1, -1, 1] and dur.tolist() == [3, 3, 1]
    assert M.direction_switches(d, np.ones(d.size), min_dwell=2) == 1  # the last run (1 sample) is dropped


# ---------------------------------------------------------------- impacts


IMPACTS = {
    "start": np.array([1.0, 2.0, 3.5, 6.0, 8.0]),
    "end": np.array([1.01, 2.02, 3.53, 6.04, 8.05]),
    "peak_force": np.array([100e3, 300e3, 200e3, 500e3, 400e3]),
}


def test_impact_train_known_statistics():
    ds = synthetic_run(T_GRID, impacts=IMPACTS)
    m = M.response_metrics(ds)
    assert m["impact_count"] == 5.0
    assert m["impact_rate_per_s"] == pytest.approx(0.5)
    assert m["impact_peak_force_max_n"] == 500e3
    assert m["impact_peak_force_mean_n"] == pytest.approx(300e3)
    assert m["impact_peak_force_median_n"] == 300e3
    # numpy's linear-interpolation percentile of [100..500] kN: 90th = 460 kN
    assert m["impact_peak_force_p90_n"] == pytest.approx(460e3)
    # durations 10, 20, 30, 40, 50 ms (to rounding of the float sums, 1e-12)
    assert m["impact_duration_mean_s"] == pytest.approx(0.03, abs=1e-12)
    assert m["impact_duration_min_s"] == pytest.approx(0.01, abs=1e-12)
    assert m["impact_duration_max_s"] == pytest.approx(0.05, abs=1e-12)
    assert m["contact_time_fraction"] == pytest.approx(0.15 / 10.0, abs=1e-12)
    counts, edges = M.impact_force_histogram(ds, bins=5)
    # edges 0, 100, ..., 500 kN; numpy bins are half-open but for the last: 500 kN joins 400 kN
    assert edges[-1] == 500e3 and counts.tolist() == [0, 1, 1, 1, 2]


def test_impacts_window_overlap_and_open_contact():
    imp = {
        # two stations in contact together on [2.00, 2.02] and [2.01, 2.03]; one contact open at the end
        "start": np.array([1.0, 2.0, 2.01, 9.99]),
        "end": np.array([1.01, 2.02, 2.03, np.nan]),
        "peak_force": np.array([1e5, 2e5, 3e5, np.nan]),
        "station": np.array([0, 0, 1, 0]),
    }
    ds = synthetic_run(T_GRID, impacts=imp)
    m = M.response_metrics(ds)
    assert m["impact_count"] == 4.0
    # union: 0.01 + 0.03 (overlap counted once) + 0.01 (open contact runs to the end)
    assert m["contact_time_fraction"] == pytest.approx(0.05 / 10.0, abs=1e-12)
    assert m["impact_duration_max_s"] == pytest.approx(0.02, abs=1e-12)  # the open one is left out
    assert m["impact_peak_force_max_n"] == 3e5
    w = M.response_metrics(ds, discard=1.5)  # the entry at 1.0 s is before the window
    assert w["impact_count"] == 3.0
    assert w["impact_rate_per_s"] == pytest.approx(3 / 8.5)


def test_no_impacts_gives_zero_counts_and_nan_statistics():
    m = M.response_metrics(synthetic_run(T_GRID))
    assert m["impact_count"] == 0.0 and m["contact_time_fraction"] == 0.0 and m["impact_peak_force_max_n"] == 0.0
    assert math.isnan(m["impact_duration_mean_s"]) and math.isnan(m["impact_peak_force_median_n"])


# ---------------------------------------------------------------- stick-slip and WOB


def test_known_stick_slip_signal():
    # period 2 s: stuck (0 rad/s) for 0.8 s, then a half sine of peak W over 1.2 s
    P, ts, W = 2.0, 0.8, 20.0
    tau = np.mod(T_GRID, P)
    bs = np.where(tau < ts, 0.0, W * np.sin(np.pi * (tau - ts) / (P - ts)))
    m = M.response_metrics(synthetic_run(T_GRID, bit_speed=bs), stick_threshold=0.1)
    mean = W * (2 / np.pi) * (P - ts) / P
    # sampled mean of the half sine: trapezoid-like error O(dt) = 1e-3 relative
    assert m["bit_speed_mean_rad_s"] == pytest.approx(mean, rel=2e-3)
    assert m["stick_slip_severity"] == pytest.approx(W / mean, rel=2e-3)
    # stuck 0.8 s per cycle plus the two ends of the half sine below 0.1 rad/s
    stuck = ts + 2 * (P - ts) / np.pi * np.arcsin(0.1 / W)
    # quantisation: at most 2 samples (2 ms) per 2 s cycle misclassified -> 1e-3
    assert m["stick_time_fraction"] == pytest.approx(stuck / P, abs=1e-3)
    assert M.response_metrics(synthetic_run(T_GRID, bit_speed=bs), stick_threshold=0.0)["stick_time_fraction"] == 0.0


def test_wob_loss_fraction_of_a_fluctuating_load():
    # W = W0 + Wf sin(wt) with Wf = 2 W0: W <= 0 for a fraction 1/2 - arcsin(1/2)/pi = 1/3
    wob = 5e4 + 1e5 * np.sin(2 * np.pi * T_GRID)
    m = M.response_metrics(synthetic_run(T_GRID, weight_on_bit=wob))
    # two crossings per 1 s period, each misplaced by at most one 1 ms sample
    assert m["wob_loss_fraction"] == pytest.approx(1 / 3, abs=2e-3)
    assert m["weight_on_bit_min_n"] == pytest.approx(-5e4, rel=1e-6)
    assert M.response_metrics(synthetic_run(T_GRID))["wob_loss_fraction"] == 0.0


# ---------------------------------------------------------------- containers and the real model


def test_registry_dataset_and_summary_agree():
    ds = synthetic_run(T_GRID, **circular_orbit(T_GRID, 0.03, -2.0), impacts=IMPACTS)
    m = M.response_metrics(ds)
    assert list(m) == list(M.METRICS)  # every key documented, in order
    assert all(isinstance(v, float) for v in m.values())
    out = M.metrics_dataset(ds, force_bins=5)
    for k, v in m.items():
        assert out[k].attrs["units"] == M.METRICS[k][0]
        assert (math.isnan(v) and math.isnan(float(out[k]))) or float(out[k]) == v
    assert int(out["impact_force_count"].sum()) == 5
    s = M.summary(ds)  # the CLI run table: its keys stay
    for k in (
        "impacts",
        "peak_contact_force_n",
        "max_radial_deflection_m",
        "forward_whirl_fraction",
        "stick_slip_severity",
    ):
        assert k in s
    assert s["impacts"] == m["impact_count"] and s["peak_contact_force_n"] == m["impact_peak_force_max_n"]
    assert s["backward_whirl_fraction"] == m["backward_whirl_fraction"] == 1.0


def test_bad_arguments():
    ds = synthetic_run(T_GRID)
    with pytest.raises(ValueError, match="discard"):
        M.response_metrics(ds, discard=20.0)
    with pytest.raises(ValueError):
        M.response_metrics(ds, stick_threshold=-1.0)


def test_metrics_of_a_short_real_run():
    from _support import cfg
    from drillvib.simulate import simulate

    ds = simulate(cfg(**{"solver.duration": 2.0}))
    m = M.response_metrics(ds)
    s = M.summary(ds)
    # same samples, same definitions: equal to the last bit
    assert m["max_radial_deflection_m"] == s["max_radial_deflection_m"]
    assert m["stick_slip_severity"] == pytest.approx(s["stick_slip_severity"], rel=1e-12)
    assert m["window_duration_s"] == pytest.approx(2.0)
    assert 0.0 <= m["forward_whirl_fraction"] <= 1.0
    assert m["wob_loss_fraction"] == 0.0  # |Pf| < |P0| in the preset: W = -P(t) >= 50 kN


def test_case_metrics_joins_summary_and_response_metrics():
    # the per-case record of a sweep: every key of both, response_metrics winning on overlaps
    from drillvib.analysis.metrics import case_metrics, response_metrics, summary
    from drillvib.config.toml import override, preset
    from drillvib.simulate import simulate

    ds = simulate(override(preset("paper"), {"solver.duration": 2.0}))
    a, r, s = case_metrics(ds), response_metrics(ds), summary(ds)
    assert set(a) == set(r) | set(s)
    for k, v in r.items():
        assert a[k] == v or (v != v and a[k] != a[k])  # equal, or both NaN
