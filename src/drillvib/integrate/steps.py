"""Compiled Runge-Kutta steps and their dense output: Dormand-Prince 5(4) and 8(5,3).

The step of the compiled loop (:mod:`drillvib.integrate.dopri5`).  The method
is exactly SciPy's: ``RK45`` is the Dormand-Prince 5(4) pair with local
extrapolation, the RMS error norm of ``err / (atol + rtol max(|y|, |y_new|))``;
``DOP853`` is Hairer's 8(5,3) pair with SciPy's error estimate.  Dense output:
Hairer's 4th-order ``contd5`` for RK45, DOP853's 7th-order interpolant.  The
tableaus come from SciPy's public classes (:mod:`drillvib.integrate.tableaus`).

Every stage is one call of the vector field ``rhs_into(t, y, data, out, w)``
(:func:`drillvib.model.kernels.rhs_into`) in :func:`stages`: the steps know
nothing of the model but ``data`` and its work array ``w``, which they pass
through.  Nothing here allocates: the stages are written into the rows of
``K`` and the stage states into a buffer of the caller's.
"""

from __future__ import annotations

import math

import numba

from drillvib.integrate.tableaus import CONTD5, DOP853_TABLEAU, RK45_A, RK45_C, RK45_E
from drillvib.model.kernels import rhs_into

__all__ = ["interp", "dense", "stages", "step_rk45", "dense_rk45", "step_dop853", "dense_dop853"]

# the tableaus as module globals (Numba freezes them as constants)
D1, D3, D4, D5, D6, D7 = CONTD5
D8_A, D8_B, D8_C, D8_E3, D8_E5, D8_D = DOP853_TABLEAU


@numba.njit(cache=True, fastmath=False)
def interp(rc, theta, i):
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
def dense(rc, theta, out):
    """The whole state at t + theta h from the dense coefficients rc (k, n)."""
    for i in range(out.shape[0]):
        out[i] = interp(rc, theta, i)


@numba.njit(cache=True, fastmath=False)
def stages(t, y, h, data, K, A, C, first, last, yt, w):
    """Runge-Kutta stages K[first..last-1] = rhs(t + C_s h, y + h sum_j A_sj K_j, data).

    ``yt`` (n,) receives each stage's state (the last one's is left in it); ``w`` is the
    right-hand side's work array (:func:`drillvib.model.kernels.work_size`).
    """
    n = y.shape[0]
    for s_ in range(first, last):
        for i in range(n):
            acc = 0.0
            for j in range(s_):
                acc += K[j, i] * A[s_, j]
            yt[i] = y[i] + h * acc
        rhs_into(t + C[s_] * h, yt, data, K[s_], w)


@numba.njit(cache=True, fastmath=False)
def step_rk45(t, y, f, h, data, K, ynew, rtol, atol, w):
    """One Dormand-Prince 5(4) step: K[0..6] = stages (K[6] = f(t+h, ynew)); returns the error norm.

    The stages are evaluated in ``ynew``: row 6 of A is B, so the last stage point is y_new.

    Written as a loop over the tableau rows (one call site of the right-hand side keeps the
    compiled code, and the Numba compile time, small).
    """
    n = y.shape[0]
    for i in range(n):
        K[0, i] = f[i]
    stages(t, y, h, data, K, RK45_A, RK45_C, 1, 7, ynew, w)  # K[6] = f(t + h, y_new)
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
def dense_rk45(t, y, ynew, h, data, K, rc, yt, w):
    """Hairer's contd5 coefficients of the last RK45 step (no extra evaluation)."""
    for i in range(y.shape[0]):
        dy = ynew[i] - y[i]
        bspl = h * K[0, i] - dy
        rc[0, i] = y[i]
        rc[1, i] = dy
        rc[2, i] = bspl
        rc[3, i] = dy - h * K[6, i] - bspl
        rc[4, i] = h * (D1 * K[0, i] + D3 * K[2, i] + D4 * K[3, i] + D5 * K[4, i] + D6 * K[5, i] + D7 * K[6, i])


@numba.njit(cache=True, fastmath=False)
def step_dop853(t, y, f, h, data, K, ynew, rtol, atol, w):
    """One DOP853 step (scipy's rk_step + _estimate_error_norm): K[0..12]; returns the error norm.

    The stages are evaluated in ``ynew`` before it receives y_new.
    """
    n = y.shape[0]
    for i in range(n):
        K[0, i] = f[i]
    stages(t, y, h, data, K, D8_A, D8_C, 1, 12, ynew, w)
    for i in range(n):
        acc = 0.0
        for j in range(12):
            acc += K[j, i] * D8_B[j]
        ynew[i] = y[i] + h * acc
    rhs_into(t + h, ynew, data, K[12], w)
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
def dense_dop853(t, y, ynew, h, data, K, rc, yt, w):
    """DOP853's 7th-order dense output: 3 extra stages (their states in ``yt``), then scipy's F rows (rc[1..7])."""
    n = y.shape[0]
    stages(t, y, h, data, K, D8_A, D8_C, 13, 16, yt, w)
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
