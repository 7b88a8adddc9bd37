"""Linear quantities of the assembled model: natural frequencies, buckling, critical speeds.

All are computed from the same modal matrices the simulation uses
(:func:`drillvib.model.assembly.assemble`), linearised about the static state under the
static weight on bit P0 with the span straight (the cubic terms vanish there).
"""

from __future__ import annotations

__all__ = [
    "lateral_stiffness", "static_axial_state", "lateral_natural_frequencies", "axial_natural_frequencies",
    "torsional_natural_frequencies", "buckling_load", "parametric_resonance_speeds", "modes_summary",
]  # fmt: skip

import math

import numpy as np
import scipy.linalg

from drillvib.analysis import whirl
from drillvib.config.schema import Config
from drillvib.model.assembly import Model, assemble
from drillvib.model.statics import lateral_stiffness, static_axial_state


def lateral_natural_frequencies(model: Model) -> np.ndarray:
    """Non-rotating lateral natural frequencies under P0 [rad/s], ascending."""
    w2 = scipy.linalg.eigh(lateral_stiffness(model), model.Ml, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0.0, None))


def axial_natural_frequencies(model: Model) -> np.ndarray:
    """Axial natural frequencies of the fixed-free string [rad/s], ascending."""
    w2 = scipy.linalg.eigh(model.data.Ka, model.Ma, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0.0, None))


def torsional_natural_frequencies(model: Model) -> np.ndarray:
    """Undamped frequencies of the 2-DOF chain motor-(K_up)-J_T-(K_dp)-J_C [rad/s].

    The drive's integral gain K_up acts as a spring to the motor's reference
    angle Omega t (eq. 18).  With K_up = 0 the lowest frequency is 0 (rigid
    rotation).
    """
    kup, kdp = model.data.p.drive_stiffness, model.pipe_stiffness
    J = np.diag([model.table_inertia_total, model.bha_inertia])
    K = np.array([[kup + kdp, -kdp], [-kdp, kdp]])
    w2 = scipy.linalg.eigh(K, J, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0.0, None))


def buckling_load(model: Model) -> float:
    """Smallest compressive axial load that buckles the span [N] (positive number)."""
    d = model.data
    return float(scipy.linalg.eigh(d.Kl, d.Gl, eigvals_only=True)[0])


def parametric_resonance_speeds(model: Model, bit_factors=(1, 2, 3)) -> dict[str, float]:
    """Principal parametric resonances of the first mode, keyed by bit factor n [rad/s].

    The exact condition ``n Omega = w_f,1(Omega) + w_b,1(Omega)`` on the whirl
    branches (:func:`drillvib.analysis.whirl.parametric_speed`, the one used by
    the critical-speed table); ``2 omega_1 / n`` without gyroscopics.
    """
    K, M, G = lateral_stiffness(model), model.Ml, model.data.Gr
    return {str(n): whirl.parametric_speed(K, M, G, n, 0) for n in bit_factors}


def modes_summary(cfg: Config) -> dict:
    """The linear quantities as a JSON-ready dict (the ``drillvib modes`` output).

    Examples
    --------
    >>> from drillvib import modes_summary, preset
    >>> out = modes_summary(preset("paper"))
    >>> round(out["lateral_natural_frequency_rad_s"], 3), round(out["parametric_resonance_speed_rad_s"]["3"], 3)
    (5.725, 3.817)
    """
    m = assemble(cfg)
    lat = lateral_natural_frequencies(m)
    ax = axial_natural_frequencies(m)
    tor = torsional_natural_frequencies(m)
    tor_pos = tor[tor > 1e-9]
    crit = whirl.critical_whirl_speeds(m)  # empty if M - 2G is not positive definite
    return {
        "lateral_natural_frequency_rad_s": float(lat[0]),
        "lateral_natural_frequencies_rad_s": [float(x) for x in lat],
        "axial_natural_frequency_rad_s": float(ax[0]),
        "axial_natural_frequencies_rad_s": [float(x) for x in ax],
        "torsional_natural_frequency_rad_s": float(tor_pos[0]) if tor_pos.size else 0.0,
        "torsional_natural_frequencies_rad_s": [float(x) for x in tor],
        "buckling_load_n": buckling_load(m),
        "critical_whirl_speed_rad_s": float(crit[0]) if crit.size else math.nan,
        "critical_whirl_speeds_rad_s": [float(x) for x in crit],
        "parametric_resonance_speed_rad_s": parametric_resonance_speeds(m),
        "static_weight_on_bit_n": m.data.p.wob_static,
        "bha_inertia_kg_m2": m.bha_inertia,
        "table_inertia_kg_m2": m.table_inertia_total,
        "pipe_torsional_stiffness_n_m_per_rad": m.pipe_stiffness,
        "lateral_natural_frequency_hz": float(lat[0]) / (2.0 * math.pi),
    }
