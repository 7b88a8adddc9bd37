"""Units out: SI results shown in the oilfield units a drilling engineer reads.

Inside drillvib everything is SI (docs/parameters.md); this module is the unit
edge on the way *out*, the twin of :mod:`drillvib.config.units` on the way in.
A unit system is ``"si"`` (values as computed) or ``"field"``:

===============  ===============  ============================================
SI unit          field unit       factor (exact by definition unless noted)
===============  ===============  ============================================
rad/s            rpm              60 / (2 pi)
N                klbf             1 / 4448.2216152605
N m              kft lbf          1 / (4448.2216152605 x 0.3048)
m/s^2            g                1 / 9.80665 (standard gravity)
m (deflection)   in               1 / 0.0254
m (along hole)   ft               1 / 0.3048
m/s              in/s             1 / 0.0254
kg/m^3           ppg              1 / 119.826427 (pound per US gallon)
Pa               psi              1 / 6894.757293168
rad              deg              180 / pi
N/m              lbf/in           0.0254 / 4.4482216152605
===============  ===============  ============================================

A length is "along hole" (ft) when it is a position or a length along the
string: the variable is named ``station``, ``distance``, ``depth``,
``position``, ``z``, ``top`` (the top of the lateral model), ``length`` (a
component's) or ``element_length``, or ends in ``_distance``, ``_position`` or
``_depth`` (:data:`ALONG_NAMES`); a dotted parameter name
(``bha.top``, ``string.sections[2].length``, a sweep axis) is judged by its
last part.  Every other length (deflection, clearance, diameter, penetration,
radius, a stabilizer's blade length) is in inches.
Units the table does not know (``s``, ``1``, ``g``, the mixed ``SI (m or rad)``
of the modal states) are left as they are, in both systems.

Signs are kept: a variable that is negative in compression stays so (the
field-unit view changes the unit, never the meaning).  The factors are the
ones of :mod:`drillvib.config.units` (:data:`~drillvib.config.units.RPM`,
:data:`~drillvib.config.units.LBF`), so a value written in field units reads
back to the same SI value.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
import xarray as xr

from drillvib.config.units import LBF, RPM
from drillvib.physics.accelerometer import STANDARD_GRAVITY

__all__ = [
    "SYSTEMS",
    "FIELD",
    "ALONG_NAMES",
    "FT",
    "INCH",
    "check_system",
    "canonical_unit",
    "unit_in",
    "to_system",
    "convert_dataset",
    "quantity",
]

#: the unit systems of every output (tables, figures, exports)
SYSTEMS = ("si", "field")
#: [m] one foot, exact by definition (international foot, 1959)
FT = 0.3048
#: [m] one inch, exact by definition
INCH = 0.0254
#: [kg/m^3] one pound per US gallon: 0.45359237 kg / 3.785411784e-3 m^3 (both exact)
PPG = 0.45359237 / 3.785411784e-3
#: [Pa] one pound-force per square inch: LBF / INCH^2
PSI = LBF / INCH**2

#: field unit and factor (field value = factor x SI value) of each canonical SI unit
FIELD: dict[str, tuple[str, float]] = {
    "rad/s": ("rpm", 1.0 / RPM),
    "N": ("klbf", 1.0 / (1e3 * LBF)),
    "N m": ("kft lbf", 1.0 / (1e3 * LBF * FT)),
    "m/s^2": ("g", 1.0 / STANDARD_GRAVITY),
    "m": ("in", 1.0 / INCH),
    "m/s": ("in/s", 1.0 / INCH),
    "kg/m^3": ("ppg", 1.0 / PPG),
    "Pa": ("psi", 1.0 / PSI),
    "rad": ("deg", 180.0 / math.pi),
    "N/m": ("lbf/in", INCH / LBF),
}
#: (unit, factor) of a length along the hole in field units
_ALONG = ("ft", 1.0 / FT)
#: names of the variables and parameters whose length is a position or a length along the string (shown in ft)
ALONG_NAMES = frozenset({"station", "distance", "depth", "position", "z", "x_along", "top", "length", "element_length"})
_ALONG_SUFFIXES = ("_distance", "_position", "_depth")
#: a trailing list index of a dotted parameter name: ``sections[2]``
_INDEX = re.compile(r"\[\d+\]$")

# spellings of the same SI unit in attributes: "N*m", "N·m", "N.m", "m s-2", "m/s2", "rad s-1"
_SPELLINGS = {
    "n*m": "N m", "n.m": "N m", "n·m": "N m", "nm": "N m", "n m": "N m",
    "m/s^2": "m/s^2", "m/s2": "m/s^2", "m s-2": "m/s^2", "m s^-2": "m/s^2", "m/s**2": "m/s^2",
    "rad/s": "rad/s", "rad s-1": "rad/s", "rad s^-1": "rad/s",
    "m/s": "m/s", "m s-1": "m/s",
    "kg/m^3": "kg/m^3", "kg/m3": "kg/m^3", "kg m-3": "kg/m^3", "kg/m**3": "kg/m^3",
    "n/m": "N/m", "n m-1": "N/m",
    "n": "N", "m": "m", "pa": "Pa", "rad": "rad",
}  # fmt: skip
_SPACES = re.compile(r"\s+")


def check_system(system: str) -> str:
    """``system`` if it is one of :data:`SYSTEMS`; ValueError with the allowed ones otherwise."""
    if system not in SYSTEMS:
        raise ValueError(f"units {system!r}: expected one of {', '.join(SYSTEMS)}")
    return system


def canonical_unit(unit: str) -> str | None:
    """The key of :data:`FIELD` that ``unit`` spells (``"N*m"`` -> ``"N m"``), or None if not in the table."""
    key = _SPACES.sub(" ", str(unit).strip()).lower()
    return _SPELLINGS.get(key)


def _is_along(name: str | None) -> bool:
    """Whether ``name`` (a variable's, or a dotted parameter's: its last part) is a length along the string."""
    if name is None:
        return False
    last = _INDEX.sub("", str(name).rsplit(".", 1)[-1])
    return last in ALONG_NAMES or last.endswith(_ALONG_SUFFIXES)


def unit_in(unit: str, system: str, name: str | None = None) -> tuple[str, float]:
    """``(unit shown, factor)`` of a quantity in SI ``unit`` in ``system``: shown value = factor x SI value.

    ``name`` is the variable's name or a dotted parameter name (judged by its
    last part): a length named as a position or length along the string
    (:data:`ALONG_NAMES`) is in ft in field units, any other in inches.
    A unit outside :data:`FIELD`, or the SI system, gives ``(unit, 1.0)``.
    """
    check_system(system)
    canon = canonical_unit(unit)
    if system == "si" or canon is None:
        return str(unit), 1.0
    if canon == "m" and _is_along(name):
        return _ALONG
    return FIELD[canon]


def to_system(value: Any, unit: str, system: str, name: str | None = None) -> tuple[Any, str]:
    """``(value shown, unit shown)``: ``value`` (a number or array in SI ``unit``) in ``system`` (:func:`unit_in`)."""
    shown, factor = unit_in(unit, system, name)
    if factor == 1.0:
        return value, shown
    return np.multiply(value, factor) if isinstance(value, np.ndarray) else value * factor, shown


def quantity(value: float, unit: str, system: str, name: str | None = None, fmt: str = ".4g") -> str:
    """``value`` in SI ``unit`` as text in ``system``: ``quantity(44482.2, "N", "field")`` -> ``"10 klbf"``."""
    v, u = to_system(float(value), unit, system, name)
    return f"{v:{fmt}} {u}" if u not in ("", "1") else f"{v:{fmt}}"


def _convert(da: xr.DataArray, name: str, system: str) -> xr.DataArray:
    unit = da.attrs.get("units")
    if unit is None or not np.issubdtype(da.dtype, np.number):
        return da
    shown, factor = unit_in(str(unit), system, name)
    if factor == 1.0 and shown == unit:
        return da
    out = da.copy(data=da.values * factor)
    out.attrs.update(units=shown, si_units=str(unit), si_factor=factor)
    return out


def convert_dataset(ds: xr.Dataset, system: str) -> xr.Dataset:
    """A copy of ``ds`` with every variable and coordinate that has a ``units`` attribute in ``system``.

    Each converted variable keeps its SI unit and factor in ``attrs["si_units"]``
    and ``attrs["si_factor"]``; the Dataset gets ``attrs["units_system"]``.
    ``time`` (s) and dimensionless variables are unchanged.  ``"si"`` returns
    ``ds`` itself (nothing to convert).
    """
    check_system(system)
    if system == "si":
        return ds
    out = ds.copy()
    for name in list(out.variables):
        if name in out.dims and name not in out.coords:
            continue
        converted = _convert(out[name], str(name), system)
        if converted is not out[name]:
            if name in out.coords:
                out = out.assign_coords({name: converted.variable})
            else:
                out[name] = converted
    out.attrs["units_system"] = system
    return out
