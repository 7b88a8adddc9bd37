"""The gyroscopic whirl eigenproblem of the linear span: one solver for every analysis.

.. math:: (K - \\omega^2 M_l + 2 \\Omega \\omega G_r)\\, a = 0   \\qquad \\text{(eq. campbell, docs/analysis-linear.md)}

:func:`whirl_modes` solves it at one speed (the Campbell diagram tracks its
branches); :func:`whirl_frequencies` and :func:`critical_whirl_speeds` are
read off the same problem.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from drillvib.model.assembly import Model
from drillvib.model.statics import lateral_stiffness

__all__ = ["DIRECTIONS", "whirl_modes", "whirl_frequencies", "critical_whirl_speeds"]

DIRECTIONS = ("forward", "backward")


def whirl_modes(K: np.ndarray, M: np.ndarray, G: np.ndarray, rotary_speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Roots and mode vectors of eq. (campbell) at one speed.

    Parameters
    ----------
    K, M, G : (N, N) stiffness [N/m], mass [kg], gyroscopic matrix [kg]
    rotary_speed : Omega [rad/s]

    Returns
    -------
    freq : (2, N) whirl frequencies [rad/s], row 0 forward, row 1 backward (magnitudes), ascending
    vec : (2, N, N) mode vectors ``vec[d, :, j]`` (modal amplitudes), ``a^T M a = 1``, the
        largest component positive
    """
    n = K.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [K, 2.0 * rotary_speed * G]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    w, z = scipy.linalg.eig(A, B)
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


def whirl_frequencies(model: Model, rotary_speed: float) -> tuple[np.ndarray, np.ndarray]:
    """(backward, forward) lateral whirl frequencies at spin ``rotary_speed`` [rad/s].

    With beta = a cos(w t), gamma = a sin(w t) the linear span obeys
    (K - w^2 M_l + 2 Omega w G_r) a = 0: positive roots w are forward whirl,
    negative roots backward whirl (returned as magnitudes), both ascending.
    Solved by :func:`whirl_modes`.
    """
    freq, _ = whirl_modes(lateral_stiffness(model), model.Ml, model.data.Gr, rotary_speed)
    return freq[1], freq[0]


def critical_whirl_speeds(model: Model) -> np.ndarray:
    """Speeds where forward whirl is synchronous with the spin, w_f(Omega) = Omega [rad/s].

    (K - Omega^2 (M_l - 2 G_r)) a = 0: the unbalance resonances.
    """
    w2 = scipy.linalg.eigh(lateral_stiffness(model), model.Ml - 2.0 * model.data.Gr, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0.0, None))
