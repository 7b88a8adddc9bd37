"""drillvib: coupled axial, lateral and torsional drill-string vibration.

An implementation of both models of Ahmadian, H., Nazari, S. & Jalali, H.,
"Drill string vibration modeling including coupling effects" (the axial-lateral
and the fully coupled model), derived and verified from the energies.

Subpackages, in data-flow order (a layer imports only the layers before it;
``tests/test_layers.py`` checks it):

============  ===============================================================
subpackage    holds
============  ===============================================================
facade        the lazy part of a subpackage's facade (PEP 562)
files         the one way of writing a file (atomic, checked), the JSON cleaner
config        the frozen parameter schema, TOML, units, presets
physics       shape functions, force laws, FE matrices (pure functions)
model         assembly of the modal model, kernels and their twins, the
              BHA's finite-element model, virtual sensors
integrate     the integration contract, compiled and scipy paths
results       the labelled result Dataset, netCDF I/O, sensors, exports
simulate      :func:`simulate`: a Config in, a Dataset out
analysis      modal, whirl, Campbell, Floquet, torsion, metrics, spectra,
              BHA modes and statics, critical speeds, tool logs, convergence
sweep         many cases: grids, store, executors, summary
plotting      figures
report        the offline HTML report of a run or a sweep
paper         the reproduction of the seed paper
verification  the SymPy derivation (optional extra ``verify``)
cli           the ``drillvib`` command
============  ===============================================================
"""

# first, before anything compiles: Numba's cache keyed by the hash of the kernels' sources
from drillvib.model import kernel_cache as _kernel_cache  # noqa: F401, I001 (configures on import)
from drillvib._version import __version__ as __version__
from drillvib.config import Config as Config
from drillvib.config import ConfigError as ConfigError
from drillvib.config import load as load
from drillvib.config import override as override
from drillvib.config import preset as preset
from drillvib.config import save as save
from drillvib.integrate import Compiled as Compiled
from drillvib.integrate import Scipy as Scipy
from drillvib.integrate import SimulationError as SimulationError
from drillvib.integrate import Status as Status
from drillvib.model.assembly import assemble as assemble
from drillvib.results.dataset import config_of as config_of
from drillvib.results.dataset import read_netcdf as read_netcdf
from drillvib.results.dataset import write_netcdf as write_netcdf
from drillvib.simulate import simulate as simulate

#: names whose modules import heavy libraries (matplotlib, Dask, lasio, openpyxl, scipy.signal and
#: scipy.optimize for the linear analysis): imported on first use, so that ``import drillvib`` (and a
#: sweep's worker, which needs only the simulation and the metrics) starts quickly
_LAZY = {
    "campbell": ("drillvib.analysis.campbell", "campbell"),
    "critical_speed_table": ("drillvib.analysis.campbell", "critical_speed_table"),
    "instability_intervals": ("drillvib.analysis.floquet", "instability_intervals"),
    "stability_chart": ("drillvib.analysis.floquet", "stability_chart"),
    "response_metrics": ("drillvib.analysis.metrics", "response_metrics"),
    "summary": ("drillvib.analysis.metrics", "summary"),
    "modes_summary": ("drillvib.analysis.modal", "modes_summary"),
    "poincare_section": ("drillvib.analysis.poincare", "poincare_section"),
    "power_spectrum": ("drillvib.analysis.spectra", "power_spectrum"),
    "torsional_stability": ("drillvib.analysis.torsion", "torsional_stability"),
    "plot": ("drillvib.plotting", "plot"),
    "plot_run": ("drillvib.plotting", "plot_run"),
    "sweep": ("drillvib.sweep", None),
    "Sensor": ("drillvib.model.sensors", "Sensor"),
    "sensors": ("drillvib.results.sensors", "sensors"),
    "to_dataframe": ("drillvib.results.exports", "to_dataframe"),
    "tool_logs": ("drillvib.analysis.tool_logs", "tool_logs"),
    "bha_modes_summary": ("drillvib.analysis.bha_summary", "bha_modes_summary"),
    "bha_statics_summary": ("drillvib.analysis.bha_summary", "bha_statics_summary"),
    "convergence": ("drillvib.analysis.convergence", "convergence"),
    "ensemble_statistics": ("drillvib.analysis.ensembles", "ensemble_statistics"),
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = importlib.import_module(module)
        return getattr(value, attr) if attr else value
    raise AttributeError(f"module 'drillvib' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    # configuration
    "Config",
    "ConfigError",
    "load",
    "save",
    "preset",
    "override",
    # model and simulation
    "assemble",
    "simulate",
    "Compiled",
    "Scipy",
    "Status",
    "SimulationError",
    # results
    "read_netcdf",
    "write_netcdf",
    "config_of",
    # analysis of a run
    "response_metrics",
    "summary",
    "power_spectrum",
    "poincare_section",
    # the BHA, sensors, exports, convergence (imported on first use)
    "bha_modes_summary",
    "bha_statics_summary",
    "Sensor",
    "sensors",
    "tool_logs",
    "to_dataframe",
    "convergence",
    "ensemble_statistics",
    # linear analysis
    "modes_summary",
    "campbell",
    "critical_speed_table",
    "instability_intervals",
    "stability_chart",
    "torsional_stability",
    # many cases, figures (imported on first use)
    "sweep",
    "plot",
    "plot_run",
    "__version__",
]
