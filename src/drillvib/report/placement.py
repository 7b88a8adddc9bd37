"""Where the report's virtual sensor sits when none is asked for.

One sensor, named ``mwd``, at the middle of the first ``mwd`` component of the
string if there is one on the lateral model, otherwise ``mid-span`` at the
middle of the lateral model (the paper's span, or the BHA to ``bha.top``).
Its radius is the component's outer radius less :data:`SENSOR_WALL`; where
that falls inside the bore, the middle of the wall, (OD + ID) / 4.
"""

from __future__ import annotations

from drillvib.config.schema import Config
from drillvib.model.sensors import Sensor

__all__ = ["SENSOR_WALL", "default_sensors", "section_at"]

#: [m] depth of the default accelerometer below the collar's outer surface: 1 in (0.0254 m),
#: chosen (a round number for a sensor pocket machined into a collar wall, not a tool maker's figure)
SENSOR_WALL = 0.0254


def section_at(cfg: Config, s: float):
    """The string component at ``s`` [m] above the bit (on a joint, the one above; above the top, the last)."""
    for bottom, top, sec in cfg.string.bounds():
        if bottom <= s < top:
            return sec
    return cfg.string.sections[-1]


def default_sensors(cfg: Config, span_length: float) -> list[Sensor]:
    """The default sensor of the report (module docstring); ``span_length`` [m] is the lateral model's top."""
    where, name = 0.5 * span_length, "mid-span"
    for bottom, top, sec in cfg.string.bounds():
        if sec.kind == "mwd" and 0.5 * (bottom + top) <= span_length:
            where, name = 0.5 * (bottom + top), "mwd"
            break
    sec = section_at(cfg, where)
    r_out, r_in = 0.5 * sec.outer_diameter, 0.5 * sec.inner_diameter
    radius = r_out - SENSOR_WALL
    if radius <= r_in:
        radius = 0.5 * (r_out + r_in)
    return [Sensor(where, radius, 0.0, name)]
