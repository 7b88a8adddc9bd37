"""Reference integration path: SciPy ``solve_ivp`` on the compiled right-hand side.

The run is integrated in chunks (1 s of simulated time by default), so that a
failure or a Ctrl-C keeps every chunk already finished, and memory stays
bounded.  Output is sampled at a fixed rate from the solver's dense output
(``t_eval``), never only at solver steps.

Wall contacts are located as events on the dense output (scipy's root finder,
to the solver's tolerance): for each contact station, the gap ``r - Dc``
crossing upwards (entry) and downwards (exit), and the radial velocity
``r dr/dt`` crossing downwards (the instant of deepest penetration, where the
contact force peaks).  Scipy can miss an event when two roots fall inside one
step; the step is bounded by :func:`auto_max_step` so that a step is never
longer than the shortest Hertz contact, which makes that impossible for the
entry/exit pair of one impact.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from drillvib.integrate.common import Integration, auto_max_step, pair_events
from drillvib.model.kernels import contact_state_numba, rhs_numba, rhs_python
from drillvib.model.assembly import Model


def _events(model: Model):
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
    return evs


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
    max_step : step bound [s]; 0 uses :func:`auto_max_step`
    compiled : use the Numba right-hand side (else the NumPy twin)
    chunk : simulated time per solve_ivp call [s]
    progress : optional callable(t_reached) called after each chunk
    """
    d = model.data
    nst = d.Zc.shape[0]
    f = rhs_numba if compiled else rhs_python
    hmax = max_step if max_step > 0.0 else auto_max_step(model)
    n_samples = int(math.floor(duration * sample_rate + 1e-9)) + 1
    t_all = np.arange(n_samples) / sample_rate
    events = _events(model)

    ts, ys = [], []
    ent = [[] for _ in range(nst)]
    ext = [[] for _ in range(nst)]
    pkt = [[] for _ in range(nst)]
    pky = [[] for _ in range(nst)]
    status, message, nfev = 0, "finished", 0
    t0, y = 0.0, np.asarray(y0, dtype=float).copy()
    start = time.perf_counter()
    k = 0
    last = [0.0, None]  # last (t, y) the solver evaluated: where a failure happened

    def fun(t, yy):
        last[0], last[1] = t, yy
        return f(t, yy, d)

    try:
        while t0 < duration - 1e-12:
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
                method=method,
                t_eval=sel,
                rtol=rtol,
                atol=atol,
                max_step=hmax,
                events=events,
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
            finite = bool(np.all(np.isfinite(sol.y))) if n_ok else True
            if sol.status < 0 or not finite or n_ok < sel.size:
                status = -1
                good = np.flatnonzero(np.all(np.isfinite(sol.y), axis=0)) if n_ok else np.zeros(0, int)
                if good.size:
                    t0, y = float(sol.t[good[-1]]), sol.y[:, good[-1]].copy()
                message = f"solver failed at t = {last[0]:.6g} s: {sol.message}"
                if not finite or not np.all(np.isfinite(last[1])):
                    message = f"non-finite state at t = {last[0]:.6g} s"
                    keep = np.all(np.isfinite(ys[-1]), axis=1) if ys else None
                    if keep is not None:
                        ts[-1], ys[-1] = ts[-1][keep], ys[-1][keep]
                break
            y = sol.y[:, -1].copy()
            t0 = t1
            k += 1
            if progress is not None:
                progress(t0)
    except KeyboardInterrupt:
        status, message = -2, f"interrupted at t = {t0:.6g} s; the finished part is kept"
    wall = time.perf_counter() - start
    n_state = len(y0)
    t_out = np.concatenate(ts) if ts else np.zeros(0)
    y_out = np.concatenate(ys) if ys else np.zeros((0, n_state))
    entries = [np.concatenate(e) if e else np.zeros(0) for e in ent]
    exits = [np.concatenate(e) if e else np.zeros(0) for e in ext]
    peaks_t = [np.concatenate(e) if e else np.zeros(0) for e in pkt]
    peaks_y = [np.concatenate([a.reshape(-1, n_state) for a in e]) if e else np.zeros((0, n_state)) for e in pky]
    return Integration(
        t=t_out,
        y=y_out,
        impacts=pair_events(model, y0, entries, exits, peaks_t, peaks_y),
        n_entries=sum(len(e) for e in entries),
        status=status,
        message=message,
        t_reached=t0,
        y_reached=y,
        t_failed=last[0] if status == -1 else math.nan,
        nfev=nfev,
        wall_time=wall,
        method=f"scipy.solve_ivp({method})" + ("" if compiled else " [python rhs]"),
    )
