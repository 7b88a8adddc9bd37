"""The compiled integrator against the library it replaces (scipy.integrate.solve_ivp)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from _support import cfg
from drillvib.analysis.metrics import summary
from drillvib.integrate import compiled as ivp_compiled
from drillvib.integrate import dopri5
from drillvib.model.assembly import assemble
from drillvib.model.initial import initial_state
from drillvib.model.kernels import rhs_numba
from drillvib.simulate import simulate

# no contact in 3 s, and the smooth (regularised) bit sign: Karnopp's switch is a discontinuity
# of the right-hand side, where round-off may shift a rejection and so the step sequence
REG = {"bit.stick_model": "regularised"}
SMOOTH = [REG, dict(REG, **{"bit.weight": "static"}), {"model.kind": "axial-lateral"}]


def _ref(m, y0, T, t_eval, method="DOP853", rtol=1e-13, atol=1e-15):
    return solve_ivp(
        lambda t, y: rhs_numba(t, y, m.data), (0, T), y0, method=method, rtol=rtol, atol=atol, t_eval=t_eval
    )


@pytest.mark.parametrize("over", SMOOTH, ids=["coupled", "coupled-static-W", "axial-lateral"])
@pytest.mark.parametrize("rtol,atol", [(1e-6, 1e-9), (1e-10, 1e-10)])
def test_same_steps_as_scipy_rk45(over, rtol, atol):
    # The compiled loop is scipy's RK45 (same tableau, norm, controller, first step), so on
    # a contact-free run it takes the very same steps: equal nfev.  Samples differ only by
    # the interpolant (Hairer's contd5 vs scipy's quartic), both 4th order: far below the
    # tolerance; we allow 0.05 of it.
    m = assemble(cfg(**over))
    y0 = initial_state(m)
    a = ivp_compiled.integrate(m, y0, 3.0, 100.0, rtol=rtol, atol=atol)
    s = _ref(m, y0, 3.0, a.t, method="RK45", rtol=rtol, atol=atol)
    assert len(a.impacts) == 0
    assert a.nfev == s.nfev  # (RK45 has no extra dense-output evaluations)
    err = np.abs(a.y - s.y.T) / (atol + rtol * np.abs(s.y.T))
    assert err.max() < 0.05


@pytest.mark.parametrize("over", SMOOTH, ids=["coupled", "coupled-static-W", "axial-lateral"])
def test_agrees_with_solve_ivp_dop853_at_rtol_1e10(over):
    # compiled DOP853 vs solve_ivp DOP853, both at rtol = atol = 1e-10, 3 s without contact:
    # scipy's tolerance-scaled difference (test_ivp.py::compute_error) stays below 5.
    # Same tableau and controller, so the steps coincide (measured: < 0.6).
    m = assemble(cfg(**over))
    y0 = initial_state(m)
    rtol = atol = 1e-10
    a = ivp_compiled.integrate(m, y0, 3.0, 100.0, method="DOP853", rtol=rtol, atol=atol)
    s = _ref(m, y0, 3.0, a.t, method="DOP853", rtol=rtol, atol=atol)
    err = np.abs(a.y - s.y.T) / (atol + rtol * np.abs(s.y.T))
    assert err.max() < 5


@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_accuracy_equals_scipys(method):
    # against a far tighter reference, the compiled path is exactly as accurate as scipy's
    # solver of the same name (global error, here 8-100x the local tolerance after 2 s for
    # both: the growth of global error, not a defect of either); equal within 5 %
    m = assemble(cfg(**REG))
    y0 = initial_state(m)
    rtol = atol = 1e-10
    a = ivp_compiled.integrate(m, y0, 2.0, 100.0, method=method, rtol=rtol, atol=atol)
    s = _ref(m, y0, 2.0, a.t, method=method, rtol=rtol, atol=atol)
    ref = _ref(m, y0, 2.0, a.t, rtol=1e-13, atol=1e-15).y.T
    sc = atol + rtol * np.abs(ref)
    ours, theirs = np.max(np.abs(a.y - ref) / sc), np.max(np.abs(s.y.T - ref) / sc)
    assert ours == pytest.approx(theirs, rel=0.05)


def _chunk_args(m, y0, opts, h):
    """The arguments of one call of a chunk loop from ``y0`` to ``opts.t_end`` (all but ``work``)."""
    y, f = y0.copy(), rhs_numba(0.0, y0, m.data)
    st = np.zeros(dopri5.N_ST)
    st[dopri5.ST_H] = h
    nst = m.data.Zc.shape[0]
    contacts = dopri5.ContactState(np.zeros(nst), np.zeros((nst, 3)), np.zeros((8, 5)), *dopri5.contact_work(m.data))
    samples = dopri5.Samples(np.array([0.0]), np.empty((1, y.size)))
    return (
        m.data,
        opts,
        y,
        f,
        st,
        opts.t_end,
        samples,
        1,
        contacts,
        0,
        dopri5.StickState(np.zeros(3), np.zeros((8, 2))),
    )


def _fixed_step(m, y0, T, n, method=dopri5.RK45):
    """n equal steps (tolerances so loose that every step is accepted, hmax = T / n)."""
    h = T / n
    args = _chunk_args(m, y0, dopri5.LoopOptions(T, 1e30, 1e30, h, 0.0, 1e12), h)
    y, st = args[2], args[4]
    code, _, _ = dopri5.RUNNERS[method](*args, dopri5.work_arrays(method, m.data))
    # n steps, or n + 1 when the sum of n rounded steps falls an ulp short of T
    assert code == dopri5.OK and st[dopri5.ST_NACC] in (n, n + 1)
    return y


def test_convergence_order_rk45_is_five():
    # global error at the end of a smooth run ~ C h^5: halving h divides it by 2^5 = 32
    m = assemble(cfg(**{"model.kind": "axial-lateral", "initial.lateral_displacement": 0.01}))
    y0 = initial_state(m)
    T = 1.0
    ref = _ref(m, y0, T, [T]).y[:, -1]
    ns = np.array([50, 100, 200, 400])  # errors 7.5e-9 .. 2.9e-13: above the reference's ~1e-15
    errs = [np.max(np.abs(_fixed_step(m, y0, T, n) - ref)) for n in ns]
    slope = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    # least-squares slope of log error vs log n (measured 4.88; pairwise 5.0, 4.6, 5.1 as
    # the largest-error component changes): the method's order 5 within 0.4
    assert 4.6 < slope < 5.4, slope


def test_convergence_order_dop853_is_eight():
    m = assemble(cfg(**{"model.kind": "axial-lateral", "initial.lateral_displacement": 0.01}))
    y0 = initial_state(m)
    T = 1.0
    ref = _ref(m, y0, T, [T]).y[:, -1]
    ns = np.array([5, 10, 20, 40])  # errors 4e-6 .. 2e-13, above the reference's floor (~2e-14)
    errs = [np.max(np.abs(_fixed_step(m, y0, T, n, dopri5.DOP853) - ref)) for n in ns]
    slope = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert 7.6 < slope < 8.4, slope  # measured 8.0 (pairwise 7.98, 8.03, 8.10)


def test_event_location_matches_scipy():
    # free, undamped, non-rotating span thrown at the wall; reference: scipy's event location
    # on a DOP853 run at rtol 1e-12.  The first entry is located to the solver's tolerance:
    # timing error ~ position error / approach speed ~ 10 rtol Dc / 0.5 m/s = 1e-9 s at
    # rtol 1e-9 (measured 3e-12 s).  Later entries inherit the trajectory error amplified
    # by each impact (measured 3e-8 s by the sixth): bound 1e-6 s, 1e-3 of a contact.
    c = cfg(
        **{
            "model.kind": "axial-lateral",
            "operation.rotary_speed": 0.0,
            "unbalance.eccentricity": 0.0,
            "damping.lateral_ratio": 0.0,
            "mud.drag_coefficient": 0.0,
            "contact.friction_coefficient": 0.0,
            "wob.fluctuation": 0.0,
            "initial.lateral_displacement": 0.0,
            "model.cubic_stiffening": False,
        }
    )
    m = assemble(c)
    y0 = initial_state(m)
    y0[m.layout.nq + m.layout.beta.start] = 0.6  # A = v / w ~ 0.105 m > Dc
    a = ivp_compiled.integrate(m, y0, 1.0, 100.0, rtol=1e-9, atol=1e-12)

    def gap(t, y):
        return math.hypot(y[1], y[2]) - c.contact.clearance

    gap.direction = 1.0

    def out_(t, y):
        return math.hypot(y[1], y[2]) - c.contact.clearance

    out_.direction = -1.0
    s = solve_ivp(lambda t, y: rhs_numba(t, y, m.data), (0, 1.0), y0, method="DOP853", rtol=1e-12, atol=1e-14,
                  events=[gap, out_], max_step=2e-4)  # fmt: skip
    ent, ext = s.t_events
    assert len(a.impacts) == len(ent) >= 2
    assert a.impacts[0, 1] == pytest.approx(ent[0], abs=1e-9)
    np.testing.assert_allclose(a.impacts[:, 1], ent, atol=1e-6)
    np.testing.assert_allclose(a.impacts[:, 2], ext[: len(ent)], atol=1e-6)
    # first entry: free flight v(t) = A sin(w t) at the linear frequency; the only nonlinear
    # term left, the axial-lateral coupling, moves it by ~(EA eps) / P ~ 1e-4 relative
    w = math.sqrt(m.data.Kl[0, 0] + c.wob.static * m.data.Gl[0, 0]) / math.sqrt(m.Ml[0, 0])
    A = 0.6 / w
    assert ent[0] == pytest.approx(math.asin(c.contact.clearance / A) / w, rel=1e-3)


def test_step_cannot_jump_over_a_contact():
    # with a loose tolerance the controller takes long steps; a grazing pass into the wall
    # must still be found (entries seen by the interpolant checks and cut there)
    c = cfg(**{"model.kind": "axial-lateral", "model.cubic_stiffening": False, "solver.duration": 20.0,
               "solver.rtol": 1e-3, "solver.atol": 1e-6})  # fmt: skip
    loose = simulate(c)
    tight = simulate(cfg(**{"model.kind": "axial-lateral", "model.cubic_stiffening": False, "solver.duration": 20.0}))
    assert loose.attrs["n_impacts"] > 0 and tight.attrs["n_impacts"] > 0
    # every sample with a contact force lies inside a located impact
    t, f = loose.time.values, loose.contact_force.values
    inside = np.zeros_like(t, dtype=bool)
    for a, b in zip(loose.impact_start.values, np.nan_to_num(loose.impact_end.values, nan=t[-1])):
        inside |= (t >= a) & (t <= b)
    assert np.all(f[~inside] == 0.0)


CHAOTIC = [
    {"model.kind": "axial-lateral", "model.cubic_stiffening": False},
    {"model.cubic_stiffening": False, "bit.weight": "static"},
]


@pytest.mark.parametrize("over", CHAOTIC, ids=["axial-lateral", "coupled-static-W"])
def test_chaotic_statistics_agree_with_reference(over):
    # contact whirl at the critical speed, 20 s: trajectories diverge, statistics must not.
    # Bounds: the reference path's own spread between rtol 1e-6 and 1e-7 is ~20 % in the
    # impact count and peak force (measured 38-47 impacts, 3.3-4.5e5 N), so we allow 35 %
    # and 40 %; max deflection = Dc + (F/K_h)^(2/3) varies by < 0.05 % over that force range
    # (bound 0.5 %); the drive's integral action pins the mean speed (bound 0.2 %).
    c = cfg(**dict(over, **{"solver.duration": 20.0}))
    a, b = summary(simulate(c)), summary(simulate(c, solver="scipy"))
    assert b["impacts"] > 10
    assert a["impacts"] == pytest.approx(b["impacts"], rel=0.35)
    assert a["peak_contact_force_n"] == pytest.approx(b["peak_contact_force_n"], rel=0.40)
    assert a["max_radial_deflection_m"] == pytest.approx(b["max_radial_deflection_m"], rel=0.005)
    assert a["mean_bit_speed_rad_s"] == pytest.approx(b["mean_bit_speed_rad_s"], rel=0.002)


@pytest.mark.parametrize(
    "over,budget",
    [
        ({"model.kind": "axial-lateral"}, 300),  # measured 243 per s (3 s, no contact)
        ({"bit.weight": "static"}, 300),  # measured 237 per s
        (REG, 800),  # stick-slip, regularised bit sign: measured 637 per s
        ({}, 500),  # stick-slip, Karnopp stick band: measured 381 per s (425 over 100 s)
        ({"model.kind": "axial-lateral", "model.cubic_stiffening": False}, 900),  # contact: 640 per s over 20 s
    ],
)
def test_cost_budget(over, budget):
    # evaluations per simulated second, as scipy's tests assert nfev < N (20 % margin)
    T = 20.0 if "model.cubic_stiffening" in over else 3.0
    m = assemble(cfg(**over))
    a = ivp_compiled.integrate(m, initial_state(m), T, 10.0)
    assert a.status == 0
    assert a.nfev / T < budget


def test_karnopp_stick_phases_are_located():
    # the located stick intervals account for the time the sampled bit speed spends in the
    # band: they differ by at most one sample period per transition
    c = cfg(**{"solver.duration": 20.0, "solver.sample_rate": 500.0})
    ds = simulate(c)
    assert c.bit.stick_model == "karnopp" and ds.sizes["stick"] >= 3
    t = ds.time.values
    end = np.nan_to_num(ds.stick_end.values, nan=t[-1])
    located = np.sum(end - ds.stick_start.values)
    sampled = np.mean(np.abs(ds.bit_speed.values) < c.bit.stick_band) * (t[-1] - t[0])
    assert located == pytest.approx(sampled, abs=2 * ds.sizes["stick"] / 500.0)
    # while stuck the bit torque holds the BHA within the static torque W (f0 + ft)
    stuck = np.abs(ds.bit_speed.values) < c.bit.stick_band
    ts = ds.weight_on_bit.values * (c.bit.f0 + c.bit.ft)
    assert np.all(np.abs(ds.bit_torque.values[stuck]) <= ts[stuck] * (1 + 1e-12))


def test_karnopp_costs_less_than_the_regularised_sign():
    # the regularised sign has the stiffness W (f0 + ft) / (w_eps J_C) ~ 3.6e3 1/s while the
    # bit sticks, which bounds an explicit step near 1 ms; Karnopp's band has none: fewer
    # than half the evaluations (measured: 1/5) for the same 20 s of stick-slip
    n = {}
    for model in ("karnopp", "regularised"):
        m = assemble(cfg(**{"bit.stick_model": model}))
        n[model] = ivp_compiled.integrate(m, initial_state(m), 20.0, 10.0).nfev
    assert n["karnopp"] < 0.5 * n["regularised"]


@pytest.mark.parametrize("rows", [5, 8])  # the dense outputs of RK45 (contd5) and DOP853
def test_whole_step_bounds_hold_on_the_interpolant(rows):
    # event_scan._bound must bound |sum_k zc_k p_k(theta)| over all of [0, 1], or a scan would be
    # skipped that had something to find; _clear_of_band must only say "clear" when no check
    # point can cross the band. Checked on random dense coefficients against the interpolant on
    # a fine grid (the 1e-12 is rounding: the bound is exact in real arithmetic); the bound is
    # also no looser than the sum of the magnitudes of every coefficient it combines
    from drillvib.integrate import event_scan
    from drillvib.integrate.steps import interp

    rng = np.random.default_rng(5)
    thetas = np.linspace(0.0, 1.0, 2001)
    for _ in range(200):
        n, N = 6, 2
        rc = rng.normal(size=(rows, n)) * rng.choice([1e-6, 1.0, 1e3], size=(rows, 1))
        zc = rng.normal(size=N)
        p = np.array([sum(zc[k] * interp(rc, th, 1 + k) for k in range(N)) for th in thetas])
        b, u = event_scan._bound(rc, 1, zc, N)
        assert np.max(np.abs(p)) <= b * (1.0 + 1e-12) and b <= u * (1.0 + 1e-12)
        assert u == pytest.approx(float(np.sum(np.abs(rc[:, 1 : 1 + N]) @ np.abs(zc))), rel=1e-12)
        band = float(rng.uniform(0.0, 2.0) * np.max(np.abs(rc[:, 0])))
        s = np.array([interp(rc, th, 0) for th in thetas])
        if event_scan._clear_of_band(rc, 0, band, False):
            assert np.all(np.abs(s) > band)
        if event_scan._clear_of_band(rc, 0, band, True):
            assert np.all(np.abs(s) < band)


def test_clear_of_wall_only_for_steps_that_stay_clear():
    # event_scan._clear_of_wall skips a step's contact scan: never for a station in contact, a
    # zero clearance or a non-finite coefficient, nor for a step whose interpolant reaches the
    # clearance; yes for one well inside it (one station, one mode)
    from collections import namedtuple

    from drillvib.integrate import event_scan

    Stations = namedtuple("Stations", "Zc clr")  # the two fields of KernelData the function reads

    def clear(rc, clearance=0.05, in_contact=0.0):
        data = Stations(np.array([[1.0]]), np.array([clearance]))
        return event_scan._clear_of_wall(rc, data, 1, 2, 1, np.array([in_contact]))

    rc = np.zeros((5, 10))  # contd5 rows, 10 states: beta at 1, gamma at 2
    rc[0, 1], rc[0, 2] = 0.02, 0.01  # r = 0.022 m at the step's start
    rc[1, 1] = 0.005  # beta moves by 5 mm over the step
    assert clear(rc)
    assert not clear(rc, in_contact=1.0) and not clear(rc, clearance=0.0)
    far = rc.copy()
    far[1, 1] = 0.04  # beta reaches 0.06 m at the step's end: beyond the clearance
    assert not clear(far)
    bad = rc.copy()
    bad[3, 2] = np.nan
    assert not clear(bad)


def test_the_loop_refuses_buffers_of_another_method():
    # the compiled loop indexes without bounds checks: RK45's buffers (5 dense rows) handed to
    # the DOP853 loop (8) must be refused, not written past their end
    m = assemble(cfg(**{"model.kind": "axial-lateral"}))
    args = _chunk_args(m, initial_state(m), dopri5.LoopOptions(0.01, 1e-6, 1e-9, np.inf, 0.0, 1e6), 1e-3)
    with pytest.raises(ValueError, match="does not fit"):
        dopri5.RUNNERS[dopri5.DOP853](*args, dopri5.work_arrays(dopri5.RK45, m.data))
    code, _, _ = dopri5.RUNNERS[dopri5.DOP853](*args, dopri5.work_arrays(dopri5.DOP853, m.data))
    assert code == dopri5.OK
