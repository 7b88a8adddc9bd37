"""The integration contract (issue 9): both integrators pass the same tests.

Status and message on success, on a non-finite state, on a spent step budget
and on an interruption; statistics present and finite where counted, NaN where
not; NaN (never 0) for what a path does not locate; the same located impacts
and stick phases on a case both locate; ``max_step`` and the budget honoured;
``throw=True``.  Also the pieces that replaced scipy's private ``_ivp``: the
initial-step rule and the tableaus, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from _support import cfg, into_the_wall
from drillvib.integrate import DOP853_TABLEAU, Scipy, SimulationError, Status, initial_step, tableaus
from drillvib.integrate import reference as ivp_scipy
from drillvib.integrate.common import auto_max_step
from drillvib.model.assembly import assemble
from drillvib.model.initial import initial_state
from drillvib.model.kernels import rhs_numba
from drillvib.simulate import simulate

pytestmark = pytest.mark.system

SOLVERS = ["compiled", "scipy"]
STATS = ("nfev", "n_steps", "n_rejected_steps", "wall_time_s")


def _short(**over):
    # 0.5 s of the paper preset (coupled, Karnopp): no contact; the bit enters the band at 0.198 s
    return cfg(**{"solver.duration": 0.5, "solver.sample_rate": 100.0, **over})


def _diverging():
    # a lateral speed of 1e200 m/s: the quadratic drag overflows to inf at once
    c = _short()
    m = assemble(c)
    y0 = initial_state(m)
    y0[m.layout.nq + m.layout.beta.start] = 1e200
    return c, y0


# ---------------------------------------------------------------- how a run ends


@pytest.mark.parametrize("solver", SOLVERS)
def test_success_status_message_statistics(solver):
    ds = simulate(_short(), solver=solver)
    a = ds.attrs
    assert (a["status"], a["result"], a["success"], a["message"]) == (0, "success", 1, "finished")
    assert a["t_reached"] == 0.5
    for k in STATS:  # both paths count all four with RK45
        assert math.isfinite(a[k]) and a[k] >= 0, k
    assert a["nfev"] > 0 and a["n_steps"] > 0 and a["wall_time_s"] > 0
    assert (a["locates_contacts"], a["locates_sticks"]) == (1, 1)
    assert a["max_steps"] == max(1000.0, 2e5 * 0.5)  # the default budget


@pytest.mark.parametrize("solver", SOLVERS)
def test_nonfinite_state(solver):
    c, y0 = _diverging()
    ds = simulate(c, y0=y0, solver=solver)
    assert (ds.attrs["status"], ds.attrs["result"], ds.attrs["success"]) == (-1, "nonfinite_state", 0)
    assert ds.attrs["message"].startswith("solver failed at t = ")
    assert "diverged" in ds.attrs["message"]  # the advice of Status.NONFINITE_STATE
    assert ds.sizes["time"] >= 1 and np.all(np.isfinite(ds.q.values))


@pytest.mark.parametrize("solver", SOLVERS)
def test_step_budget_spent(solver):
    # 50 steps cannot cover 0.5 s (the preset takes ~70 accepted + ~25 rejected)
    ds = simulate(_short(), solver=solver, max_steps=50)
    a = ds.attrs
    assert (a["status"], a["result"], a["max_steps"]) == (-1, "step_budget_spent", 50.0)
    assert "step budget of 50 steps spent" in a["message"] and "max_steps_per_second" in a["message"]
    # the compiled loop checks before each attempt: exactly the budget; scipy before each
    # accepted step, so it may pass it by the rejections of that one step (measured: 0 here)
    attempts = a["n_steps"] + a["n_rejected_steps"]
    assert attempts == 50 if solver == "compiled" else 50 <= attempts <= 60
    assert np.all(np.isfinite(ds.q.values)) and ds.time.values[-1] < 0.5


@pytest.mark.parametrize("solver", SOLVERS)
def test_budget_from_the_rate_means_the_same(solver):
    # solver.max_steps_per_second on both paths: max(1000, rate * duration) attempts; 1000
    # cannot cover 20 s of the preset on either (compiled: 974 accepted + 356 rejected; scipy,
    # bounded by the 0.74 ms contact step: ~2.7e4)
    ds = simulate(cfg(**{"solver.duration": 20.0, "solver.max_steps_per_second": 1.0}), solver=solver)
    assert (ds.attrs["result"], ds.attrs["max_steps"]) == ("step_budget_spent", 1000.0)
    assert ds.attrs["n_steps"] + ds.attrs["n_rejected_steps"] >= 1000


@pytest.mark.parametrize("solver", SOLVERS)
def test_interrupted_from_the_progress_callback(solver):
    def progress(t):
        if t >= 1.0:
            raise KeyboardInterrupt

    ds = simulate(_short(**{"solver.duration": 3.0}), solver=solver, progress=progress)
    assert (ds.attrs["status"], ds.attrs["result"], ds.attrs["success"]) == (-2, "interrupted", 0)
    assert ds.attrs["message"].startswith("interrupted at t = 1")
    # the first chunk (1 s) is kept: its samples, at 100 Hz, up to the end of its last step
    # (the compiled loop does not cut a step at a chunk's end: one step past 1 s, measured
    # 1.02 s; the scipy path ends its chunk at 1 s exactly)
    assert 1.0 - 0.01 - 1e-9 <= ds.time.values[-1] <= 1.1


@pytest.mark.parametrize("solver", SOLVERS)
def test_throw_raises_with_the_partial_result(solver):
    c, y0 = _diverging()
    with pytest.raises(SimulationError, match="solver failed at t = ") as info:
        simulate(c, y0=y0, solver=solver, throw=True)
    assert info.value.status is Status.NONFINITE_STATE
    assert info.value.result.attrs["status"] == -1 and info.value.result.sizes["time"] >= 1
    ok = simulate(_short(), solver=solver, throw=True)  # a success returns as usual
    assert ok.attrs["status"] == 0


def test_status_messages_are_actionable():
    for s in Status:
        assert s.message("x") and Status.of(s.label) is s
    assert Status.SUCCESS.code == 0 and Status.INTERRUPTED.code == -2
    assert all(s.code == -1 and s.failed for s in Status if s not in (Status.SUCCESS, Status.INTERRUPTED))
    assert "raise solver.max_steps_per_second" in Status.STEP_BUDGET_SPENT.message("1e3")


# ---------------------------------------------------------------- statistics and declarations


def test_scipy_step_counts_are_scipys_own():
    # one chunk, no events needed: solve_ivp's own accepted steps are len(sol.t) - 1, and
    # RK45 spends 2 evaluations to start and 6 per attempt (accepted or rejected)
    c = cfg(**{"model.kind": "axial-lateral"})
    m = assemble(c)
    y0 = initial_state(m)
    integ = ivp_scipy.integrate(m, y0, 1.0, 10.0, chunk=1.0)
    s = solve_ivp(lambda t, y: rhs_numba(t, y, m.data), (0, 1.0), y0, rtol=1e-6, atol=1e-9, max_step=auto_max_step(m))
    assert integ.n_accepted == len(s.t) - 1
    assert integ.nfev == s.nfev == 2 + 6 * (integ.n_accepted + integ.n_rejected_steps)
    plain = ivp_scipy.integrate(m, y0, 1.0, 10.0, chunk=1.0, count_steps=False)  # as the golden master runs it
    np.testing.assert_array_equal(plain.y, integ.y)
    assert plain.nfev == integ.nfev and math.isnan(plain.n_accepted) and math.isnan(plain.n_rejected_steps)


def test_statistics_a_path_cannot_count_are_nan():
    # Radau's step() hides its rejections and its evaluations include the Newton iterations
    ds = simulate(cfg(**{"model.kind": "axial-lateral"}), solver=Scipy(method="Radau"), t_span=(0, 0.05))
    assert ds.attrs["status"] == 0 and ds.attrs["n_steps"] > 0
    assert math.isnan(ds.attrs["n_rejected_steps"])


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(
    "over", [{"bit.stick_model": "regularised"}, {"model.kind": "axial-lateral"}], ids=["regularised", "axial-lateral"]
)
def test_what_a_path_does_not_locate_is_nan(solver, over):
    # no Karnopp band: no path locates stick phases; the metrics read NaN, never 0
    from drillvib.analysis.metrics import response_metrics

    ds = simulate(_short(**over), solver=solver)
    assert ds.attrs["locates_sticks"] == 0 and ds.attrs["locates_contacts"] == 1
    met = response_metrics(ds)
    assert math.isnan(met["stick_phase_count"]) and math.isnan(met["located_stick_time_fraction"])
    assert met["impact_count"] == 0  # contacts are located: none is a true 0


# ---------------------------------------------------------------- the same events on both paths


def test_same_located_impacts_on_both_paths():
    # Hertz impacts (span thrown at the wall), 0.3 s, rtol 1e-9: both paths locate every
    # entry, exit and peak on their dense output to the solver's tolerance.  The two
    # trajectories differ by ~rtol; an event time moves by that over the radial speed at the
    # wall (~0.5 m/s): 10 rtol Dc / 0.5 m/s ~ 1e-9 s, amplified by each impact (measured
    # 8e-9 s by the second); bound 1e-6 s, 1e-3 of a contact (1.5 ms).
    c = cfg(**{"solver.duration": 0.3, "solver.sample_rate": 1000.0, "solver.rtol": 1e-9, "solver.atol": 1e-12})
    m = assemble(c)
    y0 = into_the_wall(m, initial_state(m))
    a, b = (simulate(c, y0=y0, solver=s) for s in SOLVERS)
    assert a.sizes["impact"] == b.sizes["impact"] >= 2
    for k in ("impact_start", "impact_end", "impact_peak_time"):
        np.testing.assert_allclose(a[k].values, b[k].values, atol=1e-6, err_msg=k)
    # peak force K_h pen^1.5 at the located deepest penetration: pen is rtol-accurate relative
    # to the deflection (~Dc), i.e. ~1e-9 Dc / pen ~ 1e-7 of pen (measured 1.2e-7); bound 1e-5
    np.testing.assert_allclose(a.impact_peak_force.values, b.impact_peak_force.values, rtol=1e-5)


def test_same_located_stick_phases_on_both_paths():
    # the paper preset, 5 s: two stick phases.  A band entry is a transversal crossing: the
    # times agree to the solver's tolerance (measured 3e-9 s; bound 1e-6 s).  An exit is a
    # grazing one: at breakaway the bit's acceleration starts from zero, so a speed error e
    # moves the exit by ~sqrt(2 e / jerk) (measured 1.2e-4 s at rtol 1e-6); bound 1e-3 s,
    # 0.2 % of a stick phase (0.6 s).
    c = cfg(**{"solver.duration": 5.0})
    a, b = (simulate(c, solver=s) for s in SOLVERS)
    assert a.sizes["stick"] == b.sizes["stick"] == 2
    np.testing.assert_allclose(a.stick_start.values, b.stick_start.values, atol=1e-6)
    np.testing.assert_allclose(a.stick_end.values, b.stick_end.values, atol=1e-3)


# ---------------------------------------------------------------- the step bound


@pytest.mark.parametrize("solver", SOLVERS)
def test_max_step_is_honoured(solver):
    # max_step bounds every step: T / max_step steps at least.  0.5 ms is below the scipy
    # path's own contact bound (0.74 ms), so both paths apply exactly 0.5 ms.  Without the
    # bound both take fewer steps than that (the check can fail: the bound is what binds)
    free = simulate(cfg(**{"model.kind": "axial-lateral"}), solver=solver, t_span=(0, 0.2))
    assert free.attrs["n_steps"] < 0.2 / 5e-4
    c = cfg(**{"model.kind": "axial-lateral", "solver.max_step": 5e-4})
    ds = simulate(c, solver=solver, t_span=(0, 0.2))
    assert ds.attrs["max_step_s"] == 5e-4
    assert ds.attrs["n_steps"] >= 0.2 / 5e-4


@pytest.mark.parametrize("solver", SOLVERS)
def test_max_step_zero_means_no_bound_of_ones_own(solver):
    # 0: no user bound; the compiled path adds none, the scipy path its contact bound;
    # a user bound above the contact bound leaves the scipy path at the contact bound
    m = assemble(cfg())
    for max_step in (0.0, 1.0):
        ds = simulate(cfg(**{"solver.max_step": max_step}), solver=solver, t_span=(0, 0.1))
        want = {"compiled": max_step or math.inf, "scipy": auto_max_step(m)}[solver]
        assert ds.attrs["max_step_s"] == want


# ---------------------------------------------------------------- no private scipy


def _problems():
    m = assemble(cfg())
    y = initial_state(m)
    d = m.data

    def model(t, yy):
        return rhs_numba(t, yy, d)

    def decay(t, yy):
        return -50.0 * yy

    def constant(t, yy):
        return np.ones_like(yy)

    def still(t, yy):
        return np.zeros_like(yy)

    z = np.zeros(3)
    return [  # fun, t0, y0, t_bound, max_step, direction, order, rtol, atol
        (model, 0.0, y, 20.0, math.inf, 1.0, 4, 1e-6, 1e-9),
        (model, 0.0, y, 20.0, 1e-4, 1.0, 7, 1e-10, 1e-12),
        (decay, 0.0, np.array([1.0, 2.0]), 1.0, math.inf, 1.0, 4, 1e-3, 1e-6),
        (decay, 1.0, np.array([1.0, -2.0]), 0.0, math.inf, -1.0, 7, 1e-8, 1e-10),
        (constant, 0.0, z, 5.0, math.inf, 1.0, 4, 1e-6, 1e-9),  # d0 < 1e-5: h0 = 1e-6
        (still, 0.0, np.ones(3), 5.0, math.inf, 1.0, 4, 1e-6, 1e-9),  # d1, d2 <= 1e-15
        (decay, 0.0, np.array([1.0, 2.0]), 1e-9, math.inf, 1.0, 4, 1e-6, 1e-9),  # the interval binds
        (decay, 0.0, np.zeros(0), 1.0, math.inf, 1.0, 4, 1e-6, 1e-9),  # empty state: inf
    ]


@pytest.mark.parametrize("k", range(8))
def test_initial_step_equals_scipys_private_rule_bit_for_bit(k):
    from scipy.integrate._ivp.common import select_initial_step  # private: compared against only

    fun, t0, y0, tb, hmax, direction, order, rtol, atol = _problems()[k]
    f0 = fun(t0, y0)
    ours = initial_step(fun, t0, y0, tb, hmax, f0, direction, order, rtol, atol)
    theirs = select_initial_step(fun, t0, y0, tb, hmax, f0, direction, order, rtol, atol)
    assert ours == theirs and np.float64(ours).tobytes() == np.float64(theirs).tobytes()


def _same_bits(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def test_tableaus_from_the_public_classes_are_the_pinned_ones():
    from scipy.integrate._ivp import dop853_coefficients as d8  # private: compared against only

    # the literal Dormand-Prince 5(4) table the compiled loop was pinned with (golden master)
    A = np.zeros((7, 7))
    A[1, :1] = [1 / 5]
    A[2, :2] = [3 / 40, 9 / 40]
    A[3, :3] = [44 / 45, -56 / 15, 32 / 9]
    A[4, :4] = [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]
    A[5, :5] = [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]
    A[6, :6] = [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]
    C = [0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0]
    E = [71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40]
    assert _same_bits(tableaus.RK45_A, A) and _same_bits(tableaus.RK45_C, C) and _same_bits(tableaus.RK45_E, E)
    t = DOP853_TABLEAU
    for got, want in [(t.A, d8.A), (t.B, d8.B), (t.C, d8.C), (t.E3, d8.E3), (t.E5, d8.E5), (t.D, d8.D)]:
        assert _same_bits(got, want)
