"""The linear stability summary of a configuration: Floquet intervals, critical speeds, torsion.

What ``drillvib stability`` prints, as a JSON-ready dict built from the
library's analyses (:mod:`~drillvib.analysis.floquet`,
:mod:`~drillvib.analysis.campbell`, :mod:`~drillvib.analysis.torsion`) on one
assembled model.
"""

from __future__ import annotations

from drillvib.analysis.campbell import critical_speed_table
from drillvib.analysis.floquet import SPEED_RANGE, instability_intervals, lateral_system
from drillvib.analysis.torsion import critical_bit_slope, torsional_stability
from drillvib.config.schema import Config
from drillvib.model.assembly import assemble

__all__ = ["stability_inputs", "stability_summary"]


def stability_inputs(cfg: Config, bit_factor: int | None = None, speed_range=SPEED_RANGE) -> tuple[int, tuple[float, float]]:
    """The bit factor (default ``cfg.wob.bit_factor``) and the speed range, checked: ``ValueError`` if invalid."""
    n = cfg.wob.bit_factor if bit_factor is None else int(bit_factor)
    if n < 1:
        raise ValueError(f"bit factor {n}: must be an integer >= 1 (0 has no parametric excitation)")
    lo, hi = float(speed_range[0]), float(speed_range[1])
    if not 0.0 < lo < hi:
        raise ValueError(f"speed range {lo:g} {hi:g}: must satisfy 0 < LOW < HIGH [rad/s]")
    return n, (lo, hi)


def stability_summary(
    cfg: Config, bit_factor: int | None = None, speed_range=SPEED_RANGE, *, axial_response: bool = False
) -> dict:
    """Floquet intervals for one bit factor, the critical-speed table and the torsional verdict (SI, rad/s).

    ``axial_response``: include the dynamic axial strain of the forced axial modes in the
    parametric stiffness (the full linearisation of the simulated model), not only P(t) G_l.
    """
    n, (lo, hi) = stability_inputs(cfg, bit_factor, speed_range)
    m = assemble(cfg)  # once, for every analysis below
    ivs = instability_intervals(lateral_system(m, axial_response=axial_response), n, (lo, hi))
    tor = torsional_stability(m)
    return {
        "bit_factor": n,
        "speed_range_rad_s": [lo, hi],
        "fluctuation_n": cfg.wob.fluctuation,
        "instability_intervals_rad_s": [[iv.low, iv.high] for iv in ivs],
        "max_multipliers": [iv.max_multiplier for iv in ivs],
        "intervals": [
            {
                "low_rad_s": iv.low,
                "high_rad_s": iv.high,
                "max_multiplier": iv.max_multiplier,
                "speed_at_max_rad_s": iv.speed_at_max,
                "at_range_edge": iv.at_range_edge,
            }
            for iv in ivs
        ],
        "critical_speeds": critical_speed_table(m),
        "torsional_stability": tor.as_dict() | {"critical_bit_slope_n_m_s_per_rad": critical_bit_slope(m)},
        "axial_response": axial_response,
        "notes": "lateral: axial-lateral linearisation about the straight span, "
        + ("P(t) G_l plus the forced axial modes' strain; " if axial_response else "P(t) G_l only; ")
        + "torsion: linearised about steady rotation at operation.rotary_speed under W = -P0",
    }
