"""What the integration paths share: the step bound and budget, the contact bound, event pairing.

**The step bound and the budget mean the same on every path** (docs/solver.md):

* ``max_step`` [s] (``solver.max_step``) is an upper bound on every step of
  every path; 0 means no bound of the user's own.  A path adds the bound that
  its event location needs (:func:`step_bound`): the SciPy path sees events
  only as sign changes between step ends, so its steps are also bounded by the
  shortest Hertz contact (:func:`auto_max_step`); the compiled path checks its
  interpolant inside each step and needs no bound.  The bound applied is
  recorded (``attrs["max_step_s"]``, inf: none).
* The step budget ``max_steps`` counts attempted steps, accepted plus rejected
  (as diffrax's ``max_steps``); by default :func:`step_budget` of
  ``solver.max_steps_per_second``.  When it is spent the run stops with
  :attr:`~drillvib.integrate.status.Status.STEP_BUDGET_SPENT` and keeps what it
  computed.
"""

from __future__ import annotations

import math
import signal
import threading

import numpy as np

from drillvib.model.assembly import Model
from drillvib.model.record import COUPLED, KARNOPP

__all__ = [
    "DeferredInterrupt",
    "APPROACH_SPEED_BOUND",
    "MIN_STEP_BUDGET",
    "auto_max_step",
    "locates_sticks",
    "hertz_contact_duration",
    "pair_events",
    "pair_sticks",
    "step_bound",
    "step_budget",
]

#: approach speed [m/s] used to bound the shortest contact; 10 m/s is far above
#: any whirl speed of the span (Omega (Dc + R) is below 3 m/s for the preset).
APPROACH_SPEED_BOUND = 10.0
#: the smallest step budget [1]: a short run is never stopped by the per-second rate
MIN_STEP_BUDGET = 1000.0


def hertz_contact_duration(mass: float, stiffness: float, speed: float) -> float:
    """Duration of an elastic Hertz impact, F = K d^{3/2} [s].

    .. math:: t_c = 2.868 \\left(\\frac{m^2}{K^2 v}\\right)^{1/5}

    (Goldsmith 1960, ch. 4; the paper's ref. [13]).
    """
    return 2.868 * (mass**2 / (stiffness**2 * speed)) ** 0.2


def auto_max_step(model: Model) -> float:
    """Largest step that cannot jump over a whole contact [s].

    The shortest contact is that of the lightest modal mass seen at a station
    at the approach speed bound; with the step no longer than it, at least one
    Runge-Kutta stage lies inside any contact, the error estimate sees the
    force and the step is rejected and refined.  Infinite without contact
    stiffness.
    """
    d = model.data
    # station j: modal mass 1 / (z_j^T M^-1 z_j) against its own stiffness; a station without any has no bound
    bounds = [hertz_contact_duration(1.0 / float(z @ d.Ml_inv @ z), kh, APPROACH_SPEED_BOUND)
              for z, kh in zip(d.Zc, d.khz) if kh > 0.0]  # fmt: skip
    return min(bounds) if bounds else math.inf


def locates_sticks(model: Model) -> bool:
    """Whether a path locates stick phases: the Karnopp stick band of the coupled model (both paths)."""
    p = model.data.p
    return p.kind == COUPLED and p.stick_model == KARNOPP


def step_bound(max_step: float, contact_bound: float = math.inf) -> float:
    """The step bound a path applies [s]: ``max_step`` (0: none) and the path's own contact bound.

    Parameters
    ----------
    max_step : the user's bound [s]; 0 means none.
    contact_bound : the bound the path's event location needs [s] (inf: none).
    """
    if max_step < 0.0 or math.isnan(max_step):
        raise ValueError(f"max_step = {max_step}: must be >= 0 (0: no bound)")
    return min(max_step if max_step > 0.0 else math.inf, contact_bound)


def step_budget(max_steps_per_second: float, duration: float) -> float:
    """Default step budget [1]: ``max(1000, max_steps_per_second * duration)``."""
    return max(MIN_STEP_BUDGET, max_steps_per_second * duration)


def pair_events(model: Model, y0, entries, exits, peaks_t, peaks_y) -> np.ndarray:
    """Impact rows from located entries, exits and radial-velocity zeros, per station.

    An impact opens at an entry (or at t = 0 if the run starts in contact) and
    closes at the next exit; its peak is the deepest of the radial-velocity
    zero crossings inside it.
    """
    d = model.data
    lay = model.layout
    rows = []
    for j in range(d.Zc.shape[0]):
        z = d.Zc[j]
        Dc = d.clr[j]  # the station's own clearance
        r0 = np.hypot(z @ y0[lay.beta], z @ y0[lay.gamma])
        intervals = _intervals(r0 > Dc, entries[j], exits[j])
        pt, py = peaks_t[j], peaks_y[j]
        pr = np.hypot(py[:, lay.beta] @ z, py[:, lay.gamma] @ z) if len(pt) else np.zeros(0)
        for a, b in intervals:
            inside = (pt >= a) & (pt <= (b if np.isfinite(b) else np.inf)) & (pr > Dc)
            if inside.any():
                i = np.flatnonzero(inside)[np.argmax(pr[inside])]
                rows.append((j, a, b, pt[i], pr[i] - Dc))
            else:
                rows.append((j, a, b, np.nan, np.nan))
    rows.sort(key=lambda r: r[1])
    return np.array(rows, dtype=float).reshape(-1, 5)


def pair_sticks(stuck_at_start: bool, entries, exits) -> np.ndarray:
    """Stick intervals (start, end [s]; end NaN: still stuck) from located band entries and exits.

    A stick opens at an entry into the band ``|bit speed| < stick_band`` (or at
    t = 0 if the run starts in it) and closes at the next exit, as the compiled
    loop pairs them.
    """
    return np.array(_intervals(stuck_at_start, entries, exits), dtype=float).reshape(-1, 2)


def _intervals(open_at_start: bool, entries, exits) -> list[tuple[float, float]]:
    """(start, end) intervals from entry and exit times: one opens at an entry (or at t = 0) and closes
    at the next exit; one still open at the end has end NaN.  An entry inside an interval, or an exit
    outside one, is passed over."""
    marks = sorted([(float(t), 1) for t in entries] + [(float(t), -1) for t in exits])
    start = 0.0 if open_at_start else None
    rows = []
    for t, kind in marks:
        if kind == 1 and start is None:
            start = t
        elif kind == -1 and start is not None:
            rows.append((start, t))
            start = None
    if start is not None:
        rows.append((start, math.nan))
    return rows


class DeferredInterrupt:
    """SIGINT deferred to the integrator's next check (main thread, Python's default handler only).

    Used as a context manager: inside it, a SIGINT sets :attr:`hit` instead of
    raising; each path then stops at its next chance with everything it
    accepted (the compiled path at the end of the chunk in progress, the scipy
    path after its current step, through a terminal event) and returns
    :attr:`Status.INTERRUPTED`.  A handler of the caller's (the CLI's) is left
    in place: the caller stops the run through its progress callback.
    """

    def __init__(self):
        self.hit = False
        self._old = None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread() and (
            signal.getsignal(signal.SIGINT) is signal.default_int_handler
        ):
            self._old = signal.signal(signal.SIGINT, self._note)
        return self

    def _note(self, signum, frame):
        self.hit = True

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False
