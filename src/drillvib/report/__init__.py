"""The HTML report: one self-contained page of a run or a sweep (docs/report.md).

==========  ===============================================================
module      holds
==========  ===============================================================
sources     reading a run's result file or a sweep folder (:func:`read_source`)
placement   the default virtual sensor (at the MWD, or at mid-span)
critical    the critical-speed table of the paper's span or a whole BHA
markup      escaped HTML fragments: tables, sections, inline PNG
sections    the tables: configuration, critical speeds, severity, sweep axes
tracks      the interactive Plotly figures: a run's tracks, a sweep's maps
static      the matplotlib figures as PNG (orbit, spectrum)
html        page assembly, :func:`render_report`, :func:`write_report`
==========  ===============================================================

The layer sits above :mod:`drillvib.plotting` and uses it; nothing below
imports it.
"""

from drillvib.facade import lazy
from drillvib.report.html import render_report as render_report
from drillvib.report.html import write_report as write_report
from drillvib.report.placement import SENSOR_WALL as SENSOR_WALL
from drillvib.report.placement import default_sensors as default_sensors
from drillvib.report.sources import read_source as read_source

#: the names this facade gives the layers above without importing their modules until used (PEP 562)
_LAZY = {
    "critical_bands": "drillvib.report.critical",
}

__getattr__ = lazy(__name__, _LAZY)


#: the public surface of this subpackage: what the layers above may import
__all__ = [
    "SENSOR_WALL",
    "critical_bands",
    "default_sensors",
    "read_source",
    "render_report",
    "write_report",
]
