"""drillvib: coupled axial-lateral-torsional drill-string vibration.

After Ahmadian, Nazari & Jalali, "Drill string vibration modeling including
coupling effects".  Layers: :mod:`~drillvib.params` (frozen parameters) ->
:mod:`~drillvib.model` (assembled modal model) -> :func:`simulate` ->
:mod:`~drillvib.results` (labelled Dataset) -> :mod:`~drillvib.plots`.
"""

__version__ = "0.1.0"

from .config import load, override, preset, save  # noqa: E402
from .linear import modes_summary  # noqa: E402
from .params import Config, ConfigError  # noqa: E402
from .results import read_netcdf, write_netcdf  # noqa: E402
from .simulate import simulate  # noqa: E402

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
