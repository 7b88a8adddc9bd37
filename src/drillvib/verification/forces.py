"""The prescribed and non-conservative forces of the one-mode models, as SymPy expressions.

The spin of the collar, the weight on bit P(t) (eq. 9), the wall contact at
the mid-span station (eqs. 3-6, 21) and the bit torque (eq. 20).  Everything
is SI.
"""

from __future__ import annotations

from drillvib.verification.symbols import P, beta, beta_d, gamma, gamma_d, lam, lam_d, t
from drillvib.verification.sympy_required import sp


def spin(kind: str) -> tuple[sp.Expr, sp.Expr]:
    """(theta, theta_dot): the collar angle and spin speed of the model."""
    if kind == "coupled":
        return lam, lam_d
    return P["Omega"] * t, P["Omega"]


def axial_force(kind: str) -> sp.Expr:
    """P(t) = P0 + Pf sin(n theta) (eq. 9), compression negative."""
    th, _ = spin(kind)
    return P["P_0"] + P["P_f"] * sp.sin(P["n"] * th)


def contact_quantities(kind: str, zc: sp.Expr) -> dict[str, sp.Expr]:
    """Wall contact at the station (eqs. 3-6, 21), with zeta(s_c) = ``zc``.

    Returns r, the slip speed V_pc, F_N, F_t and the force components F_x, F_y
    on the collar centre.  F_N acts along -r_hat, F_t along t_hat = (-w, v)/r.
    """
    _, thd = spin(kind)
    v, w = zc * beta, zc * gamma
    vd, wd = zc * beta_d, zc * gamma_d
    r = sp.sqrt(v**2 + w**2)
    vpc = (v * wd - w * vd) / r + P["R"] * thd
    fn = P["K_h"] * sp.Max(r - P["D_c"], 0) ** sp.Rational(3, 2)
    ft = -P["mu"] * fn * sp.tanh(vpc / P["v_eps"])
    fx = (-fn * v - ft * w) / r
    fy = (-fn * w + ft * v) / r
    return {"r": r, "V_pc": vpc, "F_N": fn, "F_t": ft, "F_x": fx, "F_y": fy}


def bit_torque() -> sp.Expr:
    """T_bit = -W (f0 + ft exp(-gamma_b a)) tanh(lambda_dot / w_eps), W = max(-P_W, 0).

    a = |lambda_dot| for the velocity-weakening law (L = 0), a = t for the
    literal time-decay law of eq. 20 (L = 1); P_W = P(t) (dynamic weight,
    L_W = 1) or P0 (static weight, L_W = 0).
    """
    pw = P["w_dyn"] * axial_force("coupled") + (1 - P["w_dyn"]) * P["P_0"]
    wob = sp.Max(-pw, 0)
    arg = (1 - P["law"]) * sp.Abs(lam_d) + P["law"] * t
    return -wob * (P["f_0"] + P["f_t"] * sp.exp(-P["g_b"] * arg)) * sp.tanh(lam_d / P["w_eps"])
