"""Integration: one contract, two paths.

==========  ===============================================================
module      holds
==========  ===============================================================
common      the raw result :class:`Integration` and the contact step bound
dopri5      compiled Dormand-Prince 5(4) and 8(5,3) steps, event scans
compiled    the default path: chunked compiled loop with located events
reference   the :func:`scipy.integrate.solve_ivp` reference path
==========  ===============================================================

Imports the layers below (config, physics, model).
"""
