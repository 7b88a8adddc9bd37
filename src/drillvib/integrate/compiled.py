"""Default integration path: the compiled Dormand-Prince 5(4) loop of :mod:`drillvib.dopri5`.

The run is integrated in chunks of simulated time (1 s by default); each chunk
is one call into compiled code that steps, locates the contact events and
writes the output samples.  Between chunks Python only collects the results,
so memory is bounded by the output itself, a progress callback can report, and
a failure or Ctrl-C keeps every finished chunk.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate._ivp.common import select_initial_step

from drillvib.integrate import dopri5
from drillvib.integrate.common import Integration, auto_max_step
from drillvib.model.kernels import rhs_numba
from drillvib.model.assembly import Model


def check_interval(model: Model) -> float:
    """Spacing of the interpolant checks for contact entries [s].

    Half the shortest Hertz contact of the model
    (:func:`drillvib.integration.auto_max_step`): a contact cannot begin and
    end between two checks.  Infinite (one check per step) without contact
    stiffness.
    """
    return 0.5 * auto_max_step(model)


def integrate(
    model: Model,
    y0: np.ndarray,
    duration: float,
    sample_rate: float,
    *,
    method: str = "RK45",
    rtol: float = 1e-6,
    atol: float = 1e-9,
    max_step: float = 0.0,
    max_steps_per_second: float = 2e5,
    chunk: float = 1.0,
    progress=None,
) -> Integration:
    """Integrate ``model`` from ``y0`` over [0, duration]; samples at k / sample_rate.

    ``method`` is ``"RK45"`` (Dormand-Prince 5(4), as scipy's RK45) or
    ``"DOP853"`` (Dormand-Prince 8(5,3), as scipy's DOP853).  ``max_step`` [s]
    bounds the step (0: no bound; contacts are found by the interpolant
    checks, see :mod:`drillvib.dopri5`).  The run gives up with status -1 after
    ``max_steps_per_second * duration`` steps (a runaway case cannot hang a sweep).
    """
    if method not in dopri5.METHODS:
        raise ValueError(f"method = {method!r}: the compiled path offers {', '.join(dopri5.METHODS)}")
    code_m = dopri5.METHODS[method]
    runner = dopri5.RUNNERS[code_m]
    d = model.data
    nst = d.Zc.shape[0]
    y = np.array(y0, dtype=float)
    n = y.size
    hmax = max_step if max_step > 0.0 else math.inf
    dt_check = check_interval(model)
    n_samples = int(math.floor(duration * sample_rate + 1e-9)) + 1
    t_all = np.arange(n_samples) / sample_rate
    out = np.empty((n_samples, n))  # the output itself bounds the memory
    out[0] = y
    i_s = 1

    # contact state at t = 0
    lay = model.layout
    Dc = model.config.contact.clearance
    in_contact = np.zeros(nst)
    open_imp = np.full((nst, 3), np.nan)
    for j, z in enumerate(d.Zc):
        if math.hypot(z @ y[lay.beta], z @ y[lay.gamma]) > Dc:
            in_contact[j] = 1.0
            open_imp[j] = (0.0, math.nan, -math.inf)

    f = rhs_numba(0.0, y, d)
    st = np.zeros(dopri5.N_ST)
    st[dopri5.ST_NFEV] = 1.0
    # scipy's own first-step rule (Hairer, Norsett & Wanner II.4), as solve_ivp uses it;
    # the error estimator's order is 4 for RK45 and 7 for DOP853
    with np.errstate(over="ignore", invalid="ignore"):  # a non-finite start fails in the loop, with a message
        st[dopri5.ST_H] = select_initial_step(
            lambda t, yy: rhs_numba(t, yy, d), 0.0, y, duration, hmax, f, 1.0,
            4 if code_m == dopri5.RK45 else 7, rtol, atol,
        )  # fmt: skip
    st[dopri5.ST_NFEV] += 1.0
    rows = []
    cap = 4096
    stick = np.zeros(3)
    if lay.coupled and abs(y[2 * lay.nq - 1]) < model.config.bit.stick_band and model.config.bit.stick_model == "karnopp":
        stick[:2] = (1.0, 0.0)
    stk = np.empty((4096, 2))
    max_steps = max(1000.0, max_steps_per_second * duration)
    status, message = 0, "finished"
    t0 = 0.0
    start = time.perf_counter()
    try:
        while t0 < duration:
            t_soft = min(duration, t0 + chunk)
            snap = (y.copy(), f.copy(), st.copy(), in_contact.copy(), open_imp.copy(), stick.copy())
            while True:
                imp = np.empty((cap, 5))
                code, n_imp, i_new = runner(
                    d, y, f, st, t_soft, duration, rtol, atol, hmax, dt_check, t_all, out, i_s,
                    in_contact, open_imp, imp, 0, stick, stk, max_steps,
                )  # fmt: skip
                if code != dopri5.FULL:
                    break
                # more impacts or stick phases in this chunk than room: redo it with larger buffers
                cap *= 4
                if stick[2] >= stk.shape[0]:
                    stk = np.concatenate([stk, np.empty((3 * stk.shape[0], 2))])
                y, f, st, in_contact, open_imp, stick = (a.copy() for a in snap)
            i_s = i_new
            rows.append(imp[:n_imp].copy())
            t0 = float(st[dopri5.ST_T])
            if code != dopri5.OK:
                status = -1
                what = {
                    dopri5.FAIL_NONFINITE: "non-finite state",
                    dopri5.FAIL_STEP: "step size too small",
                    dopri5.FAIL_BUDGET: f"step budget of {max_steps:.3g} steps spent (solver.max_steps_per_second)",
                }[code]
                message = f"solver failed at t = {t0:.6g} s: {what}"
                break
            if progress is not None:
                progress(min(t0, duration))
    except KeyboardInterrupt:
        status, message = -2, f"interrupted at t = {t0:.6g} s; the finished part is kept"
    wall = time.perf_counter() - start
    impacts = np.concatenate(rows) if rows else np.zeros((0, 5))
    # impacts still open at the end
    for j in range(nst):
        if in_contact[j] == 1.0:
            o = open_imp[j]
            impacts = np.vstack([impacts, [j, o[0], math.nan, o[1], o[2] if np.isfinite(o[2]) else math.nan]])
    impacts[~np.isfinite(impacts[:, 4]), 3] = math.nan
    sticks = stk[: int(stick[2])].copy()
    if stick[0] == 1.0:
        sticks = np.vstack([sticks, [stick[1], math.nan]])
    order = np.argsort(impacts[:, 1], kind="stable")
    t_out = t_all[:i_s]
    y_out = out[:i_s]
    return Integration(
        t=t_out,
        y=y_out,
        impacts=impacts[order],
        sticks=sticks,
        n_entries=int(np.sum(impacts[:, 1] > 0.0)) if impacts.size else 0,
        status=status,
        message=message,
        t_reached=float(t_out[-1]) if status != 0 else duration,
        y_reached=y_out[-1].copy() if status != 0 else y.copy(),
        t_failed=float(st[dopri5.ST_T]) if status == -1 else math.nan,
        nfev=int(st[dopri5.ST_NFEV]),
        n_steps=int(st[dopri5.ST_NACC]),
        n_rejected=int(st[dopri5.ST_NREJ]),
        wall_time=wall,
        method=f"drillvib.dopri5 compiled {method}",
    )
