"""Initial state: steady rotation at the operating point plus a lateral perturbation.

Steady rotation (coupled model, docs/model.md §6): both rotary table and BHA
turn at the motor speed Omega, the pipe carries the mean bit torque
T0 = T_bit(Omega, P0) as a static twist, and the drive's integral term carries
it as a wind-up of the table behind the motor reference:

    K_dp (lambda - phi_T) = T0,      K_up (0 - phi_T) = -T0     (at t = 0)

so phi_T(0) = T0 / K_up and lambda(0) = phi_T(0) + T0 / K_dp (T0 < 0 resists
rotation, so both lag).  With K_up = 0 the table starts at 0.  The axial modes
start at their static state; the span starts straight but for a small X
deflection ``initial.lateral_displacement`` of the first lateral mode, at rest.
"""

from __future__ import annotations

import numpy as np

from drillvib.model import statics
from drillvib.model.assembly import Model
from drillvib.physics import forces


def mean_bit_torque(model: Model) -> float:
    """Bit torque at steady rotation, T_bit(Omega, P0, t = 0) [N m] (negative: resisting).

    The regularised law of :func:`drillvib.physics.forces.bit_torque`; for
    |Omega| well above ``bit.regularisation_speed`` (x114 in the preset) it is
    also the sliding torque of the Karnopp model.
    """
    p = model.data.p
    return float(
        forces.bit_torque(
            p.rotary_speed,
            0.0,
            p.wob_static,
            f0=p.f0,
            ft=p.ft,
            decay=p.decay,
            law=p.bit_law,
            speed_scale=p.regularisation_speed,
        )
    )


def initial_state(model: Model) -> np.ndarray:
    """The default initial state vector y0 = [q0, qdot0] (see the module docstring)."""
    lay, p = model.layout, model.data.p
    y = np.zeros(2 * lay.nq)
    y[lay.alpha] = statics.static_axial_state(model)
    y[lay.beta.start] = model.initial_lateral_displacement
    if lay.coupled:
        om = p.rotary_speed
        if model.steady_twist:
            t0 = mean_bit_torque(model)
            kup = p.drive_stiffness
            phit = t0 / kup if kup > 0.0 else 0.0
            y[lay.table] = phit
            y[lay.bha] = phit + t0 / model.pipe_stiffness
        y[lay.nq + lay.table] = om
        y[lay.nq + lay.bha] = om
    return y
