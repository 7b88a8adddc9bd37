"""The cases of the paper as data: its printed numbers, the configurations and the speed grids.

Ahmadian, Nazari & Jalali, §4.  Every case runs :data:`DURATION` s (the paper's
100 s) for both :data:`MODELS`; each configuration is the ``paper`` preset with
the changes of :data:`CONFIGS` (the verdict is read on ``preset``; ``variant`` is
reported beside it, docs/reproduction.md says why) or of :data:`SENSITIVITY`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from drillvib.config.schema import Config
from drillvib.config.toml import override

__all__ = [
    "MODELS",
    "PAPER",
    "CONTACT_VARIANT",
    "CONFIGS",
    "DURATION",
    "FIGURE_SPEEDS",
    "CRITICAL_SPEED",
    "PARAMETRIC_SPEED",
    "PARAMETRIC",
    "SENSITIVITY",
    "SPEED_RANGE",
    "window_speeds",
    "case_speeds",
    "base_config",
]

MODELS = ("axial-lateral", "coupled")
#: the paper's printed numbers (its §4 text and captions).
PAPER = {
    "critical_speed_rad_s": 5.725,
    "parametric_speed_n3_rad_s": 3.817,
    "axial_lateral_highest_contact_speed_rad_s": 6.8,
    "peak_force_kn": {"axial-lateral": 1412.0, "coupled": 544.0},
    "impacts_100s": {"axial-lateral": 20169, "coupled": 13903},
}
#: the two choices that decide whether the span reaches the wall at the critical speed.
CONTACT_VARIANT = {"bit.weight": "static", "model.cubic_stiffening": False}
#: the two configurations of every figure case: name -> changes to the preset.
CONFIGS: dict[str, dict] = {"preset": {}, "variant": CONTACT_VARIANT}
#: simulated time of every case [s] (the paper's 100 s).
DURATION = 100.0
#: rotary speeds of the figure cases [rad/s]: Figs 4-5, 6-7 (and 8-9, 12-13), 10-11.
FIGURE_SPEEDS = (4.8, 5.725, 8.0)
#: the paper's critical whirl speed [rad/s], where the impacts, forces and whirl are compared.
CRITICAL_SPEED = 5.725
#: the paper's parametric-resonance speed for n = 3 [rad/s] (Figs 14-15).
PARAMETRIC_SPEED = 3.817
#: changes of the parametric cases (Figs 14-15): n = 3, no unbalance.
PARAMETRIC = {"wob.bit_factor": 3, "unbalance.eccentricity": 0.0}
#: the speed range of the contact-window sweeps [rad/s] (around the paper's 4.8-8 rad/s).
SPEED_RANGE = (3.0, 9.0)
#: sensitivity study: name -> (changes, why this value).  Ranges in docs/reproduction.md.
SENSITIVITY: dict[str, tuple[dict, str]] = {
    "preset": ({}, "the paper preset as it is"),
    "static WOB in T_bit": ({"bit.weight": "static"}, "W = -P0 in eq. 20 instead of -P(t)"),
    "no cubic stiffening": ({"model.cubic_stiffening": False}, "drop the 1/8 EA (v_s^2+w_s^2)^2 term, as Appendix A"),
    "static WOB + no cubic": (CONTACT_VARIANT, "both of the above (the contact variant)"),
    "regularised stick": ({"bit.stick_model": "regularised"}, "tanh(w / 0.05 rad/s) instead of Karnopp's band"),
    "3 axial modes": ({"model.axial_modes": 3}, "paper: 1; more modes of the 1000 m string"),
    "J_T = 200 kg m^2": ({"drive.table_inertia": 200.0}, "light top drive"),
    "J_T = 2000 kg m^2": ({"drive.table_inertia": 2000.0}, "heavy rotary table"),
    "c_dp = 100 N m s/rad": ({"torsion.pipe_damping": 100.0}, "critical bit slope 124 < 136: self-excited torsion"),
    "c_dp = 400 N m s/rad": ({"torsion.pipe_damping": 400.0}, "twice the preset"),
    "C_D = 0.7": ({"mud.drag_coefficient": 0.7}, "supercritical cylinder drag"),
    "C_D = 2.0": ({"mud.drag_coefficient": 2.0}, "confined annulus, drag raised by the wall"),
    "f0 = 0": ({"bit.f0": 0.0}, "only the velocity-weakening part of eq. 20"),
    "f0 = 0.0508 m": ({"bit.f0": 0.0508}, "twice the preset: very aggressive bit"),
}


def window_speeds(step: float) -> np.ndarray:
    """The speed grid of a contact-window sweep over :data:`SPEED_RANGE`, ``step`` apart [rad/s]."""
    lo, hi = SPEED_RANGE
    return np.round(np.arange(lo, hi + 1e-9, step), 6)


def case_speeds(step: float) -> list[float]:
    """Every speed one configuration is run at [rad/s]: the window grid, the figure speeds and 5.725.

    One sweep per configuration holds them all, so a figure case that lies on
    the grid runs once.
    """
    return sorted({float(s) for s in window_speeds(step)} | set(FIGURE_SPEEDS) | {CRITICAL_SPEED})


def base_config(base: Config, changes: Mapping) -> Config:
    """``base`` with ``changes`` and the paper's duration: the base of one configuration's sweep."""
    return override(base, {**changes, "solver.duration": float(DURATION)})
