"""Virtual sensors (drillvib.physics.accelerometer, drillvib.model.sensors, drillvib.results.sensors).

Analytic checks: a rigid rotation reads the centripetal -r Omega^2 and no
tangential part; a sensor at rest in an inclined hole reads gravity's
projections; the accelerations from the right-hand side agree with second
differences of the sampled positions to the difference formula's error; the
bending moment of a static deflection is the FE statics' moment to the
Hermite interpolation's error.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import xarray as xr

import drillvib as dv
from drillvib.config import ConfigError
from drillvib.model.beam_fe import mesh
from drillvib.model.bha_statics import static_state
from drillvib.model.lateral_basis import LateralBasis, bha_beam_model
from drillvib.model.sensors import Sensor, parse_sensor, sensor_series
from drillvib.physics import accelerometer as acc
from drillvib.physics import shapes
from drillvib.results.sensors import sensors, states_of

EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def paper_model():
    return dv.assemble(dv.preset("paper"))


def _rest_state(model, theta=0.0, spin=0.0):
    lay = model.layout
    Y = np.zeros((1, 2 * lay.nq))
    Y[0, lay.bha], Y[0, lay.nq + lay.bha] = theta, spin
    return Y


def test_physics_rigid_rotation_is_centripetal_only():
    r, om = 0.05, 12.0
    phi = np.linspace(0.0, 2 * math.pi, 37)
    ax, ay = acc.point_acceleration(0.0, 0.0, r, phi, om, 0.0)
    rad, tan = acc.rotating_frame(ax, ay, phi)
    # cos^2 + sin^2 = 1 to a few ulp: 4 eps relative
    np.testing.assert_allclose(rad, -r * om**2, rtol=4 * EPS, atol=0)
    np.testing.assert_allclose(tan, 0.0, atol=4 * EPS * r * om**2)
    # an angular acceleration is read on the tangential axis only: r theta_ddot (same round-off)
    ax, ay = acc.point_acceleration(0.0, 0.0, r, phi, 0.0, 3.0)
    rad, tan = acc.rotating_frame(ax, ay, phi)
    np.testing.assert_allclose(tan, r * 3.0, rtol=4 * EPS)
    np.testing.assert_allclose(rad, 0.0, atol=4 * EPS * r * 3.0)


def test_model_rigid_rotation_reads_minus_r_omega_squared(paper_model):
    """Centred collar (q = 0) turning at constant Omega: qddot = 0 is the rigid rotation's."""
    r, om = 0.06, 10.0
    sn = [Sensor(5.0, r, 0.0, "a"), Sensor(10.0, r, 1.0, "b")]
    Y = np.repeat(_rest_state(paper_model, spin=om), 5, axis=0)
    Y[:, paper_model.layout.bha] = om * np.arange(5) * 0.01
    t = np.arange(5) * 0.01
    _, per, _ = sensor_series(paper_model, t, Y, sn, qddot=np.zeros((5, paper_model.layout.nq)))
    np.testing.assert_allclose(per["sensor_acc_radial"], -r * om**2, rtol=4 * EPS)  # round-off of cos^2 + sin^2
    np.testing.assert_allclose(per["sensor_acc_tangential"], 0.0, atol=4 * EPS * r * om**2)
    np.testing.assert_allclose(per["sensor_acc_radial_g"], -r * om**2 / acc.STANDARD_GRAVITY, rtol=8 * EPS)
    # vertical hole: the axial axis reads -g (downhole positive) exactly
    np.testing.assert_array_equal(per["sensor_acc_axial"], -acc.STANDARD_GRAVITY)
    np.testing.assert_array_equal(per["sensor_rotation_speed"], om)


def test_sensor_at_rest_in_an_inclined_hole_reads_gravity():
    inc = math.radians(30.0)
    model = dv.assemble(dv.override(dv.preset("paper"), {"hole.inclination": "30 deg"}))
    theta, psi = 0.7, 0.4
    sn = [Sensor(8.0, 0.05, psi, "a"), Sensor(12.0, 0.0, 0.0, "axis")]
    Y = _rest_state(model, theta=theta)
    _, per, _ = sensor_series(model, np.zeros(1), Y, sn, qddot=np.zeros((1, model.layout.nq)))
    g = acc.STANDARD_GRAVITY
    # one product and one sum per component: 2 eps relative to g
    tol = dict(rtol=0, atol=2 * EPS * g)
    np.testing.assert_allclose(per["sensor_acc_axial"], -g * math.cos(inc), **tol)
    np.testing.assert_allclose(per["sensor_acc_x"], -g * math.sin(inc), **tol)
    np.testing.assert_allclose(per["sensor_acc_y"], 0.0, **tol)
    phi = np.array([theta + psi, theta])
    np.testing.assert_allclose(per["sensor_acc_radial"][0], -g * math.sin(inc) * np.cos(phi), **tol)
    np.testing.assert_allclose(per["sensor_acc_tangential"][0], g * math.sin(inc) * np.sin(phi), **tol)
    np.testing.assert_allclose(per["sensor_acc_lateral_g"], math.sin(inc), rtol=4 * EPS)


@pytest.mark.slow
def test_rhs_accelerations_match_second_differences_of_positions():
    """a from the rhs at the samples = (x[i+1] - 2 x[i] + x[i-1]) / h^2 to that formula's error.

    Tight solver tolerances (1e-9) keep the dense output's error below the
    truncation error.  Truncation error of the central second difference: h^2/12 x''''; x'''' is
    estimated from the samples' fourth difference (factor 2 for that
    estimate's own O(h^2) error and the neighbouring samples).  Floor: the
    dense output's position error, 4 (atol + rtol |x|) / h^2.  Samples within
    3 steps of a located stick transition or contact (a jump of the bit's
    angular acceleration) are left out: there x'''' does not exist.
    """
    cfg = dv.override(dv.preset("paper"), {"solver.duration": 3.0, "solver.rtol": 1e-9, "solver.atol": 1e-12})
    ds = dv.simulate(cfg)
    model = dv.assemble(cfg)
    t, Y = states_of(ds)
    h = t[1] - t[0]
    lay = model.layout
    s, r, psi = 10.0, 0.05, 0.3
    _, per, _ = sensor_series(model, t, Y, [Sensor(s, r, psi)])
    z = model.lateral_basis.values(np.array([s])).reshape(1, -1)
    X, Yp = acc.point_position(Y[:, lay.beta] @ z.T, Y[:, lay.gamma] @ z.T, r, Y[:, lay.bha][:, None] + psi)
    L = model.string_length
    phi = np.array([[shapes.axial_shape(L - s, i + 1, L) for i in range(lay.n_axial)]])
    U = Y[:, lay.alpha] @ phi.T
    g_ax, g_x = acc.gravity(0.0)
    jumps = np.concatenate(
        [ds["stick_start"].values, ds["stick_end"].values, ds["impact_start"].values, ds["impact_end"].values]
    )
    jumps = jumps[np.isfinite(jumps)]
    smooth = (
        np.all(np.abs(t[1:-1, None] - jumps[None, :]) > 3.5 * h, axis=1) if jumps.size else np.ones(t.size - 2, bool)
    )
    smooth[:2] = smooth[-2:] = False  # the fourth difference is centred from the third sample on
    assert smooth.sum() > 0.8 * smooth.size
    rtol, atol = ds.attrs["rtol"], ds.attrs["atol"]
    for pos, a in ((X, per["sensor_acc_x"] + g_x), (Yp, per["sensor_acc_y"]), (U, per["sensor_acc_axial"] + g_ax)):
        pos, a = pos[:, 0], a[:, 0]
        fd = (pos[2:] - 2 * pos[1:-1] + pos[:-2]) / h**2
        d4 = np.zeros_like(pos)
        d4[2:-2] = np.abs(pos[4:] - 4 * pos[3:-1] + 6 * pos[2:-2] - 4 * pos[1:-3] + pos[:-4]) / h**4
        trunc = h**2 / 12 * np.maximum.reduce([d4[:-2], d4[1:-1], d4[2:]])
        tol = 2 * trunc + 4 * (atol + rtol * np.max(np.abs(pos))) / h**2
        err = np.abs(fd - a[1:-1])
        assert np.all(err[smooth] <= tol[smooth]), float(np.max(err[smooth] / tol[smooth]))
        # and the check has teeth: the accelerations are not small next to the tolerance
        assert np.median(np.abs(a)) > 20 * np.median(tol[smooth])


@pytest.mark.slow
def test_bending_moment_of_a_static_deflection_is_the_fe_statics_moment():
    """EI u'' of the static FE deflection (Hermite-interpolated, element above a node) = bha_statics' nodal moment.

    The nodal moments of the statics are its element end forces; EI u''
    of the cubic Hermite interpolant at an element's end differs from them by
    (L^2 / 12) EI u'''' (the interpolation error of a quartic), with
    EI u'''' = q + T u'' + T' u' (beam-column with the lateral load q, the tension T
    and its gradient, the buoyed weight): the tolerance is that, x 1.2 for u''''
    varying over the element.
    """
    cfg = dv.override(dv.preset("land-12in"), {"hole.inclination": "30 deg"})
    model = dv.assemble(cfg)
    fem = bha_beam_model(cfg)
    st = static_state(fem)
    N = model.layout.n_lateral
    dofs = np.zeros((N, 2 * len(st.nodes)))
    dofs[0, 0::2], dofs[0, 1::2] = st.deflection, st.slope
    static_basis = LateralBasis("fe", fem.top, N, nodes=st.nodes, dofs=dofs)
    probe = dataclasses.replace(model, lateral_basis=static_basis)  # beta_1 = 1: the static deflection
    nodes = st.nodes[:-1]
    Y = np.zeros((1, 2 * model.layout.nq))
    Y[0, model.layout.beta.start] = 1.0
    _, per, _ = sensor_series(
        probe, np.zeros(1), Y, [Sensor(float(x)) for x in nodes], qddot=np.zeros((1, model.layout.nq))
    )
    m = mesh(fem)
    Le = np.diff(m.nodes)
    seg = m.element_segment
    w_b = np.array([sg.weight for sg in fem.segments])[seg]
    q = w_b * math.sin(fem.inclination)
    EI = np.array([sg.EI for sg in fem.segments])[seg]
    kappa = np.abs(st.moment).max() / EI.min()
    tol = (
        1.2
        * Le**2
        / 12
        * (q + np.abs(m.tension).max() * kappa + w_b * math.cos(fem.inclination) * np.abs(st.slope).max())
    )
    err = np.abs(per["sensor_bending_moment_x"][0] - st.moment[:-1])
    assert np.all(err <= tol), float(np.max(err / tol))
    assert np.abs(st.moment).max() > 100 * tol.max()  # the moments are not small next to the tolerance
    np.testing.assert_array_equal(per["sensor_bending_moment_y"], 0.0)


def test_parse_sensor_units_and_errors():
    sn = parse_sensor("45 ft,2 in")
    assert sn.distance_from_bit == pytest.approx(45 * 0.3048, rel=1e-15)  # ft is exact: 0.3048 m
    assert sn.radius == pytest.approx(2 * 0.0254, rel=1e-15)
    assert sn.name == "s1" and sn.angle == 0.0
    sn = parse_sensor("13.7, 0.05, 90 deg, mwd", 4)
    assert (sn.distance_from_bit, sn.radius, sn.name) == (13.7, 0.05, "mwd")
    assert sn.angle == pytest.approx(math.pi / 2, rel=1e-15)
    for bad in ("45 ft", "45 ft,2 kg", "x,1", "-1,0"):
        with pytest.raises(ConfigError):
            parse_sensor(bad)


def test_sensor_dataset_labels_and_checks():
    cfg = dv.override(dv.preset("paper"), {"solver.duration": 0.5})
    ds = dv.simulate(cfg)
    out = sensors(ds, [Sensor(5.0, 0.05, name="low"), Sensor(15.0, 0.05, name="high")])
    assert out["sensor_acc_radial_g"].dims == ("time", "sensor")
    assert list(out["sensor"].values) == ["low", "high"]
    assert out["sensor_distance"].attrs["units"] == "m"
    assert out["sensor_acc_lateral_g"].attrs["units"] == "g"
    assert out["downhole_weight_on_bit"].dims == ("time",)
    np.testing.assert_array_equal(out["downhole_weight_on_bit"].values, ds["weight_on_bit"].values)
    np.testing.assert_array_equal(out["sensor_rotation_speed"].sel(sensor="high").values, ds["bit_speed"].values)
    assert "sensor_acc_axial" not in ds  # the input is not changed
    again = sensors((dv.assemble(cfg), out), [Sensor(5.0, 0.05, name="one")])  # replaces the sensor logs
    assert list(again["sensor"].values) == ["one"]
    with pytest.raises(ValueError, match="outside the lateral model"):
        sensors(ds, [Sensor(25.0)])
    with pytest.raises(ValueError, match="outside its component"):
        sensors(ds, [Sensor(5.0, 1.0)])
    with pytest.raises(ValueError, match="unique"):
        sensors(ds, [Sensor(5.0, name="a"), Sensor(6.0, name="a")])


# ------------------------------------------------------------------ window statistics (analysis.tool_logs)


def _synthetic_log():
    """21 samples at 10 Hz over 2 s: two 1 s windows (samples 0-9 and 10-20, the last sample closes the last)."""
    t = np.arange(21) * 0.1
    lat = np.zeros(21)
    lat[[2, 4, 5, 7, 9, 10, 15]] = [12.0, 30.0, 11.0, 60.0, 15.0, 40.0, 26.0]
    axial = np.full(21, -1.0)  # at rest in a vertical hole: -1 g
    axial[3] = 19.0  # an axial acceleration of 20 g
    spin = np.concatenate([[1, 2, 3, 2, 1, 2, 3, 2, 1, 3], np.full(11, 5.0)])
    ws = np.concatenate([np.ones(10), np.full(6, -5.0), np.full(5, 5.0)])
    two = lambda a: np.stack([a, a], axis=1)  # noqa: E731  two identical sensors
    return xr.Dataset(
        {
            "bit_speed": ("time", spin),
            "whirl_speed": ("time", ws),
            "sensor_acc_lateral_g": (("time", "sensor"), two(lat)),
            "sensor_acc_radial_g": (("time", "sensor"), two(lat)),
            "sensor_acc_tangential_g": (("time", "sensor"), two(np.zeros(21))),
            "sensor_acc_axial_g": (("time", "sensor"), two(axial)),
            "sensor_rotation_speed": (("time", "sensor"), two(spin)),
            "sensor_whirl_speed": (("time", "sensor"), two(ws)),
        },
        coords={"time": t, "sensor": ["a", "b"]},
    )


def test_tool_log_hand_computation():
    from drillvib.analysis.tool_logs import tool_log

    log = tool_log(_synthetic_log(), 1.0, inclination=0.0)
    np.testing.assert_array_equal(log["time"].values, [1.0, 2.0])
    np.testing.assert_array_equal(log["window_start"].values, [0.0, 1.0])
    # shocks by level (10, 25, 50 g): window 0: 12 (1), 30-11 one run (2), 60 (3);
    # window 1: the run 15-40 across the boundary counts where its peak 40 is (2), 26 (2)
    np.testing.assert_array_equal(log["lateral_shocks"].sel(sensor="a").values, [[1, 1, 1], [0, 2, 0]])
    np.testing.assert_array_equal(log["lateral_severity"].sel(sensor="b").values, [3, 2])
    np.testing.assert_array_equal(log["axial_shocks"].sel(sensor="a").values, [[1, 0, 0], [0, 0, 0]])
    np.testing.assert_array_equal(log["axial_severity"].sel(sensor="a").values, [1, 0])
    # sums of a few exact binary fractions: 1 ulp
    np.testing.assert_allclose(log["lateral_peak_g"].sel(sensor="a").values, [60.0, 40.0], rtol=EPS)
    rms0 = math.sqrt((12**2 + 30**2 + 11**2 + 60**2 + 15**2) / 10)
    rms1 = math.sqrt((40**2 + 26**2) / 11)
    np.testing.assert_allclose(log["lateral_rms_g"].sel(sensor="a").values, [rms0, rms1], rtol=4 * EPS)
    np.testing.assert_allclose(log["axial_mean_g"].sel(sensor="a").values, [1.0, -1.0], rtol=4 * EPS)
    # stick-slip index of window 0: mean 2, max - min 2, std sqrt(0.6); window 1: constant 5
    for pre in ("bit_", "sensor_"):
        sel = {"sensor": "a"} if pre == "sensor_" else {}
        np.testing.assert_allclose(log[pre + "ssi_half_range"].sel(sel).values, [0.5, 0.0], rtol=4 * EPS)
        np.testing.assert_allclose(log[pre + "ssi_range"].sel(sel).values, [1.0, 0.0], rtol=4 * EPS)
        np.testing.assert_allclose(
            log[pre + "ssi_std"].sel(sel).values, [math.sqrt(0.6) / 2, 0.0], rtol=4 * EPS, atol=EPS
        )
        np.testing.assert_allclose(log[pre + "speed_min"].sel(sel).values, [1.0, 5.0], rtol=0)
        np.testing.assert_allclose(log[pre + "speed_max"].sel(sel).values, [3.0, 5.0], rtol=0)
    # whirl: window 0 all forward, index 1 / 2; window 1: 6 of 11 backward, index (-30 + 25) / 11 / 5
    np.testing.assert_allclose(log["whirl_forward_share"].values, [1.0, 5 / 11], rtol=4 * EPS)
    np.testing.assert_allclose(log["whirl_backward_share"].values, [0.0, 6 / 11], rtol=4 * EPS)
    np.testing.assert_allclose(log["sensor_whirl_index"].sel(sensor="b").values, [0.5, -1 / 11], rtol=8 * EPS)
    assert log["lateral_rms_g"].attrs["units"] == "g"


def test_tool_log_conventions_windows_and_thresholds():
    from drillvib.analysis.tool_logs import SSI_CONVENTIONS, stick_slip_index, tool_log, tool_logs, window_index

    assert set(SSI_CONVENTIONS) == {"half_range", "range", "std"}
    assert math.isnan(stick_slip_index(np.array([0.0, 0.0]), "range"))  # mean not positive
    with pytest.raises(ValueError, match="convention"):
        stick_slip_index(np.ones(3), "p2p")
    k, n = window_index(np.arange(21) * 0.1, 0.5)
    assert n == 4 and k[-1] == 3 and k[5] == 1
    logs = tool_logs(_synthetic_log(), (1.0, 5.0), inclination=0.0)
    assert logs[1.0].sizes["time"] == 2 and logs[5.0].sizes["time"] == 0  # a 2 s run has no complete 5 s window
    log = tool_log(_synthetic_log(), 2.0, thresholds=(20.0, 50.0), inclination=0.0)
    np.testing.assert_array_equal(log["lateral_shocks"].sel(sensor="a").values, [[3, 1]])  # 30, 40, 26 | 60
    with pytest.raises(ValueError, match="increasing"):
        tool_log(_synthetic_log(), 1.0, thresholds=(20.0, 10.0))
