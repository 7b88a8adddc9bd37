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

The whole BHA (docs/model.md §4.2) starts from its static state in the
inclined hole instead of straight: the static state of
:func:`drillvib.model.bha_statics.static_state` projected on the modal basis
(``model.static_lateral``), made an exact equilibrium of the modal equations
by :func:`modal_static_state` (Hertz walls at the stations instead of the
statics' rigid walls at the nodes, the axial-lateral strain coupling), plus
the same perturbation of the first mode, but in an inclined hole in Y, across
the plane of the inclination: an X perturbation would push a BHA that rests
on the low-side wall into it (1 mm into the wall is about 21 MN of Hertz force at the
preset's stiffness).
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import scipy.optimize

from drillvib.model import energy, statics
from drillvib.model.assembly import Layout, Model
from drillvib.model.kernels import rhs_numba
from drillvib.model.record import AXIAL_LATERAL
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


#: largest residual of an accepted static state: |M a| / max|gX| (the generalised forces against the lateral load)
STATIC_RESIDUAL = 1e-6


def modal_static_state(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, beta): the static state of the modal equations with the forcing off [m].

    The zero of the axial and X-plane accelerations of the right-hand side at
    rest, without rotation (theta = 0, no unbalance, gyroscopic or friction
    force) and with P = P0: ``Ka alpha = (P0 - P_bal) phi`` with the strain
    coupling, ``(Kl + P0 Gl) beta + contact + coupling = gX``.  Started from
    the static axial state and ``model.static_lateral``; solved by MINPACK's
    hybrid Powell method (:func:`scipy.optimize.root`) to its default
    tolerance (relative 1.5e-8 of the coordinates).  Powell's method fails on
    some BHAs lying on the wall (the Hertz stations make the residual stiff:
    land-12in at 1-45 deg with 6 modes): then the state is the minimum of the
    potential energy V = V_el + V_P + V_g (:mod:`drillvib.model.energy`,
    whose gradient is minus these generalised forces), found by BFGS, and
    polished by Powell's method from there.  A state whose residual is above
    :data:`STATIC_RESIDUAL` warns (RuntimeWarning) and starts from the FE
    statics' projection.  Returns the start when there is no lateral load
    (gX = 0, the paper's span).
    """
    d, lay = model.data, model.layout
    alpha0 = statics.static_axial_state(model)
    beta0 = np.zeros(lay.n_lateral) if model.static_lateral is None else np.array(model.static_lateral)
    if not np.any(d.gX):
        return alpha0, beta0
    al = Layout("axial-lateral", lay.n_axial, lay.n_lateral)
    d0 = d._replace(p=d.p._replace(kind=AXIAL_LATERAL, rotary_speed=0.0, wob_fluctuation=0.0))
    at_rest = dataclasses.replace(model, layout=al, data=d0)
    idx = np.r_[al.alpha, al.beta]
    scale = np.concatenate(
        [np.maximum(np.abs(alpha0), 1e-6), np.full(lay.n_lateral, max(float(np.max(np.abs(beta0))), 1e-6))]
    )
    load = float(np.max(np.abs(d.gX)))

    def state(x):
        y = np.zeros(2 * al.nq)
        y[idx] = x * scale
        return y

    def force(x):  # the generalised forces M a [N] at rest
        f = rhs_numba(0.0, state(x), d0)[al.nq + idx]
        return np.concatenate(
            [np.linalg.solve(d.Ma_inv, f[: lay.n_axial]), np.linalg.solve(d.Ml_inv, f[lay.n_axial :])]
        )

    def residual(x):  # scaled by the lateral load
        return force(x) / load

    def potential(x):
        y = state(x)
        return float(energy.elastic_energy(at_rest, 0.0, y) + energy.wob_potential(at_rest, 0.0, y)
                     + energy.gravity_potential(at_rest, 0.0, y))  # fmt: skip

    x0 = np.concatenate([alpha0, beta0]) / scale
    sol = scipy.optimize.root(residual, x0, method="hybr")
    if not sol.success:
        low = scipy.optimize.minimize(potential, x0, jac=lambda x: -force(x) * scale, method="BFGS",
                                      options={"gtol": 1e-10 * load * float(np.max(scale)), "maxiter": 5000})  # fmt: skip
        sol = scipy.optimize.root(residual, low.x, method="hybr")
        if not sol.success and np.max(np.abs(residual(low.x))) < np.max(np.abs(sol.fun)):
            sol = scipy.optimize.OptimizeResult(x=low.x, fun=residual(low.x))
    if np.max(np.abs(sol.fun)) > STATIC_RESIDUAL:
        warnings.warn(
            f"the static state of the BHA's modal model did not converge (residual {np.max(np.abs(sol.fun)):.2g} of "
            "the lateral load): the run starts from the FE statics' state instead",
            RuntimeWarning,
            stacklevel=2,
        )
        return alpha0, beta0
    x = sol.x * scale
    return x[: lay.n_axial], x[lay.n_axial :]


def initial_state(model: Model) -> np.ndarray:
    """The default initial state vector y0 = [q0, qdot0] (see the module docstring)."""
    lay, p = model.layout, model.data.p
    y = np.zeros(2 * lay.nq)
    if model.whole_bha:
        y[lay.alpha], y[lay.beta] = modal_static_state(model)
    else:
        y[lay.alpha] = statics.static_axial_state(model)
    # the perturbation: in X, but in Y (across the low side's plane) when gravity loads the BHA laterally,
    # turned by initial.lateral_phase in the sense of rotation (X toward Y)
    inclined = model.whole_bha and bool(np.any(model.data.gX))
    d0, phase = model.initial_lateral_displacement, float(model.config.initial.lateral_phase)
    if phase == 0.0:
        y[(lay.gamma if inclined else lay.beta).start] += d0
    else:
        c, s = d0 * math.cos(phase), d0 * math.sin(phase)
        y[lay.beta.start] += -s if inclined else c  # the default direction Y turned by phase: (-sin, cos)
        y[lay.gamma.start] += c if inclined else s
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
