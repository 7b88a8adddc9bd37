"""Force laws of the model: small pure functions of state and parameters.

Each returns forces and writes nothing, and accepts scalars or NumPy arrays
(the result datasets evaluate them on whole time series).  The compiled right-hand side
(:mod:`drillvib.kernels`) inlines the same formulas; the tests check each law
here on its own and the kernel against these.  Sign conventions: docs/model.md.
"""

from __future__ import annotations

import numpy as np


def smooth_sign(x, scale: float):
    """Regularised sign, ``tanh(x / scale)`` [-].

    Used for sgn(V_pc) in eqs. 4 and 21 and for sgn(bit speed) in eq. 20.
    ``smooth_sign(0, s) == 0`` exactly, and it tends to sign(x) for |x| >> scale.
    """
    return np.tanh(np.asarray(x) / scale)


def hertz_normal_force(r, clearance: float, stiffness: float):
    """Hertz wall contact force magnitude (eq. 3) [N].

    .. math:: F_N = K_h (r - D_c)^{3/2} \\quad (r \\ge D_c), \\qquad 0 \\text{ otherwise}

    Parameters
    ----------
    r : radial displacement of the collar centre [m]
    clearance : radial clearance D_c [m]
    stiffness : Hertz stiffness K_h [N/m^1.5]

    The force acts on the collar towards the hole axis (along -r_hat).
    """
    pen = np.clip(np.asarray(r, dtype=float) - clearance, 0.0, None)
    return stiffness * pen * np.sqrt(pen)


def hertz_potential(r, clearance: float, stiffness: float):
    """Elastic energy stored in the Hertz contact, (2/5) K_h (r - Dc)^{5/2} [J]."""
    pen = np.clip(np.asarray(r, dtype=float) - clearance, 0.0, None)
    return 0.4 * stiffness * pen**2.5


def contact_slip_velocity(v, w, vdot, wdot, radius: float, spin):
    """Slip speed of the collar surface at the contact point (eq. 5) [m/s].

    .. math:: V_{pc} = r \\dot\\phi + R \\dot\\theta, \\qquad r\\dot\\phi = (v \\dot w - w \\dot v)/r

    with the whirl angle phi = atan2(w, v) (eq. 6, written with atan2).
    At r = 0 the whirl term is taken as 0.
    """
    r = np.hypot(v, w)
    whirl = np.divide(v * wdot - w * vdot, r, out=np.zeros_like(r, dtype=float), where=r > 0.0)
    return whirl + radius * np.asarray(spin)


def wall_contact_forces(
    v,
    w,
    vdot,
    wdot,
    spin,
    *,
    clearance: float,
    stiffness: float,
    friction: float,
    radius: float,
    slip_scale: float,
) -> tuple:
    """Wall contact at one station: (F_x, F_y, torque, F_N, F_t) (eqs. 3-6, 21).

    ``F_x, F_y`` [N] act on the collar centre in the X and Y directions, the
    torque [N m] on the collar about its axis (it goes to the BHA angle
    lambda); ``F_N`` >= 0 is the normal force magnitude and ``F_t`` the
    friction force along the tangent t = (-sin phi, cos phi).

    .. math:: F_t = -\\mu F_N \\operatorname{sgn}_\\varepsilon(V_{pc}), \\qquad T_{cont} = R F_t
    """
    r = np.hypot(v, w)
    fn = hertz_normal_force(r, clearance, stiffness)
    vpc = contact_slip_velocity(v, w, vdot, wdot, radius, spin)
    ft = -friction * fn * smooth_sign(vpc, slip_scale)
    rs = np.where(r > 0.0, r, 1.0)  # fn = 0 wherever r <= clearance, so r = 0 never divides a force
    fx = (-fn * v - ft * w) / rs
    fy = (-fn * w + ft * v) / rs
    return fx, fy, radius * ft, fn, ft


def mud_drag_force_density(vdot: np.ndarray, wdot: np.ndarray, density: float, drag: float, radius: float):
    """Quadratic mud drag per unit length (eq. 7, corrected pairing) [N/m].

    .. math:: f = -\\rho_f C_D R \\, \\mathbf{V} |\\mathbf{V}|

    which is ``-(1/2) rho_f C_D D V |V|`` with D = 2R.  Returns (f_x, f_y).
    """
    speed = np.hypot(vdot, wdot)
    c = density * drag * radius
    return -c * vdot * speed, -c * wdot * speed


def weight_on_bit(angle, static: float, fluctuation: float, bit_factor: int):
    """Bit axial force P = P0 + Pf sin(n theta) (eq. 9) [N]; compression < 0.

    ``angle`` is the collar angle theta [rad]: Omega t (axial-lateral model) or
    lambda (coupled model).
    """
    return static + fluctuation * np.sin(bit_factor * np.asarray(angle))


def bit_torque(
    speed,
    time,
    wob,
    *,
    f0: float,
    ft: float,
    decay: float,
    law: str = "velocity-weakening",
    speed_scale: float = 0.05,
):
    """Bit-rock torque on the BHA (eq. 20, read per model-notes §3) [N m].

    velocity-weakening (default)::

        T = -W (f0 + ft exp(-gamma |omega|)) sgn_eps(omega)

    time-decay (eq. 20 as printed, with its resisting direction explicit)::

        T = -W (f0 + ft exp(-gamma t)) sgn_eps(omega)

    with W = max(-P, 0) the compressive weight on bit [N] (no torque off bottom).

    Parameters
    ----------
    speed : bit angular speed omega [rad/s]
    time : time t [s] (time-decay law only)
    wob : axial bit force P [N], compression < 0
    f0, ft : bit constants [m]
    decay : gamma [s/rad] (velocity-weakening) or [1/s] (time-decay)
    """
    if law not in ("velocity-weakening", "time-decay"):
        raise ValueError(f"bit torque law {law!r}: must be 'velocity-weakening' or 'time-decay'")
    w = np.clip(-np.asarray(wob, dtype=float), 0.0, None)
    arg = np.abs(speed) if law == "velocity-weakening" else np.asarray(time)
    return -w * (f0 + ft * np.exp(-decay * arg)) * smooth_sign(speed, speed_scale)


def karnopp_bit_torque(
    speed,
    time,
    wob,
    holding_torque,
    *,
    f0: float,
    ft: float,
    decay: float,
    law: str = "velocity-weakening",
    band: float = 1e-3,
):
    """Bit torque with Karnopp's stick band (Karnopp 1985; docs/solver.md) [N m].

    Outside the band (|omega| >= band) the sliding law of :func:`bit_torque`
    with the exact sign.  Inside it the bit sticks: the torque is the
    ``holding_torque`` that keeps the BHA's angular acceleration at zero,
    saturated at the static torque T_s = W (f0 + ft) (time-decay law:
    W (f0 + ft exp(-gamma t))): beyond T_s the bit breaks away under the
    saturated torque and leaves the band.
    """
    if law not in ("velocity-weakening", "time-decay"):
        raise ValueError(f"bit torque law {law!r}: must be 'velocity-weakening' or 'time-decay'")
    w = np.clip(-np.asarray(wob, dtype=float), 0.0, None)
    speed = np.asarray(speed, dtype=float)
    arg = np.abs(speed) if law == "velocity-weakening" else np.asarray(time)
    slide = -w * (f0 + ft * np.exp(-decay * arg)) * np.sign(speed)
    ts = w * (f0 + ft * (1.0 if law == "velocity-weakening" else np.exp(-decay * np.asarray(time))))
    stick = np.clip(holding_torque, -ts, ts)
    return np.where(np.abs(speed) < band, stick, slide)


def drive_torque(time, table_angle, table_speed, rotary_speed: float, stiffness: float, damping: float):
    """Surface drive torque on the rotary table (eq. 18) [N m].

    .. math:: T_d = K_{up}(\\Omega t - \\phi_T) + C_{up}(\\Omega - \\dot\\phi_T)
    """
    return stiffness * (rotary_speed * np.asarray(time) - table_angle) + damping * (rotary_speed - table_speed)
