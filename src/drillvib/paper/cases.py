"""The cases of the paper as data: its printed numbers, the configurations and the speed grids.

Ahmadian, Nazari & Jalali, §4.  Every case runs :data:`DURATION` s (the paper's
100 s) for both :data:`MODELS`; each configuration is the ``paper`` preset with
the changes of :data:`CONFIGS` (three readings of the paper, each with its
verdicts: ``preset``, the ``variant`` that decides contact at the critical speed,
and the ``literal`` reading of the printed text; docs/reproduction.md says why)
or of :data:`SENSITIVITY`.
"""

from __future__ import annotations

from collections.abc import Mapping
from itertools import combinations

import numpy as np

from drillvib.config.schema import Config
from drillvib.config.toml import override

__all__ = [
    "MODELS",
    "PAPER",
    "CONTACT_VARIANT",
    "LITERAL_READING",
    "READING_SWITCHES",
    "CONFIGS",
    "READING_NAMES",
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
#: the three switches of the paper read as printed, each with why it is the printed reading:
#: eq. 20 prints a torque decaying in time, Appendix A has no cubic term, and nothing
#: says the runs started from a pre-twisted steady state.
READING_SWITCHES: dict[str, tuple[str, object, str]] = {
    "time-decay law": ("bit.law", "time-decay", "eq. 20 as printed: T = W (f0 + f_t e^(-gamma t))"),
    "no cubic stiffening": ("model.cubic_stiffening", False, "drop the 1/8 EA (v_s^2+w_s^2)^2 term, as Appendix A"),
    "run-up from rest": ("initial.steady_twist", False, "no pre-twisted pipe, no drive wind-up at t = 0"),
}
#: the literal reading: all three switches of :data:`READING_SWITCHES`.
LITERAL_READING = {path: value for path, value, _ in READING_SWITCHES.values()}
#: the three readings of every figure case: name -> changes to the preset.
CONFIGS: dict[str, dict] = {"preset": {}, "variant": CONTACT_VARIANT, "literal": LITERAL_READING}
#: how each reading is named in the tables.
READING_NAMES = {
    "preset": "the `paper` preset",
    "variant": "contact variant: static W in eq. 20, no cubic term",
    "literal": "literal reading: eq. 20 as printed (time decay), no cubic term (Appendix A), run-up from rest",
}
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
    # the readings of the printed text: every combination of the three switches (below)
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


def _readings() -> dict[str, tuple[dict, str]]:
    """Every non-empty combination of :data:`READING_SWITCHES` but the cubic term alone (listed above)."""
    out = {}
    names = list(READING_SWITCHES)
    for n in (1, 2, 3):
        for combo in combinations(names, n):
            if combo == ("no cubic stiffening",):
                continue
            name = "literal reading (all three)" if n == 3 else " + ".join(combo)
            out[name] = (
                {READING_SWITCHES[c][0]: READING_SWITCHES[c][1] for c in combo},
                "; ".join(READING_SWITCHES[c][2] for c in combo),
            )
    return out


_at = list(SENSITIVITY).index("static WOB + no cubic") + 1
SENSITIVITY = dict(list(SENSITIVITY.items())[:_at] + list(_readings().items()) + list(SENSITIVITY.items())[_at:])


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
