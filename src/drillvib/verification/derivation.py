"""Independent symbolic derivation of the one-mode equations of motion (SymPy).

This package re-derives, from the energies and virtual works of docs/model.md
§2, the equations of motion of both models for one axial and one lateral mode
per direction (M = N = 1):

* ``"axial-lateral"``: q = (alpha, beta, gamma), spin angle theta = Omega t
  prescribed;
* ``"coupled"``: q = (alpha, beta, gamma, phi_T, lambda), theta = lambda.

Nothing here is taken from :mod:`drillvib.model.kernels`: the shape integrals are
done exactly by SymPy on the two-section string (collar on 0 <= s <= l1, pipe
on l1 <= s <= l, s = l - x the distance above the bit), Lagrange's equations
(eq. 11) are formed by differentiating T and V, and the non-conservative
forces come from their virtual work (partial velocities).  The result is

    M(t, q) qddot = f(t, q, qdot)

with the mass matrix ``M = d2T / dqdot2`` and the forcing split into named
parts (one per energy term or force), so that a test can compare it, term by
term or as accelerations, with the coded right-hand side.

This module is the entry point: it re-exports the public names of the modules
that hold them (:mod:`~drillvib.verification.symbols`,
:mod:`~drillvib.verification.coefficients`, :mod:`~drillvib.verification.forces`,
:mod:`~drillvib.verification.equations`, :mod:`~drillvib.verification.numeric`)
and prints the equations in LaTeX (``python -m drillvib.verification.derivation``).

Public API
----------
:func:`derive`             cached :class:`Derivation` of one model (SymPy objects)
:func:`coefficients`       exact one-mode modal coefficients (SymPy expressions)
:func:`compact_equations`  the same equations written with named coefficients
:func:`parameter_values`   numbers for the parameter symbols, from a Config
:func:`coefficient_values` the modal coefficients evaluated for a Config
:func:`numeric`            lambdified M(t, q, qd), f(t, q, qd), qddot, dy/dt
:func:`whirl_frequencies`  forward/backward whirl of the linearised derivation

Everything is SI.  SymPy is an optional dependency, the extra ``verify``
(``pip install drillvib[verify]``; the ``test`` extra has it too): without it,
importing this module raises one ImportError that says so.  Nothing outside
:mod:`drillvib.verification` imports SymPy, and the package never imports
this module itself.
"""

from __future__ import annotations

from drillvib.verification.coefficients import coefficients as coefficients
from drillvib.verification.equations import FLIPPABLE as FLIPPABLE
from drillvib.verification.equations import Derivation as Derivation
from drillvib.verification.equations import compact_equations as compact_equations
from drillvib.verification.equations import derive as derive
from drillvib.verification.forces import axial_force as axial_force
from drillvib.verification.forces import bit_torque as bit_torque
from drillvib.verification.forces import contact_quantities as contact_quantities
from drillvib.verification.forces import spin as spin
from drillvib.verification.numeric import NumericEOM as NumericEOM
from drillvib.verification.numeric import coefficient_values as coefficient_values
from drillvib.verification.numeric import numeric as numeric
from drillvib.verification.numeric import parameter_values as parameter_values
from drillvib.verification.numeric import whirl_frequencies as whirl_frequencies
from drillvib.verification.symbols import KINDS as KINDS
from drillvib.verification.symbols import LATEX_NAMES as LATEX_NAMES
from drillvib.verification.symbols import S_CONTACT as S_CONTACT
from drillvib.verification.symbols import C as C
from drillvib.verification.symbols import P as P
from drillvib.verification.symbols import alpha as alpha
from drillvib.verification.symbols import alpha_d as alpha_d
from drillvib.verification.symbols import alpha_dd as alpha_dd
from drillvib.verification.symbols import beta as beta
from drillvib.verification.symbols import beta_d as beta_d
from drillvib.verification.symbols import beta_dd as beta_dd
from drillvib.verification.symbols import gamma as gamma
from drillvib.verification.symbols import gamma_d as gamma_d
from drillvib.verification.symbols import gamma_dd as gamma_dd
from drillvib.verification.symbols import lam as lam
from drillvib.verification.symbols import lam_d as lam_d
from drillvib.verification.symbols import lam_dd as lam_dd
from drillvib.verification.symbols import phi_shape as phi_shape
from drillvib.verification.symbols import phiT as phiT
from drillvib.verification.symbols import phiT_d as phiT_d
from drillvib.verification.symbols import phiT_dd as phiT_dd
from drillvib.verification.symbols import s as s
from drillvib.verification.symbols import t as t
from drillvib.verification.symbols import x as x
from drillvib.verification.symbols import zeta_shape as zeta_shape
from drillvib.verification.sympy_required import sp

__all__ = [
    "P",
    "KINDS",
    "Derivation",
    "NumericEOM",
    "derive",
    "coefficients",
    "compact_equations",
    "parameter_values",
    "coefficient_values",
    "numeric",
    "whirl_frequencies",
    "latex_equations",
    "latex_coefficients",
    "FLIPPABLE",
]


def latex_equations(kind: str = "coupled") -> list[str]:
    """LaTeX of :func:`compact_equations` (one string per equation, = 0)."""
    return [sp.latex(e, symbol_names=LATEX_NAMES) + " = 0" for e in compact_equations(kind)]


def latex_coefficients() -> dict[str, str]:
    """LaTeX of the exact coefficient formulas."""
    return {k: sp.latex(v, symbol_names=LATEX_NAMES) for k, v in coefficients().items()}


if __name__ == "__main__":  # pragma: no cover - print the equations for docs/model.md
    for k, v in latex_coefficients().items():
        print(f"{k} = {v}")
    for kd in KINDS:
        print(kd)
        for e in latex_equations(kd):
            print("  ", e)
