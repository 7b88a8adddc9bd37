"""Results: one run as a labelled, unit-annotated :class:`xarray.Dataset`; netCDF I/O.

==========  ===============================================================
module      holds
==========  ===============================================================
dataset     :func:`build_dataset`, :func:`write_netcdf`,
            :func:`read_netcdf`, :func:`config_of`
==========  ===============================================================
"""
