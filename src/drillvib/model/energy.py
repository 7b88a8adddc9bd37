"""Mechanical energy and power of every non-conservative term (docs/model.md §5).

Used by the conservation and power-balance tests and available to users for
checking their own runs.  Pure functions of (model, t, y) for one state.

Energy
    E = T + V_el (+ V_P), with T = 1/2 qdot^T M(q) qdot (the full mass matrix,
    unbalance and gyroscopic borders included, coupled model), V_el the strain
    energy of the axial, bending and axial-lateral coupling terms, the pipe
    twist and the Hertz contacts, and V_P = 1/2 P (b^T G b + g^T G g) -
    (P - P_bal) phi^T alpha the potential of a *constant* bit force (valid only
    with Pf = 0: with a fluctuating P its work is a power term instead).

Power (dE/dt = sum of these, with E excluding V_P)
    damping, drag, wall friction, bit torque, drive, pipe damping, and the
    work rate of the bit force P(t) on the axial modes and the span's
    geometric stiffness.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import block_diag

from drillvib.model.assembly import Model
from drillvib.model.kernels import bit_torque_of_state
from drillvib.physics import forces


def _split(model: Model, t: float, y: np.ndarray):
    lay, d = model.layout, model.data
    nq = lay.nq
    q, qd = y[:nq], y[nq:]
    if lay.coupled:
        th, thd = q[lay.bha], qd[lay.bha]
    else:
        th, thd = d.p.rotary_speed * t, d.p.rotary_speed
    return q, qd, th, thd


def mass_matrix(model: Model, t: float, y: np.ndarray) -> np.ndarray:
    """M(q), the matrix of the kinetic energy's quadratic form in qdot."""
    lay, d = model.layout, model.data
    q, _, th, _ = _split(model, t, y)
    blocks = [model.Ma, model.Ml, model.Ml]
    if lay.coupled:
        blocks += [[[d.p.table_inertia]], [[d.p.bha_inertia]]]
    Mm = block_diag(*blocks)
    if lay.coupled:
        be, ga = q[lay.beta], q[lay.gamma]
        bb = -np.sin(th) * d.eR + d.Gr @ ga
        bg = np.cos(th) * d.eR - d.Gr @ be
        Mm[lay.beta, lay.bha] = Mm[lay.bha, lay.beta] = bb
        Mm[lay.gamma, lay.bha] = Mm[lay.bha, lay.gamma] = bg
    return Mm


def kinetic_energy(model: Model, t: float, y: np.ndarray) -> float:
    """T2 = 1/2 qdot^T M(q) qdot [J] (axial-lateral: the part quadratic in qdot)."""
    qd = y[model.layout.nq :]
    return 0.5 * float(qd @ mass_matrix(model, t, y) @ qd)


def _span_fields(model: Model, y: np.ndarray):
    lay, d = model.layout, model.data
    q = y[: lay.nq]
    vs, ws = d.Zsq @ q[lay.beta], d.Zsq @ q[lay.gamma]
    eps = d.Fsq @ q[lay.alpha]
    return vs, ws, eps


def _stations(model: Model, y: np.ndarray):
    lay, d = model.layout, model.data
    nq = lay.nq
    q, qd = y[:nq], y[nq:]
    return d.Zc @ q[lay.beta], d.Zc @ q[lay.gamma], d.Zc @ qd[lay.beta], d.Zc @ qd[lay.gamma]


def elastic_energy(model: Model, t: float, y: np.ndarray) -> float:
    """V_el [J]: axial + bending + axial-lateral coupling + pipe twist + Hertz contacts."""
    lay, d = model.layout, model.data
    q = y[: lay.nq]
    al, be, ga = q[lay.alpha], q[lay.beta], q[lay.gamma]
    vs, ws, eps = _span_fields(model, y)
    lat2 = vs**2 + ws**2
    e = 0.5 * al @ d.Ka @ al + 0.5 * be @ d.Kl @ be + 0.5 * ga @ d.Kl @ ga
    e += float(np.sum(d.wEA * (0.5 * eps * lat2 + (1.0 if d.p.cubic_stiffening else 0.0) * lat2**2 / 8.0)))
    v, w, _, _ = _stations(model, y)
    e += float(np.sum(forces.hertz_potential(np.hypot(v, w), d.p.clearance, d.p.hertz_stiffness)))
    if lay.coupled:
        e += 0.5 * d.p.pipe_stiffness * (q[lay.bha] - q[lay.table]) ** 2
    return float(e)


def wob_potential(model: Model, t: float, y: np.ndarray) -> float:
    """V_P [J] of a constant bit force (meaningful only when Pf = 0)."""
    lay, d = model.layout, model.data
    q, _, th, _ = _split(model, t, y)
    P = forces.weight_on_bit(th, d.p.wob_static, d.p.wob_fluctuation, d.p.bit_factor)
    be, ga = q[lay.beta], q[lay.gamma]
    return float(0.5 * P * (be @ d.Gl @ be + ga @ d.Gl @ ga) - (P - d.p.wob_balance) * d.bphi @ q[lay.alpha])


def mechanical_energy(model: Model, t: float, y: np.ndarray, *, include_wob: bool = True) -> float:
    """E = T2 + V_el (+ V_P if ``include_wob``) [J]."""
    e = kinetic_energy(model, t, y) + elastic_energy(model, t, y)
    return e + (wob_potential(model, t, y) if include_wob else 0.0)


def powers(model: Model, t: float, y: np.ndarray) -> dict[str, float]:
    """Power [W] of each non-conservative term at (t, y); positive = energy in.

    In the coupled model their sum equals d/dt of ``mechanical_energy(...,
    include_wob=False)``.  Keys: damping, drag, friction, bit, drive,
    pipe_damping, wob.
    """
    lay, d = model.layout, model.data
    p = d.p
    q, qd, th, thd = _split(model, t, y)
    ald, bed, gad = qd[lay.alpha], qd[lay.beta], qd[lay.gamma]
    out = {
        "damping": float(-(ald @ d.Ca @ ald) - bed @ d.Cl @ bed - gad @ d.Cl @ gad),
    }
    vdot, wdot = d.Zq @ bed, d.Zq @ gad
    out["drag"] = float(-np.sum(d.wdrag * np.hypot(vdot, wdot) ** 3))
    v, w, vd, wd = _stations(model, y)
    _, _, _, fn, ft = forces.wall_contact_forces(
        v, w, vd, wd, thd, clearance=p.clearance, stiffness=p.hertz_stiffness, friction=p.friction, radius=p.collar_radius, slip_scale=p.slip_speed
    )
    vpc = forces.contact_slip_velocity(v, w, vd, wd, p.collar_radius, thd)
    out["friction"] = float(np.sum(ft * vpc))
    P = float(forces.weight_on_bit(th, p.wob_static, p.wob_fluctuation, p.bit_factor))
    be, ga = q[lay.beta], q[lay.gamma]
    out["wob"] = float((P - p.wob_balance) * d.bphi @ ald - P * (be @ d.Gl @ bed + ga @ d.Gl @ gad))
    if lay.coupled:
        phitd, lamd = qd[lay.table], qd[lay.bha]
        tbit = bit_torque_of_state(t, y, d)
        tdrv = forces.drive_torque(t, q[lay.table], phitd, p.rotary_speed, p.drive_stiffness, p.drive_damping)
        out["bit"] = float(tbit * lamd)
        out["drive"] = float(tdrv * phitd)
        out["pipe_damping"] = float(-p.pipe_damping * (lamd - phitd) ** 2)
        # the friction torque's power R F_t lambdadot is inside "friction" (F_t V_pc)
    else:
        out["friction"] = float(np.sum(ft * (vpc - p.collar_radius * thd)))  # spin is prescribed: its share goes to the motor
        out["bit"] = out["drive"] = out["pipe_damping"] = 0.0
    return out
