"""Default integration path: the compiled Dormand-Prince loop of :mod:`drillvib.integrate.dopri5`.

The run is integrated in chunks of simulated time (at most 1 s by default);
each chunk is one call into compiled code that steps, locates the contact and
stick events and writes the output samples.  Between chunks Python only
collects the results, so memory is bounded by the output itself, a progress
callback can report, and a failure or an interruption keeps every finished
chunk.

**Chunk length.** Compiled code cannot be interrupted, so a signal is seen
between chunks: the chunks are sized by their work (:func:`chunk_work`, the
steps and the contact scan's interpolant checks), about :data:`CHUNK_WORK`
checks each (~0.1 s of wall time), whatever the contact stiffness.  The size
follows the counts of the chunk before, never the clock, so a run is chunked
the same way every time; and since the loop never cuts a step at a chunk's end,
the chunking does not change the result (the step sequence is that of one
call over [0, T]).

**Step budget.** The loop counts accepted + rejected steps against
``max_steps``.  With a stiff contact the interpolant checks cost more than the
steps (K_h = 1e25 N/m^1.5: a check every 2e-9 s, 5e5 checks a step), so the
budget also counts them: the run stops with :attr:`Status.STEP_BUDGET_SPENT`
when ``max(steps, checks / CHECKS_PER_STEP)`` reaches it, checked after each
chunk.  The budget thus bounds the wall time on every model.

**Ctrl-C.** When :func:`integrate` runs in the main thread with Python's own
SIGINT handler, it defers SIGINT to the end of the chunk in progress, which is
kept up to its last accepted step, then stops with
:attr:`Status.INTERRUPTED`; a handler of the caller's (the CLI's) is left in
place.

Locates: wall contacts (entry, exit, deepest penetration) always; stick phases
of the bit with the Karnopp model of the coupled equations.
"""

from __future__ import annotations

import math
import time

import numpy as np

import drillvib.integrate.dopri5 as dopri5
from drillvib.integrate.common import DeferredInterrupt, auto_max_step, step_bound, step_budget
from drillvib.integrate.initial_step import initial_step
from drillvib.integrate.result import Integration
from drillvib.integrate.status import Status
from drillvib.model.assembly import Model
from drillvib.model.kernels import rhs_numba
from drillvib.model.record import COUPLED, KARNOPP

#: chunk status -> how the run ended
_FAILURES = {
    dopri5.FAIL_NONFINITE: Status.NONFINITE_STATE,
    dopri5.FAIL_STEP: Status.STEP_TOO_SMALL,
    dopri5.FAIL_BUDGET: Status.STEP_BUDGET_SPENT,
}


#: target work of one chunk, in interpolant checks (~0.1 s of wall time at 52 ns a check)
CHUNK_WORK = 2.0e6
#: cost of one step in interpolant checks: measured, paper preset 16 us a step (RK45,
#: ~40 checks each), stiff contact (K_h = 1e25 N/m^1.5) 52 ns a check.  Measured before the
#: loop stopped allocating and the scans skipped clear steps (issue 14: a paper step is now
#: about 5 us and most of its checks are skipped); kept, since the step budget counts with it
#: and a change would move where a stiff run stops
CHECKS_PER_STEP = 300.0


def chunk_work(steps: float, span: float, check_dt: float) -> float:
    """Work of ``steps`` attempted steps over ``span`` [s] of simulated time, in checks.

    The contact scan checks the interpolant every ``check_dt`` [s] (at least once a
    step), a step costs :data:`CHECKS_PER_STEP` checks.
    """
    checks = span / check_dt if check_dt > 0.0 and math.isfinite(check_dt) else 0.0
    return CHECKS_PER_STEP * steps + max(checks, steps)


def next_chunk(length: float, work: float, longest: float) -> float:
    """Length [s] of the next chunk after one of ``length`` [s] that did ``work`` checks.

    Aims at :data:`CHUNK_WORK`, grows at most 4x and shrinks at most 8x a chunk,
    never beyond ``longest`` [s].
    """
    if work <= 0.0:
        return min(longest, 4.0 * length)
    return min(longest, 4.0 * length, max(length / 8.0, length * CHUNK_WORK / work))


def check_interval(model: Model) -> float:
    """Spacing of the interpolant checks for contact entries [s].

    Half the shortest Hertz contact of the model
    (:func:`drillvib.integrate.common.auto_max_step`): a contact cannot begin and
    end between two checks.  Infinite (one check per step) without contact
    stiffness.
    """
    return 0.5 * auto_max_step(model)


def locates_sticks(model: Model) -> bool:
    """Whether stick phases are located: the Karnopp stick band of the coupled model."""
    p = model.data.p
    return p.kind == COUPLED and p.stick_model == KARNOPP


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
    max_steps: float | None = None,
    chunk: float = 1.0,
    progress=None,
) -> Integration:
    """Integrate ``model`` from ``y0`` over [0, duration]; samples at k / sample_rate.

    Parameters
    ----------
    model : the assembled model; y0 : initial state [SI]
    duration : simulated time [s]; sample_rate : output rate [Hz]
    method : ``"RK45"`` (Dormand-Prince 5(4), as scipy's RK45) or ``"DOP853"``
        (Dormand-Prince 8(5,3), as scipy's DOP853)
    rtol, atol : tolerances [1], [SI]
    max_step : bound on every step [s] (0: none); this path needs no contact bound of
        its own (its interpolant checks find contacts, see :mod:`drillvib.integrate.dopri5`)
    max_steps : step budget, accepted + rejected steps (default
        :func:`~drillvib.integrate.common.step_budget` of ``max_steps_per_second`` [1/s]);
        when spent the run stops with :attr:`Status.STEP_BUDGET_SPENT`
    chunk : the longest simulated time per call into compiled code [s]; chunks are
        shorter where the work is large (see the module docstring)
    progress : optional callable(t_reached), called at t = 0 before the first chunk
        and after each chunk; a ``KeyboardInterrupt`` raised in it stops the run
        (:attr:`Status.INTERRUPTED`) keeping everything integrated so far
    """
    if method not in dopri5.METHODS:
        raise ValueError(f"method = {method!r}: the compiled path offers {', '.join(dopri5.METHODS)}")
    code_m = dopri5.METHODS[method]
    d = model.data
    nst = d.Zc.shape[0]
    y = np.array(y0, dtype=float)
    n = y.size
    hmax = step_bound(max_step)
    budget = step_budget(max_steps_per_second, duration) if max_steps is None else float(max_steps)
    opts = dopri5.LoopOptions(float(duration), float(rtol), float(atol), hmax, check_interval(model), budget)
    n_samples = int(math.floor(duration * sample_rate + 1e-9)) + 1
    samples = dopri5.Samples(np.arange(n_samples) / sample_rate, np.empty((n_samples, n)))
    samples.out[0] = y
    i_s = 1

    # contact state at t = 0
    lay = model.layout
    in_contact = np.zeros(nst)
    open_imp = np.full((nst, 3), np.nan)
    for j, z in enumerate(d.Zc):
        if math.hypot(z @ y[lay.beta], z @ y[lay.gamma]) > d.clr[j]:  # the station's own clearance
            in_contact[j] = 1.0
            open_imp[j] = (0.0, math.nan, -math.inf)
    work = dopri5.contact_work(d)

    f = rhs_numba(0.0, y, d)
    st = np.zeros(dopri5.N_ST)
    st[dopri5.ST_NFEV] = 1.0
    # the first-step rule of Hairer, Norsett & Wanner II.4, as solve_ivp uses it
    with np.errstate(over="ignore", invalid="ignore"):  # a non-finite start fails in the loop, with a message
        st[dopri5.ST_H] = initial_step(
            lambda t, yy: rhs_numba(t, yy, d), 0.0, y, duration, hmax, f, 1.0, dopri5.ORDER[code_m], rtol, atol
        )
    st[dopri5.ST_NFEV] += 1.0
    rows = []
    cap = 4096
    stick = np.zeros(3)
    sticky = locates_sticks(model)
    if sticky and abs(y[2 * lay.nq - 1]) < d.p.stick_band:
        stick[:2] = (1.0, 0.0)
    stk = np.empty((4096, 2))
    loop_work = dopri5.work_arrays(code_m, d)
    result, detail = Status.SUCCESS, ""
    t0 = 0.0
    check_dt = opts.check_dt
    length = min(chunk, CHUNK_WORK * check_dt) if check_dt > 0.0 else chunk
    start = time.perf_counter()
    checks = 0.0  # interpolant checks so far (chunk_work)
    deferred = DeferredInterrupt().__enter__()
    try:
        if progress is not None:
            progress(0.0)
        while t0 < duration:
            t_soft = min(duration, t0 + length)
            steps_before = st[dopri5.ST_NACC] + st[dopri5.ST_NREJ]
            snap = (y.copy(), f.copy(), st.copy(), in_contact.copy(), open_imp.copy(), stick.copy())
            while True:
                contacts = dopri5.ContactState(in_contact, open_imp, np.empty((cap, 5)), *work)
                code, n_imp, i_new = dopri5.RUNNERS[code_m](
                    d, opts, y, f, st, t_soft, samples, i_s, contacts, 0, dopri5.StickState(stick, stk), loop_work
                )
                if code != dopri5.FULL:
                    break
                # more impacts or stick phases in this chunk than room: redo it with larger buffers
                cap *= 4
                if stick[2] >= stk.shape[0]:
                    stk = np.concatenate([stk, np.empty((3 * stk.shape[0], 2))])
                y, f, st, in_contact, open_imp, stick = (a.copy() for a in snap)
            i_s = i_new
            rows.append(contacts.imp[:n_imp].copy())
            t_prev, t0 = t0, float(st[dopri5.ST_T])
            steps = st[dopri5.ST_NACC] + st[dopri5.ST_NREJ]
            checks += max((t0 - t_prev) / check_dt if check_dt > 0.0 else 0.0, steps - steps_before)
            if code == dopri5.OK and t0 < duration and checks / CHECKS_PER_STEP >= budget:
                code = dopri5.FAIL_BUDGET  # the contact scan spent the budget (module docstring)
            if code != dopri5.OK:
                result = _FAILURES[code]
                if result is Status.STEP_TOO_SMALL and not (
                    math.isfinite(st[dopri5.ST_H]) and np.all(np.isfinite(f)) and np.all(np.isfinite(y))
                ):
                    result = Status.NONFINITE_STATE  # a NaN/inf step comes from a non-finite f or state
                detail = f"{budget:.3g}" if result is Status.STEP_BUDGET_SPENT else ""
                if result is Status.STEP_BUDGET_SPENT and checks / CHECKS_PER_STEP >= budget:
                    detail += (
                        f" (the contact scan's {checks:.3g} interpolant checks, one every {check_dt:.3g} s, "
                        f"count {1 / CHECKS_PER_STEP:.3g} step each: a stiff contact)"
                    )
                break
            if deferred.hit and t0 < duration:
                raise KeyboardInterrupt
            if progress is not None:
                progress(min(t0, duration))
            length = next_chunk(length, chunk_work(steps - steps_before, t0 - t_prev, check_dt), chunk)
    except KeyboardInterrupt:
        result = Status.INTERRUPTED
    finally:
        deferred.__exit__(None, None, None)
    wall = time.perf_counter() - start
    if result is Status.SUCCESS:
        message = result.message()
    elif result is Status.INTERRUPTED:
        message = f"interrupted at t = {t0:.6g} s; the finished part is kept"
    else:
        message = f"solver failed at t = {t0:.6g} s: {result.message(detail)}"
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
    t_out = samples.t[:i_s]
    y_out = samples.out[:i_s]
    ok = result is Status.SUCCESS
    return Integration(
        t=t_out,
        y=y_out,
        impacts=impacts[order],
        sticks=sticks,
        n_entries=int(np.sum(impacts[:, 1] > 0.0)) if impacts.size else 0,
        result=result,
        message=message,
        t_reached=duration if ok else float(t_out[-1]),
        y_reached=y.copy() if ok else y_out[-1].copy(),
        t_failed=float(st[dopri5.ST_T]) if result.failed else math.nan,
        nfev=float(st[dopri5.ST_NFEV]),
        n_accepted=float(st[dopri5.ST_NACC]),
        n_rejected_steps=float(st[dopri5.ST_NREJ]),
        wall_time=wall,
        locates_contacts=True,
        locates_sticks=sticky,
        max_step=hmax,
        max_steps=budget,
        rtol=rtol,
        atol=atol,
        method=f"drillvib.integrate.dopri5 compiled {method}",
    )
