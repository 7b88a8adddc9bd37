"""What the integration paths share: the raw result and the contact step bound."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drillvib.model.assembly import Model

#: approach speed [m/s] used to bound the shortest contact; 10 m/s is far above
#: any whirl speed of the span (Omega (Dc + R) is below 3 m/s for the preset).
APPROACH_SPEED_BOUND = 10.0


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
    force and the step is rejected and refined.
    """
    d = model.data
    kh = model.config.contact.hertz_stiffness
    if kh == 0.0:  # no contact stiffness
        return math.inf
    # modal mass seen at station j: 1 / (z_j^T M^-1 z_j)
    m_eff = min(1.0 / float(z @ d.Ml_inv @ z) for z in d.Zc)
    return hertz_contact_duration(m_eff, kh, APPROACH_SPEED_BOUND)


@dataclass
class Integration:
    """Raw output of an integration path (before it becomes a Dataset)."""

    t: np.ndarray
    y: np.ndarray  # (n_samples, n_state)
    impacts: np.ndarray  # (n, 5) rows: station, start, end (NaN: open), peak time, peak penetration
    n_entries: int = 0  # located contact entries (== rows, but for an impact open at t = 0)
    sticks: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # bit stick intervals (Karnopp)
    status: int = 0  # 0 finished, -1 solver failure, -2 interrupted
    message: str = ""
    t_reached: float = 0.0  # last time with a good state (end of run, or last sample before a failure)
    y_reached: np.ndarray = field(default_factory=lambda: np.zeros(0))
    t_failed: float = math.nan  # time of the solver's last evaluation when it failed
    nfev: int = 0
    n_steps: int = -1  # accepted steps (-1: not reported by the path)
    n_rejected: int = -1
    wall_time: float = 0.0
    method: str = ""




def pair_events(model: Model, y0, entries, exits, peaks_t, peaks_y) -> np.ndarray:
    """Impact rows from located entries, exits and radial-velocity zeros, per station.

    An impact opens at an entry (or at t = 0 if the run starts in contact) and
    closes at the next exit; its peak is the deepest of the radial-velocity
    zero crossings inside it.
    """
    d = model.data
    Dc = model.config.contact.clearance
    lay = model.layout
    rows = []
    for j in range(d.Zc.shape[0]):
        z = d.Zc[j]
        r0 = np.hypot(z @ y0[lay.beta], z @ y0[lay.gamma])
        marks = sorted([(t, 1) for t in entries[j]] + [(t, -1) for t in exits[j]])
        start = 0.0 if r0 > Dc else None
        intervals = []
        for t, kind in marks:
            if kind == 1 and start is None:
                start = t
            elif kind == -1 and start is not None:
                intervals.append((start, t))
                start = None
        if start is not None:
            intervals.append((start, np.nan))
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
