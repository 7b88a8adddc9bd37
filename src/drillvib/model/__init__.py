"""The assembled model: modal coefficients, kernel parameters, compiled right-hand side.

==========  ===============================================================
module      holds
==========  ===============================================================
assembly    :class:`Model`, :class:`Layout`, :func:`assemble` (modal
            matrices by quadrature, the kernel data)
kernels     the compiled right-hand side and contact state (Numba), with
            their plain NumPy twin
initial     the default initial state (static axial state, steady twist)
energy      energies and powers of the assembled model (verification)
==========  ===============================================================

Imports :mod:`drillvib.config` and :mod:`drillvib.physics` only.
"""
