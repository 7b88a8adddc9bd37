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
from scipy.integrate._ivp import dop853_coefficients as _d8

from drillvib.model.kernels import rhs_numba
from drillvib.model.record import COUPLED, KARNOPP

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

# DOP853 (Hairer's 8(5,3) with its 7th-order dense output): scipy's own coefficient tables,
# read at import (numba freezes global arrays as constants)
D8_A = np.ascontiguousarray(_d8.A, dtype=np.float64)  # (16, 16): 12 stages + 1 + 3 dense
D8_B = np.ascontiguousarray(_d8.B, dtype=np.float64)  # (12,)
D8_C = np.ascontiguousarray(_d8.C, dtype=np.float64)  # (16,)
D8_E3 = np.ascontiguousarray(_d8.E3, dtype=np.float64)  # (13,)
D8_E5 = np.ascontiguousarray(_d8.E5, dtype=np.float64)  # (13,)
D8_D = np.ascontiguousarray(_d8.D, dtype=np.float64)  # (4, 16)

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0

# the same tableau as arrays (row 6 = the 5th-order weights B: the FSAL stage point is y_new)
RK45_A = np.zeros((7, 7))
RK45_A[1, :1] = [A21]
RK45_A[2, :2] = [A31, A32]
RK45_A[3, :3] = [A41, A42, A43]
RK45_A[4, :4] = [A51, A52, A53, A54]
RK45_A[5, :5] = [A61, A62, A63, A64, A65]
RK45_A[6, :6] = [B1, 0.0, B3, B4, B5, B6]
RK45_C = np.array([0.0, C2, C3, C4, C5, 1.0, 1.0])
RK45_E = np.array([E1, 0.0, E3, E4, E5, E6, E7])

#: method codes of run_chunk
RK45 = 0
DOP853 = 1
METHODS = {"RK45": RK45, "DOP853": DOP853}
#: error exponent -1 / (error estimator order + 1), number of dense coefficients
_EXPONENT = (-1.0 / 5.0, -1.0 / 8.0)
N_DENSE = (5, 8)

# status codes of one chunk
OK = 0
FAIL_NONFINITE = 1
FAIL_STEP = 2
FULL = 3  # event buffer full: grow it and re-run the chunk
FAIL_BUDGET = 4  # step budget of the run spent

# layout of the carried integrator state (float array)
ST_T, ST_H, ST_NFEV, ST_NACC, ST_NREJ, ST_NCUT = 0, 1, 2, 3, 4, 5
N_ST = 6


@numba.njit(cache=True, fastmath=False)
def _interp(rc, theta, i):
    """Component i of the interpolant C0 + x (C1 + (1-x) (C2 + x (C3 + ...))).

    Both dense outputs have this alternating form: Hairer's contd5 (5 rows) and
    DOP853's 7th-order one (8 rows, scipy's Dop853DenseOutput).
    """
    k = rc.shape[0]
    acc = rc[k - 1, i]
    t1 = 1.0 - theta
    for j in range(k - 2, -1, -1):
        acc = rc[j, i] + (theta if (j + 1) % 2 == 1 else t1) * acc
    return acc


@numba.njit(cache=True, fastmath=False)
def _dense(rc, theta, out):
    """The whole state at t + theta h from the dense coefficients rc (k, n)."""
    for i in range(out.shape[0]):
        out[i] = _interp(rc, theta, i)


@numba.njit(cache=True, fastmath=False)
def _station(rc, theta, zc, b0, g0, nq, N):
    """(v, w, vdot, wdot) at one station from the interpolant."""
    v = 0.0
    w = 0.0
    vd = 0.0
    wd = 0.0
    for k in range(N):
        v += zc[k] * _interp(rc, theta, b0 + k)
        w += zc[k] * _interp(rc, theta, g0 + k)
        vd += zc[k] * _interp(rc, theta, nq + b0 + k)
        wd += zc[k] * _interp(rc, theta, nq + g0 + k)
    return v, w, vd, wd


@numba.njit(cache=True, fastmath=False)
def _stages(t, y, h, data, K, A, C, first, last):
    """Runge-Kutta stages K[first..last-1] = f(t + C_s h, y + h sum_j A_sj K_j)."""
    n = y.shape[0]
    yt = np.empty(n)
    for s_ in range(first, last):
        for i in range(n):
            acc = 0.0
            for j in range(s_):
                acc += K[j, i] * A[s_, j]
            yt[i] = y[i] + h * acc
        K[s_] = rhs_numba(t + C[s_] * h, yt, data)
    return yt


@numba.njit(cache=True, fastmath=False)
def _step_rk45(t, y, f, h, data, K, ynew, rtol, atol):
    """One Dormand-Prince 5(4) step: K[0..6] = stages (K[6] = f(t+h, ynew)); returns the error norm.

    Written as a loop over the tableau rows (one call site of the right-hand side keeps the
    compiled code, and the Numba compile time, small).
    """
    n = y.shape[0]
    for i in range(n):
        K[0, i] = f[i]
    yt = _stages(t, y, h, data, K, RK45_A, RK45_C, 1, 7)
    for i in range(n):
        ynew[i] = yt[i]  # row 6 of A is B: the last stage point is y_new and K[6] = f(t + h, y_new)
    s = 0.0
    for i in range(n):
        if not (math.isfinite(ynew[i]) and math.isfinite(K[6, i])):
            return math.inf
        e = 0.0
        for j in range(7):
            e += K[j, i] * RK45_E[j]
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        s += (h * e / sc) ** 2
    return math.sqrt(s / n)


@numba.njit(cache=True, fastmath=False)
def _dense_rk45(y, ynew, h, K, rc):
    """Hairer's contd5 coefficients of the last RK45 step."""
    for i in range(y.shape[0]):
        dy = ynew[i] - y[i]
        bspl = h * K[0, i] - dy
        rc[0, i] = y[i]
        rc[1, i] = dy
        rc[2, i] = bspl
        rc[3, i] = dy - h * K[6, i] - bspl
        rc[4, i] = h * (D1 * K[0, i] + D3 * K[2, i] + D4 * K[3, i] + D5 * K[4, i] + D6 * K[5, i] + D7 * K[6, i])


@numba.njit(cache=True, fastmath=False)
def _step_dop853(t, y, f, h, data, K, ynew, rtol, atol):
    """One DOP853 step (scipy's rk_step + _estimate_error_norm): K[0..12]; returns the error norm."""
    n = y.shape[0]
    for i in range(n):
        K[0, i] = f[i]
    _stages(t, y, h, data, K, D8_A, D8_C, 1, 12)
    for i in range(n):
        acc = 0.0
        for j in range(12):
            acc += K[j, i] * D8_B[j]
        ynew[i] = y[i] + h * acc
    K[12] = rhs_numba(t + h, ynew, data)
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        if not (math.isfinite(ynew[i]) and math.isfinite(K[12, i])):
            return math.inf
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        a5 = 0.0
        a3 = 0.0
        for j in range(13):
            a5 += K[j, i] * D8_E5[j]
            a3 += K[j, i] * D8_E3[j]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)


@numba.njit(cache=True, fastmath=False)
def _dense_dop853(t, y, ynew, h, data, K, rc):
    """DOP853's 7th-order dense output: 3 extra stages, then scipy's F rows (rc[1..7])."""
    n = y.shape[0]
    _stages(t, y, h, data, K, D8_A, D8_C, 13, 16)
    for i in range(n):
        dy = ynew[i] - y[i]
        rc[0, i] = y[i]
        rc[1, i] = dy
        rc[2, i] = h * K[0, i] - dy
        rc[3, i] = 2.0 * dy - h * (K[12, i] + K[0, i])
        for r in range(4):
            acc = 0.0
            for j in range(16):
                acc += D8_D[r, j] * K[j, i]
            rc[4 + r, i] = h * acc


@numba.njit(cache=True, fastmath=False)
def _gfun(rc, theta, zc, b0, g0, nq, N, dc, which):
    """Event functions: 0 gap r - Dc, 1 r dr/dt at a station; 2 |bit speed| - band (dc = band)."""
    if which == 2:
        return abs(_interp(rc, theta, 2 * nq - 1)) - dc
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


def _make_run_chunk(method: int):
    """The compiled chunk loop of one method (RK45 or DOP853).

    ``method`` is a closure constant, so Numba prunes the other method's branches before
    typing them: an RK45 run never compiles the DOP853 stages (which would add ~2.4 s to
    a cold start), and each loop is cached on its own.
    """

    def run_chunk(
        data,
        y,
        f,
        st,
        t_soft,
        t_end,
        rtol,
        atol,
        hmax,
        check_dt,
        sample_t,
        out,
        i_s_start,
        in_contact,
        open_imp,
        imp,
        n_imp_start,
        stick,
        stk,
        max_steps,
    ):
        """Integrate from st[ST_T] in place until the first step end >= ``t_soft``,
        never past ``t_end`` (the end of the run); see the module docstring.

        Steps are not cut at ``t_soft``, so the step sequence does not depend on
        how a run is chunked (it is the step sequence of scipy's RK45 over
        [0, t_end]) -- except at contact entries, where steps are cut on purpose.

        Parameters (arrays are modified in place)
        ----------
        y, f : state and its derivative at st[ST_T] (FSAL)
        st : carried scalars (ST_* indices): t, h, counters
        sample_t : all output times of the run; out : (len(sample_t), n) samples;
            samples from index ``i_s_start`` on are written as steps pass them
        in_contact : (nst,) 1.0 where a station is in contact
        open_imp : (nst, 3) of the open impact per station: start, peak time, peak gap
        imp : (cap, 5) rows station, start, end, peak time, peak gap; n_imp_start rows used
        stick : (3,) Karnopp bit stick state carried: in the band (1/0), start of the stick,
            number of rows of ``stk`` used
        stk : (cap, 2) located stick intervals (start, end) of the bit (Karnopp model only)
        max_steps : the run gives up (FAIL_BUDGET) once accepted + rejected steps reach it

        Returns (status, number of impact rows, number of samples written).
        """
        n = y.shape[0]
        p = data.p
        M = data.Ka.shape[0]
        N = data.Kl.shape[0]
        nq = M + 2 * N + (2 if p.kind == COUPLED else 0)
        b0 = M
        g0 = M + N
        dc = p.clearance
        nst = data.Zc.shape[0]
        cap = imp.shape[0]
        n_imp = n_imp_start
        K = np.empty((16, n))
        yt = np.empty(n)
        ynew = np.empty(n)
        rc = np.empty((N_DENSE[method], n))
        expo = _EXPONENT[method]
        last_f = 6 if method == RK45 else 12
        track_stick = p.kind == COUPLED and p.stick_model == KARNOPP
        band = p.stick_band
        n_stk = int(stick[2])
        cap_stk = stk.shape[0]
        zdum = data.Zc[0]
        gprev = np.empty(nst)
        gcur = np.empty(nst)
        pprev = np.empty(nst)
        pcur = np.empty(nst)
        t = st[ST_T]
        h = st[ST_H]
        rejected = False  # scipy: no step growth right after a rejection
        i_s = i_s_start
        n_s = sample_t.shape[0]
        while t < t_soft and t < t_end:
            # step size as scipy's _step_impl: within [10 ulp(t), hmax], then land on t_end
            hmin = 10.0 * abs(np.nextafter(t, np.inf) - t)
            if not math.isfinite(h):
                st[ST_T] = t
                st[ST_H] = h
                return FAIL_STEP, n_imp, i_s
            if h > hmax:
                h = hmax
            elif h < hmin:
                if rejected:  # shrunk below the floor by rejections: give up, as scipy does
                    st[ST_T] = t
                    st[ST_H] = h
                    return FAIL_STEP, n_imp, i_s
                h = hmin
            last = False
            if t + h >= t_end:
                h = t_end - t
                last = True
            if st[ST_NACC] + st[ST_NREJ] >= max_steps:
                st[ST_T] = t
                st[ST_H] = h
                return FAIL_BUDGET, n_imp, i_s
            # ---- one step
            if method == RK45:
                en = _step_rk45(t, y, f, h, data, K, ynew, rtol, atol)
                st[ST_NFEV] += 6.0
            else:
                en = _step_dop853(t, y, f, h, data, K, ynew, rtol, atol)
                st[ST_NFEV] += 12.0
            finite = math.isfinite(en)
            if not (en <= 1.0):
                st[ST_NREJ] += 1.0
                rejected = True
                if not finite and not (h > hmin * 10.0):
                    st[ST_T] = t
                    st[ST_H] = h
                    return FAIL_NONFINITE, n_imp, i_s
                fac = MIN_FACTOR if not finite else max(MIN_FACTOR, SAFETY * en**expo)
                h *= fac
                continue
            # ---- accepted: dense output coefficients
            if method == RK45:
                _dense_rk45(y, ynew, h, K, rc)
            else:
                _dense_dop853(t, y, ynew, h, data, K, rc)
                st[ST_NFEV] += 3.0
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
            sprev = _gfun(rc, 0.0, zdum, b0, g0, nq, N, band, 2) if track_stick else 0.0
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
                if track_stick:
                    # bit stick/slip transitions: |bit speed| crossing the Karnopp band
                    ths = theta_end if jbest >= 0 else th
                    scur = _gfun(rc, ths, zdum, b0, g0, nq, N, band, 2)
                    if stick[0] == 0.0 and sprev >= 0.0 and scur < 0.0:
                        stick[0] = 1.0
                        stick[1] = t + h * _root(rc, th_prev, ths, sprev, scur, zdum, b0, g0, nq, N, band, 2)
                    elif stick[0] == 1.0 and sprev < 0.0 and scur >= 0.0:
                        if n_stk >= cap_stk:
                            return FULL, n_imp, i_s
                        stk[n_stk, 0] = stick[1]
                        stk[n_stk, 1] = t + h * _root(rc, th_prev, ths, sprev, scur, zdum, b0, g0, nq, N, band, 2)
                        n_stk += 1
                        stick[0] = 0.0
                        stick[2] = n_stk
                    sprev = scur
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
            fac = MAX_FACTOR if en == 0.0 else min(MAX_FACTOR, SAFETY * en**expo)
            if rejected:
                fac = min(1.0, fac)
            rejected = False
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
                    f[i] = K[last_f, i]
                h = h * fac
            t = t_end if (last and not cut) else t_new
        st[ST_T] = t
        st[ST_H] = h
        return OK, n_imp, i_s

    return numba.njit(cache=True, fastmath=False)(run_chunk)


run_chunk_rk45 = _make_run_chunk(RK45)
run_chunk_dop853 = _make_run_chunk(DOP853)
#: method code -> compiled chunk runner (see ``run_chunk`` inside :func:`_make_run_chunk`)
RUNNERS = {RK45: run_chunk_rk45, DOP853: run_chunk_dop853}
