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
    """Bit torque at steady rotation, T_bit(Omega, P0, t = 0) [N m] (negative: resisting)."""
    cfg = model.config
    b = cfg.bit
    return float(
        forces.bit_torque(
            cfg.operation.rotary_speed,
            0.0,
            cfg.wob.static,
            f0=b.f0,
            ft=b.ft,
            decay=b.gamma,
            law=b.law,
            speed_scale=b.regularisation_speed,
        )
    )


def initial_state(model: Model) -> np.ndarray:
    """The default initial state vector y0 = [q0, qdot0] (see the module docstring)."""
    cfg, lay = model.config, model.layout
    y = np.zeros(2 * lay.nq)
    y[lay.alpha] = statics.static_axial_state(model)
    y[lay.beta.start] = cfg.initial.lateral_displacement
    if lay.coupled:
        om = cfg.operation.rotary_speed
        if cfg.initial.steady_twist:
            t0 = mean_bit_torque(model)
            kup = cfg.drive.stiffness
            phit = t0 / kup if kup > 0.0 else 0.0
            y[lay.table] = phit
            y[lay.bha] = phit + t0 / model.pipe_stiffness
        y[lay.nq + lay.table] = om
        y[lay.nq + lay.bha] = om
    return y
