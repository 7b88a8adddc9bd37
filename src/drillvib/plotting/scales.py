"""The unit each figure axis shows, in either unit system (``units="si"`` or ``"field"``).

The Dataset holds SI; a figure shows a quantity scaled to a readable unit:

==============  ============  ==============================================
quantity        ``"si"``      ``"field"`` (:mod:`drillvib.results.units`)
==============  ============  ==============================================
deflection      mm            in
force           kN            klbf
torque          kN m          kft lbf
speed           rad/s         rpm
==============  ============  ==============================================

:func:`scale` gives the factor and the unit label; :func:`label` the axis
label ``"name [unit]"``.  Time stays in seconds and durations in milliseconds
in both systems.
"""

from __future__ import annotations

from drillvib.results.units import check_system, unit_in

__all__ = ["QUANTITIES", "scale", "label"]

#: quantity -> (SI unit of the Dataset, SI display factor, SI display unit)
QUANTITIES: dict[str, tuple[str, float, str]] = {
    "deflection": ("m", 1e3, "mm"),
    "force": ("N", 1e-3, "kN"),
    "torque": ("N m", 1e-3, "kN m"),
    "speed": ("rad/s", 1.0, "rad/s"),
}


def scale(quantity: str, units: str = "si") -> tuple[float, str]:
    """``(factor, unit)``: a value in SI times ``factor`` is in ``unit`` of ``units`` (module table)."""
    check_system(units)
    si_unit, factor, shown = QUANTITIES[quantity]
    if units == "si":
        return factor, shown
    shown, factor = unit_in(si_unit, units)
    return factor, shown


def label(name: str, quantity: str, units: str = "si") -> str:
    """``"<name> [<unit>]"`` of ``quantity`` in ``units``."""
    return f"{name} [{scale(quantity, units)[1]}]"
