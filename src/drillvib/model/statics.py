"""The static state of the assembled model under the static weight on bit P0.

One definition of the static axial state and of the linear lateral stiffness
about it, used by the assembly (modal damping), the initial state and every
linear analysis (docs/model.md §5).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the assembly imports this module
    from drillvib.model.assembly import Model

__all__ = ["static_axial_coordinates", "static_lateral_stiffness", "static_axial_state", "lateral_stiffness"]


def static_axial_coordinates(Ka: np.ndarray, bphi: np.ndarray, p0: float, p_balance: float) -> np.ndarray:
    """Static axial modal coordinates alpha_st [m]: K_a alpha = (P0 - P_bal) phi(l - l1).

    ``p_balance`` is the part of P0 that the string's own weight balances
    (P0 when ``model.static_axial_equilibrium``, else 0).
    """
    return np.linalg.solve(Ka, (p0 - p_balance) * bphi)


def static_lateral_stiffness(
    Kl: np.ndarray, Gl: np.ndarray, Zsq: np.ndarray, wEA: np.ndarray, Fsq: np.ndarray, alpha_st: np.ndarray, p0: float
) -> np.ndarray:
    """Linear non-rotating lateral stiffness about the static state [N/m].

    .. math:: K = K_l + P_0 G_l + \\int EA\\,\\varepsilon_{st}\\, z' z'^T ds

    with the static strain eps_st = Fsq alpha_st at the span quadrature points
    (``wEA`` holds weight * EA there).
    """
    return Kl + p0 * Gl + (Zsq.T * (wEA * (Fsq @ alpha_st))) @ Zsq


def static_axial_state(model: Model) -> np.ndarray:
    """Static axial modal coordinates alpha_st of an assembled model under P0 [m].

    Zero when the string's weight balances P0 (``model.static_axial_equilibrium``).
    """
    p = model.data.p
    return static_axial_coordinates(model.data.Ka, model.data.bphi, p.wob_static, p.wob_balance)


def lateral_stiffness(model: Model) -> np.ndarray:
    """Linear lateral stiffness of an assembled model about its static state [N/m]."""
    d = model.data
    return static_lateral_stiffness(d.Kl, d.Gl, d.Zsq, d.wEA, d.Fsq, static_axial_state(model), d.p.wob_static)
