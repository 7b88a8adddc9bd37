"""Results: one run as a labelled, unit-annotated :class:`xarray.Dataset`; netCDF I/O.

==========  ===============================================================
module      holds
==========  ===============================================================
dataset     :func:`build_dataset`, :func:`write_netcdf`,
            :func:`read_netcdf`, :func:`config_of`
sensors     the virtual sensors' variables added to a run's Dataset
memory      :func:`result_size`, :func:`check_memory`: a run's memory, checked first
exports     CSV, LAS 2.0, Excel and netCDF exports; :func:`to_dataframe`
==========  ===============================================================
"""
