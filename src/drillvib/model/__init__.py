"""The assembled model: modal coefficients, kernel parameters, compiled right-hand side.

==============  ===============================================================
module          holds
==============  ===============================================================
record          :class:`KernelParams`, the named scalar parameters of the
                kernels, built once by :func:`kernel_params`
assembly        :class:`Model`, :class:`Layout`, :func:`assemble` (modal
                matrices by quadrature, the kernel data, the derived quantities
                consumers read: clearance, collar radius, stations...)
statics         the static state under P0 and the linear lateral stiffness
kernels         the compiled right-hand side and contact state (Numba), with
                their plain NumPy twin
initial         the default initial state (static axial state, steady twist)
derived         physical time series from sampled states (contact forces, bit
                and drive torques, whirl speed, bit displacement), vectorised
energy          energies and powers, vectorised over samples (verification)
beam_fe         the BHA's lateral finite-element model as plain data
                (:class:`BeamModel`, segments, supports), its mesh and matrices
bha             the component list of a config to the :class:`BeamModel`, and
                the whole string's arrays for the axial and torsional FE models
bha_statics     the static state of the BHA in an inclined hole, wall contact
lateral_basis   the lateral shapes at any point: the paper's sines, the span's
                or the whole BHA's finite-element modes
torsion_chain   the two-inertia torsional chain of any config, unassembled
sensors         virtual sensors: accelerations, rotation speed, bending moment
                at a point of the BHA from the sampled states
borrow          arrays without reference counting for the compiled hot loops
kernel_cache    Numba's cache folder, named by the hash of the kernels' sources
                (set when :mod:`drillvib` is imported, before anything compiles)
==============  ===============================================================

Imports :mod:`drillvib.config` and :mod:`drillvib.physics` only.
"""
