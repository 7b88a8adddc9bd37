"""Verification: the symbolic derivation of the equations (needs the optional extra ``verify``: SymPy).

Importing this package needs nothing optional; ``from drillvib.verification
import derivation`` (or any module below) needs SymPy
(``pip install drillvib[verify]``) and says so in one ImportError if it is
missing.

============  =============================================================
module        holds
============  =============================================================
symbols       the parameter, coefficient and state symbols, the one-mode
              shapes, their LaTeX names
coefficients  the exact shape integrals and modal coefficients
forces        spin, weight on bit, wall contact, bit torque (SymPy)
equations     Lagrange's equations from the energies (``derive``), the
              compact form, the flippable parts
numeric       parameter numbers from a Config, lambdified M and f, whirl
derivation    the entry point: re-exports the public names, prints LaTeX
sympy_required  SymPy, with the one ImportError that names the extra
============  =============================================================
"""

#: the public surface of this subpackage: its modules (each needs SymPy; no layer imports them)
__all__ = ["coefficients", "derivation", "equations", "forces", "numeric", "symbols"]
