"""drillvib: coupled axial, lateral and torsional drill-string vibration.

An implementation of both models of Ahmadian, H., Nazari, S. & Jalali, H.,
"Drill string vibration modeling including coupling effects" (the axial-lateral
and the fully coupled model), derived and verified from the energies.

Subpackages, in data-flow order (a layer imports only the layers before it;
``tests/test_layers.py`` checks it):

============  ===============================================================
subpackage    holds
============  ===============================================================
config        the frozen parameter schema, TOML, units, presets
physics       shape functions and force laws (pure functions)
model         assembly of the modal model, kernels and their twins
integrate     the integration contract, compiled and scipy paths
results       the labelled result Dataset, netCDF I/O
simulate      :func:`simulate`: a Config in, a Dataset out
analysis      modal, whirl, Campbell, Floquet, torsion, metrics, spectra
sweep         many cases: grids, store, executors, summary
plotting      figures
paper         the reproduction of the seed paper
verification  the SymPy derivation (optional extra ``verify``)
cli           the ``drillvib`` command
============  ===============================================================
"""

from drillvib._version import __version__ as __version__
from drillvib.analysis.modal import modes_summary as modes_summary
from drillvib.config import Config as Config
from drillvib.config import ConfigError as ConfigError
from drillvib.config import load as load
from drillvib.config import override as override
from drillvib.config import preset as preset
from drillvib.config import save as save
from drillvib.results.dataset import read_netcdf as read_netcdf
from drillvib.results.dataset import write_netcdf as write_netcdf
from drillvib.simulate import simulate as simulate

__all__ = [
    "Config",
    "ConfigError",
    "load",
    "save",
    "preset",
    "override",
    "simulate",
    "modes_summary",
    "read_netcdf",
    "write_netcdf",
    "__version__",
]
