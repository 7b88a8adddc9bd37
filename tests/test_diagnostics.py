"""Nonlinear diagnostics: spectra, Poincare sections, bifurcation diagrams, Lyapunov exponents.

Textbook systems with known answers (damped linear oscillator, Duffing's chaotic
oscillator, pure tones, periodic orbits) test the algorithms; short runs of the
model test the drillvib adapters.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from _support import circular_orbit, synthetic_run
from drillvib.analysis import lyapunov, poincare, spectra
from drillvib.config.toml import override, preset
from drillvib.sweep import bifurcation_diagram

# ---------------------------------------------------------------- Lyapunov: textbook systems


@pytest.mark.parametrize("zeta", [0.05, -0.05])
def test_lyapunov_of_a_linear_oscillator_is_minus_zeta_omega(zeta):
    # x'' + 2 zeta w x' + w^2 x = 0: both exponents are -zeta w (complex pair);
    # the exact flow map expm(A dt) leaves no integration error
    w = 2.0
    A = np.array([[0.0, 1.0], [-(w**2), -2 * zeta * w]])

    def advance(y, t0, dt):
        return scipy.linalg.expm(A * dt) @ y

    tau, n = 1.3, 200
    # the reference sits at the fixed point 0: for a linear flow the separation does not
    # depend on it, and a growing reference (zeta < 0) would swamp d0 in rounding
    est = lyapunov.largest_lyapunov(advance, np.zeros(2), interval=tau, n_intervals=n, perturbation=1e-6)
    # for a linear flow the renormalised sum telescopes: sum ln(d_k/d0) = ln |e^{A n tau} u| / |u|,
    # which lies within ln cond(V) of -zeta w n tau (V: eigenvectors of A); hence the bound
    V = np.linalg.eig(A)[1]
    bound = np.log(np.linalg.cond(V)) / (n * tau)
    assert abs(est.exponent - (-zeta * w)) <= bound
    assert np.sign(est.exponent) == -np.sign(zeta)  # the test can fail: the sign follows the damping


def _duffing_advance(delta=0.3, gamma=0.5, omega=1.2):
    def f(t, y):
        return [y[1], -delta * y[1] + y[0] - y[0] ** 3 + gamma * np.cos(omega * t)]

    def advance(y, t0, dt):
        return solve_ivp(f, (t0, t0 + dt), y, method="DOP853", rtol=1e-9, atol=1e-11).y[:, -1]

    return advance


def test_lyapunov_of_the_chaotic_duffing_oscillator_is_positive():
    # x'' + 0.3 x' - x + x^3 = 0.5 cos 1.2 t: a strange attractor.  A long run of this
    # code (4000 forcing periods) gives 0.106 +- 0.004 per unit time, within the
    # literature's 0.1-0.2.  Over 180 periods the spread between initial conditions is
    # 0.02 (12 starts), so 0.05 .. 0.25 is more than 2.5 spreads either side.
    omega = 1.2
    est = lyapunov.largest_lyapunov(
        _duffing_advance(omega=omega),
        np.array([1.0, 0.0]),
        interval=2 * np.pi / omega,
        n_intervals=200,
        transient_intervals=20,
        perturbation=1e-8,
    )
    assert 0.05 < est.exponent < 0.25
    assert est.exponent > 3 * est.stderr  # clearly positive by its own error bar
    assert est.n_transient == 20 and est.local_rates.size == 200


def test_lyapunov_of_the_periodic_duffing_regime_is_negative():
    # gamma = 0.20: a period-1 orbit in the right well (the start of the
    # period-doubling route), so the largest exponent is negative
    omega = 1.2
    est = lyapunov.largest_lyapunov(
        _duffing_advance(gamma=0.2, omega=omega),
        np.array([1.0, 0.0]),
        interval=2 * np.pi / omega,
        n_intervals=60,
        transient_intervals=20,
    )
    assert est.exponent + 3 * est.stderr < 0


def test_batch_means_and_input_checks():
    m, se = lyapunov.batch_means(np.full(40, 0.3), 10)
    assert m == pytest.approx(0.3, abs=1e-15) and se == pytest.approx(0.0, abs=1e-15)  # rounding of the sums only
    # blocks of [0, 1] pairs: block means 0.5 exactly, so the error is 0 although the values vary
    m, se = lyapunov.batch_means(np.tile([0.0, 1.0], 10), 10)
    assert m == 0.5 and se == 0.0
    # blocks with means 0 and 1 alternating: std of the means 0.5 (ddof=1 on 10 values: 0.527)
    m, se = lyapunov.batch_means(np.repeat(np.tile([0.0, 1.0], 5), 4), 10)
    assert se == pytest.approx(np.std(np.tile([0.0, 1.0], 5), ddof=1) / np.sqrt(10))
    with pytest.raises(ValueError):
        lyapunov.largest_lyapunov(lambda y, t, dt: y, np.zeros(2), interval=1.0, n_intervals=5, transient_intervals=5)
    with pytest.raises(FloatingPointError):  # a flow that merges trajectories loses the neighbour
        lyapunov.largest_lyapunov(lambda y, t, dt: np.zeros(2), np.zeros(2), interval=1.0, n_intervals=5)
    with pytest.raises(FloatingPointError, match="resolution"):  # d0 drowned in the rounding of a growing state
        lyapunov.largest_lyapunov(lambda y, t, dt: 1e8 * y, np.ones(2), interval=1.0, n_intervals=5, perturbation=1e-6)


# ---------------------------------------------------------------- Lyapunov: the model


def test_model_flow_in_segments_equals_one_integration():
    # the period shift (phi_T, lambda - 2 pi k) must reproduce the continuous run
    from drillvib.integrate import compiled as ivp_compiled
    from drillvib.model.assembly import assemble
    from drillvib.model.initial import initial_state

    model = assemble(preset("paper"))
    y0 = initial_state(model)
    T = poincare.forcing_period(model.config.operation.rotary_speed)
    adv = lyapunov.model_flow(model)
    y = y0
    for k in range(3):
        y = adv(y, k * T, T)
    ref = ivp_compiled.integrate(model, y0, 3 * T, 1.0, method="DOP853", rtol=1e-10, atol=1e-12).y_reached
    # both DOP853 at rtol 1e-10 with different step sequences: each has a global error
    # of order 100 rtol in scaled units over 3 s (measured 6e-12); a wrong shift gives O(1)
    assert np.max(np.abs((y - ref) / lyapunov.state_scale(model))) < 1e-8
    with pytest.raises(ValueError, match="revolutions"):
        adv(y0, 0.5 * T, T)


def _damped_axial_lateral(**extra):
    # axial-lateral model without the WOB fluctuation and with 30 % lateral damping:
    # the unbalance response is a periodic orbit reached after a short transient
    # (decay zeta w_n = 1.7 /s)
    return override(
        preset("paper"), {"model.kind": "axial-lateral", "wob.fluctuation": 0.0, "damping.lateral_ratio": 0.3, **extra}
    )


def test_model_lyapunov_is_negative_on_a_stable_periodic_orbit():
    est = lyapunov.model_lyapunov(
        _damped_axial_lateral(**{"operation.rotary_speed": 3.0}), duration=12.0, transient=4.0
    )
    assert est.exponent < 0 and est.exponent + 2 * est.stderr < 0
    # 12 s hold 5.7 revolutions of 2.09 s: the run is cut to 5 whole ones
    assert est.settings["duration_s"] == pytest.approx(5 * 2 * np.pi / 3.0, rel=1e-12)


# ---------------------------------------------------------------- spectra


def test_psd_peak_at_a_known_frequency():
    t = np.arange(0.0, 40.0, 1 / 200)
    f0, a = 1.7, 0.01
    ds = synthetic_run(t, **circular_orbit(t, 0.02, 3.0), bit_speed=5.0 + 2.0 * np.sin(2 * np.pi * 0.4 * t))
    ds["radial_deflection"] = ("time", 0.02 + a * np.sin(2 * np.pi * f0 * t), {"units": "m"})
    p = spectra.power_spectrum(ds, "radial_deflection")
    df = float(p["frequency"][1] - p["frequency"][0])
    assert abs(spectra.dominant_frequency(p) - f0) <= df / 2  # the peak is the bin nearest f0
    # Parseval: the PSD integrates to the variance a^2/2; the Hann window's leakage and
    # the segment edges (68 cycles per segment) leave it within 2 %
    assert float(p.sum()) * df == pytest.approx(a**2 / 2, rel=0.02)
    assert p.attrs["units"] == "(m)^2/Hz"
    pb = spectra.power_spectrum(ds, "bit_speed", discard=10.0)
    assert abs(spectra.dominant_frequency(pb) - 0.4) <= float(pb["frequency"][1]) / 2
    s = spectra.spectrogram(ds, "radial_deflection")
    peak = s["frequency"].values[np.argmax(s.values, axis=0)]
    assert np.all(np.abs(peak - f0) <= float(s["frequency"][1]) / 2)  # every slice peaks at f0
    with pytest.raises(ValueError):
        spectra.power_spectrum(ds, "no_such_variable")


# ---------------------------------------------------------------- Poincare sections


def test_poincare_points_of_a_periodic_orbit_collapse():
    om = 5.0  # rotary speed; the orbit whirls at 2 Omega (period T/2, so also T-periodic)
    t = np.arange(0.0, 30.0, 1 / 200)  # 200 Hz: section times fall between samples
    ds = synthetic_run(t, **circular_orbit(t, 0.02, 2 * om), rotary_speed=om)
    sec = poincare.poincare_section(ds, discard=1.0)
    assert sec.attrs["section_method"] == "cubic interpolation"
    T = 2 * np.pi / om
    assert sec.sizes["section"] == np.floor(t[-1] / T) - np.ceil(1.0 / T) + 1  # t_k = k T inside [1 s, t_end]
    # cubic-spline error (5/384) (w dt)^4 a with w dt = 0.05: 8e-9 m; bound 1e-8 m
    assert poincare.section_spread(sec) < 1e-8
    # a quasi-periodic orbit (whirl at sqrt(2) Omega) does not collapse: the test can fail
    q = synthetic_run(t, **circular_orbit(t, 0.02, np.sqrt(2) * om), rotary_speed=om)
    assert poincare.section_spread(poincare.poincare_section(q, discard=1.0)) > 0.01


def test_poincare_section_takes_samples_when_they_fall_on_the_section():
    om = 5.0
    T = 2 * np.pi / om
    t = np.arange(0, 12 * 64 + 1) * (T / 64)  # 64 samples per period
    ds = synthetic_run(t, **circular_orbit(t, 0.02, 3.3), rotary_speed=om)
    sec = poincare.poincare_section(ds)
    assert sec.attrs["section_method"] == "samples"
    np.testing.assert_array_equal(sec["x"].values, ds["x"].values[::64])


def test_bifurcation_diagram_is_a_sweep_that_resumes_and_equals_the_direct_runs(tmp_path):
    import math

    import xarray as xr

    from drillvib.simulate import simulate

    cfg = _damped_axial_lateral()
    ended: list[tuple[int, float]] = []
    kw = {"duration": 4.0, "discard": 1.0, "folder": tmp_path / "bd", "progress": lambda i, om: ended.append((i, om))}
    bd = bifurcation_diagram(cfg, [3.0, 4.0], **kw)
    assert sorted(ended) == [(0, 3.0), (1, 4.0)]
    again = bifurcation_diagram(cfg, [3.0, 4.0], **kw)
    assert len(ended) == 2  # resumed: both runs were in the folder, none ran again
    xr.testing.assert_identical(again, bd)
    # a row is the section of the run with that speed and the sample rate locked to the period,
    # exactly (same config, deterministic integrator: equal to the bit)
    period = poincare.forcing_period(4.0)
    rate = math.ceil(cfg.solver.sample_rate * period) / period
    ds = simulate(override(cfg, {"operation.rotary_speed": 4.0, "solver.duration": 4.0, "solver.sample_rate": rate}))
    sec = poincare.poincare_section(ds, discard=1.0, variables=["x", "bit_speed"])
    assert sec.attrs["section_method"] == "samples"
    for v in ("x", "bit_speed"):
        np.testing.assert_array_equal(bd[v].values[1, : sec.sizes["section"]], sec[v].values)
    assert bd["status"].dtype == np.int32 and bd["n_impacts"].values[1] == ds.attrs["n_impacts"]


def test_bifurcation_diagram_of_a_periodic_regime_collapses_per_speed():
    bd = bifurcation_diagram(_damped_axial_lateral(), [3.0, 4.0], duration=20.0, discard=10.0)
    assert bd["x"].dims == ("rotary_speed", "section")
    assert bd["rotary_speed"].values.tolist() == [3.0, 4.0]
    assert (bd["status"].values == 0).all()
    for i in range(2):
        x, y = bd["x"].values[i], bd["y"].values[i]
        ok = np.isfinite(x)
        assert ok.sum() >= 5  # one point per revolution over the last 10 s
        # transient left at 10 s: e^{-1.7 * 10} of the 1 mm start, ~4e-11 m; the
        # bound 1e-8 m leaves room for the integrator's tolerance (atol 1e-9 SI)
        assert np.max(np.hypot(x[ok] - x[ok].mean(), y[ok] - y[ok].mean())) < 1e-8
    # the two speeds give different orbits (the unbalance response grows towards 5.7 rad/s)
    assert np.nanmean(bd["radial_deflection"].values[1]) > 1.5 * np.nanmean(bd["radial_deflection"].values[0])
    with pytest.raises(ValueError):
        poincare.forcing_period(0.0)
