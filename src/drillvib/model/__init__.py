"""The assembled model: modal coefficients, kernel parameters, compiled right-hand side.

==========  ===============================================================
module      holds
==========  ===============================================================
record      :class:`KernelParams`, the named scalar parameters of the
            kernels, built once by :func:`kernel_params`
assembly    :class:`Model`, :class:`Layout`, :func:`assemble` (modal
            matrices by quadrature, the kernel data, the derived quantities
            consumers read: clearance, collar radius, stations...)
statics     the static state under P0 and the linear lateral stiffness
kernels     the compiled right-hand side and contact state (Numba), with
            their plain NumPy twin
initial     the default initial state (static axial state, steady twist)
derived     physical time series from sampled states (contact forces, bit
            and drive torques, whirl speed, bit displacement), vectorised
energy      energies and powers, vectorised over samples (verification)
==========  ===============================================================

Imports :mod:`drillvib.config` and :mod:`drillvib.physics` only.
"""
