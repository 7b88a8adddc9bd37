"""Configuration: the frozen parameter schema, TOML in and out, units at the edge, presets.

==========  ===============================================================
module      holds
==========  ===============================================================
schema      the frozen parameter groups of :class:`Config`, each field with
            its unit, source and allowed range; :class:`ConfigError`
toml        TOML and dict round trip, pint unit conversion, ``override``,
            ``describe``, the built-in presets (``presets/*.toml``)
==========  ===============================================================

The lowest layer: it imports nothing else of drillvib.
"""

from drillvib.config.schema import Config as Config
from drillvib.config.schema import ConfigError as ConfigError
from drillvib.config.toml import describe as describe
from drillvib.config.toml import dumps as dumps
from drillvib.config.toml import from_dict as from_dict
from drillvib.config.toml import load as load
from drillvib.config.toml import loads as loads
from drillvib.config.toml import override as override
from drillvib.config.toml import preset as preset
from drillvib.config.toml import preset_names as preset_names
from drillvib.config.toml import save as save
from drillvib.config.toml import to_dict as to_dict

__all__ = [
    "Config", "ConfigError", "describe", "dumps", "from_dict", "load", "loads", "override", "preset",
    "preset_names", "save", "to_dict",
]  # fmt: skip
