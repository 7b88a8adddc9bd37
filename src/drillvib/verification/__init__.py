"""Verification: the symbolic derivation of the equations (needs the optional extra ``verify``: SymPy).

Importing this package needs nothing optional; ``from drillvib.verification
import derivation`` needs SymPy (``pip install drillvib[verify]``) and says so
in one ImportError if it is missing.

==========  ===============================================================
module      holds
==========  ===============================================================
derivation  Lagrange's equations from the energies (SymPy), numeric checks
==========  ===============================================================
"""
