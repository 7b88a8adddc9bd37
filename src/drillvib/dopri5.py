"""Compiled Dormand-Prince 5(4) integrator with located wall-contact events.

Why write one: SciPy's ``solve_ivp`` spends most of its time in per-step
Python overhead (tens of microseconds a step against ~1 us for our compiled
right-hand side), and no maintained compiled ODE integrator for Python offers
event location inside its step loop.  This is the small piece we write
ourselves; it is tested against ``solve_ivp`` (the library it replaces) in
``tests/test_dopri5.py``.

The method is exactly SciPy's ``RK45``: the Dormand-Prince 5(4) pair
(Dormand & Prince 1980), local extrapolation, the same error norm (RMS of
``err / (atol + rtol max(|y|, |y_new|))``), the same step-size controller
(safety 0.9, factor in [0.2, 10], exponent -1/5) and the same initial step
rule; dense output is Hairer's 4th-order continuous extension (DOPRI5
``contd5``, Hairer, Norsett & Wanner, *Solving ODEs I*, II.6).

Contact handling (docs/solver.md):

* Every accepted step's interpolant is checked for the gap ``r - Dc`` of each
  contact station at points no further apart than ``check_dt`` (half the
  shortest possible Hertz contact), so a contact that starts and ends inside
  one step is seen even when no Runge-Kutta stage falls inside it.
* An entry (gap crossing upwards) found inside a step of a station out of
  contact is located by root finding on the interpolant; the step is cut there
  and the integration restarts from the interpolated state at the entry.
  Before the entry the contact force is zero, so the interpolant is the
  solution there; after it, the stages see the force.  A step therefore never
  jumps over a contact.
* Exits (gap crossing downwards) and the deepest penetration of each impact
  (``r dr/dt`` crossing downwards) are located by root finding on the
  interpolant as well; together they form one row per impact.

Everything (steps, events, output sampling at a fixed rate from the dense
output) runs inside one compiled loop per chunk of simulated time.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .kernels import rhs_numba
from .model import S_DC, S_KIND

# Dormand-Prince 5(4) tableau
C2, C3, C4, C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0
B1, B3, B4, B5, B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
# error = y5 - y4 coefficients (scipy RK45.E)
E1, E3, E4, E5, E6, E7 = 71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0
# dense output (Hairer's contd5)
D1 = -12715105075.0 / 11282082432.0
D3 = 87487479700.0 / 32700410799.0
D4 = -10690763975.0 / 1880347072.0
D5 = 701980252875.0 / 199316789632.0
D6 = -1453857185.0 / 822651844.0
D7 = 69997945.0 / 29380423.0

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0

# status codes of one chunk
OK = 0
FAIL_NONFINITE = 1
FAIL_STEP = 2
FULL = 3  # event buffer full: grow it and re-run the chunk

# layout of the carried integrator state (float array)
ST_T, ST_H, ST_NFEV, ST_NACC, ST_NREJ, ST_NCUT = 0, 1, 2, 3, 4, 5
N_ST = 6


@numba.njit(cache=True, fastmath=False)
def _norm(err, y, ynew, rtol, atol):
    s = 0.0
    n = err.shape[0]
    for i in range(n):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        e = err[i] / sc
        s += e * e
    return math.sqrt(s / n)


@numba.njit(cache=True, fastmath=False)
def initial_step(t0, y0, f0, data, rtol, atol, t_end):
    """SciPy's ``select_initial_step`` for order 5 (Hairer, Norsett & Wanner II.4)."""
    n = y0.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + abs(y0[i]) * rtol
        d0 += (y0[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t_end - t0)
    y1 = y0 + h0 * f0
    f1 = rhs_numba(t0 + h0, y1, data)
    d2 = 0.0
    for i in range(n):
        sc = atol + abs(y0[i]) * rtol
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    return min(100.0 * h0, h1, t_end - t0)


@numba.njit(cache=True, fastmath=False)
def _dense(rc, theta, out):
    """y(t + theta h) from the contd5 coefficients rc (5, n)."""
    t1 = 1.0 - theta
    for i in range(out.shape[0]):
        out[i] = rc[0, i] + theta * (rc[1, i] + t1 * (rc[2, i] + theta * (rc[3, i] + t1 * rc[4, i])))


@numba.njit(cache=True, fastmath=False)
def _station(rc, theta, zc, b0, g0, nq, N):
    """(v, w, vdot, wdot) at one station from the interpolant."""
    t1 = 1.0 - theta
    v = 0.0
    w = 0.0
    vd = 0.0
    wd = 0.0
    for k in range(N):
        ib = b0 + k
        ig = g0 + k
        yb = rc[0, ib] + theta * (rc[1, ib] + t1 * (rc[2, ib] + theta * (rc[3, ib] + t1 * rc[4, ib])))
        yg = rc[0, ig] + theta * (rc[1, ig] + t1 * (rc[2, ig] + theta * (rc[3, ig] + t1 * rc[4, ig])))
        ib += nq
        ig += nq
        ybd = rc[0, ib] + theta * (rc[1, ib] + t1 * (rc[2, ib] + theta * (rc[3, ib] + t1 * rc[4, ib])))
        ygd = rc[0, ig] + theta * (rc[1, ig] + t1 * (rc[2, ig] + theta * (rc[3, ig] + t1 * rc[4, ig])))
        v += zc[k] * yb
        w += zc[k] * yg
        vd += zc[k] * ybd
        wd += zc[k] * ygd
    return v, w, vd, wd


@numba.njit(cache=True, fastmath=False)
def _gfun(rc, theta, zc, b0, g0, nq, N, dc, which):
    v, w, vd, wd = _station(rc, theta, zc, b0, g0, nq, N)
    if which == 0:
        return math.sqrt(v * v + w * w) - dc
    return v * vd + w * wd


@numba.njit(cache=True, fastmath=False)
def _root(rc, a, b, ga, gb, zc, b0, g0, nq, N, dc, which):
    """Root of g on [a, b] (theta units) with g(a), g(b) of opposite sign: Illinois method."""
    side = 0
    for _ in range(100):
        if b - a <= 1e-15:
            break
        c = (a * gb - b * ga) / (gb - ga)
        if not (a < c < b):
            c = 0.5 * (a + b)
        gc = _gfun(rc, c, zc, b0, g0, nq, N, dc, which)
        if gc == 0.0:
            return c
        if (gc > 0.0) == (gb > 0.0):
            b, gb = c, gc
            if side == 1:
                ga *= 0.5
            side = 1
        else:
            a, ga = c, gc
            if side == -1:
                gb *= 0.5
            side = -1
    return b if abs(gb) < abs(ga) else a


@numba.njit(cache=True, fastmath=False)
def run_chunk(
    data,
    y,
    f,
    st,
    t_end,
    rtol,
    atol,
    hmax,
    check_dt,
    sample_t,
    out,
    in_contact,
    open_imp,
    imp,
    n_imp_start,
):
    """Integrate from st[ST_T] to ``t_end`` in place; see the module docstring.

    Parameters (arrays are modified in place)
    ----------
    y, f : state and its derivative at st[ST_T] (FSAL)
    st : carried scalars (ST_* indices): t, h, counters
    sample_t : output times in (t, t_end]; out : (len(sample_t), n) samples
    in_contact : (nst,) 1.0 where a station is in contact
    open_imp : (nst, 3) of the open impact per station: start, peak time, peak gap
    imp : (cap, 5) rows station, start, end, peak time, peak gap; n_imp_start rows used

    Returns (status, number of impact rows, number of samples written).
    """
    n = y.shape[0]
    sc = data.sc
    M = data.Ka.shape[0]
    N = data.Kl.shape[0]
    nq = M + 2 * N + (2 if sc[S_KIND] == 0.0 else 0)
    b0 = M
    g0 = M + N
    dc = sc[S_DC]
    nst = data.Zc.shape[0]
    cap = imp.shape[0]
    n_imp = n_imp_start
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k5 = np.empty(n)
    k6 = np.empty(n)
    yt = np.empty(n)
    ynew = np.empty(n)
    err = np.empty(n)
    rc = np.empty((5, n))
    gprev = np.empty(nst)
    gcur = np.empty(nst)
    pprev = np.empty(nst)
    pcur = np.empty(nst)
    t = st[ST_T]
    h = st[ST_H]
    i_s = 0
    n_s = sample_t.shape[0]
    while t < t_end:
        h = min(h, hmax, t_end - t)
        last = False
        if t + h >= t_end - 1e-14 * max(1.0, abs(t_end)):
            h = t_end - t
            last = True
        hmin = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if not (h >= hmin):  # also catches h = NaN
            st[ST_T] = t
            st[ST_H] = h
            return FAIL_STEP, n_imp, i_s
        # ---- stages
        for i in range(n):
            yt[i] = y[i] + h * A21 * f[i]
        k2[:] = rhs_numba(t + C2 * h, yt, data)
        for i in range(n):
            yt[i] = y[i] + h * (A31 * f[i] + A32 * k2[i])
        k3[:] = rhs_numba(t + C3 * h, yt, data)
        for i in range(n):
            yt[i] = y[i] + h * (A41 * f[i] + A42 * k2[i] + A43 * k3[i])
        k4[:] = rhs_numba(t + C4 * h, yt, data)
        for i in range(n):
            yt[i] = y[i] + h * (A51 * f[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        k5[:] = rhs_numba(t + C5 * h, yt, data)
        for i in range(n):
            yt[i] = y[i] + h * (A61 * f[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
        k6[:] = rhs_numba(t + h, yt, data)
        for i in range(n):
            ynew[i] = y[i] + h * (B1 * f[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        k7 = rhs_numba(t + h, ynew, data)
        st[ST_NFEV] += 6.0
        finite = True
        for i in range(n):
            err[i] = h * (E1 * f[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
            if not (math.isfinite(ynew[i]) and math.isfinite(k7[i])):
                finite = False
        en = _norm(err, y, ynew, rtol, atol) if finite else math.inf
        if not (en <= 1.0):
            st[ST_NREJ] += 1.0
            if not finite and not (h > hmin * 10.0):
                st[ST_T] = t
                st[ST_H] = h
                return FAIL_NONFINITE, n_imp, i_s
            fac = MIN_FACTOR if not math.isfinite(en) else max(MIN_FACTOR, SAFETY * en ** (-0.2))
            h *= fac
            continue
        # ---- accepted: dense output coefficients
        for i in range(n):
            dy = ynew[i] - y[i]
            bspl = h * f[i] - dy
            rc[0, i] = y[i]
            rc[1, i] = dy
            rc[2, i] = bspl
            rc[3, i] = dy - h * k7[i] - bspl
            rc[4, i] = h * (D1 * f[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i])
        # ---- contact events on the interpolant
        m = int(math.ceil(h / check_dt)) if check_dt > 0.0 else 1
        if m < 1:
            m = 1
        theta_end = 1.0
        cut = False
        for j in range(nst):
            gprev[j] = _gfun(rc, 0.0, data.Zc[j], b0, g0, nq, N, dc, 0)
            pprev[j] = _gfun(rc, 0.0, data.Zc[j], b0, g0, nq, N, dc, 1)
            pcur[j] = pprev[j]
        th_prev = 0.0
        for q in range(1, m + 1):
            th = q / m
            # earliest entry among stations out of contact in (th_prev, th]
            best = 2.0
            jbest = -1
            for j in range(nst):
                gcur[j] = _gfun(rc, th, data.Zc[j], b0, g0, nq, N, dc, 0)
                if in_contact[j] == 0.0 and gprev[j] <= 0.0 and gcur[j] > 0.0:
                    r = _root(rc, th_prev, th, gprev[j], gcur[j], data.Zc[j], b0, g0, nq, N, dc, 0)
                    if r < best:
                        best = r
                        jbest = j
            if jbest >= 0:
                # cut the step at the entry (if not at its very end) and open the impact
                theta_end = best
                cut = best < 1.0 - 1e-12
                # exits/peaks of other stations before the cut are handled below with th limited
            for j in range(nst):
                if in_contact[j] == 1.0:
                    thj = theta_end if jbest >= 0 else th
                    gj = gcur[j] if jbest < 0 else _gfun(rc, thj, data.Zc[j], b0, g0, nq, N, dc, 0)
                    pj = _gfun(rc, thj, data.Zc[j], b0, g0, nq, N, dc, 1)
                    # deepest penetration: r rdot crossing downwards
                    if pprev[j] > 0.0 and pj <= 0.0:
                        tp = _root(rc, th_prev, thj, pprev[j], pj, data.Zc[j], b0, g0, nq, N, dc, 1)
                        gp = _gfun(rc, tp, data.Zc[j], b0, g0, nq, N, dc, 0)
                        if gp > open_imp[j, 2]:
                            open_imp[j, 1] = t + tp * h
                            open_imp[j, 2] = gp
                    # exit
                    if gprev[j] > 0.0 and gj <= 0.0:
                        te = _root(rc, th_prev, thj, gprev[j], gj, data.Zc[j], b0, g0, nq, N, dc, 0)
                        if n_imp >= cap:
                            return FULL, n_imp, i_s
                        imp[n_imp, 0] = j
                        imp[n_imp, 1] = open_imp[j, 0]
                        imp[n_imp, 2] = t + te * h
                        imp[n_imp, 3] = open_imp[j, 1]
                        imp[n_imp, 4] = open_imp[j, 2]
                        n_imp += 1
                        in_contact[j] = 0.0
                    gcur[j] = gj
                    pcur[j] = pj
            if jbest >= 0:
                in_contact[jbest] = 1.0
                open_imp[jbest, 0] = t + best * h
                open_imp[jbest, 1] = math.nan
                open_imp[jbest, 2] = -math.inf
                break
            for j in range(nst):
                gprev[j] = gcur[j]
                pprev[j] = pcur[j]
            th_prev = th
        t_new = t + theta_end * h
        # ---- samples in (t, t_new]
        while i_s < n_s and sample_t[i_s] <= t_new:
            _dense(rc, (sample_t[i_s] - t) / h, out[i_s])
            i_s += 1
        st[ST_NACC] += 1.0
        fac = MAX_FACTOR if en == 0.0 else min(MAX_FACTOR, SAFETY * en ** (-0.2))
        if cut:
            st[ST_NCUT] += 1.0
            _dense(rc, theta_end, yt)
            for i in range(n):
                y[i] = yt[i]
            f[:] = rhs_numba(t_new, y, data)
            st[ST_NFEV] += 1.0
            h = max(theta_end * h, h * 0.1)  # resume with a step of the same scale
        else:
            for i in range(n):
                y[i] = ynew[i]
                f[i] = k7[i]
            h = h * fac
        t = t_end if (last and not cut) else t_new
    st[ST_T] = t
    st[ST_H] = h
    return OK, n_imp, i_s
