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

from drillvib.facade import lazy

#: the names this facade gives the layers above without importing their modules until used (PEP 562)
_LAZY = {
    "METRIC_SERIES": "drillvib.results.dataset",
    "add_sensors": "drillvib.results.sensors",
    "build_dataset": "drillvib.results.dataset",
    "check_memory": "drillvib.results.memory",
    "check_system": "drillvib.results.units",
    "config_of": "drillvib.results.dataset",
    "convert_dataset": "drillvib.results.units",
    "quantity": "drillvib.results.units",
    "read_netcdf": "drillvib.results.dataset",
    "result_size": "drillvib.results.memory",
    "to_system": "drillvib.results.units",
    "unit_in": "drillvib.results.units",
    "with_configured_sensors": "drillvib.results.sensors",
    "write_netcdf": "drillvib.results.dataset",
}

__getattr__ = lazy(__name__, _LAZY)


#: the public surface of this subpackage: what the layers above may import
__all__ = [
    "METRIC_SERIES",
    "add_sensors",
    "build_dataset",
    "check_memory",
    "check_system",
    "config_of",
    "convert_dataset",
    "exports",
    "quantity",
    "read_netcdf",
    "result_size",
    "to_system",
    "unit_in",
    "with_configured_sensors",
    "write_netcdf",
]
