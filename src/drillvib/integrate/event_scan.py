"""Compiled event scans of one accepted step: wall contacts and Karnopp stick phases.

The events of the compiled loop (:mod:`drillvib.integrate.dopri5`), located on
the interpolant of the step (docs/solver.md, "Contacts: never stepped over,
located").  Each event family is one scan over the same check points
``theta = q / m`` of the step (``m = ceil(h / check_dt)``):

* :func:`scan_contacts` -- per contact station, the gap ``r - Dc`` (its own ``Dc``) (entry:
  crossing upwards, out of contact; exit: downwards, in contact) and ``r dr/dt``
  crossing downwards (deepest penetration).  The earliest entry cuts the step:
  the scan returns where (``theta_end``) and at which check point.
* :func:`scan_sticks` -- ``|bit speed| - stick_band`` (entry into the band:
  crossing downwards; exit: upwards), up to the cut.

A crossing is located by the Illinois method (:func:`root`) on the event
function (:func:`gfun`).  A new event family is one more scan with the same
arguments (the dense coefficients, the step, the check points up to the cut)
and its own state record, called by the loop after :func:`scan_contacts`.

**Steps with nothing to find.** Most steps of a run are far from the wall and
from the stick band, and checking them costs about a third of the run.  Each
scan first bounds its event function over the whole step from the dense
coefficients (:func:`_bound`: for the alternating form of :func:`interp`,
``|p(theta)| <= sum_r |C_r|`` on [0, 1]) and returns at once when the bound
shows that no check point could see a crossing (:func:`_clear_of_wall`,
:func:`_clear_of_band`).  The bound must also cover the rounding of the
checks, which is relative to the magnitudes of the terms they add (where the
modes cancel at a station, these exceed the combined bound): a step is skipped
only when it stays clear by :data:`BOUND_MARGIN` of those magnitudes, far above
the rounding.  So a skipped scan is exactly one that would have found nothing:
the same floating-point results (the golden master of ``tests/test_golden.py``
holds with the same evaluation counts; its trajectories compared equal to the
bit on the development machine).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from drillvib.integrate.steps import interp

__all__ = ["GAP", "PEAK", "BAND", "ContactState", "StickState", "gfun", "root", "scan_contacts", "scan_sticks"]

# event functions of gfun
GAP = 0  # r - Dc at a station
PEAK = 1  # r dr/dt at a station
BAND = 2  # |bit speed| - stick band

#: scan outcome: FULL means a buffer of rows is full (the chunk is re-run with larger buffers)
SCAN_OK = 0
SCAN_FULL = 3

#: relative margin of the whole-step bounds [1], of the magnitudes of the terms the checks add:
#: their rounding is at most (number of terms) x eps ~ 1e-14 of those, so 1e-9 leaves five
#: orders of room
BOUND_MARGIN = 1e-9


class ContactState(NamedTuple):
    """Carried contact state and rows (arrays modified in place by :func:`scan_contacts`)."""

    in_contact: np.ndarray  # (nst,) 1.0 where a station is in contact
    open_imp: np.ndarray  # (nst, 3) of the open impact per station: start, peak time, peak gap
    imp: np.ndarray  # (cap, 5) rows station, start, end, peak time, peak gap
    gprev: np.ndarray  # (nst,) work: gap at the previous check point
    gcur: np.ndarray  # (nst,) work: gap at the current check point
    pprev: np.ndarray  # (nst,) work: r dr/dt at the previous check point
    pcur: np.ndarray  # (nst,) work: r dr/dt at the current check point
    u: np.ndarray  # (4 N,) work: the interpolated lateral coordinates at a check point
    u_end: np.ndarray  # (4 N,) work: the same at a cut


class StickState(NamedTuple):
    """Carried Karnopp stick state of the bit (modified in place by :func:`scan_sticks`)."""

    stick: np.ndarray  # (3,) in the band (1/0), start of the open stick, rows of stk used
    stk: np.ndarray  # (cap, 2) located stick intervals (start, end)


@numba.njit(cache=True, fastmath=False)
def _station(rc, theta, zc, b0, g0, nq, N):
    """(v, w, vdot, wdot) at one station from the interpolant."""
    v = 0.0
    w = 0.0
    vd = 0.0
    wd = 0.0
    for k in range(N):
        v += zc[k] * interp(rc, theta, b0 + k)
        w += zc[k] * interp(rc, theta, g0 + k)
        vd += zc[k] * interp(rc, theta, nq + b0 + k)
        wd += zc[k] * interp(rc, theta, nq + g0 + k)
    return v, w, vd, wd


@numba.njit(cache=True, fastmath=False)
def _modal(rc, theta, b0, g0, nq, N, u):
    """The interpolated lateral coordinates into ``u`` (4N,): beta, gamma, their rates."""
    for k in range(N):
        u[k] = interp(rc, theta, b0 + k)
        u[N + k] = interp(rc, theta, g0 + k)
        u[2 * N + k] = interp(rc, theta, nq + b0 + k)
        u[3 * N + k] = interp(rc, theta, nq + g0 + k)


@numba.njit(cache=True, fastmath=False)
def _gap_peak(u, zc, N, dc):
    """(r - Dc, r dr/dt) at one station from the lateral coordinates ``u`` of :func:`_modal`.

    The same sums, in the same order, as :func:`gfun` on the interpolant: equal to the bit.
    """
    v = 0.0
    w = 0.0
    vd = 0.0
    wd = 0.0
    for k in range(N):
        v += zc[k] * u[k]
        w += zc[k] * u[N + k]
        vd += zc[k] * u[2 * N + k]
        wd += zc[k] * u[3 * N + k]
    return math.sqrt(v * v + w * w) - dc, v * vd + w * wd


@numba.njit(cache=True, fastmath=False)
def gfun(rc, theta, zc, b0, g0, nq, N, dc, which):
    """Event functions: GAP r - Dc, PEAK r dr/dt at a station; BAND |bit speed| - band (dc = band)."""
    if which == BAND:
        return abs(interp(rc, theta, 2 * nq - 1)) - dc
    v, w, vd, wd = _station(rc, theta, zc, b0, g0, nq, N)
    if which == GAP:
        return math.sqrt(v * v + w * w) - dc
    return v * vd + w * wd


@numba.njit(cache=True, fastmath=False)
def root(rc, a, b, ga, gb, zc, b0, g0, nq, N, dc, which):
    """Root of g on [a, b] (theta units) with g(a), g(b) of opposite sign: Illinois method."""
    side = 0
    for _ in range(100):
        if b - a <= 1e-15:
            break
        c = (a * gb - b * ga) / (gb - ga)
        if not (a < c < b):
            c = 0.5 * (a + b)
        gc = gfun(rc, c, zc, b0, g0, nq, N, dc, which)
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
def _bound(rc, i, zc, N):
    """``(B, U)``: B bounds ``|sum_k zc[k] p_{i+k}(theta)|`` over theta in [0, 1], U the magnitudes.

    Each coefficient row r of the combination is c_r = sum_k zc[k] rc[r, i + k]; in the
    alternating form C0 + x (C1 + (1 - x) (C2 + ...)) with x, 1 - x in [0, 1] the
    value is at most B = sum_r |c_r|.  U = sum_r sum_k |zc[k] rc[r, i + k]| >= B is the
    scale of the rounding of the checks' sums.
    """
    b = 0.0
    u = 0.0
    for r in range(rc.shape[0]):
        c = 0.0
        for k in range(N):
            term = zc[k] * rc[r, i + k]
            c += term
            u += abs(term)
        b += abs(c)
    return b, u


@numba.njit(cache=True, fastmath=False)
def _clear_of_wall(rc, data, b0, g0, N, in_contact):
    """True when every station is out of contact and stays clear of the wall over the step.

    The radius at a station is at most sqrt(Bv^2 + Bw^2) with Bv, Bw the bounds of
    :func:`_bound` on its displacements; below its clearance by :data:`BOUND_MARGIN` of
    the magnitudes Uv + Uw (and of the clearance), no check point can see an entry (nor
    is there an exit or a peak to track).  A non-finite coefficient never passes.
    """
    for j in range(data.Zc.shape[0]):
        if in_contact[j] != 0.0:
            return False
        bv, uv = _bound(rc, b0, data.Zc[j], N)
        bw, uw = _bound(rc, g0, data.Zc[j], N)
        dc = data.clr[j]
        if not (math.sqrt(bv * bv + bw * bw) + BOUND_MARGIN * (uv + uw + dc) < dc):
            return False
    return True


@numba.njit(cache=True, fastmath=False)
def _clear_of_band(rc, i, band, in_band):
    """True when the bit speed (component i) cannot cross the stick band over the step.

    With p = C0 + x q(x), |q| <= S = sum_{r >= 1} |C_r|: out of the band it stays out
    when |C0| - S > band, in it it stays in when |C0| + S < band (each by
    :data:`BOUND_MARGIN` of the magnitudes).
    """
    c0 = abs(rc[0, i])
    s = 0.0
    for r in range(1, rc.shape[0]):
        s += abs(rc[r, i])
    room = BOUND_MARGIN * (c0 + s + band)
    if in_band:
        return band - (c0 + s) > room
    return (c0 - s) - band > room


@numba.njit(cache=True, fastmath=False)
def check_points(h, check_dt):
    """Number m of check points of a step of length h [s] (1 without a check interval)."""
    m = int(math.ceil(h / check_dt)) if check_dt > 0.0 else 1
    return m if m >= 1 else 1


@numba.njit(cache=True, fastmath=False)
def scan_contacts(rc, t, h, m, data, nq, cs, n_imp):
    """Wall-contact events of one step; returns (status, theta_end, q_last, entered, n_imp).

    Entries of stations out of contact, exits and deepest penetrations of
    stations in contact, at the check points q / m, q = 1..m.  At the earliest
    entry the scan stops: ``theta_end`` is its place in the step (1.0 if none),
    ``q_last`` the check point where it was found (m if none), and the entering
    station's impact is opened.  Closed impacts are appended to ``cs.imp`` from
    row ``n_imp`` on; ``status`` is SCAN_FULL when it has no room left.
    Each station has its own clearance, ``data.clr[j]``.  At each check point
    the lateral coordinates are interpolated once (:func:`_modal`) and every
    station's gap and approach rate taken from them (:func:`_gap_peak`), not
    each station from the interpolant: the same numbers, at 1 / (2 n_stations)
    of the interpolations.
    """
    M = data.Ka.shape[0]
    N = data.Kl.shape[0]
    b0 = M
    g0 = M + N
    nst = data.Zc.shape[0]
    cap = cs.imp.shape[0]
    in_contact, open_imp, imp = cs.in_contact, cs.open_imp, cs.imp
    gprev, gcur, pprev, pcur = cs.gprev, cs.gcur, cs.pprev, cs.pcur
    if _clear_of_wall(rc, data, b0, g0, N, in_contact):
        return SCAN_OK, 1.0, m, False, n_imp
    theta_end = 1.0
    u, u_end = cs.u, cs.u_end
    _modal(rc, 0.0, b0, g0, nq, N, u)
    for j in range(nst):
        gprev[j], pprev[j] = _gap_peak(u, data.Zc[j], N, data.clr[j])
        pcur[j] = pprev[j]
    th_prev = 0.0
    for q in range(1, m + 1):
        th = q / m
        # earliest entry among stations out of contact in (th_prev, th]
        best = 2.0
        jbest = -1
        _modal(rc, th, b0, g0, nq, N, u)
        for j in range(nst):
            gcur[j], pcur[j] = _gap_peak(u, data.Zc[j], N, data.clr[j])
            if in_contact[j] == 0.0 and gprev[j] <= 0.0 and gcur[j] > 0.0:
                r = root(rc, th_prev, th, gprev[j], gcur[j], data.Zc[j], b0, g0, nq, N, data.clr[j], GAP)
                if r < best:
                    best = r
                    jbest = j
        if jbest >= 0:
            theta_end = best  # the step is cut here; exits/peaks of the others up to it
            _modal(rc, theta_end, b0, g0, nq, N, u_end)
        for j in range(nst):
            if in_contact[j] == 1.0:
                thj = theta_end if jbest >= 0 else th
                if jbest < 0:
                    gj, pj = gcur[j], pcur[j]
                else:
                    gj, pj = _gap_peak(u_end, data.Zc[j], N, data.clr[j])
                # deepest penetration: r rdot crossing downwards
                if pprev[j] > 0.0 and pj <= 0.0:
                    tp = root(rc, th_prev, thj, pprev[j], pj, data.Zc[j], b0, g0, nq, N, data.clr[j], PEAK)
                    gp = gfun(rc, tp, data.Zc[j], b0, g0, nq, N, data.clr[j], GAP)
                    if gp > open_imp[j, 2]:
                        open_imp[j, 1] = t + tp * h
                        open_imp[j, 2] = gp
                # exit
                if gprev[j] > 0.0 and gj <= 0.0:
                    te = root(rc, th_prev, thj, gprev[j], gj, data.Zc[j], b0, g0, nq, N, data.clr[j], GAP)
                    if n_imp >= cap:
                        return SCAN_FULL, theta_end, q, jbest >= 0, n_imp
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
            return SCAN_OK, theta_end, q, True, n_imp
        for j in range(nst):
            gprev[j] = gcur[j]
            pprev[j] = pcur[j]
        th_prev = th
    return SCAN_OK, theta_end, m, False, n_imp


@numba.njit(cache=True, fastmath=False)
def scan_sticks(rc, t, h, m, q_last, theta_end, cut_at_last, data, nq, band, ss):
    """Karnopp stick-band transitions of the bit in one step, up to the cut; returns the status.

    The same check points as :func:`scan_contacts`, q = 1..q_last, the last one
    at ``theta_end`` when the step was cut there (``cut_at_last``).  An entry
    opens a stick (``ss.stick``), an exit closes it into a row of ``ss.stk``.
    """
    stick, stk = ss.stick, ss.stk
    if _clear_of_band(rc, 2 * nq - 1, band, stick[0] == 1.0):
        return SCAN_OK
    zdum = data.Zc[0]
    M = data.Ka.shape[0]
    N = data.Kl.shape[0]
    b0 = M
    g0 = M + N
    n_stk = int(stick[2])
    cap_stk = stk.shape[0]
    sprev = gfun(rc, 0.0, zdum, b0, g0, nq, N, band, BAND)
    th_prev = 0.0
    for q in range(1, q_last + 1):
        th = q / m
        ths = theta_end if (cut_at_last and q == q_last) else th
        scur = gfun(rc, ths, zdum, b0, g0, nq, N, band, BAND)
        if stick[0] == 0.0 and sprev >= 0.0 and scur < 0.0:
            stick[0] = 1.0
            stick[1] = t + h * root(rc, th_prev, ths, sprev, scur, zdum, b0, g0, nq, N, band, BAND)
        elif stick[0] == 1.0 and sprev < 0.0 and scur >= 0.0:
            if n_stk >= cap_stk:
                return SCAN_FULL
            stk[n_stk, 0] = stick[1]
            stk[n_stk, 1] = t + h * root(rc, th_prev, ths, sprev, scur, zdum, b0, g0, nq, N, band, BAND)
            n_stk += 1
            stick[0] = 0.0
            stick[2] = n_stk
        sprev = scur
        th_prev = th
    return SCAN_OK
