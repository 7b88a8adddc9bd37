"""The gyroscopic whirl eigenproblem of the linear span: one solver for every analysis.

.. math::
   :label: whirl

   (K - \\omega^2 M_l + 2 \\Omega \\omega G_r)\\, a = 0   \\qquad \\text{(eq. campbell, docs/analysis-linear.md §1)}

===========================  ===================================================
function                     solves
===========================  ===================================================
whirl_modes                  eq. (whirl) at one speed: roots and mode vectors
signed_whirl_roots           eq. (whirl) at one speed: signed roots only
synchronous_speeds           r Omega = w_f(Omega) or w_b(Omega), exactly
parametric_speed             n Omega = w_f,k(Omega) + w_b,k(Omega), exactly
whirl_frequencies            the roots of an assembled model at one speed
critical_whirl_speeds        Omega = w_f(Omega): the unbalance resonances
===========================  ===================================================

Every root of eq. (whirl) comes from one generalized eigenproblem, the
first-order pencil of :func:`_pencil` (Campbell, Floquet, the critical-speed
table and ``drillvib modes`` all read it); the speed conditions with a linear
speed dependence reduce to a symmetric problem, solved exactly.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.optimize

from drillvib.model.assembly import Model
from drillvib.model.statics import lateral_stiffness

__all__ = [
    "DIRECTIONS", "whirl_modes", "signed_whirl_roots", "synchronous_speeds", "parametric_speed",
    "whirl_frequencies", "critical_whirl_speeds",
]  # fmt: skip

DIRECTIONS = ("forward", "backward")


def _pencil(K: np.ndarray, M: np.ndarray, G: np.ndarray, rotary_speed: float, vectors: bool):
    """Eigenvalues (and right vectors) of eq. (whirl) as ``A z = w B z``, z = [a, w a]."""
    n = K.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [K, 2.0 * rotary_speed * G]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    return scipy.linalg.eig(A, B, right=vectors)


def whirl_modes(K: np.ndarray, M: np.ndarray, G: np.ndarray, rotary_speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Roots and mode vectors of eq. (whirl) at one speed.

    Parameters
    ----------
    K, M, G : (N, N) stiffness [N/m], mass [kg], gyroscopic matrix [kg]
    rotary_speed : Omega [rad/s]

    Returns
    -------
    freq : (2, N) whirl frequencies [rad/s], row 0 forward, row 1 backward (magnitudes), ascending
    vec : (2, N, N) mode vectors ``vec[d, :, j]`` (modal amplitudes), ``a^T M a = 1``, the
        largest component positive

    Raises ``ValueError`` if a root is complex (the span is not stable under P0).
    """
    n = K.shape[0]
    w, z = _pencil(K, M, G, rotary_speed, True)
    if np.any(np.abs(w.imag) > 1e-9 * np.max(np.abs(w))) or np.any(~np.isfinite(w)):
        raise ValueError("whirl_modes: complex roots, the span is not stable under P0 (buckled?)")
    w = w.real
    freq = np.empty((2, n))
    vec = np.empty((2, n, n))
    for d, sel in enumerate((w > 0.0, w < 0.0)):
        idx = np.flatnonzero(sel)
        if idx.size != n:
            raise ValueError(f"whirl_modes: {idx.size} {DIRECTIONS[d]} roots, expected {n}")
        idx = idx[np.argsort(np.abs(w[idx]))]
        freq[d] = np.abs(w[idx])
        for j, k in enumerate(idx):
            a = z[:n, k]
            a = a / a[np.argmax(np.abs(a))]  # a real vector up to a complex factor
            a = a.real / math.sqrt(a.real @ M @ a.real)
            vec[d, :, j] = a if a[np.argmax(np.abs(a))] > 0 else -a
    return freq, vec


def signed_whirl_roots(K: np.ndarray, M: np.ndarray, G: np.ndarray, rotary_speed: float) -> np.ndarray:
    """Roots w of eq. (whirl) at one speed, signed [rad/s]: forward (>= 0) ascending, then backward (< 0) by |w|.

    The real parts of the eigenvalues, without the check of :func:`whirl_modes`
    (a buckled span gives complex roots; their real parts are returned).
    """
    r = np.real(_pencil(K, M, G, rotary_speed, False))
    return np.concatenate([np.sort(r[r >= 0.0]), -np.sort(-r[r < 0.0])])


def synchronous_speeds(K: np.ndarray, M: np.ndarray, G: np.ndarray, order: float = 1.0, direction: float = 1.0):
    """Frequencies w [rad/s] where ``order * Omega = w`` meets a whirl branch, Omega = w / order.

    With ``w = r Omega`` eq. (whirl) becomes ``(K - w^2 (M -/+ 2 G / r)) a = 0``
    (``direction`` +1: forward branches, -1: backward), a symmetric problem solved
    exactly.  Returns an empty array where ``M - 2 G / r`` is not positive definite
    (no such crossing).
    """
    try:
        w2 = scipy.linalg.eigh(K, M - direction * 2.0 * G / order, eigvals_only=True)
    except np.linalg.LinAlgError:
        return np.array([])
    return np.sqrt(np.clip(w2, 0.0, None))


def parametric_speed(K: np.ndarray, M: np.ndarray, G: np.ndarray, order: int, mode: int = 0) -> float:
    """The speed Omega [rad/s] with ``order * Omega = w_f,k(Omega) + w_b,k(Omega)``, k = ``mode``.

    The principal parametric resonance of branch pair k (k-th forward and
    backward roots by ascending frequency) under a forcing at ``order * Omega``;
    ``2 w_k / order`` without gyroscopics.  Solved exactly on eq. (whirl) by
    Brent's method (xtol 1e-12 rad/s, rtol 1e-14); NaN if no root is bracketed
    below 2^30 times the first guess.
    """

    def h(om):
        f, _ = whirl_modes(K, M, G, om)
        return order * om - (f[0, mode] + f[1, mode])

    hi = 4.0 * whirl_modes(K, M, G, 0.0)[0][0, mode] / order
    for _ in range(30):
        if h(hi) > 0.0:
            return float(scipy.optimize.brentq(h, 0.0, hi, xtol=1e-12, rtol=1e-14))
        hi *= 2.0
    return math.nan


def whirl_frequencies(model: Model, rotary_speed: float) -> tuple[np.ndarray, np.ndarray]:
    """(backward, forward) lateral whirl frequencies at spin ``rotary_speed`` [rad/s].

    With beta = a cos(w t), gamma = a sin(w t) the linear span obeys eq.
    (whirl): positive roots w are forward whirl, negative roots backward whirl
    (returned as magnitudes), both ascending.  Solved by :func:`whirl_modes`.
    """
    freq, _ = whirl_modes(lateral_stiffness(model), model.Ml, model.data.Gr, rotary_speed)
    return freq[1], freq[0]


def critical_whirl_speeds(model: Model) -> np.ndarray:
    """Speeds where forward whirl is synchronous with the spin, w_f(Omega) = Omega [rad/s].

    (K - Omega^2 (M_l - 2 G_r)) a = 0: the unbalance resonances
    (:func:`synchronous_speeds` with order 1, forward).
    """
    return synchronous_speeds(lateral_stiffness(model), model.Ml, model.data.Gr, 1.0, 1.0)
