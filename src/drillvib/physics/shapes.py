"""Assumed-mode shape functions (eqs. 16-17) and Gauss quadrature on the string.

Coordinates (docs/model.md §1): ``x`` runs from the hook (x = 0, fixed) down to
the bit (x = l, free, loaded by the bit force); ``s = l - x`` is the distance
above the bit.  The lateral span is 0 <= s <= l1.

The shapes are amplitude-normalised (largest value 1) instead of the paper's
mass normalisation ``sqrt(2/(rho A L))``: the generalised coordinates then are
displacements in metres (alpha_1 is the bit's axial displacement, beta_1 the
mid-span deflection).  The equations of motion are the same up to a scaling of
each coordinate; the modal masses are computed by quadrature instead.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.polynomial.legendre import leggauss


def axial_shape(x: np.ndarray, i: int, length: float) -> np.ndarray:
    """Fixed-free bar mode ``sin((2i-1) pi x / (2 l))`` (eq. 16, i >= 1) [-]."""
    return np.sin((2 * i - 1) * np.pi * np.asarray(x) / (2.0 * length))


def axial_shape_dx(x: np.ndarray, i: int, length: float) -> np.ndarray:
    """d/dx of :func:`axial_shape` [1/m]."""
    k = (2 * i - 1) * np.pi / (2.0 * length)
    return k * np.cos(k * np.asarray(x))


def axial_shape_dx_above_bit(s: np.ndarray, i: int, length: float) -> np.ndarray:
    """d/dx of :func:`axial_shape` at x = l - s, written without cancellation [1/m].

    cos(k (l - s)) = (-1)^(i+1) sin(k s) for k = (2i-1) pi / (2l): near the bit the
    direct form evaluates the cosine next to its zero and loses ~eps l / s relative.
    """
    k = (2 * i - 1) * np.pi / (2.0 * length)
    return (-1.0) ** (i + 1) * k * np.sin(k * np.asarray(s))


def lateral_shape(s: np.ndarray, k: int, span: float) -> np.ndarray:
    """Simply supported beam mode ``sin(k pi s / l1)`` (eq. 17, k >= 1) [-]."""
    return np.sin(k * np.pi * np.asarray(s) / span)


def lateral_shape_ds(s: np.ndarray, k: int, span: float) -> np.ndarray:
    """d/ds of :func:`lateral_shape` [1/m]."""
    q = k * np.pi / span
    return q * np.cos(q * np.asarray(s))


def lateral_shape_dss(s: np.ndarray, k: int, span: float) -> np.ndarray:
    """d^2/ds^2 of :func:`lateral_shape` [1/m^2]."""
    q = k * np.pi / span
    return -(q**2) * np.sin(q * np.asarray(s))


@functools.lru_cache(maxsize=64)
def legendre_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """NumPy's ``leggauss(n)`` on [-1, 1], computed once per ``n`` (read-only arrays).

    A model's assembly asks for the same few rules again and again, and ``leggauss``
    evaluates Legendre series each time: it was 0.6 ms of a 1 ms assembly, paid by every
    case of a sweep.
    """
    xi, wi = leggauss(n)
    xi.flags.writeable = False
    wi.flags.writeable = False
    return xi, wi


def gauss(a: float, b: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n``-point Gauss-Legendre nodes and weights on [a, b]."""
    xi, wi = legendre_rule(n)
    half = 0.5 * (b - a)
    return a + half * (xi + 1.0), half * wi
