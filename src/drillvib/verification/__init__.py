"""Verification: the symbolic derivation of the equations (needs the optional SymPy extra).

==========  ===============================================================
module      holds
==========  ===============================================================
derivation  Lagrange's equations from the energies (SymPy), numeric checks
==========  ===============================================================
"""
