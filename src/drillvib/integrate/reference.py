"""Reference integration path: SciPy ``solve_ivp`` on the compiled right-hand side.

The run is integrated in chunks (1 s of simulated time by default), so that a
failure or a Ctrl-C keeps every chunk already finished, and memory stays
bounded.  Output is sampled at a fixed rate from the solver's dense output
(``t_eval``), never only at solver steps.

Events are located on the dense output (scipy's root finder, to the solver's
tolerance): for each contact station, the gap ``r - Dc`` crossing upwards
(entry) and downwards (exit), and the radial velocity ``r dr/dt`` crossing
downwards (the instant of deepest penetration, where the contact force peaks);
with the Karnopp model of the coupled equations, ``|bit speed| - stick_band``
crossing downwards (the bit enters the stick band) and upwards (it leaves it),
as the compiled loop locates them.  Scipy can miss an event when two roots fall
inside one step; the step is bounded by :func:`auto_max_step` so that a step is
never longer than the shortest Hertz contact, which makes that impossible for
the entry/exit pair of one impact.

Statistics: scipy's ``OdeResult`` reports ``nfev`` only.  The path counts
accepted steps by running a subclass of the method's class that overrides its
public ``step()``, and, for the explicit Runge-Kutta methods, rejected steps
from the evaluations each ``step()`` spent (``n_stages`` per attempt).  For
Radau, BDF and LSODA the rejected steps cannot be counted (NaN), and the step
budget counts their accepted steps only.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.integrate
from scipy.integrate import DOP853, RK23, RK45, OdeSolver, solve_ivp

from drillvib.integrate.common import (
    DeferredInterrupt,
    auto_max_step,
    pair_events,
    pair_sticks,
    step_bound,
    step_budget,
)
from drillvib.integrate.result import Integration
from drillvib.integrate.status import Status
from drillvib.model.assembly import Model
from drillvib.model.kernels import contact_state_numba, rhs_numba, rhs_python
from drillvib.model.record import COUPLED, KARNOPP

#: methods whose rejected steps are counted from their evaluations (n_stages per attempt)
_EXPLICIT_RK = (RK23, RK45, DOP853)


@dataclass
class _StepCount:
    """Steps of a run, across its chunks (one solver object per chunk)."""

    budget: float
    accepted: float = 0.0
    rejected: float = 0.0
    spent: bool = False


def counting(method: str | type[OdeSolver]) -> type[OdeSolver]:
    """A subclass of scipy's ``method`` class that counts its steps and enforces a step budget.

    Its constructor takes one more keyword, ``counter`` (a :class:`_StepCount`),
    which ``solve_ivp`` passes through its options.  ``step()`` is scipy's,
    preceded by the budget check and followed by the counts, so the steps taken
    are those of the plain class.
    """
    base = getattr(scipy.integrate, method) if isinstance(method, str) else method
    explicit = issubclass(base, _EXPLICIT_RK)

    class Counted(base):
        def __init__(self, fun, t0, y0, t_bound, *, counter: _StepCount, **options):
            self._counter = counter
            super().__init__(fun, t0, y0, t_bound, **options)
            if not explicit:
                counter.rejected = math.nan

        def step(self):
            c = self._counter
            if c.accepted + (c.rejected if explicit else 0.0) >= c.budget:
                c.spent = True
                self.status = "failed"
                return "step budget spent"
            n0 = self.nfev
            message = super().step()
            if self.nfev > n0:  # a step was attempted (not only the landing on t_bound)
                ok = 1.0 if self.status != "failed" else 0.0
                c.accepted += ok
                if explicit:
                    c.rejected += (self.nfev - n0) / self.n_stages - ok
            return message

    Counted.__name__ = Counted.__qualname__ = f"Counted{base.__name__}"
    return Counted


def locates_sticks(model: Model) -> bool:
    """Whether stick phases are located: the Karnopp stick band of the coupled model."""
    p = model.data.p
    return p.kind == COUPLED and p.stick_model == KARNOPP


def _events(model: Model, sticks: bool):
    d = model.data
    nst = d.Zc.shape[0]
    evs = []
    for j in range(nst):

        def gap_in(t, y, j=j):
            return contact_state_numba(y, d)[0, j]

        def gap_out(t, y, j=j):
            return contact_state_numba(y, d)[0, j]

        def peak(t, y, j=j):
            return contact_state_numba(y, d)[1, j]

        gap_in.direction = 1.0
        gap_out.direction = -1.0
        peak.direction = -1.0
        evs += [gap_in, gap_out, peak]
    if sticks:
        i_bit, band = 2 * model.layout.nq - 1, d.p.stick_band

        def band_in(t, y):
            return abs(y[i_bit]) - band

        def band_out(t, y):
            return abs(y[i_bit]) - band

        band_in.direction = -1.0
        band_out.direction = 1.0
        evs += [band_in, band_out]
    return evs


def _classify(sol, counter: _StepCount, finite: bool) -> tuple[Status, str]:
    if counter.spent:
        return Status.STEP_BUDGET_SPENT, f"{counter.budget:.3g}"
    if not finite:
        return Status.NONFINITE_STATE, ""
    if sol.message == RK45.TOO_SMALL_STEP:
        return Status.STEP_TOO_SMALL, ""
    return Status.SOLVER_FAILED, f"scipy: {sol.message}"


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
    count_steps: bool = True,
    compiled: bool = True,
    chunk: float = 1.0,
    progress=None,
) -> Integration:
    """Integrate ``model`` from ``y0`` over [0, duration] with ``solve_ivp``.

    Parameters
    ----------
    duration : simulated time [s]
    sample_rate : output rate [Hz]; samples at k / sample_rate
    method, rtol, atol : as in :func:`scipy.integrate.solve_ivp`
    max_step : bound on every step [s] (0: none); the step is also bounded by
        :func:`auto_max_step`, which this path's event location needs
    max_steps : step budget, accepted + rejected steps (default
        :func:`~drillvib.integrate.common.step_budget` of ``max_steps_per_second`` [1/s])
    count_steps : run scipy's class through :func:`counting` (steps counted, budget
        enforced); ``False`` runs the plain class: steps NaN, no budget
    compiled : use the Numba right-hand side (else the NumPy twin)
    chunk : simulated time per solve_ivp call [s]
    progress : optional callable(t_reached) called after each chunk
    """
    d = model.data
    nst = d.Zc.shape[0]
    f = rhs_numba if compiled else rhs_python
    hmax = step_bound(max_step, auto_max_step(model))
    budget = step_budget(max_steps_per_second, duration) if max_steps is None else float(max_steps)
    counter = _StepCount(budget if count_steps else math.inf)
    solver_class = counting(method) if count_steps else method
    options = {"counter": counter} if count_steps else {}
    n_samples = int(math.floor(duration * sample_rate + 1e-9)) + 1
    t_all = np.arange(n_samples) / sample_rate
    sticky = locates_sticks(model)
    deferred = DeferredInterrupt().__enter__()
    noticed = [math.nan]  # the step end at which the stop event first saw the SIGINT

    def stop(t, yy):
        """Terminal event of a deferred SIGINT: -1 before it; after it, t - t_noticed + 4 ulp, so that
        the root lies just before the step end where it was noticed (the step is kept), and brentq
        sees a sign change on the step (-1 at its start would not be evaluated again)."""
        if not deferred.hit:
            return -1.0
        if math.isnan(noticed[0]):
            noticed[0] = t
        return t - noticed[0] + 4.0 * np.spacing(max(abs(noticed[0]), 1.0))

    stop.terminal = True
    stop.direction = 1.0
    events = [*_events(model, sticky), stop]  # the stop event last: the others keep their indices

    ts, ys = [], []
    ent = [[] for _ in range(nst)]
    ext = [[] for _ in range(nst)]
    pkt = [[] for _ in range(nst)]
    pky = [[] for _ in range(nst)]
    band_in, band_out = [], []
    result, message, nfev = Status.SUCCESS, Status.SUCCESS.message(), 0
    t0, y = 0.0, np.asarray(y0, dtype=float).copy()
    start = time.perf_counter()
    k = 0
    last = [0.0, None]  # last (t, y) the solver evaluated: where a failure happened

    def fun(t, yy):
        last[0], last[1] = t, yy
        return f(t, yy, d)

    # scipy's initial-step rule turns a non-finite f(0, y0) into a NaN step, with which its
    # step loop never ends: check it first.  Not counted in nfev on success (solve_ivp
    # evaluates the same f(0, y0) itself, and nfev stays solve_ivp's count)
    with np.errstate(all="ignore"):
        f0_finite = bool(np.all(np.isfinite(f(0.0, y, d))))
    try:
        if not f0_finite:
            nfev, last[0] = 1, 0.0
            result = Status.NONFINITE_STATE
            message = f"solver failed at t = 0 s: {result.message()}"
            if np.all(np.isfinite(y)):  # the start state is a good sample
                ts, ys = [t_all[:1]], [y[None, :].copy()]
        while f0_finite and t0 < duration - 1e-12:
            t1 = min(duration, t0 + chunk)
            lo = t0 if k == 0 else np.nextafter(t0, np.inf)
            sel = t_all[(t_all >= lo) & (t_all <= t1)]
            is_sample = np.ones(sel.size, dtype=bool)
            if sel.size == 0 or sel[-1] != t1:  # also evaluate the chunk's end, to restart from it
                sel = np.append(sel, t1)
                is_sample = np.append(is_sample, False)
            sol = solve_ivp(
                fun,
                (t0, t1),
                y,
                method=solver_class,
                t_eval=sel,
                rtol=rtol,
                atol=atol,
                max_step=hmax,
                events=events,
                **options,
            )
            nfev += sol.nfev
            n_ok = sol.t.size
            if n_ok:
                ts.append(sol.t[is_sample[:n_ok]])
                ys.append(sol.y.T[is_sample[:n_ok]])
            for j in range(nst):
                ent[j].append(sol.t_events[3 * j])
                ext[j].append(sol.t_events[3 * j + 1])
                pkt[j].append(sol.t_events[3 * j + 2])
                pky[j].append(sol.y_events[3 * j + 2])
            if sticky:
                band_in.append(sol.t_events[3 * nst])
                band_out.append(sol.t_events[3 * nst + 1])
            finite = bool(np.all(np.isfinite(sol.y))) if n_ok else True
            if deferred.hit and finite and sol.status >= 0:  # SIGINT: everything accepted is kept
                if n_ok:
                    t0, y = float(sol.t[-1]), sol.y[:, -1].copy()
                raise KeyboardInterrupt
            if sol.status < 0 or not finite or n_ok < sel.size:
                good = np.flatnonzero(np.all(np.isfinite(sol.y), axis=0)) if n_ok else np.zeros(0, int)
                if good.size:
                    t0, y = float(sol.t[good[-1]]), sol.y[:, good[-1]].copy()
                finite = finite and (last[1] is None or bool(np.all(np.isfinite(last[1]))))
                result, detail = _classify(sol, counter, finite)
                if not finite:
                    keep = np.all(np.isfinite(ys[-1]), axis=1) if ys else None
                    if keep is not None:
                        ts[-1], ys[-1] = ts[-1][keep], ys[-1][keep]
                message = f"solver failed at t = {last[0]:.6g} s: {result.message(detail)}"
                break
            y = sol.y[:, -1].copy()
            t0 = t1
            k += 1
            if progress is not None:
                progress(t0)
    except KeyboardInterrupt:
        result, message = Status.INTERRUPTED, f"interrupted at t = {t0:.6g} s; the finished part is kept"
    finally:
        deferred.__exit__(None, None, None)
    wall = time.perf_counter() - start
    n_state = len(y0)
    t_out = np.concatenate(ts) if ts else np.zeros(0)
    y_out = np.concatenate(ys) if ys else np.zeros((0, n_state))
    entries = [np.concatenate(e) if e else np.zeros(0) for e in ent]
    exits = [np.concatenate(e) if e else np.zeros(0) for e in ext]
    peaks_t = [np.concatenate(e) if e else np.zeros(0) for e in pkt]
    peaks_y = [np.concatenate([a.reshape(-1, n_state) for a in e]) if e else np.zeros((0, n_state)) for e in pky]
    if sticky:
        stuck0 = abs(float(y0[2 * model.layout.nq - 1])) < d.p.stick_band
        sticks = pair_sticks(
            stuck0, np.concatenate(band_in) if band_in else [], np.concatenate(band_out) if band_out else []
        )
    else:
        sticks = np.zeros((0, 2))
    return Integration(
        t=t_out,
        y=y_out,
        impacts=pair_events(model, y0, entries, exits, peaks_t, peaks_y),
        n_entries=sum(len(e) for e in entries),
        sticks=sticks,
        result=result,
        message=message,
        t_reached=t0,
        y_reached=y,
        t_failed=last[0] if result.failed else math.nan,
        nfev=float(nfev),
        n_accepted=counter.accepted if count_steps else math.nan,
        n_rejected_steps=counter.rejected if count_steps else math.nan,
        wall_time=wall,
        locates_contacts=True,
        locates_sticks=sticky,
        max_step=hmax,
        max_steps=counter.budget,
        rtol=rtol,
        atol=atol,
        method=f"scipy.solve_ivp({method})" + ("" if compiled else " [python rhs]"),
    )
